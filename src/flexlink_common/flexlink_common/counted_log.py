"""Repeated events of a node: counted every time, logged at most once a second per kind.

The rate limit is rclpy's own (``throttle_duration_sec``, on the steady system clock, so it
holds on sim time too). Each kind logs through a child logger of its own (``<node>.<kind>``),
so one flood never hides another kind's first message.
"""

from __future__ import annotations

from rclpy.impl.rcutils_logger import RcutilsLogger

THROTTLE_S = 1.0


class CountedLog:
    """``warn(kind, text)``: count the event, log "text (#n of its kind)" throttled."""

    def __init__(self, logger: RcutilsLogger, counts: dict[str, int] | None = None,
                 throttle_s: float = THROTTLE_S) -> None:
        self.logger = logger
        self.counts: dict[str, int] = counts if counts is not None else {}
        self.throttle_s = throttle_s
        self._loggers: dict[str, RcutilsLogger] = {}

    def warn(self, kind: str, text: str) -> int:
        """Count one more ``kind``; returns the count."""
        n = self.counts[kind] = self.counts.get(kind, 0) + 1
        log = self._loggers.get(kind)
        if log is None:
            log = self._loggers[kind] = self.logger.get_child(kind)
        log.warning(f"{text} (#{n} of its kind)", throttle_duration_sec=self.throttle_s)
        return n
