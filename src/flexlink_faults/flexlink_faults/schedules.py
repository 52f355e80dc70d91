"""Intermittent actuator fault schedules: varpi = phi_j U + U_f,j on fault j, else U (16).

A schedule maps (t, U) to (varpi, FaultState). Formula (16) lives in faulted_torque();
every schedule only decides which FaultState holds at t.
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol, runtime_checkable

import numpy as np

from flexlink_common.validation import (
    integer,
    positive,
    real,
    real_range,
    real_vector,
)
from flexlink_faults.biases import Bias, ConstantBias, ExpDecayBias, SineBias

__all__ = [
    "NO_FAULT",
    "ConstantBias",
    "ExpDecayBias",
    "FaultInterval",
    "FaultSchedule",
    "FaultState",
    "IntervalFaults",
    "NoFaults",
    "PaperFaults40",
    "RandomRecurringFaults",
    "SineBias",
    "StuckActuator",
    "faulted",
    "faulted_torque",
    "combine",
    "hold_interval_states",
]


@dataclass(frozen=True)
class FaultState:
    """What the actuator does over one hold interval [t_k, t_k+1): the interval's averages.

    ``fraction`` of the interval lies inside a fault; over it (16) gives varpi = phi U + U_f,
    and U elsewhere. With U held over the interval (zero-order hold), the average torque is
    varpi = phi U + U_f with the effective phi = 1 - sum_j f_j (1 - phi_j) and
    U_f = sum_j f_j mean(U_f,j) over fault j's part of the interval (:func:`combine`).
    On an interval wholly inside fault j these are its own phi_j and the mean of its bias;
    on a healthy one, 1 and 0 (``active`` False).
    """

    active: bool
    phi: float
    U_f: float
    fraction: float = 1.0


NO_FAULT = FaultState(active=False, phi=1.0, U_f=0.0, fraction=0.0)


def faulted(U: Any, phi: Any, U_f: Any) -> Any:
    """(16) averaged over the hold interval: varpi = phi U + U_f (floats or arrays over a
    batch; a healthy interval has phi = 1, U_f = 0, which gives U exactly)."""
    return phi * U + U_f


def faulted_torque(U: float, fault: FaultState) -> float:
    """(16), averaged over the hold interval: varpi = phi U + U_f while a fault is active,
    varpi = U otherwise."""
    return faulted(U, fault.phi, fault.U_f) if fault.active else U


def add_part(fraction: Any, phi: Any, U_f: Any, f: Any, phi_j: Any,
             mean_j: Any) -> tuple[Any, Any, Any]:
    """Fault j's share of the hold interval's averages (see :class:`FaultState`):
    fraction + f_j, sum of f_j (1 - phi_j), sum of f_j mean(U_f,j); floats or arrays."""
    return fraction + f, phi + f * (1.0 - phi_j), U_f + f * mean_j


def overlap_ns(t0_ns: int, t1_ns: int, start_ns: float, end_ns: float) -> int:
    """Length (ns) of [t0, t1) ∩ [start, end); ``end`` may be inf."""
    lo = max(t0_ns, start_ns)
    hi = min(t1_ns, end_ns)
    return int(hi - lo) if hi > lo else 0


def combine(t0_ns: int, t1_ns: int,
            parts: Sequence[tuple[int, float, Bias, float, float]]) -> FaultState:
    """The hold interval's FaultState from the faults it meets.

    parts: (overlap ns, phi_j, bias_j, overlap start s, overlap end s) for each fault j
    that meets [t0, t1). The averages are exact: fraction f_j = overlap / (t1 - t0) and
    the bias averaged over the overlap (:meth:`Bias.mean`).
    """
    if not parts:
        return NO_FAULT
    span = t1_ns - t0_ns
    fraction = phi = U_f = 0.0
    for length, phi_j, bias_j, a, b in parts:
        fraction, phi, U_f = add_part(fraction, phi, U_f, length / span, phi_j,
                                      bias_j.mean(a, b))
    return FaultState(active=True, phi=1.0 - phi, U_f=U_f, fraction=fraction)


def to_ns(t: float) -> float:
    """Seconds → nanoseconds for a fault boundary (an int, or inf for 'never ends')."""
    return t if math.isinf(t) else round(t * 1e9)


@runtime_checkable
class FaultSchedule(Protocol):
    """What the injector needs from a schedule."""

    def apply(self, t0_ns: int, t1_ns: int, U: float) -> tuple[float, FaultState]: ...

    def reset(self) -> None: ...


Window = tuple[float, float, float, Bias]  # (onset ns, end ns or inf, phi_j, bias_j)


class _StatelessSchedule:
    """A schedule whose FaultState depends on the hold interval only."""

    def state_over(self, t0_ns: int, t1_ns: int) -> FaultState:
        raise NotImplementedError

    def windows(self, until_ns: int) -> list[Window]:
        """The fault windows with an onset before ``until_ns``, in time order (what the
        batched loop decides every hold interval from at once, :func:`hold_interval_states`)."""
        raise NotImplementedError

    def apply(self, t0_ns: int, t1_ns: int, U: float) -> tuple[float, FaultState]:
        """varpi averaged over the hold interval [t0, t1) with U held (see FaultState)."""
        fault = self.state_over(t0_ns, t1_ns)
        return faulted_torque(U, fault), fault

    def reset(self) -> None:
        """Nothing to clear."""


class NoFaults(_StatelessSchedule):
    """varpi = U at all times."""

    def state_over(self, t0_ns: int, t1_ns: int) -> FaultState:
        return NO_FAULT

    def windows(self, until_ns: int) -> list[Window]:
        return []

    def __repr__(self) -> str:
        return "NoFaults()"


class PaperFaults40(_StatelessSchedule):
    """Scenario (40): varpi = 0.5 U + 0.1 exp(-0.2 t) for t in the open (o-1, o), o odd >= 1.

    The faults cover (0,1), (2,3), (4,5), ...: a hold interval [t_k, t_k+1) inside one of
    them is faulted over its whole length (the single instants o-1, o have measure zero),
    so the first interval [0, h) is faulted. No fault from ``horizon`` on (default: none,
    the faults recur for ever).
    """

    def __init__(
        self,
        phi: float = 0.5,
        amplitude: float = 0.1,
        rate: float = 0.2,
        horizon: float | None = None,
    ) -> None:
        self.phi = _effectiveness("PaperFaults40", "phi", phi)
        self.bias = ExpDecayBias(amplitude, rate)
        self.horizon = (
            math.inf if horizon is None else positive("PaperFaults40", "horizon", horizon)
        )
        self._horizon_ns = to_ns(self.horizon)

    def state_over(self, t0_ns: int, t1_ns: int) -> FaultState:
        parts = []
        for s, e in self._faulted(t0_ns, t1_ns):
            length = overlap_ns(t0_ns, t1_ns, s, e)
            if length:
                lo = max(t0_ns, s)
                parts.append((length, self.phi, self.bias, lo / 1e9, (lo + length) / 1e9))
        return combine(t0_ns, t1_ns, parts)

    def windows(self, until_ns: int) -> list[Window]:
        return [(s, e, self.phi, self.bias) for s, e in self._faulted(0, until_ns)]

    def _faulted(self, t0_ns: int, t1_ns: int) -> Iterator[tuple[int, float]]:
        """(40)'s fault windows [2j, 2j + 1) s (cut at the horizon) from the one that holds
        t0_ns to the last that starts before t1_ns."""
        j = max(0, t0_ns // 2_000_000_000)
        while 2_000_000_000 * j < min(t1_ns, self._horizon_ns):
            s = 2_000_000_000 * j
            yield s, min(s + 1_000_000_000, self._horizon_ns)
            j += 1

    def __repr__(self) -> str:
        return (
            f"PaperFaults40(phi={self.phi}, amplitude={self.bias.amplitude}, "
            f"rate={self.bias.rate}, horizon={self.horizon})"
        )


def _effectiveness(where: str, name: str, phi: object) -> float:
    phi = real(where, name, phi)
    if not 0.0 < phi <= 1.0:
        raise ValueError(f"{where}: {name} must be in (0, 1], got {name}={phi!r}")
    return phi


def _check_window(where: str, t_s: object, t_e: object) -> tuple[float, float]:
    t_s = real(where, "t_s", t_s)
    t_e = real(where, "t_e", t_e, allow_inf=True)
    if not t_s < t_e:
        raise ValueError(f"{where}: need t_s < t_e, got t_s={t_s!r}, t_e={t_e!r}")
    return t_s, t_e


@dataclass(frozen=True)
class FaultInterval:
    """Fault j of (16): effectiveness phi and bias U_f(t) on the half-open [t_s, t_e)."""

    t_s: float
    t_e: float
    phi: float
    bias: Bias = field(default_factory=ConstantBias)

    def __post_init__(self) -> None:
        t_s, t_e = _check_window("FaultInterval", self.t_s, self.t_e)
        object.__setattr__(self, "t_s", t_s)
        object.__setattr__(self, "t_e", t_e)
        object.__setattr__(self, "phi", _effectiveness("FaultInterval", "phi", self.phi))
        if not isinstance(self.bias, Bias):
            raise ValueError(f"FaultInterval: bias must be a bias object, got bias={self.bias!r}")

    def contains(self, t: float) -> bool:
        """t_s <= t < t_e."""
        return self.t_s <= t < self.t_e


def _sorted_windows(where: str, windows: Sequence, span: Callable) -> list:
    """Sort by onset and refuse overlaps (touching [a, b), [b, c) is allowed).

    span(window) -> (t_s, t_e).
    """
    ordered = sorted(windows, key=lambda w: span(w)[0])
    for prev, nxt in zip(ordered, ordered[1:], strict=False):
        (ps, pe), (ns, ne) = span(prev), span(nxt)
        if ns < pe:
            raise ValueError(f"{where}: intervals overlap: [{ps}, {pe}) and [{ns}, {ne})")
    return ordered


def _interval_span(iv: FaultInterval) -> tuple[float, float]:
    return iv.t_s, iv.t_e


def _window_span(w: tuple[float, float]) -> tuple[float, float]:
    return w


def _meeting(onsets: list[float], ends: list[float], t0_ns: int, t1_ns: int) -> range:
    """Indices of the windows [onsets[i], ends[i]) (ns, sorted, disjoint) that meet [t0, t1)."""
    first = bisect.bisect_right(ends, t0_ns)  # ends[i] > t0
    last = bisect.bisect_left(onsets, t1_ns)  # onsets[i] < t1
    return range(first, last)


class IntervalFaults(_StatelessSchedule):
    """Faults on a list of non-overlapping half-open intervals [t_s, t_e) (16)."""

    def __init__(self, intervals: Sequence[FaultInterval]) -> None:
        for i, iv in enumerate(intervals):
            if not isinstance(iv, FaultInterval):
                raise ValueError(f"IntervalFaults: intervals[{i}] is not a FaultInterval: {iv!r}")
        self.intervals: list[FaultInterval] = _sorted_windows(
            "IntervalFaults", intervals, _interval_span
        )
        self._onsets = [to_ns(iv.t_s) for iv in self.intervals]
        self._ends = [to_ns(iv.t_e) for iv in self.intervals]

    def state_over(self, t0_ns: int, t1_ns: int) -> FaultState:
        parts = []
        for i in _meeting(self._onsets, self._ends, t0_ns, t1_ns):
            iv = self.intervals[i]
            lo = max(t0_ns, self._onsets[i])
            length = overlap_ns(t0_ns, t1_ns, self._onsets[i], self._ends[i])
            parts.append((length, iv.phi, iv.bias, lo / 1e9, (lo + length) / 1e9))
        return combine(t0_ns, t1_ns, parts)

    def windows(self, until_ns: int) -> list[Window]:
        return [(s, e, iv.phi, iv.bias)
                for s, e, iv in zip(self._onsets, self._ends, self.intervals, strict=True)
                if s < until_ns]

    def __repr__(self) -> str:
        return f"IntervalFaults({self.intervals!r})"


class RandomRecurringFaults(IntervalFaults):
    """Recurring faults drawn once, from numpy.random.default_rng(seed), up to horizon.

    Starting at t = 0, repeatedly: a healthy gap ~ U(gap), then a fault of duration
    ~ U(length) with effectiveness ~ U(phi) and a constant bias ~ U(bias). Draw order per
    fault: gap, length, phi, bias. Onsets are < horizon; a fault may end after it.
    The draws are in .intervals (a list of FaultInterval) for logging.
    """

    def __init__(
        self,
        seed: int,
        horizon: float,
        gap: tuple[float, float] = (0.5, 2.0),
        length: tuple[float, float] = (0.2, 1.0),
        phi: tuple[float, float] = (0.5, 1.0),
        bias: tuple[float, float] = (-0.1, 0.1),
    ) -> None:
        where = "RandomRecurringFaults"
        self.seed = integer(where, "seed", seed)
        self.horizon = positive(where, "horizon", horizon)
        self.gap = real_range(where, "gap", gap)
        self.length = real_range(where, "length", length)
        self.phi = real_range(where, "phi", phi)
        self.bias = real_range(where, "bias", bias)
        if self.gap[0] < 0.0:
            raise ValueError(f"{where}: gap must be >= 0, got gap={gap!r}")
        if self.length[0] <= 0.0:
            raise ValueError(f"{where}: length must be > 0, got length={length!r}")
        if not (0.0 < self.phi[0] and self.phi[1] <= 1.0):
            raise ValueError(f"{where}: phi must lie in (0, 1], got phi={phi!r}")
        rng = np.random.default_rng(self.seed)
        drawn: list[FaultInterval] = []
        t = 0.0
        while True:
            t_s = t + float(rng.uniform(*self.gap))
            if t_s >= self.horizon:
                break
            t_e = t_s + float(rng.uniform(*self.length))
            phi_j = float(rng.uniform(*self.phi))
            bias_j = float(rng.uniform(*self.bias))
            drawn.append(FaultInterval(t_s, t_e, phi_j, ConstantBias(bias_j)))
            t = t_e
        super().__init__(drawn)

    def __repr__(self) -> str:
        return (
            f"RandomRecurringFaults(seed={self.seed}, horizon={self.horizon}, gap={self.gap}, "
            f"length={self.length}, phi={self.phi}, bias={self.bias})"
        )


def hold_interval_states(schedule: FaultSchedule | None, n: int,
                         period_ns: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(active, phi, U_f) of the hold intervals [k P, (k+1) P), k < n, all at once.

    The same averages as ``schedule.apply`` gives interval by interval (:func:`combine`,
    :func:`add_part`), computed over the samples each window meets: what the batched loop
    needs (every member's fault law decided before its run, by its own schedule). Only
    stateless schedules (none, paper40, intervals, random); a stuck actuator depends on
    the torque applied before it and is refused.
    """
    fraction = np.zeros(n)
    phi = np.zeros(n)
    U_f = np.zeros(n)
    if schedule is not None:
        if not isinstance(schedule, _StatelessSchedule):
            raise ValueError(f"the batched loop takes stateless fault schedules only "
                             f"(none, paper40, intervals, random), not {schedule!r}")
        end_ns = n * period_ns
        for s, e, phi_j, bias_j in schedule.windows(end_ns):
            s, e_ns = int(s), int(min(e, end_ns))
            k0, k1 = s // period_ns, min(n, -(-e_ns // period_ns))  # samples k0 .. k1 - 1
            if k0 >= k1:
                continue
            t0 = np.arange(k0, k1, dtype=np.int64) * period_ns
            lo = np.maximum(t0, s)
            length = np.minimum(t0 + period_ns, e_ns) - lo
            ks = slice(k0, k1)
            fraction[ks], phi[ks], U_f[ks] = add_part(
                fraction[ks], phi[ks], U_f[ks], length / period_ns, phi_j,
                bias_j.mean(lo / 1e9, (lo + length) / 1e9))
    return fraction > 0.0, 1.0 - phi, U_f


