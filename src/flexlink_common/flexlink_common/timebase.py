"""One time base for the offline loop and the nodes: integer nanoseconds.

Sample k of a loop with period ``period_ns`` is at ``k * period_ns`` ns. Every stage (plant,
controller, fault injector) converts that integer to seconds with :func:`seconds`, so the
offline simulation and a lockstep run through message stamps see bit-identical times.
"""

from __future__ import annotations

import math


def period_to_ns(period_s: float, name: str = "period") -> int:
    """Period in seconds → integer nanoseconds; refuses periods that are not whole ns."""
    if not math.isfinite(period_s) or period_s <= 0:
        raise ValueError(f"{name} must be a positive finite number of seconds, got {period_s!r}")
    ns = round(period_s * 1e9)
    if ns < 1 or abs(ns - period_s * 1e9) > 1e-6 * max(1.0, ns):
        raise ValueError(f"{name} = {period_s!r} s is not a whole number of nanoseconds")
    return ns


def seconds(t_ns: int) -> float:
    """Integer nanoseconds → float seconds (the only conversion used anywhere)."""
    return t_ns / 1e9


def split_ns(t_ns: int) -> tuple[int, int]:
    """Integer nanoseconds ≥ 0 → (sec, nanosec) as in builtin_interfaces/Time."""
    if t_ns < 0:
        raise ValueError(f"a stamp must be >= 0 ns, got {t_ns}")
    return t_ns // 1_000_000_000, t_ns % 1_000_000_000
