"""Campaigns on a LocalCluster of two workers: chunk- and worker-independent results, resume
after a kill, rerun of a row, the outputs a person looks at (issue 11 items 2-3)."""

import json

import numpy as np
import pyarrow.parquet as pq
import pytest

from flexlink_campaign import cli
from flexlink_campaign.runner import (
    METRICS,
    close_client,
    done_histories,
    execute,
    make_client,
    metric_row,
    read_rows,
    run_chunk,
)
from flexlink_campaign.spec import parse_spec, scenario_from_description, scenario_of
from flexlink_record.reader import BagReader
from flexlink_record.rundata_bag import run_data
from flexlink_study.closed_loop import run as run_single

SPEC = {
    "name": "t", "seed": 7, "histories": 5, "duration": 0.6,
    "controllers": [{"controller": "diftc"}, {"controller": "pdc"}, {"controller": "bc"},
                    {"controller": "ftc"},
                    {"label": "pdc_soft", "controller": "pdc", "gains": {"k_p": 4.0}}],
    "scenario": {"faults": {"gap": [0.05, 0.2], "length": [0.05, 0.2]},
                 "plant": {"sensors": ["ideal", "rig"], "torque_limit": [1.28, 10.0]}},
    "worst": {"n": 1, "metric": "total_variation_u_Nm"},
    "chunk": 2,
}


@pytest.fixture(scope="module")
def client():
    c = make_client(None, 2)
    yield c
    close_client(c, own_cluster=True)


def _table(tmp_path, client, chunk, name, stop_after=None):
    spec = parse_spec(SPEC)
    parts = tmp_path / name
    seen = []

    def killed(path):
        seen.append(path)
        if stop_after is not None and len(seen) >= stop_after:
            raise KeyboardInterrupt  # as a kill: the chunks in flight are lost

    try:
        execute(spec, parts, client, chunk, on_part=killed)
    except KeyboardInterrupt:
        pass
    return parts, seen


def _metrics(table):
    return {m: np.asarray(table.column(m)) for m in ("run", "history", *METRICS)}


def test_results_do_not_depend_on_chunks_or_workers(tmp_path, client):
    parts_a, _ = _table(tmp_path, client, 1, "a")
    parts_b, _ = _table(tmp_path, client, 3, "b")
    a = read_rows(parts_a.glob("*.parquet"))
    b = read_rows(parts_b.glob("*.parquet"))
    one_worker = run_chunk(parse_spec(SPEC).as_dict(), 0, 5)  # everything in one batch
    assert a.num_rows == b.num_rows == 25 == len(one_worker)
    ma, mb = _metrics(a), _metrics(b)
    for k in ma:
        np.testing.assert_array_equal(ma[k], mb[k], err_msg=k)
        np.testing.assert_array_equal(ma[k], [r[k] for r in one_worker], err_msg=k)
    assert a.column("scenario").to_pylist() == b.column("scenario").to_pylist()


def test_a_killed_campaign_resumes_where_it_stopped(tmp_path, client):
    parts, seen = _table(tmp_path, client, 1, "k", stop_after=2)
    assert len(seen) == 2
    kept = {p.name: p.stat().st_mtime_ns for p in parts.glob("*.parquet")}
    assert len(kept) == 2 and len(done_histories(parts)) == 2
    assert not list(parts.glob(".*tmp"))  # no half-written part
    spec = parse_spec(SPEC)
    assert execute(spec, parts, client, 1) == 3  # only the histories no part holds
    for name, mtime in kept.items():
        assert (parts / name).stat().st_mtime_ns == mtime
    whole, _ = _table(tmp_path, client, 2, "whole")
    mk = _metrics(read_rows(parts.glob("*.parquet")))
    mw = _metrics(read_rows(whole.glob("*.parquet")))
    for k in mk:
        np.testing.assert_array_equal(mk[k], mw[k], err_msg=k)
    assert execute(spec, parts, client, 1) == 0


def test_every_row_holds_its_scenario_and_reruns_alone(tmp_path, client):
    parts, _ = _table(tmp_path, client, 2, "r")
    table = read_rows(parts.glob("*.parquet"))
    spec = parse_spec(SPEC)
    rows = table.to_pylist()
    for row in rows[::4]:
        sc = scenario_from_description(json.loads(row["scenario"]))
        assert sc.describe() == scenario_of(spec, row["run"]).describe()
        assert cli.reproduce(row) == {}  # exactly, every metric
    # the single loop agrees with the batch to round-off
    row = rows[5]
    single = run_single(scenario_from_description(json.loads(row["scenario"])))
    assert abs(float(np.max(np.abs(single.c_l)))) > 0
    from flexlink_campaign.runner import metric_row

    again = metric_row(single)
    for m in ("peak_abs_varpi_Nm", "total_variation_u_Nm"):
        assert again[m] == pytest.approx(row[m], rel=1e-9, abs=1e-12)


