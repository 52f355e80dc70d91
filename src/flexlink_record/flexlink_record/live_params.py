"""The live node's parameters (command-line options override them) and what each means.
The build writes share/flexlink_record/config/live.yaml from these."""

from __future__ import annotations

from typing import Any

DEFAULTS: dict[str, Any] = {
    "host": "127.0.0.1",
    "port": 8765,
    "display_rate": 100.0,
    "wait_for_client": False,
    "client_backlog": 10000,
    "allow_set_parameters": False,
    "queue_depth": 5000,
    "batch_period": 0.02,
    "nice": 10,
}

DESCRIPTIONS: dict[str, str] = {
    "host": "address to listen on; 127.0.0.1 (loopback): only this machine can connect",
    "port": "port of the Foxglove WebSocket server (8765: Foxglove's default; 0: any free "
            "port, printed at start)",
    "display_rate": "Hz of the loop topics sent to clients, chosen by sample stamp (0: every "
                    "message); the bag keeps the full rate",
    "wait_for_client": "hold joint_states back until a client has subscribed (a lockstep "
                       "plant counting this node then starts with the client watching)",
    "client_backlog": "messages buffered per client before the oldest is dropped",
    "allow_set_parameters": "a client may set the controller's xi_d (forwarded to the "
                            "controller, which validates it); false: read-only",
    "queue_depth": "KEEP_LAST depth of each subscription (5 s at 1 kHz, as the recorder's)",
    "batch_period": "s the taking thread lets messages gather after a take",
    "nice": "niceness of the taking thread only (0: as the process)",
}

PARAM_FILES = [("live.yaml", "Parameters of the Foxglove live view (flexlink_record live); "
                "command-line options override them.", DEFAULTS, DESCRIPTIONS)]
USAGE = "live --ros-args --params-file share/flexlink_record/config/{name}"
