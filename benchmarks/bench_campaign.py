"""Benchmark: the single closed loop, the batched loop, a LocalCluster, a 10 000-run campaign.

Measured side by side in one process (DIFTC, 10 s scenarios at 1 kHz):
  single     flexlink_study.closed_loop.run, the paper's scenario
  batched    run_batch of B DIFTC runs on one worker (this process, one BLAS thread), B fault
             histories drawn by the campaign spec on one shared plant (one matrix product a
             step), and again with every member's plant parameters ±10 % (stacked product)
  cluster    the same B-history DIFTC campaign on the embedded LocalCluster (one worker a core)
  campaign   `campaign` end to end: 4 controllers × 2 500 histories (10 000 runs) with
             metrics, Parquet, summaries, figures and the worst runs' bags
The machine's load (os.getloadavg) is printed before and after: the machine is shared.
Goals (issue 11): batched ≥ 5 000 simulated s per wall s; single ≥ 100; campaign ≤ 120 s.

    .venv/bin/python benchmarks/bench_campaign.py [--batch 512] [--histories 2500]
        [--seconds 10] [--out /tmp/bench_campaign]

Last line: one JSON object (single_sim_s_per_wall_s, batched_sim_s_per_wall_s,
cluster_sim_s_per_wall_s, batch_size, campaign_runs, campaign_wall_s, peak_rss_mb, ...).
"""

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # one worker = one core (as Dask's)
os.environ.setdefault("OMP_NUM_THREADS", "1")

import argparse
import json
import resource
import shutil
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
for pkg in ("flexlink_common", "flexlink_sim", "flexlink_control", "flexlink_faults",
            "flexlink_study", "flexlink_record", "flexlink_campaign"):
    sys.path.insert(0, str(ROOT / "src" / pkg))

import yaml  # noqa: E402

from flexlink_campaign import cli  # noqa: E402
from flexlink_campaign.batch import METRIC_SERIES, METRIC_SIGNALS, run_batch  # noqa: E402
from flexlink_campaign.runner import close_client, execute, make_client  # noqa: E402
from flexlink_campaign.spec import parse_spec, scenarios_of  # noqa: E402
from flexlink_study.closed_loop import Scenario, run  # noqa: E402


def load():
    return [round(v, 2) for v in os.getloadavg()]


def spec_doc(histories, seconds, controllers, fraction, name):
    return {"name": name, "seed": 11, "histories": histories, "duration": seconds,
            "controllers": [{"controller": c} for c in controllers],
            "scenario": {"plant": {"fraction": fraction}},
            "worst": {"n": 1, "metric": "max_abs_cl_after_2s_m"}, "chunk": 16}


def timed(fn):
    """(wall s, CPU s of this process) of fn(): on a shared machine the CPU time says what
    one free core would do, the wall time what this one did."""
    w0, c0 = time.perf_counter(), time.process_time()
    fn()
    return time.perf_counter() - w0, time.process_time() - c0


def batched(B, seconds, fraction):
    spec = parse_spec(spec_doc(B, seconds, ["diftc"], fraction, "bench"))
    scenarios = scenarios_of(spec, 0, B)
    wall, cpu = timed(lambda: run_batch(scenarios, series=METRIC_SERIES,
                                        group=1 if fraction else None,
                                        signals=METRIC_SIGNALS))
    return B * seconds / wall, B * seconds / cpu


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--batch", type=int, default=512)
    ap.add_argument("--histories", type=int, default=2500)
    ap.add_argument("--seconds", type=float, default=10.0)
    ap.add_argument("--workers", type=int, default=os.cpu_count())
    ap.add_argument("--out", type=Path, default=Path("/tmp/bench_campaign"))
    a = ap.parse_args()
    out = {"load_before": load(), "cpus": os.cpu_count()}
    wall, cpu = timed(lambda: run(Scenario(controller="diftc", duration=a.seconds)))
    out["single_sim_s_per_wall_s"] = a.seconds / wall
    out["single_sim_s_per_cpu_s"] = a.seconds / cpu
    print(f"  single      {out['single_sim_s_per_wall_s']:8.1f} sim s / wall s "
          f"({out['single_sim_s_per_cpu_s']:.1f} per CPU s)", file=sys.stderr)
    out["batch_size"] = a.batch
    out["batched_sim_s_per_wall_s"], out["batched_sim_s_per_cpu_s"] = batched(
        a.batch, a.seconds, 0.0)
    print(f"  batched     {out['batched_sim_s_per_wall_s']:8.1f} (B = {a.batch}, shared plant; "
          f"{out['batched_sim_s_per_cpu_s']:.1f} per CPU s)", file=sys.stderr)
    out["batched_stacked_sim_s_per_wall_s"], out["batched_stacked_sim_s_per_cpu_s"] = batched(
        a.batch, a.seconds, 0.1)
    print(f"  stacked     {out['batched_stacked_sim_s_per_wall_s']:8.1f} (B = {a.batch}, "
          f"a plant each; {out['batched_stacked_sim_s_per_cpu_s']:.1f} per CPU s)",
          file=sys.stderr)

    client = make_client(None, a.workers)
    try:
        spec = parse_spec(spec_doc(a.batch * a.workers, a.seconds, ["diftc"], 0.1, "cluster"))
        parts = a.out / "cluster_parts"
        shutil.rmtree(parts, ignore_errors=True)
        cpu0 = sum(client.run(time.process_time).values())
        t0 = time.perf_counter()
        execute(spec, parts, client, chunk=a.batch // 2)
        out["cluster_sim_s_per_wall_s"] = spec.n_runs * a.seconds / (time.perf_counter() - t0)
        cpu = sum(client.run(time.process_time).values()) - cpu0
        out["cluster_sim_s_per_worker_cpu_s"] = spec.n_runs * a.seconds / cpu
        out["cluster_workers"] = a.workers
    finally:
        close_client(client, own_cluster=True)
    print(f"  cluster     {out['cluster_sim_s_per_wall_s']:8.1f} ({a.workers} workers, a plant "
          "each)", file=sys.stderr)

    camp = a.out / "campaign"
    shutil.rmtree(camp, ignore_errors=True)
    camp.mkdir(parents=True)
    doc = spec_doc(a.histories, a.seconds, ["diftc", "pdc", "bc", "ftc"], 0.1, "bench10k")
    doc["chunk"] = 32
    (camp / "campaign.yaml").write_text(yaml.safe_dump(doc))
    t0 = time.perf_counter()
    rc = cli.main([str(camp / "campaign.yaml"), "--out", str(camp / "out"), "--workers",
                   str(a.workers)])
    out["campaign_wall_s"] = time.perf_counter() - t0
    out["campaign_runs"] = parse_spec(doc).n_runs
    out["campaign_exit"] = rc
    out["campaign_sim_s_per_wall_s"] = out["campaign_runs"] * a.seconds / out["campaign_wall_s"]
    peak = max(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss,
               resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss)
    out["peak_rss_mb"] = peak / 1024
    out["load_after"] = load()
    print(json.dumps(out))


if __name__ == "__main__":
    main()
