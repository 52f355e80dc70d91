"""The campaign command.

    campaign SPEC.yaml [--out results/campaign] [--scheduler tcp://HOST:PORT] [--workers N]
                       [--chunk N] [--no-bags] [--fresh]
    campaign rerun ROW [--out results/campaign] [--bag PATH]

This command is ROS-side (it writes bags, through flexlink_campaign.bags); the libraries it
drives are not. The first form runs the campaign on Dask distributed (a LocalCluster with
one worker a core, or the running cluster at --scheduler, whose workers must have flexlink
installed), writing
per-chunk Parquet parts under OUT/parts/ as chunks finish, then OUT/runs.parquet,
summary.{md,json}, figures/ and the worst runs' bags under worst/. Run it again into the
same OUT and it resumes: only histories no part holds are run. The second form simulates
row ROW (the ``run`` column) again from its own scenario, alone, and compares every metric
with the row: its exit status is 0 only if they are identical.
"""

from __future__ import annotations

import argparse
import json
import math
import shutil
import sys
import time
from pathlib import Path

from .bags import write_run_bag
from .runner import (
    METRICS,
    Progress,
    close_client,
    execute,
    make_client,
    read_rows,
    rows_of,
)
from .spec import load_spec, parse_spec, scenario_from_description


def _run(a: argparse.Namespace) -> int:
    try:
        spec = load_spec(a.spec)
    except (OSError, ValueError) as e:
        msg = str(e)
        print(msg if msg.startswith("campaign") else f"campaign: {msg}", file=sys.stderr)
        return 2
    out: Path = a.out
    if a.fresh and out.exists():
        shutil.rmtree(out)
    out.mkdir(parents=True, exist_ok=True)
    doc = spec.as_dict()
    doc.pop("chunk")
    stamp = out / "spec.json"
    if stamp.exists() and json.loads(stamp.read_text()) != doc:
        print(f"campaign: {out} holds the parts of another campaign (its spec.json differs); "
              "use another --out or --fresh", file=sys.stderr)
        return 2
    stamp.write_text(json.dumps(doc, indent=1, sort_keys=True) + "\n")
    parts = out / "parts"
    t0 = time.monotonic()
    print(f"campaign {spec.name}: {spec.n_runs} runs ({spec.histories} histories x "
          f"{len(spec.entries)} controllers) of {spec.duration:g} s", file=sys.stderr)
    from .runner import done_histories

    done = len(done_histories(parts)) if parts.exists() else 0
    if done:
        print(f"  resuming: {done} histories already done", file=sys.stderr)
    client = make_client(a.scheduler, a.workers)
    try:
        workers = len(client.scheduler_info().get("workers", {}))
        print(f"  on {a.scheduler or 'a LocalCluster'} with {workers} workers", file=sys.stderr)
        progress = Progress(spec.n_runs, done * len(spec.entries))
        execute(spec, parts, client, a.chunk, progress)
        from .results import write_outputs

        table = read_rows(parts.glob("histories-*.parquet"))
        write_outputs(table, spec, out, client, bags=None if a.no_bags else write_run_bag)
    finally:
        close_client(client, own_cluster=not a.scheduler)
    print((out / "summary.md").read_text())
    print(f"campaign: {table.num_rows} runs in {time.monotonic() - t0:.1f} s; wrote "
          f"{out}/runs.parquet, summary.md, figures/, worst/", file=sys.stderr)
    return 0


def reproduce(row: dict) -> dict[str, tuple[float, float]]:
    """Row's run simulated again from its scenario alone, as the campaign computed it (a
    plant group of the row's size); metric -> (row's, again) for each that differs."""
    sc = scenario_from_description(json.loads(row["scenario"]))
    group = int(row["group"])
    again = rows_of([sc] * group, group, int(row["run"]), int(row["history"]),
                    [str(row["label"])] * group)[0]
    differ = {}
    for m in METRICS:
        a, b = row[m], again[m]
        if not (a == b or (isinstance(a, float) and math.isnan(a) and math.isnan(b))):
            differ[m] = (a, b)
    return differ


def _rerun(a: argparse.Namespace) -> int:
    import pyarrow.compute as pc
    import pyarrow.parquet as pq

    path = a.out / "runs.parquet"
    try:
        table = pq.read_table(path)
    except (OSError, ValueError) as e:
        print(f"campaign rerun: cannot read {path}: {e}", file=sys.stderr)
        return 2
    sel = table.filter(pc.equal(table.column("run"), a.row)).to_pylist()
    if not sel:
        print(f"campaign rerun: no run {a.row} in {path} (runs 0..{table.num_rows - 1})",
              file=sys.stderr)
        return 2
    row = sel[0]
    print(f"campaign rerun: run {a.row} (history {row['history']}, {row['label']})",
          file=sys.stderr)
    differ = reproduce(row)
    for m in METRICS:
        print(f"  {m:<36} {row[m]!r:>24}" + (f"  again {differ[m][1]!r}" if m in differ
                                              else "  identical"))
    if a.bag is not None:
        from flexlink_study.closed_loop import run as run_single

        run = run_single(scenario_from_description(json.loads(row["scenario"])))
        write_run_bag(run, a.bag, a.row)
        print(f"  wrote {a.bag} (the single loop's run, with deflection profiles)",
              file=sys.stderr)
    print("IDENTICAL" if not differ else "DIFFERENT")
    return 0 if not differ else 1


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    if argv[:1] == ["rerun"]:
        ap = argparse.ArgumentParser(prog="campaign rerun",
                                     description="simulate one row again and compare")
        ap.add_argument("row", type=int)
        ap.add_argument("--out", type=Path, default=Path("results/campaign"))
        ap.add_argument("--bag", type=Path, default=None,
                        help="also write the run as a bag here")
        return _rerun(ap.parse_args(argv[1:]))
    ap = argparse.ArgumentParser(prog="campaign", description=__doc__.splitlines()[0])
    ap.add_argument("spec", help="campaign.yaml")
    ap.add_argument("--out", type=Path, default=Path("results/campaign"))
    ap.add_argument("--scheduler", default=None, help="tcp://HOST:PORT of a running cluster")
    ap.add_argument("--workers", type=int, default=None,
                    help="LocalCluster workers (default: one a core)")
    ap.add_argument("--chunk", type=int, default=None, help="histories per task (spec's)")
    ap.add_argument("--no-bags", action="store_true", help="no bags of the worst runs")
    ap.add_argument("--fresh", action="store_true", help="delete OUT first (no resume)")
    return _run(ap.parse_args(argv))


__all__ = ["main", "parse_spec", "reproduce"]

if __name__ == "__main__":
    sys.exit(main())
