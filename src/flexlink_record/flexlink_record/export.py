"""A recorded run's signals, on one time base, for MATLAB (.mat), pandas (Parquet) or CSV.

    report BAG --export mat|parquet|csv --output PATH

The time base is the run's samples (rundata_bag.run_data): t[k] = the stamp of sample k
(the plant's sample clock), every signal the value that sample carried or that answered it
(joined on the stamp, interfaces.md). Each signal has a name that is a MATLAB identifier and
a pandas column, a unit and a description (:func:`signals`):

* joint_states: ``xi``, ``xi_dot``, ``c_l``, ``c_l_dot``; the reference ``xi_d``;
* ``u`` (torque_command), ``U`` (the dead-zone output), ``varpi`` (torque_applied),
  ``fault_active``, ``fault_fraction``, ``fault_phi``, ``fault_U_f`` (fault_state);
* ``ctrl_<name>``: every value of controller_state (U_b, iota, U_d, omega_hat, ...);
* ``profile_c_<i>``: c(ν_i, t) from deflection_profile, at the samples that carry one and
  NaN at the others (it comes at a reduced rate); the ν_i are in the file's metadata.

Files:

* .mat (scipy.io.savemat, MATLAB 5): one column vector per signal, a struct ``units`` and
  a struct ``descriptions`` (same field names), ``profile_nu`` and a struct ``meta``;
* .parquet (pyarrow): one float64 column per signal, each field's metadata ``unit`` and
  ``description``, the table's metadata ``flexlink`` (JSON: units, ν_i, source, integrity);
* .csv: ``#`` comment lines (source, then ``name [unit]: description`` per signal), a
  header line, rows in ``%.17g`` (reads back bit for bit): ``pandas.read_csv(p, comment="#")``.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from flexlink_study.rundata import RunData

FORMATS = ("mat", "parquet", "csv")

_BASE = (
    ("t", "s", "sample time: the stamp of joint_states (the plant's sample clock)"),
    ("xi", "rad", "hub angle ξ (joint_states position[0])"),
    ("xi_dot", "rad/s", "hub rate ξ̇ (joint_states velocity[0])"),
    ("c_l", "m", "tip deflection c_l (joint_states position[1])"),
    ("c_l_dot", "m/s", "tip deflection rate ċ_l (joint_states velocity[1])"),
    ("xi_d", "rad", "reference ξ_d the controller used"),
    ("u", "N*m", "controller command u (torque_command)"),
    ("U", "N*m", "dead-zone output U (fault_state)"),
    ("varpi", "N*m", "applied torque ϖ (torque_applied)"),
    ("fault_active", "1", "1 if any part of the sample's hold interval is in a fault "
     "(fault_state active > 0)"),
)
_FAULT = {"active": ("fraction", "1", "fraction of the hold interval inside a fault "
                     "(fault_state active)"),
          "phi": ("phi", "1", "remaining effectiveness φ of the active fault (fault_state)"),
          "U_f": ("U_f", "N*m", "floating bias U_f of the active fault (fault_state)")}
_STATE_UNITS = {"U_b": "rad/s", "U_d": "N*m", "u": "N*m", "v": "N*m", "omega_hat": "1",
                "xi_d": "rad"}
_NO_UNIT = "paper units"  # an adaptive state whose unit the paper's gains absorb


@dataclass(frozen=True)
class Signal:
    name: str
    unit: str
    description: str
    values: np.ndarray  # float64, one per sample


def signals(run: RunData) -> list[Signal]:
    """Every signal of the run on its sample time base, in a fixed order."""
    out = [Signal(n, u, d, np.asarray(getattr(run, n), dtype=float)) for n, u, d in _BASE]
    for name, values in run.meta.get("fault_values", {}).items():
        if name in _FAULT:
            label, unit, text = _FAULT[name]
            out.append(Signal(f"fault_{label}", unit, text, np.asarray(values, dtype=float)))
    for name, values in run.state.items():
        out.append(Signal(f"ctrl_{name}", _STATE_UNITS.get(name, _NO_UNIT),
                          f"controller_state {name} ({run.controller})",
                          np.asarray(values, dtype=float)))
    if len(run.profile_t):
        rows = np.searchsorted(run.t, run.profile_t)
        ok = (rows < len(run.t)) & (run.t[np.minimum(rows, len(run.t) - 1)] == run.profile_t)
        for i, nu in enumerate(run.profile_nu):
            col = np.full(len(run.t), math.nan)
            col[rows[ok]] = run.profile_c[ok, i]
            out.append(Signal(f"profile_c_{i:02d}", "m",
                              f"deflection c(ν, t) at ν = {nu:.6f} m (deflection_profile; NaN "
                              "at samples without one)", col))
    return out


def metadata(run: RunData) -> dict[str, Any]:
    whole = run.meta.get("integrity")
    return {"source": run.meta.get("source", ""), "controller": run.controller,
            "scenario": run.meta.get("scenario", ""),
            "time_mode": run.meta.get("time_mode", ""),
            "flexlink_version": run.meta.get("flexlink_version", ""),
            "git_commit": run.meta.get("git_commit", ""),
            "samples": len(run.t), "profile_nu_m": [float(v) for v in run.profile_nu],
            "incomplete": whole.describe() if whole is not None else [],
            "warnings": list(run.meta.get("warnings", []))}


def write(run: RunData, path: str | Path, fmt: str) -> list[Signal]:
    """Write the run's signals to ``path`` as ``fmt`` (one of FORMATS); returns them."""
    if fmt not in FORMATS:
        raise ValueError(f"export format must be one of {FORMATS}, got {fmt!r}")
    sig = signals(run)
    meta = metadata(run)
    path = Path(path)
    {"mat": _mat, "parquet": _parquet, "csv": _csv}[fmt](sig, meta, path)
    return sig


