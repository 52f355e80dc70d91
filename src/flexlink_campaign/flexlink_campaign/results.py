"""What a finished campaign writes: runs.parquet, summaries, figures, the worst runs' bags.

Only rows travel from the workers; the worst runs' histories are simulated again here from
their rows' scenarios (by the single loop, flexlink_study.closed_loop.run, with deflection
profiles), so no history is ever held for the whole campaign.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from flexlink_study.closed_loop import run as run_single
from flexlink_study.metrics import METRIC_LABELS
from flexlink_study.rundata import RunData

from .runner import METRICS, metric_row
from .spec import CampaignSpec, scenario_from_description

SUMMARY_METRICS = [m for m in METRICS if m != "bounded"]


def _plt() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save_figure(fig: Any, title: str, path: Path) -> Path:
    """Title, lay out, write as PNG and close a figure."""
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    _plt().close(fig)
    return path


def column(table: Any, name: str) -> np.ndarray:
    return np.asarray(table.column(name).to_numpy(zero_copy_only=False))


def summarize(table: Any) -> dict[str, dict[str, Any]]:
    """Per controller label: runs, fraction bounded, and median / p95 / worst of each
    metric (worst = largest; a settle time that never comes is inf; NaN where a metric
    does not apply)."""
    labels = column(table, "label")
    out: dict[str, dict[str, Any]] = {}
    for label in dict.fromkeys(labels.tolist()):
        sel = labels == label
        entry: dict[str, Any] = {"runs": int(sel.sum()),
                                 "bounded_fraction": float(column(table, "bounded")[sel].mean())}
        for m in SUMMARY_METRICS:
            v = column(table, m)[sel].astype(float)
            v = v[~np.isnan(v)]
            if not len(v):
                continue
            # empirical quantiles (no interpolation: a settle time may be inf)
            q = np.quantile(v, [0.5, 0.95], method="inverted_cdf")
            entry[m] = {"median": float(q[0]), "p95": float(q[1]), "worst": float(np.max(v))}
        out[label] = entry
    return out


def _fmt(v: float) -> str:
    return "never" if math.isinf(v) else f"{v:.4g}"


def summary_markdown(summary: dict[str, dict[str, Any]], spec: CampaignSpec) -> str:
    labels = list(summary)
    lines = [f"# Campaign {spec.name}: {spec.n_runs} runs ({spec.histories} histories × "
             f"{len(spec.entries)} controllers), {spec.duration:g} s each", "",
             "median / p95 / worst of each metric, per controller", "",
             "| metric | " + " | ".join(labels) + " |", "|---|" + "---|" * len(labels)]
    lines.append("| bounded runs | " + " | ".join(
        f"{100 * summary[k]['bounded_fraction']:.1f} %" for k in labels) + " |")
    for m in SUMMARY_METRICS:
        cells = []
        for k in labels:
            s = summary[k].get(m)
            cells.append("—" if s is None else
                         f"{_fmt(s['median'])} / {_fmt(s['p95'])} / {_fmt(s['worst'])}")
        lines.append(f"| {METRIC_LABELS[m]} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def distribution_figure(table: Any, spec: CampaignSpec, path: Path) -> Path:
    """Box plots of the metrics per controller (settle times that never come at the end)."""
    plt = _plt()
    labels = list(dict.fromkeys(column(table, "label").tolist()))
    shown = ["cl_settle_time_s", "max_abs_cl_after_2s_m", "mean_abs_xi_e_8_10s_rad",
             "abs_xi_e_10s_rad", "peak_abs_varpi_Nm", "total_variation_u_Nm"]
    fig, axes = plt.subplots(2, 3, figsize=(13, 7))
    lab = column(table, "label")
    for ax, m in zip(axes.flat, shown, strict=True):
        data = []
        for k in labels:
            v = column(table, m)[lab == k].astype(float)
            if m == "cl_settle_time_s":
                v = np.where(np.isinf(v), spec.duration, v)
            data.append(v[np.isfinite(v)])
        ax.boxplot(data, whis=(5, 95), showfliers=True, flierprops={"markersize": 2})
        ax.set_xticks(range(1, len(labels) + 1), labels, rotation=20)
        ax.set_title(METRIC_LABELS[m], fontsize=9)
        if m != "cl_settle_time_s" and all(len(d) and np.all(d > 0) for d in data):
            ax.set_yscale("log")
        ax.grid(alpha=0.3)
    return save_figure(fig, f"Campaign {spec.name}: {spec.histories} histories per controller "
                       "(boxes: quartiles; whiskers: 5–95 %; never settled = duration)", path)


def worst_rows(table: Any, metric: str, n: int) -> dict[str, list[int]]:
    """Per label, the row positions of the n largest values of ``metric`` (NaN last)."""
    labels = column(table, "label")
    values = column(table, metric).astype(float)
    out = {}
    for label in dict.fromkeys(labels.tolist()):
        pos = np.nonzero(labels == label)[0]
        v = np.where(np.isnan(values[pos]), -np.inf, values[pos])
        order = np.argsort(-v, kind="stable")[:n]
        out[label] = [int(pos[i]) for i in order]
    return out


def trajectories_figure(runs: list[RunData], title: str, path: Path) -> Path:
    """c_l, ξ − ξ_d and ϖ of some runs, one colour each."""
    plt = _plt()
    fig, axes = plt.subplots(3, 1, figsize=(9, 8), sharex=True)
    for r in runs:
        lab = str(r.meta.get("name", r.controller)).rsplit("/", 2)[-2]
        axes[0].plot(r.t, 1e3 * r.c_l, lw=0.8, label=f"run {lab}")
        axes[1].plot(r.t, r.xi - r.xi_d, lw=0.8)
        axes[2].plot(r.t, r.varpi, lw=0.6)
    axes[0].set_ylabel("c_l (mm)")
    axes[1].set_ylabel("ξ − ξ_d (rad)")
    axes[2].set_ylabel("ϖ (N·m)")
    axes[2].set_xlabel("t (s)")
    axes[0].legend(fontsize=8)
    for ax in axes:
        ax.grid(alpha=0.3)
    return save_figure(fig, title, path)


BagWriter = Callable[[RunData, str, int], None]  # (run, path, campaign run): bags.write_run_bag


def worst_run(row: dict[str, Any], bag: str | None,
              writer: BagWriter | None = None) -> tuple[RunData, float]:
    """A row's run again by the single loop (with profiles), written by ``writer`` to
    ``bag``; returns the run and the largest |difference| of a metric to the row's (a Dask
    task)."""
    run = run_single(scenario_from_description(json.loads(row["scenario"])))
    again = metric_row(run)
    diff = 0.0
    for m in SUMMARY_METRICS:
        a, b = float(row[m]), float(again[m])
        if not (a == b or (math.isnan(a) and math.isnan(b))):
            diff = max(diff, abs(a - b))
    if bag is not None and writer is not None:
        writer(run, bag, int(row["run"]))
    return run, diff


def write_outputs(table: Any, spec: CampaignSpec, out: Path, client: Any = None,
                  bags: BagWriter | None = None) -> dict:
    """runs.parquet, summary.{json,md}, figures/, worst/ under ``out``; the worst runs are
    simulated again (and written as bags by ``bags``, e.g. bags.write_run_bag) on
    ``client``'s cluster if given."""
    import pyarrow.parquet as pq

    out.mkdir(parents=True, exist_ok=True)
    pq.write_table(table, out / "runs.parquet")
    summary = summarize(table)
    (out / "summary.json").write_text(json.dumps(summary, indent=1) + "\n")
    (out / "summary.md").write_text(summary_markdown(summary, spec))
    figs = out / "figures"
    figs.mkdir(exist_ok=True)
    distribution_figure(table, spec, figs / "metrics_by_controller.png")
    metric, n = spec.worst["metric"], int(spec.worst["n"])
    worst_doc: dict[str, list] = {}
    wdir = out / "worst"
    wdir.mkdir(exist_ok=True)
    jobs = []
    for label, rows in worst_rows(table, metric, n).items():
        for i in rows:
            row = table.slice(i, 1).to_pylist()[0]
            bag = str(wdir / f"{label}-run{row['run']:06d}") if bags is not None else None
            jobs.append((label, row, bag))
    if client is not None:
        futures = [client.submit(worst_run, row, bag, bags, pure=False)
                   for _, row, bag in jobs]
        done = client.gather(futures)
    else:
        done = [worst_run(row, bag, bags) for _, row, bag in jobs]
    by_label: dict[str, list[RunData]] = {}
    for (label, row, bag), (run, diff) in zip(jobs, done, strict=True):
        entry: dict[str, Any] = {"run": int(row["run"]), metric: float(row[metric]),
                                 "single_loop_metric_max_abs_diff": diff}
        if bag is not None:
            entry["bag"] = bag
        worst_doc.setdefault(label, []).append(entry)
        by_label.setdefault(label, []).append(run)
    for label, runs in by_label.items():
        if runs:
            trajectories_figure(runs, f"{label}: the {len(runs)} worst runs by "
                                f"{METRIC_LABELS[metric]}", figs / f"worst_{label}.png")
    (out / "worst.json").write_text(json.dumps(worst_doc, indent=1) + "\n")
    return summary
