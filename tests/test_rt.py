"""flexlink_common.rt: the real-time loops' thread tuning and their collector hold."""

from __future__ import annotations

import gc

from flexlink_common.rt import NoCycleCollection, tune_thread


def test_no_collection_inside_and_the_cycles_left_are_counted_after():
    assert gc.isenabled()
    hold = NoCycleCollection()
    with hold:
        assert not gc.isenabled() and gc.get_freeze_count() > 0
        for _ in range(5):  # five reference cycles made while the collector is off
            a: list = []
            a.append(a)
        del a
    assert gc.isenabled() and gc.get_freeze_count() == 0
    # (another thread of the test process could add a stray cycle: hence >= and < 5)
    assert hold.found >= 5
    with NoCycleCollection() as clean:
        [float(i) for i in range(1000)]  # no cycles: reference counting frees it all
    assert clean.found < 5


def test_a_collector_left_off_stays_off():
    gc.disable()
    try:
        with NoCycleCollection():
            pass
        assert not gc.isenabled()
    finally:
        gc.enable()


def test_tune_thread_says_what_it_was_refused_or_nothing():
    assert tune_thread(0) is None
    said = tune_thread(1)  # CAP_SYS_NICE or not: granted, or one line saying it is not
    assert said is None or "SCHED_FIFO refused" in said
    if said is None:  # back to normal scheduling for the rest of the test session
        import os

        os.sched_setscheduler(0, os.SCHED_OTHER, os.sched_param(0))
