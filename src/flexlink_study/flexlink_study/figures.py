"""The study's figures, in the spirit of the paper's Figs. 3–10, from RunData.

write_figures(runs, out_dir) writes:
  surface_<label>.png   deflection c(ν, t) over the link and time, one per run
  tip_deflection.png    c_l(t) of every run
  hub_angle.png         ξ(t) of every run against ξ_d
  tracking_error.png    |ξ_e(t)| of every run (log scale)
  inputs_<label>.png    U_d, U and ϖ of each run that has U_d (DIFTC), faults shaded
  adaptive_<label>.png  ω̂, ℵ̂ and σ̂ of each run that has them
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .rundata import RunData


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def fault_intervals(run: RunData) -> list[tuple[float, float]]:
    """(start, end) of each stretch of samples with a fault active."""
    a = np.asarray(run.fault_active, dtype=bool)
    if not len(a):
        return []
    edges = np.diff(a.astype(int))
    starts = [int(i) for i in np.nonzero(edges == 1)[0] + 1]
    ends = [int(i) for i in np.nonzero(edges == -1)[0] + 1]
    if a[0]:
        starts.insert(0, 0)
    if a[-1]:
        ends.append(len(a) - 1)
    return [(float(run.t[s]), float(run.t[e])) for s, e in zip(starts, ends, strict=True)]


def _shade(ax: Any, run: RunData) -> None:
    for i, (a, b) in enumerate(fault_intervals(run)):
        ax.axvspan(a, b, color="tab:red", alpha=0.12, lw=0, label="fault" if i == 0 else None)


def _label(run: RunData) -> str:
    return str(run.meta.get("label", run.controller))


def surface(run: RunData, path: Path) -> Path:
    plt = _plt()
    fig = plt.figure(figsize=(7, 5))
    ax = fig.add_subplot(projection="3d")
    if run.profile_c.size:
        T, NU = np.meshgrid(run.profile_t, run.profile_nu, indexing="ij")
        ax.plot_surface(T, NU, 1e3 * run.profile_c, cmap="viridis", linewidth=0,
                        antialiased=True, rcount=120, ccount=40)
    ax.set_xlabel("t (s)")
    ax.set_ylabel("ν (m)")
    ax.set_zlabel("c(ν, t) (mm)")
    ax.set_title(f"Deflection of the link: {_label(run)}")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _overlay(runs: Sequence[RunData], path: Path, series: Callable[[RunData], np.ndarray],
             ylabel: str, title: str,
             log: bool = False, reference: bool = False) -> Path:
    plt = _plt()
    fig, ax = plt.subplots(figsize=(8, 4.2))
    _shade(ax, runs[0])
    for r in runs:
        ax.plot(r.t, series(r), lw=1.1, label=_label(r))
    if reference:
        ax.plot(runs[0].t, runs[0].xi_d, "k--", lw=1, label="ξ_d")
    if log:
        ax.set_yscale("log")
    ax.set_xlabel("t (s)")
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, ncol=2)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def inputs(run: RunData, path: Path) -> Path:
    plt = _plt()
    fig, axes = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    for ax in axes:
        _shade(ax, run)
        ax.grid(alpha=0.3)
    axes[0].plot(run.t, run.state["U_d"], lw=1.2, label="U_d (desired)")
    axes[0].plot(run.t, run.U, lw=1.0, ls="--", label="U = D(u) (dead-zone output)")
    axes[0].plot(run.t, run.u, lw=0.8, alpha=0.7, label="u (command)")
    axes[0].set_ylabel("N·m")
    axes[0].legend(fontsize=8)
    axes[1].plot(run.t, run.U, lw=1.0, label="U")
    axes[1].plot(run.t, run.varpi, lw=1.0, label="ϖ (applied, after faults)")
    axes[1].set_ylabel("N·m")
    axes[1].set_xlabel("t (s)")
    axes[1].legend(fontsize=8)
    axes[0].set_title(f"Inputs: {_label(run)} (faults shaded)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def adaptive(run: RunData, path: Path) -> Path:
    plt = _plt()
    names: list[str] = [n for n in ("omega_hat", "aleph_hat") if n in run.state]
    sig = [n for n in run.state if n.startswith("sigma_hat_")]
    fig, axes = plt.subplots(2, 1, figsize=(8, 5.5), sharex=True)
    for n in names:
        axes[0].plot(run.t, run.state[n], label=n)
    for n in sig:
        axes[1].plot(run.t, run.state[n], label=n)
    for ax in axes:
        _shade(ax, run)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    axes[1].set_xlabel("t (s)")
    axes[0].set_title(f"Adaptive states: {_label(run)}")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def write_figures(runs: Sequence[RunData], out_dir: Path) -> list[Path]:
    """All figures of the study for these runs; returns the files written."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    runs = list(runs)
    if not runs:
        return []
    files = [surface(r, out_dir / f"surface_{_label(r)}.png") for r in runs]
    files.append(_overlay(runs, out_dir / "tip_deflection.png", lambda r: 1e3 * r.c_l,
                          "c_l (mm)", "Tip deflection"))
    files.append(_overlay(runs, out_dir / "hub_angle.png", lambda r: r.xi, "ξ (rad)",
                          "Hub angle against the reference", reference=True))
    files.append(_overlay(runs, out_dir / "tracking_error.png",
                          lambda r: np.maximum(np.abs(r.xi - r.xi_d), 1e-6), "|ξ_e| (rad)",
                          "Tracking error", log=True))
    for r in runs:
        if "U_d" in r.state:
            files.append(inputs(r, out_dir / f"inputs_{_label(r)}.png"))
        if "omega_hat" in r.state:
            files.append(adaptive(r, out_dir / f"adaptive_{_label(r)}.png"))
    return files
