"""report: what recorded runs hold, their figures and metrics (no ROS graph needed).

    report BAG [BAG ...] [--out DIR] [--no-figures] [--json FILE]
    report --compare FIRST SECOND [--topic torque_command] [--tolerance 0]
    report BAG --params-out DIR
    report BAG --export mat|parquet|csv --output PATH

For each bag: the info summary (info.py); then the run as a RunData (rundata_bag.py),
the metrics table of flexlink_study.metrics.compute_metrics and the figures of
flexlink_study.figures.write_figures — the functions the offline study uses, so a recorded
run and the offline study of the same scenario give the same numbers and figures.

A truncated or damaged bag: what it holds is reported, with WARNING lines; holes in the
samples and a run cut before the plant's duration are INCOMPLETE lines, and every metric
whose window they touch is refused: "(hole)" or "(truncated)" in the table, null in the
JSON (integrity.py). A file that is not MCAP, or garbage after the magic, or a contract
topic of the wrong type: one line on stderr, exit code 1. --compare exits 0 if the topic
agrees sample by sample (within --tolerance), 1 if not. --params-out writes, per recorded
node, a --params-file YAML of the parameters it ran with (but the graph's wiring:
observers, min_subscribers).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import yaml

from .compare import compare, comparison_dict
from .export import FORMATS
from .info import format_summary, summarize
from .reader import BagContentError, BagReader, NotMcapError
from .rundata_bag import run_data

EXIT_UNREADABLE = 1
_ROS_OWN = {"start_type_description_service"}
_WIRING = {"observers", "min_subscribers"}
"""Parameters of the graph a node ran in (set by run_graph and the launch for the recorder
and live view they started), not of the node: --params-out leaves them out, so a node
re-run from the file does not wait for readers that are not there."""


def parse(argv: Sequence[str]) -> argparse.Namespace:
    p = argparse.ArgumentParser(prog="report", description=__doc__.split("\n\n")[0])
    p.add_argument("bags", nargs="*", help="MCAP files or rosbag2 directories")
    p.add_argument("--out", type=Path, default=None,
                   help="directory for figures (default: report/ next to the first bag)")
    p.add_argument("--no-figures", action="store_true")
    p.add_argument("--json", type=Path, help="write the summaries and metrics as JSON")
    p.add_argument("--compare", nargs=2, metavar=("FIRST", "SECOND"))
    p.add_argument("--topic", default="torque_command", help="topic for --compare")
    p.add_argument("--tolerance", type=float, default=0.0)
    p.add_argument("--params-out", type=Path, help="write each node's recorded parameters")
    p.add_argument("--export", choices=FORMATS,
                   help="write every signal of the bag on one time base (export.py)")
    p.add_argument("--output", type=Path, help="the file --export writes")
    a = p.parse_args(list(argv))
    if not a.bags and not a.compare:
        p.error("give one or more bags, or --compare FIRST SECOND")
    if a.export and (len(a.bags) != 1 or a.output is None or a.compare):
        p.error("--export takes one bag and --output PATH")
    if a.output is not None and not a.export:
        p.error("--output goes with --export mat|parquet|csv")
    return a


def _fmt(v: Any) -> str:
    if isinstance(v, bool):
        return str(v)
    if isinstance(v, (int, float)):
        return f"{v:.6g}" if math.isfinite(v) else str(v)
    return str(v)


def metrics_table(labels: list[str], metrics: list[dict[str, Any]]) -> str:
    names: list[str] = []
    for m in metrics:
        names += [k for k in m if k not in names]
    width = max([len(n) for n in names] + [6]) + 2
    cols = [max(12, len(lb) + 2) for lb in labels]
    lines = ["metric".ljust(width) + "".join(lb.rjust(c) for lb, c in zip(labels, cols,
                                                                        strict=True))]
    for n in names:
        lines.append(n.ljust(width) + "".join(
            _fmt(m.get(n, "-")).rjust(c) for m, c in zip(metrics, cols, strict=True)))
    return "\n".join(lines)


def write_params(reader: BagReader, out: Path) -> list[Path]:
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for node, values in reader.node_parameters().items():
        keep = {k: v for k, v in sorted(values.items()) if k not in _ROS_OWN | _WIRING}
        path = out / (node.strip("/").replace("/", "__") + ".yaml")
        path.write_text(yaml.safe_dump({node: {"ros__parameters": _nest(keep)}},
                                       sort_keys=False))
        paths.append(path)
    return paths


def _nest(flat: dict[str, Any]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, v in flat.items():
        d = out
        parts = key.split(".")
        for p in parts[:-1]:
            d = d.setdefault(p, {})
        d[parts[-1]] = v
    return out


def refusals(run: Any, metrics: dict[str, Any]) -> dict[str, str]:
    """{metric: "hole" | "truncated"} for the metrics the run's integrity does not back."""
    whole = run.meta["integrity"]
    end = float(run.t[-1]) if len(run) else 0.0
    out = {}
    for name in metrics:
        why = whole.refusal(name, end)
        if why is not None:
            out[name] = why
    return out


