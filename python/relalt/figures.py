"""The figures of a replay or a demo run (like the paper's Figs. 5-9): top_view.png, altitude.png,
velocity.png, ground.png. matplotlib is optional (the cli extra): without it, one line and no figure."""

from __future__ import annotations

import os
import sys
from typing import Dict, List

import numpy as np

from .cli_common import _plt


def write_plots(out: str, cols: Dict[str, np.ndarray], title: str, truth: bool) -> List[str]:
    """top_view.png, altitude.png, velocity.png (and ground.png when known) in `out`."""
    plt = _plt()
    if plt is None:
        print("relalt: matplotlib is not installed (pip install 'relalt[cli]'): no plots", file=sys.stderr)
        return []
    files = []
    k = cols["frame"]

    fig, ax = plt.subplots(figsize=(6, 6))
    ax.plot(cols["camera_east"], cols["camera_north"], "-", color="0.6", lw=1, label="camera")
    if truth:
        ax.plot(cols["true_east"], cols["true_north"], "k-", lw=1.5, label="truth")
    ax.plot(cols["east"], cols["north"], ".", ms=3, color="tab:orange", label="estimate")
    ax.plot(cols["filtered_east"], cols["filtered_north"], "-", color="tab:blue", lw=1.2, label="filtered")
    ax.set_xlabel("east [m]")
    ax.set_ylabel("north [m]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_title(f"{title}: top view")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    files.append(os.path.join(out, "top_view.png"))
    fig.savefig(files[-1], dpi=90, bbox_inches="tight")
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(8, 3.5))
    if truth:
        ax.plot(k, cols["true_altitude"], "k-", lw=1.5, label="truth")
    h, sh = cols["altitude"], cols["altitude_sigma"]
    ax.fill_between(k, h - 2 * sh, h + 2 * sh, color="tab:orange", alpha=0.25, lw=0, label="±2σ")
    ax.plot(k, h, ".", ms=3, color="tab:orange", label="estimate")
    ax.set_xlabel("frame")
    ax.set_ylabel("relative altitude h [m]")
    ax.set_title(f"{title}: relative altitude")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    files.append(os.path.join(out, "altitude.png"))
    fig.savefig(files[-1], dpi=90, bbox_inches="tight")
    plt.close(fig)

    fig, axes = plt.subplots(2, 1, figsize=(8, 5), sharex=True)
    for ax, comp in zip(axes, ("north", "east")):
        ax.plot(k, cols[f"raw_v_{comp}"], ".", ms=3, color="tab:orange", alpha=0.7, label="differencing")
        ax.plot(k, cols[f"filtered_v_{comp}"], "-", color="tab:blue", lw=1.2, label="filtered")
        if truth:
            ax.plot(k, cols[f"true_v_{comp}"], "k-", lw=1.2, label="truth")
        ax.set_ylabel(f"v {comp} [m/s]")
        ax.grid(True, alpha=0.3)
    axes[0].set_title(f"{title}: target velocity")
    axes[0].legend(loc="best", fontsize=8)
    axes[1].set_xlabel("frame")
    files.append(os.path.join(out, "velocity.png"))
    fig.savefig(files[-1], dpi=90, bbox_inches="tight")
    plt.close(fig)

    if np.isfinite(cols["ground_raw"]).any():
        fig, ax = plt.subplots(figsize=(8, 3.5))
        ax.plot(k, cols["ground_raw"], ".", ms=3, color="tab:orange", label="A_c − h")
        ax.plot(k, cols["ground_elevation"], "-", color="tab:blue", label="filtered")
        if truth:
            ax.plot(k, cols["true_ground_elevation"], "k-", label="truth")
        ax.set_xlabel("frame")
        ax.set_ylabel("ground elevation [m]")
        ax.set_title(f"{title}: ground elevation under the target")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize=8)
        files.append(os.path.join(out, "ground.png"))
        fig.savefig(files[-1], dpi=90, bbox_inches="tight")
        plt.close(fig)
    return files