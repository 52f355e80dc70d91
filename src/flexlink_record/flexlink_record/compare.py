"""Two bags, one topic: do their messages agree sample by sample? (no rclpy)

The way to regression-test a controller change against a recorded run: replay the
recorded joint_states into the changed controller, record its torque_command, and compare
that with the original bag's. Messages are joined on their header stamp; every float
array field (position, velocity, effort) is compared.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

from .msg_types import contract_problems
from .reader import BagContentError, BagReader
from .rundata_bag import find_topic

FIELDS = ("position", "velocity", "effort")


@dataclass
class Comparison:
    topic: str
    common: int = 0
    only_first: int = 0
    only_second: int = 0
    differing: int = 0
    max_abs_diff: float = 0.0
    first_difference_ns: int | None = None
    notes: list[str] = field(default_factory=list)

    def identical(self, tolerance: float = 0.0) -> bool:
        return (self.common > 0 and self.only_first == 0 and self.only_second == 0
                and self.max_abs_diff <= tolerance and not self.notes)

    def text(self) -> str:
        head = (f"{self.topic}: {self.common} common samples, {self.only_first} only in the "
                f"first bag, {self.only_second} only in the second; {self.differing} differ, "
                f"max |difference| {self.max_abs_diff:.6g}")
        if self.first_difference_ns is not None:
            head += f", first at stamp {self.first_difference_ns / 1e9:.9f} s"
        return "\n".join([head, *self.notes])


def _values(reader: BagReader, topic: str) -> dict[int, dict[str, list[float]]]:
    out: dict[int, dict[str, list[float]]] = {}
    for _, msg in reader.decoded(topic, sort=False):
        stamp = int(msg.header.stamp.sec) * 1_000_000_000 + int(msg.header.stamp.nanosec)
        out.setdefault(stamp, {f: [float(v) for v in getattr(msg, f, ())] for f in FIELDS})
    return out


def _diff(a: dict[str, list[float]], b: dict[str, list[float]]) -> float:
    worst = 0.0
    for f in FIELDS:
        if len(a[f]) != len(b[f]):
            return math.inf
        for x, y in zip(a[f], b[f], strict=True):
            if x != y:
                d = abs(x - y)
                worst = max(worst, d if math.isfinite(d) else math.inf)
    return worst


def compare(first: BagReader, second: BagReader, topic: str) -> Comparison:
    ta, tb = find_topic(first, topic), find_topic(second, topic)
    c = Comparison(topic)
    if ta is None or tb is None:
        c.notes.append(f"{topic} missing from the {'first' if ta is None else 'second'} bag")
        return c
    for r, t in ((first, ta), (second, tb)):
        info = r.topics[t]
        text = info.schema.data.decode(errors="replace") if info.schema else ""
        wrong = contract_problems({t: (info.type, text)})
        if wrong:
            raise BagContentError(f"{r.path.name}: {wrong[0]}")
    a, b = _values(first, ta), _values(second, tb)
    common = sorted(set(a) & set(b))
    c.common, c.only_first, c.only_second = len(common), len(set(a) - set(b)), len(set(b) - set(a))
    for k in common:
        d = _diff(a[k], b[k])
        if d > 0:
            c.differing += 1
            c.max_abs_diff = max(c.max_abs_diff, d)
            if c.first_difference_ns is None:
                c.first_difference_ns = k
    return c


def comparison_dict(c: Comparison) -> dict[str, Any]:
    from dataclasses import asdict

    return asdict(c)
