import importlib.util
import os
import sys

import numpy as np
import pytest

ROOT = os.path.join(os.path.dirname(__file__), "..", "..")


@pytest.fixture
def rng():
    return np.random.default_rng(20261214)


def _write_camera_yaml(path, K, size=(640, 480)):
    """An OpenCV calibration YAML (of size (w, h) images, no distortion) for `relalt run --intrinsics`."""
    path.write_text(
        "%YAML:1.0\n---\n"
        f"image_width: {size[0]}\nimage_height: {size[1]}\n"
        "camera_matrix: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n"
        f"   data: [ {K.fx!r}, 0., {K.cx!r}, 0., {K.fy!r}, {K.cy!r}, 0., 0., 1. ]\n"
        "distortion_coefficients: !!opencv-matrix\n   rows: 1\n   cols: 5\n   dt: d\n"
        "   data: [ 0., 0., 0., 0., 0. ]\n")



@pytest.fixture(scope="session")
def write_camera_yaml():
    return _write_camera_yaml


def _load_by_path(rel, name=None):
    """The module at `rel` (relative to the repository: a bench script, an example), imported by
    path: they are scripts, not packages. Registered in sys.modules (dataclasses look it up)."""
    name = name or os.path.splitext(os.path.basename(rel))[0]
    spec = importlib.util.spec_from_file_location(name, os.path.join(ROOT, rel))
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod
    spec.loader.exec_module(mod)
    return mod


@pytest.fixture(scope="session")
def load_by_path():
    return _load_by_path


@pytest.fixture(scope="session")
def visp_cube(tmp_path_factory):
    """ViSP's real cube/ video with its reference (realdata.cube_sequence: the dots' centres, the
    calibration and each frame's solvePnP pose), made once per session."""
    import realdata as rd
    return rd.cube_sequence(str(tmp_path_factory.mktemp("cube")))
