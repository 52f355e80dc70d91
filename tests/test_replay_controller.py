"""Regression-testing a controller against a recorded run (docs/recording.md).

A DIFTC run is recorded in lockstep; its joint_states are replayed, paced by the answers,
into a fresh controller node started with the parameters the bag recorded; that
controller's torque_command is recorded and compared with the original's: identical for
the same controller and gains, different when a gain differs.
"""

from __future__ import annotations

import subprocess

from ros_harness import NodeProcess, allocate_domain, executable, ros_env

from flexlink_record.reader import BagReader


def _run(domain, *argv, timeout=180) -> subprocess.CompletedProcess:
    return subprocess.run([str(a) for a in argv], capture_output=True, text=True,
                          timeout=timeout, env=ros_env(domain))


def _replay_into_controller(tmp_path, domain, orig, params, tag, *extra) -> tuple:
    new = tmp_path / f"{tag}.mcap"
    rec = NodeProcess("flexlink_record", "recorder",
                      ["--output", str(new), "--topics", "torque_command"], domain, tmp_path,
                      tag=f"recorder_{tag}")
    ctrl = None
    try:
        assert rec.wait_for_output("ready", 30), rec.output()
        ctrl = NodeProcess("flexlink_control", "controller",
                           ["--ros-args", "--params-file", str(params), *extra], domain,
                           tmp_path, tag=f"controller_{tag}")
        # the recorder must hear the controller before the first sample goes out
        assert rec.wait_for_output("/flexlink/torque_command: 1 publisher matched", 60), \
            rec.output() + ctrl.output()
        p = _run(domain, executable("flexlink_record", "replay"), orig, "--topics",
                 "joint_states", "--pace", "joint_states:torque_command", "--quiet")
        assert p.returncode == 0, p.stderr + ctrl.output()
    finally:
        if ctrl is not None:
            assert ctrl.stop() == 0, ctrl.log_path.read_text()
        assert rec.stop() == 0, rec.log_path.read_text()
    return new, _run(domain, executable("flexlink_record", "report"), "--compare", orig, new,
                     "--topic", "torque_command")


def test_replayed_samples_reproduce_the_recorded_commands(tmp_path):
    orig = tmp_path / "diftc.mcap"
    with allocate_domain() as domain:
        p = _run(domain, executable("flexlink_bringup", "run_graph"), "--mode", "lockstep",
                 "--duration", "1", "--controller", "diftc", "--record", orig,
                 "--domain-id", domain, "--quiet")
        assert p.returncode == 0, p.stdout + p.stderr
        n = BagReader(orig).topics["/flexlink/torque_command"].message_count
        assert n == 1001
        # the parameters the controller ran with, from the bag alone
        p = _run(domain, executable("flexlink_record", "report"), orig, "--no-figures",
                 "--params-out", tmp_path / "params")
        assert p.returncode == 0, p.stderr
        params = tmp_path / "params" / "flexlink__controller.yaml"
        assert params.is_file(), p.stdout
        # the gains and the law, but not the graph it ran in (it waited for the recorder)
        text = params.read_text()
        assert "diftc:" in text and "observers" not in text, text

        same, cmp_same = _replay_into_controller(tmp_path, domain, orig, params, "same")
        assert cmp_same.returncode == 0, cmp_same.stdout + cmp_same.stderr
        assert "IDENTICAL" in cmp_same.stdout and "1001 common samples" in cmp_same.stdout
        assert BagReader(same).topics["/flexlink/torque_command"].message_count == n

        other, cmp_other = _replay_into_controller(tmp_path, domain, orig, params, "k_xi",
                                                   "-p", "diftc.k_xi:=5.0")
        assert cmp_other.returncode == 1, cmp_other.stdout + cmp_other.stderr
        assert "DIFFERENT" in cmp_other.stdout and "1001 common samples" in cmp_other.stdout
