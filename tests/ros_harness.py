"""Running installed flexlink executables as real processes, each test on its own domain.

* :func:`allocate_domain` takes a ROS_DOMAIN_ID nobody else on this machine holds (an
  exclusive lock file per id under /tmp), so tests run in parallel (or by several
  developers at once) never cross-talk.
* :func:`ros_env` is the environment a node process gets: localhost-only discovery and
  the loopback-only Fast DDS profile (flexlink_common.network), that domain, the colcon
  install on PYTHONPATH/AMENT_PREFIX_PATH.
* :func:`executable` finds ros2_ws/install/<pkg>/lib/<pkg>/<exe>, where `ros2 run` looks.
* :class:`NodeProcess` starts one, captures its output to a file, stops it with SIGINT
  and a bounded wait.
"""

from __future__ import annotations

import contextlib
import fcntl
import os
import signal
import subprocess
import time
from pathlib import Path

from flexlink_common.network import network_env

ROOT = Path(__file__).resolve().parents[1]
INSTALL = ROOT / "ros2_ws" / "install"
LOCK_DIR = Path("/tmp/flexlink-domains")


@contextlib.contextmanager
def allocate_domain(first: int = 10, last: int = 200):
    """Yield a ROS_DOMAIN_ID held exclusively (flock) until the block ends."""
    LOCK_DIR.mkdir(exist_ok=True)
    start = first + (os.getpid() % (last - first))
    for i in range(last - first):
        d = first + (start - first + i) % (last - first)
        f = open(LOCK_DIR / f"{d}.lock", "w")
        try:
            fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            f.close()
            continue
        try:
            yield d
        finally:
            fcntl.flock(f, fcntl.LOCK_UN)
            f.close()
        return
    raise RuntimeError("no free ROS_DOMAIN_ID")


def ros_env(domain_id: int) -> dict[str, str]:
    env = dict(os.environ)
    env["ROS_DOMAIN_ID"] = str(domain_id)
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    network_env(env)  # the loopback-only profile (and the range it needs)
    env.setdefault("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp")
    env["PYTHONUNBUFFERED"] = "1"
    env["MPLBACKEND"] = "Agg"
    return env


def executable(package: str, name: str) -> Path:
    path = INSTALL / package / "lib" / package / name
    if not path.exists():
        raise FileNotFoundError(f"{path} is not installed: run scripts/setup.sh")
    return path


def share(package: str, *parts: str) -> Path:
    return INSTALL / package / "share" / package / Path(*parts)


class NodeProcess:
    """One installed executable as a process; output in ``log_path``."""

    def __init__(self, package: str, name: str, args: list[str], domain_id: int,
                 log_dir: Path, tag: str | None = None) -> None:
        self.tag = tag or name
        self.log_path = Path(log_dir) / f"{self.tag}.log"
        self._log = open(self.log_path, "w")
        self.proc = subprocess.Popen(
            [str(executable(package, name)), *args], env=ros_env(domain_id),
            stdout=self._log, stderr=subprocess.STDOUT, start_new_session=True)

    def output(self) -> str:
        self._log.flush()
        return self.log_path.read_text(errors="replace")

    def wait_for_output(self, text: str, timeout: float = 20.0) -> bool:
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if text in self.output():
                return True
            if self.proc.poll() is not None:
                return text in self.output()
            time.sleep(0.05)
        return False

    def stop(self, timeout: float = 10.0) -> int:
        """SIGINT, then wait; SIGKILL if it does not end in time. Returns the exit code."""
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGINT)
            try:
                self.proc.wait(timeout)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(5)
        self._log.close()
        return self.proc.returncode

    def kill(self) -> None:
        if self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait(5)
