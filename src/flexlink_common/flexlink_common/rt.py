"""Tuning the calling thread for a real-time loop; no rclpy.

Used by every thread that ticks a loop on deadlines (the plant's tick thread, the driver's
read loop): the kernel's timer slack to 1 µs (a sleep wakes within microseconds of its
deadline instead of the default 50 µs) and, if asked, SCHED_FIFO for this thread only.
"""

from __future__ import annotations

import ctypes
import gc
import os

PR_SET_TIMERSLACK = 29  # linux/prctl.h
TIMER_SLACK_NS = 1


def tune_thread(priority: int = 0) -> str | None:
    """Tight sleeps and, for ``priority`` > 0, SCHED_FIFO at that priority.

    Returns None when everything asked for was granted, else one line saying what was
    refused and what runs instead (the caller logs it once).
    """
    try:
        ctypes.CDLL(None, use_errno=True).prctl(PR_SET_TIMERSLACK, TIMER_SLACK_NS, 0, 0, 0)
    except (OSError, AttributeError):
        pass  # not Linux: the default slack only costs precision
    if priority <= 0:
        return None
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
    except (OSError, AttributeError) as e:
        return (f"realtime_priority {priority}: SCHED_FIFO refused ({e}); running with "
                "normal scheduling (needs root or CAP_SYS_NICE)")
    return None


class NoCycleCollection:
    """No cyclic garbage collection while a real-time loop runs (a context manager).

    CPython's collector runs in whichever thread allocates past its threshold and holds the
    GIL throughout: measured in the in-process loop (30 s real time at 1 kHz, quiet machine)
    young collections took p50 0.14 ms / max 0.9 ms, middle ones p50 1.1 ms / max 3.6 ms and
    a full one 18 ms, each a late tick or eighteen. The loops create no reference cycles
    (a collection after 30 s found none: reference counting frees everything), so on entry
    everything alive is collected once and frozen (never scanned again) and the collector is
    off until exit; on exit it is back on, and :attr:`found` holds what a full collection
    then found unreachable (0 if nothing leaked, else the size of the leak, for the stats).
    """

    def __init__(self) -> None:
        self.found = 0
        self._was_enabled = False

    def __enter__(self) -> NoCycleCollection:
        self._was_enabled = gc.isenabled()
        gc.collect()
        gc.freeze()
        gc.disable()
        return self

    def __exit__(self, *exc: object) -> None:
        gc.unfreeze()
        if self._was_enabled:
            gc.enable()
        self.found = gc.collect()
