"""Loopback-only transport by default: no flexlink process binds an outside address.

* the environment rule (flexlink_common.network): the loopback profile and the discovery
  range it needs by default; a profile of one's own or FLEXLINK_NETWORK=1 opts out;
* a lockstep graph with the recorder and the Foxglove live view (run_graph --record
  --live 0: its WebSocket on an ephemeral port), alive (the bag fills): every
  socket of every process of it, read from /proc/PID/fd and /proc/PID/net/{udp,tcp}[6],
  is bound to 127.0.0.1; counted, with a control run (FLEXLINK_NETWORK=1) that shows the
  probe does see a socket on another address.
"""

from __future__ import annotations

import os
import signal
import socket
import struct
import subprocess
import time
from pathlib import Path

from ros_harness import allocate_domain, executable, ros_env

from flexlink_common.network import (
    OPT_IN_VAR,
    PROFILE_VARS,
    RANGE_VAR,
    loopback_profile,
    network_env,
)
from flexlink_record.reader import BagReader

LOOPBACK = {"127.0.0.1", "::1"}


def _addr(hex_addr: str) -> str:
    if len(hex_addr) == 8:
        return socket.inet_ntoa(struct.pack("<I", int(hex_addr, 16)))
    words = struct.pack("<4I", *(int(hex_addr[i:i + 8], 16) for i in range(0, 32, 8)))
    return socket.inet_ntop(socket.AF_INET6, words)


def sockets(pid: int) -> list[tuple[str, str, int]]:
    """(protocol, local address, port) of every IP socket the process holds."""
    inodes = set()
    for fd in os.listdir(f"/proc/{pid}/fd"):
        try:
            link = os.readlink(f"/proc/{pid}/fd/{fd}")
        except OSError:
            continue
        if link.startswith("socket:["):
            inodes.add(link[8:-1])
    out = []
    for proto in ("udp", "udp6", "tcp", "tcp6"):
        try:
            lines = Path(f"/proc/{pid}/net/{proto}").read_text().splitlines()[1:]
        except OSError:
            continue
        for line in lines:
            f = line.split()
            if f[9] in inodes:
                addr, port = f[1].split(":")
                out.append((proto, _addr(addr), int(port, 16)))
    return out


def descendants(pid: int) -> list[int]:
    children: dict[int, list[int]] = {}
    for d in os.listdir("/proc"):
        if d.isdigit():
            try:
                ppid = int(Path(f"/proc/{d}/stat").read_text().rsplit(")", 1)[1].split()[1])
            except (OSError, IndexError, ValueError):
                continue
            children.setdefault(ppid, []).append(int(d))
    out, todo = [], [pid]
    while todo:
        p = todo.pop()
        for c in children.get(p, []):
            out.append(c)
            todo.append(c)
    return out


def test_the_environment_rule():
    ours = loopback_profile()
    assert ours is not None and ours.name == "loopback.xml"
    env = network_env({})
    assert all(env[v] == str(ours) for v in PROFILE_VARS)
    assert env[RANGE_VAR] == "SYSTEM_DEFAULT"  # not LOCALHOST: rmw would add a transport
    assert network_env({RANGE_VAR: "LOCALHOST"})[RANGE_VAR] == "SYSTEM_DEFAULT"
    own = network_env({PROFILE_VARS[0]: "/etc/my_rig.xml"})
    assert own[PROFILE_VARS[1]] == "/etc/my_rig.xml" and own[RANGE_VAR] == "LOCALHOST"
    opted = network_env({OPT_IN_VAR: "1"})
    assert not any(v in opted for v in PROFILE_VARS) and opted[RANGE_VAR] == "SUBNET"
    # what the tests and the shell run with
    assert os.environ[PROFILE_VARS[0]] == str(ours)


def _graph_sockets(tmp_path, domain: int, env: dict[str, str], *extra: str) -> dict[str, list]:
    """Start a lockstep graph with the recorder, wait until the bag fills, return the
    sockets of each of its processes (name: list), then stop it."""
    bag = tmp_path / "net.mcap"
    proc = subprocess.Popen(
        [str(executable("flexlink_bringup", "run_graph")), "--mode", "lockstep",
         "--duration", "60", "--record", str(bag), "--domain-id", str(domain), "--quiet",
         "--log-dir", str(tmp_path / "logs"), *extra],
        env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        end = time.monotonic() + 90  # a bound on waiting, not an assertion on time
        n = 0
        while time.monotonic() < end and proc.poll() is None:
            try:
                info = BagReader(bag).topics.get("/flexlink/joint_states") if bag.exists() \
                    else None
            except ValueError:
                info = None
            n = info.message_count if info else 0
            if n > 200:
                break
            time.sleep(0.2)
        assert n > 200, f"the graph never ran: {n} samples in the bag"
        out = {}
        for pid in descendants(proc.pid):
            try:
                name = Path(f"/proc/{pid}/cmdline").read_bytes().split(b"\0")
                label = next((Path(a.decode()).name for a in name
                              if b"/lib/flexlink_" in a), str(pid))
                out[label] = sockets(pid)
            except OSError:
                continue
        return out
    finally:
        proc.send_signal(signal.SIGINT)
        try:
            proc.communicate(timeout=60)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.communicate()


def test_no_flexlink_process_binds_an_outside_address(tmp_path):
    with allocate_domain() as domain:
        got = _graph_sockets(tmp_path, domain, ros_env(domain), "--live", "0")
    names = {"plant", "controller", "injector", "recorder", "live"}
    nodes = {k: v for k, v in got.items() if k in names}
    assert set(nodes) == names, got
    assert all(any(p.startswith("udp") for p, _, _ in s) for s in nodes.values()), nodes
    outside = {k: [s for s in v if s[1] not in LOOPBACK] for k, v in got.items()}
    assert sum(len(v) for v in outside.values()) == 0, outside


def test_opting_in_to_a_network_is_seen(tmp_path):
    """The control: with FLEXLINK_NETWORK=1 the same probe sees sockets on other
    addresses (0.0.0.0 at least), so the test above can fail."""
    with allocate_domain() as domain:
        env = ros_env(domain)
        for v in PROFILE_VARS:
            env.pop(v, None)
        env[OPT_IN_VAR] = "1"
        env[RANGE_VAR] = "LOCALHOST"  # discovery stays here; listening does not
        got = _graph_sockets(tmp_path, domain, env)
    outside = [s for v in got.values() for s in v if s[1] not in LOOPBACK]
    assert len(outside) >= 4, got