def _open(path: str) -> BagReader | None:
    try:
        return BagReader(path)
    except NotMcapError as e:
        print(f"report: {e}", file=sys.stderr)
    except OSError as e:
        print(f"report: {path}: {e.strerror}", file=sys.stderr)
    return None


def main(argv: Sequence[str] | None = None) -> int:
    a = parse(sys.argv[1:] if argv is None else argv)
    if a.compare:
        first, second = (_open(p) for p in a.compare)
        if first is None or second is None:
            return EXIT_UNREADABLE
        for r in (first, second):
            for w in r.warnings:
                print(f"WARNING    {w}")
        try:
            c = compare(first, second, a.topic)
        except BagContentError as e:
            print(f"report: {e}", file=sys.stderr)
            return EXIT_UNREADABLE
        print(c.text())
        same = c.identical(a.tolerance)
        print("IDENTICAL" if same else "DIFFERENT")
        if a.json:
            a.json.write_text(json.dumps(comparison_dict(c), indent=1))
        return 0 if same else 1
    if a.export:
        return _export(a)
    readers = []
    for path in a.bags:
        r = _open(path)
        if r is None:
            return EXIT_UNREADABLE
        readers.append(r)
    out: dict[str, Any] = {"bags": []}
    runs, labels = [], []
    for r in readers:
        s = summarize(r)
        print(format_summary(s))
        entry: dict[str, Any] = {"summary": s.as_dict()}
        try:
            run = run_data(r)
        except BagContentError as e:
            print(f"report: {e}", file=sys.stderr)
            return EXIT_UNREADABLE
        except ValueError as e:
            print(f"run        not a run of the flexlink graph: {e}")
            run = None
        if run is not None:
            runs.append(run)
            labels.append(r.path.stem)
            for w in run.meta["warnings"][len(s.warnings):]:
                print(f"WARNING    {w}")
            for w in run.meta["integrity"].describe():
                print(f"INCOMPLETE {w}")
            entry["integrity"] = run.meta["integrity"].as_dict()
            print(f"run        {len(run)} samples of {run.controller}, "
                  f"t = {run.t[0] if len(run) else 0:.3f} .. {run.t[-1] if len(run) else 0:.3f} s")
        if a.params_out:
            for p in write_params(r, a.params_out):
                print(f"params     {p}")
        out["bags"].append(entry)
        print()
    code = 0
    if runs:
        code = _analyse(runs, labels, a, readers, out)
    if a.json:
        a.json.write_text(json.dumps(out, indent=1, default=str))
    return code


def _export(a: argparse.Namespace) -> int:
    from .export import write

    r = _open(a.bags[0])
    if r is None:
        return EXIT_UNREADABLE
    try:
        run = run_data(r)
    except ValueError as e:  # BagContentError, or not a run of the graph
        print(f"report: {e}", file=sys.stderr)
        return EXIT_UNREADABLE
    for w in run.meta["warnings"]:
        print(f"WARNING    {w}")
    for w in run.meta["integrity"].describe():
        print(f"INCOMPLETE {w}")
    try:
        sig = write(run, a.output, a.export)
    except OSError as e:
        print(f"report: cannot write {a.output}: {e.strerror or e}", file=sys.stderr)
        return EXIT_UNREADABLE
    print(f"export     {a.output} ({a.export}): {len(run)} samples x {len(sig)} signals")
    return 0


def _analyse(runs: list, labels: list[str], a: argparse.Namespace, readers: list[BagReader],
             out: dict[str, Any]) -> int:
    try:
        from flexlink_study.metrics import compute_metrics
    except ImportError as e:
        print(f"metrics    not available ({e})")
        compute_metrics = None
    if compute_metrics is not None:
        try:
            metrics = [compute_metrics(run) for run in runs]
        except Exception as e:  # the study's code on a recorded run: say which, exit 1
            print(f"report: metrics failed: {type(e).__name__}: {e}", file=sys.stderr)
            return 1
        refused = [refusals(run, m) for run, m in zip(runs, metrics, strict=True)]
        shown = [{k: (f"({why[k]})" if k in why else v) for k, v in m.items()}
                 for m, why in zip(metrics, refused, strict=True)]
        print(metrics_table(labels, shown))
        for label, why in zip(labels, refused, strict=True):
            if why:
                print(f"REFUSED    {label}: {', '.join(sorted(why))}: computed across a hole "
                      "or past the end of a cut run (see INCOMPLETE above)")
        out["metrics"] = {lb: {k: (None if k in why else v) for k, v in m.items()}
                          for lb, m, why in zip(labels, metrics, refused, strict=True)}
        out["refused"] = dict(zip(labels, refused, strict=True))
    if a.no_figures:
        return 0
    try:
        from flexlink_study.figures import write_figures
    except ImportError as e:
        print(f"figures    not available ({e})")
        return 0
    out_dir = a.out or readers[0].path.parent / f"{readers[0].path.stem}_report"
    try:
        paths = write_figures(runs, out_dir)
    except Exception as e:  # as above
        print(f"report: figures failed: {type(e).__name__}: {e}", file=sys.stderr)
        return 1
    for p in paths:
        print(f"figure     {p}")
    out["figures"] = [str(p) for p in paths]
    return 0


if __name__ == "__main__":
    sys.exit(main())
