"""The study's metrics of one run (issue: the paper's simulation study reproduced).

Every number is computed from a :class:`RunData`, so the offline study and a recorded bag
give the same table. Times are in s, angles in rad, deflections in m, torques in N·m.
"""

from __future__ import annotations

import math

import numpy as np

from .rundata import RunData

CL_SETTLE_BAND = 1e-3  # m
BOUND_XI = 100.0  # rad: a run beyond this has diverged
LINK_LENGTH = 0.419  # m: a tip deflection beyond the link length has diverged

METRIC_LABELS = {
    "cl_settle_time_s": "time after which |c_l| < 1 mm (s)",
    "max_abs_cl_after_2s_m": "max |c_l| after 2 s (m)",
    "abs_xi_e_5s_rad": "|ξ_e| at 5 s (rad)",
    "abs_xi_e_10s_rad": "|ξ_e| at 10 s (rad)",
    "mean_abs_xi_e_8_10s_rad": "mean |ξ_e| over 8–10 s (rad)",
    "peak_abs_varpi_Nm": "peak |ϖ| (N·m)",
    "total_variation_u_Nm": "total variation of u (N·m)",
    "max_abs_U_minus_U_d_after_0_5s_Nm": "max |U − U_d| after 0.5 s (N·m)",
    "bounded": "bounded",
}


def settle_time(t: np.ndarray, y: np.ndarray, band: float) -> float | None:
    """First time after which |y| stays below ``band`` to the end; None if it never does."""
    outside = np.nonzero(np.abs(y) >= band)[0]
    if len(outside) == 0:
        return float(t[0])
    last = outside[-1]
    if last == len(t) - 1:
        return None
    return float(t[last + 1])


def value_at(t: np.ndarray, y: np.ndarray, when: float) -> float:
    """y at the sample nearest ``when``; NaN when the run does not reach it."""
    if len(t) == 0 or when > t[-1] + 0.5 * _dt(t) or when < t[0]:
        return math.nan
    return float(y[int(np.argmin(np.abs(t - when)))])


def _dt(t: np.ndarray) -> float:
    return float(t[1] - t[0]) if len(t) > 1 else 0.0


# the window of each metric, which compute_metrics reads and a report checks against the
# bag's holes: (t0, t1); t1 None: to the end of the run; t0 == t1: one point
METRIC_WINDOWS: dict[str, tuple[float, float | None]] = {
    "cl_settle_time_s": (0.0, None),
    "max_abs_cl_after_2s_m": (2.0, None),
    "abs_xi_e_5s_rad": (5.0, 5.0),
    "abs_xi_e_10s_rad": (10.0, 10.0),
    "mean_abs_xi_e_8_10s_rad": (8.0, 10.0),
    "peak_abs_varpi_Nm": (0.0, None),
    "total_variation_u_Nm": (0.0, None),
    "max_abs_U_minus_U_d_after_0_5s_Nm": (0.5, None),
    "bounded": (0.0, None),
}

def _window(t: np.ndarray, y: np.ndarray, t0: float, t1: float | None = None) -> np.ndarray:
    mask = t >= t0 if t1 is None else (t >= t0) & (t <= t1)
    return y[mask]


def _max_abs(y: np.ndarray) -> float:
    return float(np.max(np.abs(y))) if len(y) else math.nan


def compute_metrics(run: RunData) -> dict[str, float | bool | None]:
    """The metrics table row of one run (keys of :data:`METRIC_LABELS`)."""
    t = run.t
    xi_e = run.xi - run.xi_d
    finite = all(bool(np.all(np.isfinite(a))) for a in (run.xi, run.c_l, run.u, run.varpi))
    bounded = finite and _max_abs(run.xi) < BOUND_XI and _max_abs(run.c_l) < LINK_LENGTH
    W = METRIC_WINDOWS
    w = _window(t, np.abs(xi_e), *W["mean_abs_xi_e_8_10s_rad"])
    out: dict[str, float | bool | None] = {
        "cl_settle_time_s": settle_time(t, run.c_l, CL_SETTLE_BAND),
        "max_abs_cl_after_2s_m": _max_abs(_window(t, run.c_l, *W["max_abs_cl_after_2s_m"])),
        "abs_xi_e_5s_rad": abs(value_at(t, xi_e, W["abs_xi_e_5s_rad"][0])),
        "abs_xi_e_10s_rad": abs(value_at(t, xi_e, W["abs_xi_e_10s_rad"][0])),
        "mean_abs_xi_e_8_10s_rad": float(np.mean(w)) if len(w) else math.nan,
        "peak_abs_varpi_Nm": _max_abs(run.varpi),
        "total_variation_u_Nm": float(np.sum(np.abs(np.diff(run.u)))),
        "max_abs_U_minus_U_d_after_0_5s_Nm": (
            _max_abs(_window(t, run.U - run.state["U_d"],
                             *W["max_abs_U_minus_U_d_after_0_5s_Nm"])) if "U_d" in run.state
            else None),
        "bounded": bool(bounded),
    }
    return out


def _fmt(v: float | bool | None) -> str:
    if v is None:
        return "—"
    if isinstance(v, bool):
        return "yes" if v else "**no**"
    if isinstance(v, float) and math.isnan(v):
        return "n/a"
    return f"{v:.4g}"


def markdown_table(rows: dict[str, dict[str, float | bool | None]]) -> str:
    """Rows (run label → metrics) as a markdown table, one column per run."""
    labels = list(rows)
    lines = ["| metric | " + " | ".join(labels) + " |",
             "|---|" + "---|" * len(labels)]
    for key, text in METRIC_LABELS.items():
        cells = []
        for r in labels:
            v = rows[r].get(key)
            cells.append("never" if key == "cl_settle_time_s" and v is None else _fmt(v))
        label = text.replace("|", "\\|")  # a literal bar inside a markdown cell
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"
