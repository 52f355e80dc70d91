"""report --export mat|parquet|csv: every signal on one time base, equal to the bag's values.

The bag is the offline study's run written as the graph's bag (with a fault, a dead-zone
and the deflection profile). The expected values are decoded from the bag here, topic by
topic (mcap-ros2-support), joined on the stamp; each file is read back with the reader
its users have (scipy.io.loadmat, pandas.read_parquet, pandas.read_csv) and compared
bit for bit, names and units included.
"""

from __future__ import annotations

import json
import math
import subprocess

import numpy as np
import pandas as pd
import pyarrow.parquet as pq
import pytest
from ros_harness import executable, ros_env
from scipy.io import loadmat

from flexlink_common import topics as T
from flexlink_record.offline_bag import write_offline_bag
from flexlink_record.reader import BagReader
from flexlink_study.closed_loop import Scenario, run


@pytest.fixture(scope="module")
def bag(tmp_path_factory):
    d = tmp_path_factory.mktemp("export")
    rd = run(Scenario(duration=2.0))
    path = d / "run.mcap"
    write_offline_bag(rd, path, plant_parameters={"mode": "lockstep", "duration": 2.0,
                                                   "plant.period": 0.001})
    return path


def expected(path) -> dict[str, np.ndarray]:
    """The bag's signals, decoded topic by topic and joined on the stamp."""
    r = BagReader(path)

    def by_stamp(name):
        out = {}
        for _, msg in r.decoded(f"/flexlink/{name}"):
            out.setdefault(T.ns_from_stamp(msg.header.stamp), msg)
        return out

    js, tc, ta = by_stamp("joint_states"), by_stamp("torque_command"), by_stamp(
        "torque_applied")
    cs, fs, prof = by_stamp("controller_state"), by_stamp("fault_state"), by_stamp(
        "deflection_profile")
    stamps = sorted(js)
    named = {k: dict(zip(m.name, m.position, strict=True)) for k, m in cs.items()}
    fault = {k: dict(zip(m.name, m.position, strict=True)) for k, m in fs.items()}
    out = {"t": np.array([k / 1e9 for k in stamps]),
           "xi": np.array([js[k].position[0] for k in stamps]),
           "xi_dot": np.array([js[k].velocity[0] for k in stamps]),
           "c_l": np.array([js[k].position[1] for k in stamps]),
           "c_l_dot": np.array([js[k].velocity[1] for k in stamps]),
           "u": np.array([tc[k].effort[0] for k in stamps]),
           "varpi": np.array([ta[k].effort[0] for k in stamps]),
           "U": np.array([fault[k]["U"] for k in stamps]),
           "fault_active": np.array([float(fault[k]["active"] > 0) for k in stamps]),
           "fault_fraction": np.array([fault[k]["active"] for k in stamps]),
           "fault_phi": np.array([fault[k]["phi"] for k in stamps]),
           "fault_U_f": np.array([fault[k]["U_f"] for k in stamps])}
    for name in named[stamps[0]]:
        out[f"ctrl_{name}"] = np.array([named[k][name] for k in stamps])
    n_nodes = len(next(iter(prof.values())).position)
    for i in range(n_nodes):
        out[f"profile_c_{i:02d}"] = np.array(
            [T.profile_values(prof[k])[2][i] if k in prof else math.nan for k in stamps])
    return out


def same(a, b) -> bool:
    a, b = np.asarray(a, dtype=float).ravel(), np.asarray(b, dtype=float).ravel()
    return a.shape == b.shape and bool(np.all((a == b) | (np.isnan(a) & np.isnan(b))))


def _export(bag, fmt, out) -> str:
    p = subprocess.run([str(executable("flexlink_record", "report")), str(bag), "--export",
                        fmt, "--output", str(out)], capture_output=True, text=True,
                       timeout=120, env=ros_env(0))
    assert p.returncode == 0, p.stdout + p.stderr
    assert out.exists() and "export" in p.stdout
    return p.stdout


def test_mat_loads_with_scipy_and_equals_the_bag(bag, tmp_path):
    want = expected(bag)
    out = tmp_path / "run.mat"
    _export(bag, "mat", out)
    m = loadmat(out, simplify_cells=True)
    got = {k: v for k, v in m.items() if not k.startswith("__")}
    signals = set(got["units"])
    assert set(want) <= signals and signals - set(want) == {"xi_d"}, signals ^ set(want)
    for name, values in want.items():
        assert same(got[name], values), name
    assert len(got["t"]) == len(want["t"]) > 1000
    assert np.any(got["fault_active"] == 1) and np.any(got["fault_active"] == 0)
    assert got["units"]["xi"] == "rad" and got["units"]["varpi"] == "N*m"
    assert got["units"]["t"] == "s" and "stamp" in got["descriptions"]["t"]
    assert len(got["profile_nu"]) == sum(k.startswith("profile_c_") for k in want)
    assert got["meta"]["controller"] == "diftc" and got["meta"]["time_mode"].startswith(
        "lockstep")


def test_parquet_reads_into_pandas_and_equals_the_bag(bag, tmp_path):
    want = expected(bag)
    out = tmp_path / "run.parquet"
    _export(bag, "parquet", out)
    df = pd.read_parquet(out)
    assert list(df.columns)[:10] == ["t", "xi", "xi_dot", "c_l", "c_l_dot", "xi_d", "u", "U",
                                     "varpi", "fault_active"]
    assert set(df.columns) - set(want) == {"xi_d"} and set(want) <= set(df.columns)
    for name, values in want.items():
        assert same(df[name].to_numpy(), values), name
    schema = pq.read_schema(out)
    assert schema.field("c_l").metadata[b"unit"] == b"m"
    meta = json.loads(schema.metadata[b"flexlink"])
    assert meta["units"]["xi_dot"] == "rad/s" and meta["samples"] == len(df)
    # the same columns and values as the .mat and the .csv
    _export(bag, "csv", tmp_path / "run.csv")
    csv = pd.read_csv(tmp_path / "run.csv", comment="#")
    assert list(csv.columns) == list(df.columns)
    for name in df.columns:
        assert same(csv[name].to_numpy(), df[name].to_numpy()), name
    text = (tmp_path / "run.csv").read_text()
    assert "# xi [rad]: hub angle" in text and "# u [N*m]: controller command" in text


def test_export_refuses_bad_use(bag, tmp_path):
    exe = str(executable("flexlink_record", "report"))
    for args in (["--export", "mat"], ["--export", "xls", "--output", "x"],
                 ["--output", str(tmp_path / "x.mat")]):
        p = subprocess.run([exe, str(bag), *args], capture_output=True, text=True,
                           timeout=60, env=ros_env(0))
        assert p.returncode == 2 and "Traceback" not in p.stderr, (args, p.stderr)
    p = subprocess.run([exe, str(bag), "--export", "csv", "--output",
                        str(tmp_path / "no" / "such" / "dir.csv")], capture_output=True,
                       text=True, timeout=60, env=ros_env(0))
    assert p.returncode == 1 and p.stderr.count("\n") == 1 and "cannot write" in p.stderr
