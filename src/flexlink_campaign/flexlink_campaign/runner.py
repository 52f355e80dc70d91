"""Run a campaign's chunks on Dask distributed; every finished chunk is a Parquet part.

A chunk is a range of histories, simulated as one batch (flexlink_campaign.batch) and
reduced to the study's metrics in the worker (flexlink_study.metrics): only rows come back,
so memory stays bounded by the chunk, whatever the campaign's size. A part is written
atomically when its chunk completes, so a killed campaign loses at most the chunks in
flight; run it again into the same directory and it does only the histories no part holds.
"""

from __future__ import annotations

import json
import math
import os
import sys
import time
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any

import numpy as np

from flexlink_study.metrics import METRIC_LABELS, compute_metrics

from .batch import METRIC_SERIES, METRIC_SIGNALS, run_batch
from .spec import CampaignSpec, parse_spec, scenarios_of

METRICS = tuple(METRIC_LABELS)  # the study's metrics, in its order


def metric_row(run: Any) -> dict[str, Any]:
    """compute_metrics of a RunData as Parquet-friendly values: a settle time that never
    comes is inf, a metric that does not apply (U − U_d without U_d) is NaN."""
    m = compute_metrics(run)
    out: dict[str, Any] = {}
    for k in METRICS:
        v = m[k]
        if k == "bounded":
            out[k] = bool(v)
        elif v is None:
            out[k] = math.inf if k == "cl_settle_time_s" else math.nan
        else:
            out[k] = float(v)
    return out


def rows_of(scenarios: list, group: int, first_run: int, first_history: int,
            labels: list[str]) -> list[dict[str, Any]]:
    """Simulate ``scenarios`` as one batch (plant groups of ``group``) and reduce each run
    to its row: metrics, torque counts and its full scenario."""
    res = run_batch(scenarios, series=METRIC_SERIES, group=group, signals=METRIC_SIGNALS)
    rows = []
    for b, sc in enumerate(scenarios):
        row = {"run": first_run + b, "history": first_history + b // group,
               "label": labels[b % group], "controller": sc.controller,
               "group": group, **metric_row(res.run(b)),
               "clipped_samples": int(res.clipped[b]),
               "nonfinite_samples": int(res.nonfinite[b]),
               "scenario": json.dumps(sc.describe(), sort_keys=True)}
        rows.append(row)
    return rows


def run_chunk(spec_doc: dict[str, Any], h0: int, h1: int) -> list[dict[str, Any]]:
    """The rows of histories h0..h1-1 (what a Dask worker runs; pure in its arguments)."""
    spec = parse_spec(spec_doc)
    C = len(spec.entries)
    return rows_of(scenarios_of(spec, h0, h1), C, h0 * C, h0, [e.label for e in spec.entries])


# -- parts on disk ----------------------------------------------------------------------

def part_name(h0: int, h1: int) -> str:
    return f"histories-{h0:07d}-{h1:07d}.parquet"


def done_histories(parts: Path) -> set[int]:
    """Histories that a complete part already holds (from the parts' names)."""
    done: set[int] = set()
    for p in parts.glob("histories-*.parquet"):
        _, a, b = p.stem.split("-")
        done.update(range(int(a), int(b)))
    return done


def todo_chunks(spec: CampaignSpec, done: set[int], chunk: int) -> list[tuple[int, int]]:
    """Contiguous ranges of at most ``chunk`` histories that no part holds."""
    out, h = [], 0
    while h < spec.histories:
        if h in done:
            h += 1
            continue
        h1 = h
        while h1 < spec.histories and h1 not in done and h1 - h < chunk:
            h1 += 1
        out.append((h, h1))
        h = h1
    return out


def write_part(parts: Path, h0: int, h1: int, rows: list[dict[str, Any]]) -> Path:
    """Rows of one chunk as a Parquet part, written to a temporary name then renamed."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    final = parts / part_name(h0, h1)
    tmp = parts / f".{final.name}.tmp"
    pq.write_table(pa.Table.from_pylist(rows), tmp)
    os.replace(tmp, final)
    return final


class Progress:
    """A one-line progress bar on stderr: runs done, rate, time left."""

    def __init__(self, total: int, done: int = 0, stream: Any = None) -> None:
        self.total, self.done, self.start_done = total, done, done
        self.t0 = time.monotonic()
        self.stream = stream if stream is not None else sys.stderr

    def add(self, n: int) -> None:
        self.done += n
        frac = self.done / self.total if self.total else 1.0
        el = time.monotonic() - self.t0
        rate = (self.done - self.start_done) / el if el > 0 else 0.0
        left = (self.total - self.done) / rate if rate > 0 else math.inf
        bar = "#" * int(30 * frac)
        self.stream.write(f"\r  runs [{bar:<30}] {self.done}/{self.total} "
                          f"{rate:7.1f} runs/s  {el:6.1f} s  left {left:6.1f} s ")
        if self.done >= self.total:
            self.stream.write("\n")
        self.stream.flush()


def make_client(scheduler: str | None, workers: int | None) -> Any:
    """A Client of the cluster at ``scheduler``, or of a new LocalCluster on the loopback
    (one worker a core, one thread each; its dashboard on a free port, if bokeh is there)."""
    from dask.distributed import Client, LocalCluster

    if scheduler:
        return Client(scheduler)
    cluster = LocalCluster(n_workers=workers or os.cpu_count() or 1, threads_per_worker=1,
                           processes=True, host="127.0.0.1",
                           dashboard_address="127.0.0.1:0")
    return Client(cluster)


def close_client(client: Any, own_cluster: bool) -> None:
    """Close the client, and the LocalCluster it made (workers first, quietly)."""
    cluster = getattr(client, "cluster", None)
    client.close()
    if own_cluster and cluster is not None:
        cluster.close()


def execute(spec: CampaignSpec, parts: Path, client: Any, chunk: int | None = None,
            progress: Progress | None = None,
            on_part: Callable[[Path], None] | None = None) -> int:
    """Run every chunk no part holds on ``client``; returns the number of chunks run."""
    from dask.distributed import as_completed

    parts.mkdir(parents=True, exist_ok=True)
    todo = todo_chunks(spec, done_histories(parts), chunk or spec.chunk)
    if not todo:
        return 0
    doc = spec.as_dict()
    futures = [client.submit(run_chunk, doc, h0, h1, pure=False) for h0, h1 in todo]
    ranges = {f.key: r for f, r in zip(futures, todo, strict=True)}
    C = len(spec.entries)
    for fut in as_completed(futures):
        h0, h1 = ranges[fut.key]
        path = write_part(parts, h0, h1, fut.result())
        fut.release()
        if progress is not None:
            progress.add((h1 - h0) * C)
        if on_part is not None:
            on_part(path)
    return len(todo)


def read_rows(paths: Iterable[Path]) -> Any:
    """Every part as one pyarrow Table, sorted by run."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    tables = [pq.read_table(p) for p in sorted(paths)]
    table = pa.concat_tables(tables)
    order = np.argsort(np.asarray(table.column("run")), kind="stable")
    return table.take(order)
