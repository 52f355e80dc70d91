"""Tuning the calling thread for a real-time loop; no rclpy.

Used by every thread that ticks a loop on deadlines (the plant's tick thread, the driver's
read loop): the kernel's timer slack to 1 µs (a sleep wakes within microseconds of its
deadline instead of the default 50 µs) and, if asked, SCHED_FIFO for this thread only.
"""

from __future__ import annotations

import ctypes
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
