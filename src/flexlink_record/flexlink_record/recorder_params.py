"""The recorder node's parameters (command-line options override them) and what each means.
The build writes share/flexlink_record/config/recorder.yaml from these."""

from __future__ import annotations

from typing import Any

from flexlink_common.param_file import Range

DEFAULTS: dict[str, Any] = {
    "output": "",
    "topics": "",
    "regex": "",
    "exclude_regex": "",
    "include_hidden": False,
    "presubscribe": True,
    "compression": "zstd",
    "chunk_size": 1048576,
    "flush_period": 0.5,
    "queue_depth": 5000,
    "discovery_period": 0.25,
    "batch_period": 0.02,
    "nice": 10,
    "scenario": "",
    "overwrite": False,
}

DESCRIPTIONS: dict[str, str] = {
    "output": "the bag: NAME.mcap (one MCAP file) or a directory (rosbag2 layout)",
    "topics": "space-separated topic names (relative: in the node's namespace); '': all",
    "regex": "record topics whose full name matches (with topics: either)",
    "exclude_regex": "never record topics whose full name matches",
    "include_hidden": "also topics with a path element starting with '_'",
    "presubscribe": "subscribe to the contract's topics before any node publishes",
    "compression": "zstd | lz4 | none (chunk compression)",
    "chunk_size": "bytes of messages per chunk",
    "flush_period": "s: a chunk is closed and flushed at least this often (what a SIGKILL "
                    "can lose)",
    "queue_depth": "KEEP_LAST depth of each recording subscription (5 s at 1 kHz)",
    "discovery_period": "s between looks at the graph for new topics and nodes",
    "batch_period": "s the recording thread lets messages gather after a take",
    "nice": "niceness of the recording thread only (0: as the process)",
    "scenario": "name of the scenario, stored in the bag",
    "overwrite": "replace an existing bag at output",
}

RANGES: dict[str, Range] = {
    "chunk_size": (1, None),
    "flush_period": (1e-3, None),
    "queue_depth": (1, None),
    "discovery_period": (1e-3, None),
    "batch_period": (0.0, 0.1),
    "nice": (0, 19),
}
RUNTIME: tuple[str, ...] = ()
"""The parameters that may change while the node runs (the others are read-only)."""

PARAM_FILES = [("recorder.yaml", "Parameters of the recorder (flexlink_record recorder); "
                "command-line options override them.", DEFAULTS, DESCRIPTIONS, RANGES)]
USAGE = "recorder --output run.mcap --ros-args --params-file share/flexlink_record/config/{name}"
