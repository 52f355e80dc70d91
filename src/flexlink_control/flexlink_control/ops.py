"""The arithmetic a control law needs, for one float or for numpy arrays of B members.

Each law is written once against an ``ops`` namespace: ``SCALAR`` (math, for the nodes and
the single closed loop: plain floats, no numpy call per sample) or ``ARRAY`` (numpy, for a
batch of B members whose signals, states and gains are arrays that broadcast). Both give
the same IEEE result on the same inputs: every function here is elementwise.
zero_unless(ok, values) gives the tuple values where ok, zeros elsewhere.
"""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np


def _clip(x: float, lo: float, hi: float) -> float:
    return lo if x < lo else hi if x > hi else x


def _where(cond: bool, a: float, b: float) -> float:
    return a if cond else b


def _zero_unless(ok: bool, values: tuple) -> tuple:
    return values if ok else (0.0,) * len(values)


def _zero_unless_array(ok: np.ndarray, values: tuple) -> tuple:
    return tuple([np.where(ok, v, 0.0) for v in values])


SCALAR = SimpleNamespace(
    name="scalar", sqrt=math.sqrt, tanh=math.tanh, abs=abs, clip=_clip, where=_where,
    isfinite=math.isfinite, zero_unless=_zero_unless,
)
"""Plain Python floats (math). Booleans combine with & and |, as numpy's do."""

ARRAY = SimpleNamespace(
    name="array", sqrt=np.sqrt, tanh=np.tanh, abs=np.abs, clip=np.clip, where=np.where,
    isfinite=np.isfinite, zero_unless=_zero_unless_array,
)
"""numpy arrays (any shape that broadcasts; a batch is shape (B,))."""
