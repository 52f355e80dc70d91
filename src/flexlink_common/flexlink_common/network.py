"""Where DDS listens: loopback only, unless the user opts in to a network (no rclpy).

The default is the Fast DDS profile share/flexlink_common/dds/loopback.xml: a UDPv4
transport allow-listing 127.0.0.1 plus shared memory, the built-in transports off, and
discovery by unicast to this machine's participants (no multicast). Fast DDS reads it from
FASTRTPS_DEFAULT_PROFILES_FILE (2.x) or FASTDDS_DEFAULT_PROFILES_FILE (3.x); both are set.

With that profile in force ROS_AUTOMATIC_DISCOVERY_RANGE must not be LOCALHOST: for
LOCALHOST, Jazzy's rmw_fastrtps appends a UDPv4 transport of its own, on every interface
(rmw_fastrtps_shared_cpp participant.cpp), so every node would again bind 0.0.0.0 and the
machine's outside address. The range becomes SYSTEM_DEFAULT ("as the profile says"), which
keeps discovery on this machine through the profile itself.

Opting in to a network is a choice the user makes, in one of two ways:

* ``FLEXLINK_NETWORK=1``: no profile of ours; Fast DDS's own transports on every interface
  and ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET unless set;
* a profile of one's own in FASTRTPS_DEFAULT_PROFILES_FILE (e.g. allow-listing the rig's
  interface); the discovery range is then left as set (LOCALHOST if unset).

``python -m flexlink_common.network`` prints the ``export`` lines for a shell
(scripts/env.sh uses it).
"""

from __future__ import annotations

import os
import shlex
import sys
from collections.abc import Mapping, MutableMapping
from pathlib import Path

PROFILE_VARS = ("FASTRTPS_DEFAULT_PROFILES_FILE", "FASTDDS_DEFAULT_PROFILES_FILE")
RANGE_VAR = "ROS_AUTOMATIC_DISCOVERY_RANGE"
OPT_IN_VAR = "FLEXLINK_NETWORK"
PROFILE_NAME = "loopback.xml"


def loopback_profile() -> Path | None:
    """The installed loopback profile, or None if it is not installed."""
    # install/flexlink_common/lib/pythonX.Y/site-packages/flexlink_common/network.py
    here = Path(__file__).resolve()
    candidates = [here.parents[4] / "share" / "flexlink_common" / "dds" / PROFILE_NAME]
    for prefix in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep):
        if prefix:
            candidates.append(Path(prefix) / "share" / "flexlink_common" / "dds" / PROFILE_NAME)
    for path in candidates:
        if path.is_file():
            return path
    return None


def opted_in(env: Mapping[str, str]) -> bool:
    """Has the user opted in to a network with FLEXLINK_NETWORK?"""
    return env.get(OPT_IN_VAR, "") not in ("", "0")


def describe(env: Mapping[str, str]) -> str:
    """One phrase: where DDS listens under ``env`` (after :func:`network_env`)."""
    if opted_in(env):
        return f"on every interface ({OPT_IN_VAR}=1)"
    chosen = env.get(PROFILE_VARS[0], "")
    ours = loopback_profile()
    if ours is not None and chosen and Path(chosen).resolve() == ours:
        return "on loopback only (flexlink_common/dds/loopback.xml)"
    return f"as the profile {chosen} says" if chosen else "on every interface (no profile)"


def network_env(env: MutableMapping[str, str]) -> MutableMapping[str, str]:
    """Apply the default (loopback only) to ``env`` where the user chose nothing else."""
    if opted_in(env):
        env.setdefault(RANGE_VAR, "SUBNET")
        return env
    chosen = next((env[v] for v in PROFILE_VARS if env.get(v)), "")
    ours = loopback_profile()
    if not chosen and ours is not None:
        chosen = str(ours)
    if chosen:
        for v in PROFILE_VARS:
            env[v] = chosen
    if ours is not None and chosen and Path(chosen).resolve() == ours:
        if env.get(RANGE_VAR, "") in ("", "LOCALHOST"):
            env[RANGE_VAR] = "SYSTEM_DEFAULT"
    else:
        env.setdefault(RANGE_VAR, "LOCALHOST")
    return env


def main() -> int:
    env = network_env(dict(os.environ))
    for name in (*PROFILE_VARS, RANGE_VAR):
        if name in env and env.get(name) != os.environ.get(name):
            print(f"export {name}={shlex.quote(env[name])}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
