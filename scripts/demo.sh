#!/usr/bin/env bash
# Quick start, command 1: set up, install relalt, and run the main job (relalt demo).
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/setup.sh"
"$VENV_PY" -m pip install -q --disable-pip-version-check "$ROOT[cli]"
cd "$ROOT"
"$ROOT/.venv/bin/relalt" demo "$@"