def _mat(sig: list[Signal], meta: dict[str, Any], path: Path) -> None:
    from scipy.io import savemat

    data: dict[str, Any] = {s.name: s.values for s in sig}
    data["units"] = {s.name: s.unit for s in sig}
    data["descriptions"] = {s.name: s.description for s in sig}
    data["profile_nu"] = np.asarray(meta["profile_nu_m"], dtype=float)
    data["meta"] = {k: (json.dumps(v) if isinstance(v, list) else v) for k, v in meta.items()
                    if k != "profile_nu_m"}
    savemat(path, data, oned_as="column", do_compression=True)


def _parquet(sig: list[Signal], meta: dict[str, Any], path: Path) -> None:
    import pyarrow as pa
    import pyarrow.parquet as pq

    fields = [pa.field(s.name, pa.float64(), metadata={"unit": s.unit,
                                                        "description": s.description})
              for s in sig]
    units = {s.name: s.unit for s in sig}
    schema = pa.schema(fields, metadata={"flexlink": json.dumps({**meta, "units": units})})
    table = pa.Table.from_arrays([pa.array(s.values, type=pa.float64()) for s in sig],
                                 schema=schema)
    pq.write_table(table, path)


def _csv(sig: list[Signal], meta: dict[str, Any], path: Path) -> None:
    data = np.column_stack([s.values for s in sig]) if sig else np.empty((0, 0))
    with open(path, "w", encoding="utf-8", newline="\n") as f:
        f.write(f"# flexlink export of {meta['source']} ({meta['controller']}, "
                f"{meta['samples']} samples, time mode {meta['time_mode']})\n")
        for line in meta["incomplete"]:
            f.write(f"# INCOMPLETE {line}\n")
        for s in sig:
            f.write(f"# {s.name} [{s.unit}]: {s.description}\n")
        f.write(",".join(s.name for s in sig) + "\n")
        np.savetxt(f, data, delimiter=",", fmt="%.17g")
