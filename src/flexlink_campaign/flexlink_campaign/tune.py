"""Gain design: CMA-ES over each controller's gains, on fault histories, within the rig.

    tune [--campaign campaign.yaml] [--out results/tune] [--controllers diftc,pdc,bc,ftc]
         [--generations 12] [--popsize 8] [--train 8] [--test 64] [--torque-limit 1.28]
         [--seed 1] [--scheduler tcp://HOST:PORT] [--workers N]

The objective of a gain set, averaged over the training histories (each run 10 s, the
rig's torque limit in the loop: the plant clips at ``torque_limit`` and the controller
limits u to it)::

    J = t_settle / T + c_max / 1 cm + e_track / ξ_d + 0.01 · TV(u) / (T · τ_max)
        (1000 for a run that diverged)

t_settle: time after which |c_l| < 1 mm (T if never) and c_max: max |c_l| after 2 s: the
tip vibration's settling and what is left of it (with faults recurring to the end, the
1 mm band is seldom reached, so the size of what is left is the term that discriminates);
e_track: mean |ξ_e| over 8–10 s; TV(u): total variation of u (N·m): the torque's effort
and chatter; T = 10 s the run, ξ_d the reference, τ_max the torque limit. All are the
study's metrics (flexlink_study.metrics).

Every controller gets the same budget (generations × popsize gain sets, each on the same
training histories). The search runs over log10(gain / paper's gain) in [-2, 2] for the
gains listed in :data:`TUNED`, from the paper's gains (x = 0, σ0 = 0.5). The tuned and the
paper's gains are then compared on held-out histories (another seed), and each of the
paper's claims is checked on them (:func:`claims`).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from collections.abc import Mapping, Sequence
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from flexlink_control.gains import gains_class
from flexlink_study.closed_loop import Scenario
from flexlink_study.closed_loop import run as run_single

from .runner import close_client, make_client, rows_of
from .spec import CampaignSpec, history, parse_spec

TUNED: dict[str, tuple[str, ...]] = {
    "diftc": ("eta", "delta", "gamma", "k_xi", "k", "k1"),
    "pdc": ("k_d", "k_p"),
    "bc": ("k", "k1", "delta", "k_xi"),
    "ftc": ("k", "k1", "delta", "k_xi", "phi_omega"),
}
BOUND = 2.0  # |log10(gain / paper's)| <= 2
RIG_TORQUE = 1.28  # N m: the SRV02 at 10 V
VIBRATION_SCALE_M = 0.01  # 1 cm of tip deflection left after 2 s weighs as much as T of settling
UNBOUNDED_J = 1000.0  # a run that diverged (|xi| >= 100 rad or |c_l| >= l): worse than any other
DURATION = 10.0
DEFAULT_CAMPAIGN: dict[str, Any] = {
    "name": "tune", "histories": 1, "duration": DURATION,
    "scenario": {"faults": {"gap": [0.5, 2.0], "length": [0.2, 1.0], "phi": [0.3, 1.0]},
                 "plant": {"fraction": 0.1, "sensors": ["ideal", "rig"],
                           "initial_state": "paper"}},
}

# thresholds of the claims' checks (stated in the README)
SETTLE_CLAIM_S = 1.5
TRACK_NEAR_ZERO_RAD = 0.01
U_FOLLOWS_U_D_NM = 0.05


def paper_gains(controller: str) -> dict[str, float]:
    g = gains_class(controller)()
    return {k: float(getattr(g, k)) for k in TUNED[controller]}


def gains_of(controller: str, x: Sequence[float]) -> dict[str, float]:
    """The gain set of a point x (log10 of the ratio to the paper's, per tuned gain)."""
    paper = paper_gains(controller)
    return {k: paper[k] * 10.0 ** float(v) for k, v in zip(TUNED[controller], x, strict=True)}


def objective(row: Mapping[str, Any], xi_d: float, torque_limit: float) -> float:
    """J of one run (see the module doc)."""
    settle = row["cl_settle_time_s"]
    settle = DURATION if not math.isfinite(settle) else settle
    c_max = row["max_abs_cl_after_2s_m"]
    track = row["mean_abs_xi_e_8_10s_rad"]
    tv = row["total_variation_u_Nm"]
    if not (row["bounded"] and math.isfinite(track) and math.isfinite(tv)
            and math.isfinite(c_max)):
        return UNBOUNDED_J
    return (settle / DURATION + c_max / VIBRATION_SCALE_M + track / xi_d
            + 0.01 * tv / (DURATION * torque_limit))


class Evaluator:
    """Runs gain sets on histories, as batches (one plant group a history), on a cluster."""

    def __init__(self, spec: CampaignSpec, torque_limit: float, client: Any = None,
                 chunks: int = 2) -> None:
        self.spec, self.torque_limit, self.client, self.chunks = spec, torque_limit, client, chunks
        self.runs = 0

    def histories(self, seed: int, n: int) -> list[tuple]:
        spec = replace(self.spec, seed=seed, histories=n)
        out = []
        for i in range(n):
            plant, injector = history(spec, i)
            out.append((_with_limit(plant, self.torque_limit), injector))
        return out

    def rows(self, controller: str, gain_sets: Sequence[Mapping[str, float]],
             hists: Sequence[tuple]) -> list[list[dict[str, Any]]]:
        """rows[h][g]: the metric row of gain set g on history h."""
        P = len(gain_sets)
        scenarios = [Scenario(controller=controller, gains=dict(g), plant=plant,
                              injector=injector, duration=self.spec.duration,
                              xi_d=self.spec.xi_d, name=f"tune/{controller}/{h}/{j}")
                     for h, (plant, injector) in enumerate(hists)
                     for j, g in enumerate(gain_sets)]
        self.runs += len(scenarios)
        H = len(hists)
        per = max(1, math.ceil(H / self.chunks))
        pieces = [(h0, min(H, h0 + per)) for h0 in range(0, H, per)]
        labels = [controller] * P
        if self.client is not None:
            futures = [self.client.submit(rows_of, scenarios[h0 * P:h1 * P], P, h0 * P, h0,
                                          labels, pure=False) for h0, h1 in pieces]
            flat = [r for part in self.client.gather(futures) for r in part]
        else:
            flat = [r for h0, h1 in pieces
                    for r in rows_of(scenarios[h0 * P:h1 * P], P, h0 * P, h0, labels)]
        return [flat[h * P:(h + 1) * P] for h in range(H)]

    def J(self, controller: str, gain_sets: Sequence[Mapping[str, float]],
          hists: Sequence[tuple]) -> tuple[np.ndarray, list[list[dict]]]:
        rows = self.rows(controller, gain_sets, hists)
        J = np.array([[objective(r, self.spec.xi_d, self.torque_limit) for r in per_h]
                      for per_h in rows]).mean(axis=0)
        return J, rows


def _with_limit(plant: Any, limit: float) -> Any:
    return replace(plant, torque_limit=limit)


def tune_controller(ev: Evaluator, controller: str, train: Sequence[tuple], generations: int,
                    popsize: int, seed: int, log: Any = None) -> dict[str, Any]:
    """CMA-ES on one controller; every evaluated gain set is kept (the trade-off figure)."""
    import cma

    n = len(TUNED[controller])
    es = cma.CMAEvolutionStrategy(np.zeros(n), 0.5, {
        "popsize": popsize, "seed": seed + 1, "bounds": [-BOUND, BOUND], "verbose": -9,
        "maxiter": generations})
    evaluated: list[dict[str, Any]] = []
    best: tuple[float, list[float]] = (math.inf, [0.0] * n)
    paper_J, paper_rows = ev.J(controller, [paper_gains(controller)], train)
    evaluated.append(_point(controller, [0.0] * n, float(paper_J[0]), [r[0] for r in paper_rows],
                            "paper"))
    for gen in range(generations):
        xs = es.ask()
        J, rows = ev.J(controller, [gains_of(controller, x) for x in xs], train)
        es.tell(xs, J.tolist())
        for j, x in enumerate(xs):
            evaluated.append(_point(controller, list(x), float(J[j]),
                                    [per_h[j] for per_h in rows], f"gen{gen}"))
            if J[j] < best[0]:
                best = (float(J[j]), [float(v) for v in x])
        if log is not None:
            log(f"  {controller:<6} generation {gen + 1}/{generations}: best J {best[0]:.4f} "
                f"(paper's {paper_J[0]:.4f})")
    return {"controller": controller, "paper_J_train": float(paper_J[0]), "best_J_train": best[0],
            "x": best[1], "gains": gains_of(controller, best[1]),
            "paper_gains": paper_gains(controller), "evaluated": evaluated}


def _point(controller: str, x: list, J: float, rows: list[dict], tag: str) -> dict[str, Any]:
    settle = [DURATION if not math.isfinite(r["cl_settle_time_s"]) else r["cl_settle_time_s"]
              for r in rows]
    return {"tag": tag, "x": [float(v) for v in x], "J": J,
            "settle_s": float(np.mean(settle)),
            "cl_max_m": float(np.mean([r["max_abs_cl_after_2s_m"] for r in rows])),
            "track_rad": float(np.mean([r["mean_abs_xi_e_8_10s_rad"] for r in rows])),
            "tv_u_Nm": float(np.mean([r["total_variation_u_Nm"] for r in rows]))}


def stats(rows: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """median / p95 / worst of the metrics the claims use, over held-out runs."""
    out: dict[str, Any] = {"runs": len(rows),
                           "bounded_fraction": float(np.mean([r["bounded"] for r in rows]))}
    for m in ("cl_settle_time_s", "max_abs_cl_after_2s_m", "mean_abs_xi_e_8_10s_rad",
              "abs_xi_e_10s_rad", "peak_abs_varpi_Nm", "total_variation_u_Nm",
              "max_abs_U_minus_U_d_after_0_5s_Nm"):
        v = np.array([r[m] for r in rows], dtype=float)
        v = v[~np.isnan(v)]
        if len(v):
            q = np.quantile(v, [0.5, 0.95], method="inverted_cdf")
            out[m] = {"median": float(q[0]), "p95": float(q[1]), "worst": float(np.max(v))}
    return out


def claims(held: Mapping[str, Mapping[str, Any]], which: str) -> list[dict[str, Any]]:
    """The paper's claims (README §7) checked on held-out runs with ``which`` gains
    ("paper" | "tuned"); each: claim, verdict, the numbers it rests on."""
    def med(c: str, m: str) -> float:
        return float(held[c][which].get(m, {}).get("median", math.nan))

    out = []
    if "diftc" in held:
        s = med("diftc", "cl_settle_time_s")
        out.append({"claim": 1, "text": "DIFTC: deflection near zero within 1.5 s",
                    "holds": s <= SETTLE_CLAIM_S,
                    "numbers": f"median time to |c_l| < 1 mm: {s:.3g} s "
                               f"(p95 {held['diftc'][which]['cl_settle_time_s']['p95']:.3g})"})
        e = med("diftc", "mean_abs_xi_e_8_10s_rad")
        out.append({"claim": 2, "text": "DIFTC: xi tracks pi/4 with |xi_e| near zero",
                    "holds": e < TRACK_NEAR_ZERO_RAD,
                    "numbers": f"median mean |xi_e| over 8-10 s: {e:.3g} rad "
                               f"(near zero: < {TRACK_NEAR_ZERO_RAD})"})
        d = med("diftc", "max_abs_U_minus_U_d_after_0_5s_Nm")
        out.append({"claim": 3, "text": "DIFTC: U follows U_d closely",
                    "holds": d < U_FOLLOWS_U_D_NM,
                    "numbers": f"median max |U - U_d| after 0.5 s: {d:.3g} N m "
                               f"(closely: < {U_FOLLOWS_U_D_NM})"})
        b = held["diftc"][which]["bounded_fraction"]
        out.append({"claim": 4, "text": "DIFTC: the loop holds through the faults (bounded)",
                    "holds": b == 1.0, "numbers": f"bounded runs: {100 * b:.1f} %"})
    if {"diftc", "pdc", "bc"} <= set(held):
        sd = med("diftc", "cl_settle_time_s")
        sp, sb = med("pdc", "cl_settle_time_s"), med("bc", "cl_settle_time_s")
        ep, eb = med("pdc", "mean_abs_xi_e_8_10s_rad"), med("bc", "mean_abs_xi_e_8_10s_rad")
        out.append({"claim": 5, "text": "PDC and BC: slower deflection convergence than DIFTC "
                                        "and a steady-state angle error",
                    "holds": bool(sp > sd and sb > sd and ep >= TRACK_NEAR_ZERO_RAD
                                  and eb >= TRACK_NEAR_ZERO_RAD),
                    "numbers": f"median settle PDC {sp:.3g} s, BC {sb:.3g} s, DIFTC {sd:.3g} s;"
                               f" median mean |xi_e| 8-10 s PDC {ep:.3g}, BC {eb:.3g} rad"})
    if {"diftc", "ftc"} <= set(held):
        cf, cd = med("ftc", "max_abs_cl_after_2s_m"), med("diftc", "max_abs_cl_after_2s_m")
        bf = held["ftc"][which]["bounded_fraction"]
        out.append({"claim": 6, "text": "FTC: deflection grows after 2 s; does not cope with "
                                        "recurring faults",
                    "holds": bool(bf < 1.0 or cf > 2.0 * cd),
                    "numbers": f"median max |c_l| after 2 s FTC {1e3 * cf:.3g} mm, DIFTC "
                               f"{1e3 * cd:.3g} mm; FTC bounded {100 * bf:.1f} %"})
    return out


def tradeoff_figure(results: Mapping[str, Mapping[str, Any]], path: Path) -> Path:
    """Every evaluated gain set: the vibration left after 2 s against the tracking error."""
    from matplotlib.colors import LogNorm

    from .results import _plt, save_figure

    plt = _plt()
    fig, axes = plt.subplots(1, len(results), figsize=(4.2 * len(results), 4), squeeze=False)
    for ax, (c, r) in zip(axes[0], results.items(), strict=True):
        pts = r["evaluated"]
        s = 1e3 * np.array([p["cl_max_m"] for p in pts])
        e = np.array([p["track_rad"] for p in pts])
        J = np.array([p["J"] for p in pts])
        sc = ax.scatter(e, s, c=J, s=10, cmap="viridis_r", norm=LogNorm())
        ax.scatter(e[:1], s[:1], marker="s", s=60, facecolors="none", edgecolors="red",
                   label="paper's gains")
        i = int(np.argmin(J))
        ax.scatter(e[i:i + 1], s[i:i + 1], marker="*", s=120, color="black", label="tuned")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("mean |ξ_e| over 8–10 s (rad)")
        ax.set_ylabel("max |c_l| after 2 s (mm)")
        ax.set_title(c)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
        fig.colorbar(sc, ax=ax, label="J")
    return save_figure(fig, "Vibration against tracking: every gain set CMA-ES tried "
                       "(training means; colour: J)", path)


def comparison_figure(runs: Mapping[str, tuple], path: Path) -> Path:
    """Paper's against tuned gains on one held-out history: c_l, ξ and ϖ per controller."""
    from .results import _plt, save_figure

    plt = _plt()
    fig, axes = plt.subplots(3, len(runs), figsize=(4.2 * len(runs), 7.5), sharex=True,
                             squeeze=False)
    for j, (c, (paper, tuned)) in enumerate(runs.items()):
        for r, lab, st in ((paper, "paper's gains", "--"), (tuned, "tuned", "-")):
            axes[0, j].plot(r.t, 1e3 * r.c_l, st, lw=0.8, label=lab)
            axes[1, j].plot(r.t, r.xi, st, lw=0.8)
            axes[2, j].plot(r.t, r.varpi, st, lw=0.6)
        axes[1, j].axhline(paper.xi_d[0], color="grey", lw=0.5)
        axes[0, j].set_title(c)
        axes[0, j].legend(fontsize=8)
    axes[0, 0].set_ylabel("c_l (mm)")
    axes[1, 0].set_ylabel("ξ (rad)")
    axes[2, 0].set_ylabel("ϖ (N·m)")
    for ax in axes[2]:
        ax.set_xlabel("t (s)")
    for ax in axes.flat:
        ax.grid(alpha=0.3)
    return save_figure(fig, "Tuned against the paper's gains, one held-out fault history, "
                       "torque limit in the loop", path)


def tune(spec: CampaignSpec, controllers: Sequence[str], generations: int, popsize: int,
         n_train: int, n_test: int, torque_limit: float, seed: int, out: Path,
         client: Any = None, log: Any = None) -> dict[str, Any]:
    """Tune every controller, compare on held-out histories, check the claims; writes
    tune.json, tune.md and figures under ``out``."""
    out.mkdir(parents=True, exist_ok=True)
    ev = Evaluator(spec, torque_limit, client)
    train = ev.histories(seed, n_train)
    test = ev.histories(seed + 1000, n_test)
    results, held = {}, {}
    for c in controllers:
        results[c] = tune_controller(ev, c, train, generations, popsize, seed, log)
        rows = ev.rows(c, [results[c]["paper_gains"], results[c]["gains"]], test)
        held[c] = {"paper": stats([r[0] for r in rows]), "tuned": stats([r[1] for r in rows]),
                   "paper_J": float(np.mean([objective(r[0], spec.xi_d, torque_limit)
                                             for r in rows])),
                   "tuned_J": float(np.mean([objective(r[1], spec.xi_d, torque_limit)
                                             for r in rows]))}
    verdicts = {"paper": claims(held, "paper"), "tuned": claims(held, "tuned")}
    figs = out / "figures"
    figs.mkdir(exist_ok=True)
    tradeoff_figure(results, figs / "tradeoff.png")
    plant, injector = test[0]
    pair = {}
    for c in controllers:
        pair[c] = tuple(run_single(Scenario(controller=c, gains=g, plant=plant,
                                            injector=injector, duration=spec.duration,
                                            xi_d=spec.xi_d))
                        for g in (results[c]["paper_gains"], results[c]["gains"]))
    comparison_figure(pair, figs / "tuned_vs_paper.png")
    doc = {"objective": "J = t_settle/T + max|c_l|(t>2s)/1cm + e_track/xi_d + "
                        "0.01 TV(u)/(T tau_max); 1000 if unbounded",
           "torque_limit": torque_limit, "generations": generations, "popsize": popsize,
           "train_histories": n_train, "test_histories": n_test, "seed": seed,
           "runs_simulated": ev.runs,
           "tuned": {c: {k: v for k, v in r.items() if k != "evaluated"}
                     for c, r in results.items()},
           "held_out": held, "claims": verdicts,
           "evaluated": {c: r["evaluated"] for c, r in results.items()}}
    (out / "tune.json").write_text(json.dumps(doc, indent=1) + "\n")
    (out / "tune.md").write_text(markdown(doc))
    return doc


def markdown(doc: Mapping[str, Any]) -> str:
    lines = [f"# Gains tuned by CMA-ES (torque limit {doc['torque_limit']} N·m in the loop)", "",
             f"Objective: {doc['objective']}; {doc['generations']} generations × "
             f"{doc['popsize']} gain sets per controller on {doc['train_histories']} training "
             f"histories; compared on {doc['test_histories']} held-out histories.", "",
             "| controller | J train paper → tuned | J held-out paper → tuned | tuned gains |",
             "|---|---|---|---|"]
    for c, t in doc["tuned"].items():
        h = doc["held_out"][c]
        gains = ", ".join(f"{k}={v:.3g}" for k, v in t["gains"].items())
        lines.append(f"| {c} | {t['paper_J_train']:.3f} → {t['best_J_train']:.3f} | "
                     f"{h['paper_J']:.3f} → {h['tuned_J']:.3f} | {gains} |")
    lines += ["", "Held-out medians (paper's gains → tuned):", "",
              "| controller | settle 1 mm (s) | max abs c_l after 2 s (mm) | mean abs ξ_e 8–10 s "
              "(rad) | peak abs ϖ (N·m) | bounded |", "|---|---|---|---|---|---|"]
    for c, h in doc["held_out"].items():
        def m(which: str, key: str, scale: float = 1.0, h: Mapping = h) -> str:
            v = h[which].get(key, {}).get("median", math.nan) * scale
            return "never" if math.isinf(v) else f"{v:.3g}"
        lines.append(
            f"| {c} | {m('paper', 'cl_settle_time_s')} → {m('tuned', 'cl_settle_time_s')} | "
            f"{m('paper', 'max_abs_cl_after_2s_m', 1e3)} → "
            f"{m('tuned', 'max_abs_cl_after_2s_m', 1e3)} | "
            f"{m('paper', 'mean_abs_xi_e_8_10s_rad')} → {m('tuned', 'mean_abs_xi_e_8_10s_rad')}"
            f" | {m('paper', 'peak_abs_varpi_Nm')} → {m('tuned', 'peak_abs_varpi_Nm')} | "
            f"{100 * h['paper']['bounded_fraction']:.0f} % → "
            f"{100 * h['tuned']['bounded_fraction']:.0f} % |")
    lines += ["", "The paper's claims on the held-out histories:", "",
              "| claim | paper's gains | tuned gains |", "|---|---|---|"]
    for p, t in zip(doc["claims"]["paper"], doc["claims"]["tuned"], strict=True):
        lines.append(f"| {p['claim']}. {p['text']} | {'holds' if p['holds'] else 'does not'}: "
                     f"{p['numbers']} | {'holds' if t['holds'] else 'does not'}: "
                     f"{t['numbers']} |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="tune", description=__doc__.splitlines()[0])
    ap.add_argument("--campaign", type=Path, default=None,
                    help="campaign.yaml whose scenario distributions give the histories")
    ap.add_argument("--out", type=Path, default=Path("results/tune"))
    ap.add_argument("--controllers", default="diftc,pdc,bc,ftc")
    ap.add_argument("--generations", type=int, default=12)
    ap.add_argument("--popsize", type=int, default=8)
    ap.add_argument("--train", type=int, default=8)
    ap.add_argument("--test", type=int, default=64)
    ap.add_argument("--torque-limit", type=float, default=RIG_TORQUE)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--scheduler", default=None)
    ap.add_argument("--workers", type=int, default=None)
    a = ap.parse_args(argv)
    try:
        import yaml

        doc = dict(DEFAULT_CAMPAIGN)
        if a.campaign is not None:
            doc = yaml.safe_load(a.campaign.read_text()) or {}
        doc["duration"] = DURATION
        doc.setdefault("histories", 1)
        spec = parse_spec(doc)
        controllers = [c for c in a.controllers.split(",") if c]
        for c in controllers:
            if c not in TUNED:
                raise ValueError(f"unknown controller {c!r} (allowed: {', '.join(TUNED)})")
        for name in ("generations", "popsize", "train", "test"):
            if getattr(a, name) < 1:
                raise ValueError(f"--{name} must be >= 1")
        if not (math.isfinite(a.torque_limit) and a.torque_limit > 0):
            raise ValueError(f"--torque-limit must be positive, got {a.torque_limit}")
    except (OSError, ValueError) as e:
        print(f"tune: {e}", file=sys.stderr)
        return 2
    t0 = time.monotonic()
    client = make_client(a.scheduler, a.workers)
    try:
        doc = tune(spec, controllers, a.generations, a.popsize, a.train, a.test,
                   a.torque_limit, a.seed, a.out, client,
                   log=lambda s: print(s, file=sys.stderr, flush=True))
    finally:
        close_client(client, own_cluster=not a.scheduler)
    print((a.out / "tune.md").read_text())
    print(f"tune: {doc['runs_simulated']} runs in {time.monotonic() - t0:.1f} s; wrote "
          f"{a.out}/tune.json, tune.md, figures/", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
