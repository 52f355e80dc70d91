"""The campaign's ROS side: a run written as a bag in the graph's layout.

The only campaign module that reaches rclpy (through flexlink_record.offline_bag, which
serializes the graph's messages); the batched loop, the spec, the runner, the results and
tune stay pure libraries and are handed this writer by the command (flexlink_campaign.cli).
"""

from __future__ import annotations

from pathlib import Path

from flexlink_record.offline_bag import write_offline_bag
from flexlink_study.rundata import RunData


def write_run_bag(run: RunData, path: str | Path, campaign_run: int) -> None:
    """``run`` as a bag at ``path`` (``report`` reads it, Foxglove opens it)."""
    write_offline_bag(run, path, controller_parameters={
        "controller": run.controller, "xi_d": float(run.xi_d[0]) if len(run) else 0.0,
        "campaign_run": int(campaign_run)})
