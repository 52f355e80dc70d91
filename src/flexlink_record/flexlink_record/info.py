"""What a bag holds: topics, counts, rates, duration, gaps and late samples (no rclpy).

Computed from the MCAP records alone (no message is decoded): a record's publish_time is
the header stamp of a stamped message (the sample time), its log_time the time the
recorder received it.

* rate: (count - 1) / (last stamp - first stamp);
* gaps: consecutive stamps further apart than 1.5 × the median period (samples missing
  from the run or never recorded);
* stalls: receive times further apart than max(20 × median period, 50 ms);
* late samples: a joint_states sample whose torque_applied (torque_command if there is
  none) reached the recorder after the next sample did: the plant would have held the old
  torque for that tick. Approximate: the recorder's receive times stand in for the
  plant's. Samples with no answer at all are counted apart (unanswered).
"""

from __future__ import annotations

from collections import defaultdict
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from flexlink_common import topics as T

from .reader import BagReader
from .rundata_bag import find_topic, time_mode

GAP_FACTOR = 1.5


@dataclass
class TopicSummary:
    name: str
    type: str
    count: int
    rate_hz: float
    first_s: float
    last_s: float
    median_period_s: float
    gaps: int
    max_gap_s: float
    stalls: int
    qos: str


@dataclass
class BagSummary:
    path: str
    size_bytes: int
    finalized: bool
    message_count: int
    duration_s: float
    start_wall_ns: int
    mode: str
    topics: list[TopicSummary] = field(default_factory=list)
    samples: int = 0
    late: int = 0
    unanswered: int = 0
    late_answer_topic: str = ""
    warnings: list[str] = field(default_factory=list)
    run: dict[str, str] = field(default_factory=dict)
    lost: dict[str, Any] | None = None  # the recorder's count per topic (None: no record)

    def as_dict(self) -> dict[str, Any]:
        from dataclasses import asdict

        return asdict(self)


def _topic(name: str, type_name: str, pub: np.ndarray, log: np.ndarray,
           qos: str) -> TopicSummary:
    n = len(pub)
    if n == 0:
        return TopicSummary(name, type_name, 0, 0.0, 0.0, 0.0, 0.0, 0, 0.0, 0, qos)
    order = np.sort(pub)
    d = np.diff(order) / 1e9
    span = (order[-1] - order[0]) / 1e9
    med = float(np.median(d)) if len(d) else 0.0
    gaps = d[d > GAP_FACTOR * med] if med > 0 else np.empty(0)
    dl = np.diff(np.sort(log)) / 1e9
    stall = max(20 * med, 0.05)
    return TopicSummary(
        name, type_name, n, (n - 1) / span if span > 0 else 0.0, order[0] / 1e9,
        order[-1] / 1e9, med, len(gaps), float(gaps.max()) if len(gaps) else 0.0,
        int(np.count_nonzero(dl > stall)), qos)


def _qos_text(profiles: list[dict[str, Any]]) -> str:
    if not profiles:
        return "-"
    p = profiles[0]
    more = f" (+{len(profiles) - 1})" if len(profiles) > 1 else ""
    return f"{p.get('reliability', '?')}/{p.get('durability', '?')}{more}"


def summarize(reader: BagReader) -> BagSummary:
    pub: dict[str, list[int]] = defaultdict(list)
    log: dict[str, list[int]] = defaultdict(list)
    for m in reader.messages(sort=False):
        pub[m.topic].append(m.publish_time)
        log[m.topic].append(m.log_time)
    lo, hi = reader.log_time_range()
    lost = reader.recorded_losses()  # before the warnings are copied: these may add one
    mode = time_mode(reader)
    s = BagSummary(str(reader.path), reader.file_size, reader.finalized, reader.message_count,
                   (hi - lo) / 1e9, lo, mode,
                   warnings=list(reader.warnings), run=reader.run_metadata(), lost=lost)
    for name, info in sorted(reader.topics.items()):
        s.topics.append(_topic(name, info.type, np.asarray(pub[name], dtype=np.int64),
                               np.asarray(log[name], dtype=np.int64),
                               _qos_text(info.offered_qos_profiles)))
    js = find_topic(reader, T.JOINT_STATES)
    ans = find_topic(reader, T.TORQUE_APPLIED) or find_topic(reader, T.TORQUE_COMMAND)
    if js and ans:
        s.late_answer_topic = ans
        sample_log = dict(zip(pub[js], log[js], strict=True))
        answer_log: dict[int, int] = {}
        for p, lt in zip(pub[ans], log[ans], strict=True):
            answer_log.setdefault(p, lt)
        stamps = sorted(sample_log)
        s.samples = len(stamps)
        for k, t in enumerate(stamps):
            a = answer_log.get(t)
            if a is None:
                s.unanswered += 1
            elif k + 1 < len(stamps) and a > sample_log[stamps[k + 1]]:
                s.late += 1
    return s


def format_summary(s: BagSummary) -> str:
    lines = [
        f"bag        {s.path}",
        f"size       {s.size_bytes / 1e6:.3f} MB   {'closed' if s.finalized else 'NOT CLOSED'}",
        f"messages   {s.message_count}   duration {s.duration_s:.3f} s   mode {s.mode}",
    ]
    for key in ("controller", "scenario", "flexlink_version", "git_commit"):
        if s.run.get(key):
            lines.append(f"{key:<10} {s.run[key]}")
    lines.append(f"{'topic':<34}{'type':<30}{'count':>8}{'rate Hz':>10}{'gaps':>6}"
                 f"{'max gap s':>11}{'stalls':>7}  qos")
    for t in s.topics:
        lines.append(f"{t.name:<34}{t.type:<30}{t.count:>8}{t.rate_hz:>10.2f}{t.gaps:>6}"
                     f"{t.max_gap_s:>11.4f}{t.stalls:>7}  {t.qos}")
    if s.samples and s.mode.startswith("lockstep"):
        # the plant steps only on each answer: "late" cannot happen, and the recorder's
        # receive order across topics (the only clue it has) is not causal
        lines.append(f"samples    {s.samples}   late n/a (lockstep)   "
                     f"unanswered {s.unanswered}")
    elif s.samples:
        lines.append(f"samples    {s.samples}   late {s.late} "
                     f"({s.late / s.samples:.4%}; answer on {s.late_answer_topic} after the "
                     f"next sample)   unanswered {s.unanswered}")
    if s.lost is None:
        lines.append("lost       no loss record (not written by the recorder, or not closed)")
    else:
        bad = {t: v.get("lost") for t, v in sorted(s.lost.items()) if v.get("lost") != 0}
        lines.append("lost       " + (", ".join(f"{t} {'unknown' if n is None else n}"
                                               for t, n in bad.items()) if bad else
                                     f"none (recorder: stamps of {len(s.lost)} topics "
                                     "unbroken)"))
    for w in s.warnings:
        lines.append(f"WARNING    {w}")
    return "\n".join(lines)