class StuckActuator:
    """Stuck actuator (Remark 7): on [t_s, t_e) varpi is frozen at its last value before onset.

    Stateful (calls must come in time order; reset() clears). Over a hold interval of which
    a fraction f is stuck, the average is varpi = (1 - f) U + f frozen: the FaultState has
    phi = 1 - f and U_f = f frozen (phi = 0 and U_f = frozen inside). The frozen value is
    the last output before the interval that met the window; 0 before any output.
    """

    def __init__(self, intervals: Sequence[tuple[float, float]]) -> None:
        windows = []
        for i, w in enumerate(intervals):
            t_s, t_e = real_vector("StuckActuator", f"intervals[{i}]", w, 2)
            windows.append(_check_window(f"StuckActuator intervals[{i}]", t_s, t_e))
        self.intervals: list[tuple[float, float]] = _sorted_windows(
            "StuckActuator", windows, _window_span
        )
        self._onsets = [to_ns(w[0]) for w in self.intervals]
        self._ends = [to_ns(w[1]) for w in self.intervals]
        self.reset()

    def reset(self) -> None:
        """Forget the last output and any frozen value."""
        self._last = 0.0
        self._stuck: int | None = None
        self._frozen = 0.0

    def apply(self, t0_ns: int, t1_ns: int, U: float) -> tuple[float, FaultState]:
        meeting = _meeting(self._onsets, self._ends, t0_ns, t1_ns)
        if not meeting:
            self._stuck = None
            fault = NO_FAULT
        else:
            i = meeting[0]
            if i != self._stuck:
                self._stuck, self._frozen = i, self._last
            stuck = sum(overlap_ns(t0_ns, t1_ns, self._onsets[j], self._ends[j])
                        for j in meeting)
            f = stuck / (t1_ns - t0_ns)
            fault = FaultState(active=True, phi=1.0 - f, U_f=f * self._frozen, fraction=f)
        varpi = faulted_torque(U, fault)
        self._last = varpi
        return varpi, fault

    def __repr__(self) -> str:
        return f"StuckActuator({self.intervals!r})"