def test_campaign_command_end_to_end(tmp_path, capsys):
    spec = tmp_path / "campaign.yaml"
    import yaml

    spec.write_text(yaml.safe_dump(SPEC))
    out = tmp_path / "out"
    assert cli.main([str(spec), "--out", str(out), "--workers", "2"]) == 0
    table = pq.read_table(out / "runs.parquet")
    assert table.num_rows == 25
    summary = json.loads((out / "summary.json").read_text())
    assert set(summary) == {"diftc", "pdc", "bc", "ftc", "pdc_soft"}
    for s in summary.values():
        v = s["total_variation_u_Nm"]
        assert v["median"] <= v["p95"] <= v["worst"]
    assert (out / "figures" / "metrics_by_controller.png").stat().st_size > 10_000
    for label in summary:
        assert (out / "figures" / f"worst_{label}.png").exists()
    worst = json.loads((out / "worst.json").read_text())
    for entries in worst.values():
        assert len(entries) == 1
        e = entries[0]
        assert e["single_loop_metric_max_abs_diff"] < 1e-9
        bag_run = run_data(BagReader(e["bag"]))  # what `report` reads
        assert len(bag_run) == 601
        assert metric_row(bag_run)["total_variation_u_Nm"] == pytest.approx(
            e["total_variation_u_Nm"], rel=1e-9)
    # the worst run by the metric is what the worst bag holds
    lab = np.asarray(table.column("label"))
    values = np.asarray(table.column("total_variation_u_Nm"))
    runs = np.asarray(table.column("run"))
    for label, entries in worst.items():
        assert entries[0]["run"] == runs[lab == label][np.argmax(values[lab == label])]
    # a second run into the same directory resumes (nothing left to do) and agrees
    assert cli.main([str(spec), "--out", str(out), "--workers", "2"]) == 0
    assert "resuming: 5 histories already done" in capsys.readouterr().err
    assert cli.main(["rerun", "4", "--out", str(out)]) == 0
    assert "IDENTICAL" in capsys.readouterr().out
    # a different campaign into the same directory is refused, naming the problem
    other = dict(SPEC, seed=8)
    spec.write_text(yaml.safe_dump(other))
    assert cli.main([str(spec), "--out", str(out), "--workers", "2"]) == 2
    assert "another campaign" in capsys.readouterr().err


def test_bad_specs_are_refused_by_name():
    with pytest.raises(ValueError, match="histories"):
        parse_spec({"duration": 1.0})
    with pytest.raises(ValueError, match="unknown"):
        parse_spec({"histories": 2, "bogus": 1})
    with pytest.raises(ValueError, match="controller must be one of"):
        parse_spec({"histories": 2, "controllers": [{"controller": "lqr"}]})
    with pytest.raises(ValueError, match="k_p"):
        parse_spec({"histories": 2, "controllers": [{"controller": "pdc",
                                                      "gains": {"k_p": -1}}]})
    with pytest.raises(ValueError, match="fraction"):
        parse_spec({"histories": 2, "scenario": {"plant": {"fraction": 1.5}}})
    with pytest.raises(ValueError, match="low <= high"):
        parse_spec({"histories": 2, "scenario": {"faults": {"phi": [0.9, 0.1]}}})
    with pytest.raises(ValueError, match="labels must be unique"):
        parse_spec({"histories": 2, "controllers": [{"controller": "pdc"},
                                                     {"controller": "pdc"}]})


def test_scheduler_option_sends_the_campaign_to_a_running_cluster(tmp_path, client):
    import yaml

    spec = tmp_path / "campaign.yaml"
    spec.write_text(yaml.safe_dump(dict(SPEC, histories=2)))
    out = tmp_path / "out"
    address = client.scheduler.address
    assert address.startswith("tcp://127.0.0.1:")
    assert cli.main([str(spec), "--out", str(out), "--scheduler", address, "--no-bags"]) == 0
    table = pq.read_table(out / "runs.parquet")
    ref = run_chunk(parse_spec(dict(SPEC, histories=2)).as_dict(), 0, 2)
    assert table.column("total_variation_u_Nm").to_pylist() == [
        r["total_variation_u_Nm"] for r in ref]
    assert client.status == "running"  # the cluster it was sent to is left running


def test_installed_executables_refuse_a_bad_spec_in_one_line(tmp_path):
    import shutil
    import subprocess

    exe = shutil.which("campaign")
    assert exe is not None and "flexlink_campaign" in exe, "run . scripts/env.sh"
    bad = tmp_path / "bad.yaml"
    bad.write_text("histories: 3\nscenario: {plant: {fraction: 2.0}}\n")
    p = subprocess.run([exe, str(bad), "--out", str(tmp_path / "o")], capture_output=True,
                       text=True, timeout=60)
    assert p.returncode == 2
    assert p.stderr.strip().splitlines() == [
        "campaign: plant.fraction must be in [0, 1), got 2.0"]
    assert not (tmp_path / "o").exists()  # nothing written for a refused spec
    p = subprocess.run([shutil.which("tune"), "--generations", "0"], capture_output=True,
                       text=True, timeout=60)
    assert p.returncode == 2 and "--generations must be >= 1" in p.stderr
