"""The fake HIL card (flexlink_hardware.fake_hil): the Quanser API's shape, its clock-paced
blocking read, the simulated rig behind it, injected errors, and the driver's tick running
the real controller and injector against it offline, compared with the simulated plant."""

import array
import inspect
import math
import sys
import threading
import time

import numpy as np
import pytest

from flexlink_control.base import Sample
from flexlink_control.factory import make_controller
from flexlink_faults.injector import make_injector
from flexlink_hardware.config import config_with
from flexlink_hardware.core import DriverCore
from flexlink_hardware.fake_hil import FakeHIL, FakeHILError, fake_api, last_writes, read_log
from flexlink_hardware.hil import CardSession, HilApi, error_text
from flexlink_sim.plant import PlantConfig
from flexlink_study.closed_loop import Scenario, run

INFINITE = 0x7FFFFFFF


def config(**changes):
    return config_with(card_type="fake", **changes)


def card(cfg, paced=True):
    c = FakeHIL(cfg.fake, cfg.wiring, cfg.motor, cfg.period, paced=paced)
    c.open("fake", "0")
    return c


def reader(c, samples_in_buffer=100):
    return c.task_create_reader(samples_in_buffer, array.array("I", [0]), 1,
                                array.array("I", [0]), 1, None, 0, None, 0)


# Parameter names of quanser.hardware.HIL's methods, from Quanser's Python API (hil.py)
QUANSER_SIGNATURES = {
    "open": ["card_type", "card_identifier"],
    "close": [],
    "is_valid": [],
    "write_analog": ["channels", "num_channels", "buffer"],
    "write_digital": ["channels", "num_channels", "buffer"],
    "read_analog": ["channels", "num_channels", "buffer"],
    "read_encoder": ["channels", "num_channels", "buffer"],
    "set_encoder_counts": ["channels", "num_channels", "counts"],
    "set_digital_directions": ["input_channels", "num_input_channels", "output_channels",
                               "num_output_channels"],
    "task_create_reader": ["samples_in_buffer", "analog_channels", "num_analog_channels",
                           "encoder_channels", "num_encoder_channels", "digital_channels",
                           "num_digital_channels", "other_channels", "num_other_channels"],
    "task_start": ["task", "clock", "frequency", "num_samples"],
    "task_read": ["task", "num_samples", "analog_buffer", "encoder_buffer", "digital_buffer",
                  "other_buffer"],
    "task_stop": ["task"],
    "task_delete": ["task"],
}


@pytest.mark.parametrize("name", sorted(QUANSER_SIGNATURES))
def test_same_methods_and_arguments_as_quanser_hil(name):
    params = list(inspect.signature(getattr(FakeHIL, name)).parameters)[1:]
    assert params == QUANSER_SIGNATURES[name]


def test_blocking_read_is_paced_by_the_task_clock():
    cfg = config()
    c = card(cfg)
    task = reader(c)
    volts, counts = array.array("d", [0.0]), array.array("i", [0])
    c.task_start(task, 0, 1000.0, INFINITE)
    t0 = time.monotonic()
    for _ in range(60):
        assert c.task_read(task, 1, volts, counts, None, None) == 1
    # sample 59 is due 59 ms after the start: the read cannot return earlier
    assert time.monotonic() - t0 >= 0.059 - 1e-4
    c.task_stop(task)
    assert c.task_read(task, 1, volts, counts, None, None) == 0
    c.close()


def test_task_stop_unblocks_a_read_from_another_thread():
    cfg = config()
    c = card(cfg)
    task = reader(c)
    c.task_start(task, 0, 1000.0, INFINITE)
    c.task_read(task, 1, array.array("d", [0.0]), array.array("i", [0]), None, None)
    task.t0 += 30.0  # the next sample is "due" in 30 s
    result = []
    th = threading.Thread(target=lambda: result.append(c.task_read(
        task, 1, array.array("d", [0.0]), array.array("i", [0]), None, None)))
    th.start()
    time.sleep(0.05)
    c.task_stop(task)
    th.join(5.0)
    assert not th.is_alive() and result == [0]
    c.close()


def test_finite_task_and_overflow():
    cfg = config()
    c = card(cfg)
    task = reader(c, samples_in_buffer=10)
    buf_v, buf_c = array.array("d", [0.0] * 3), array.array("i", [0] * 3)
    c.task_start(task, 0, 1000.0, 5)
    assert c.task_read(task, 3, buf_v, buf_c, None, None) == 3
    assert c.task_read(task, 3, buf_v, buf_c, None, None) == 2  # only 5 samples
    c.task_stop(task)
    c.task_start(task, 0, 1000.0, INFINITE)
    time.sleep(0.05)  # 50 samples due, 10 fit in the buffer
    with pytest.raises(FakeHILError, match="overflow"):
        c.task_read(task, 1, buf_v, buf_c, None, None)
    with pytest.raises(FakeHILError, match="frequency"):
        c.task_start(reader(c), 0, 500.0, INFINITE)
    c.close()


def test_errors_like_hil_errors():
    cfg = config()
    c = FakeHIL(cfg.fake, cfg.wiring, cfg.motor, cfg.period)
    with pytest.raises(FakeHILError, match="not open") as e:
        c.write_analog(array.array("I", [0]), 1, array.array("d", [0.0]))
    assert e.value.error_code < 0 and "not open" in error_text(e.value)
    c.open("fake", "0")
    with pytest.raises(FakeHILError, match="channel 9"):
        c.write_analog(array.array("I", [9]), 1, array.array("d", [0.0]))
    c.close()
    bad = config(**{"fake.fail_open": True})
    with pytest.raises(FakeHILError, match="injected open"):
        FakeHIL(bad.fake, bad.wiring, bad.motor, bad.period).open("fake", "0")


def test_encoder_zero_and_gauge_offset_at_rest(tmp_path):
    log = tmp_path / "card.jsonl"
    cfg = config(**{"fake.xi0": 0.5, "fake.gauge_offset": 0.3, "fake.log_path": str(log)})
    session = CardSession(fake_api(cfg.fake, cfg.wiring, cfg.motor, cfg.period), "fake", "0",
                          cfg.wiring)
    session.open()
    offset, std = session.measure_offset(200)
    assert offset == pytest.approx(0.3, abs=0.002) and 0.002 < std < 0.01
    session.create_task(100)
    session.start(1000.0)
    counts, volts = session.read()
    assert counts == 0  # zeroed at open although the hub sits at 0.5 rad
    session.write(2.0)
    errors = session.close()
    assert errors == []
    entries = read_log(str(log))
    calls = [e["call"] for e in entries]
    assert calls[0] == "open" and calls[-1] == "close"
    assert last_writes(entries)[-1] == 0.0 and calls[-2] == "write_analog"
    assert "set_encoder_counts" in calls and "task_delete" in calls


def run_constant(cfg, daq_volts, seconds, **enable):
    c = card(cfg, paced=False)
    task = reader(c)
    v, n = array.array("d", [0.0]), array.array("i", [0])
    if cfg.channels.amplifier_enable >= 0 and enable.get("enabled", True):
        c.write_digital(array.array("I", [cfg.channels.amplifier_enable]), 1,
                        array.array("b", [1]))
    c.write_analog(array.array("I", [0]), 1, array.array("d", [daq_volts]))
    c.task_start(task, 0, 1000.0, INFINITE)
    xi = []
    for _ in range(round(seconds * 1000)):
        c.task_read(task, 1, v, n, None, None)
        xi.append(cfg.encoder.angle(n[0]))
    c.close()
    return np.array(xi)


def test_motor_model_behind_the_card_reaches_the_analytic_speed():
    cfg = config()
    xi = run_constant(cfg, 1.0, 1.0)
    rate = (xi[-1] - xi[-201]) / 0.2
    p, link = cfg.motor, cfg.fake.link
    # steady state: K (V − b ξ̇) = C l³/3 ξ̇ (viscous drag of the rigidly turning link)
    K, b = p.torque_per_volt, p.back_emf_per_rate
    expected = K * 1.0 / (K * b + link["C"] * link["l"] ** 3 / 3)
    assert rate == pytest.approx(expected, rel=0.01)


def test_amplifier_sign_gain_and_enable_line():
    base = run_constant(config(), 0.5, 0.3)[-1]
    assert base > 0
    flipped = run_constant(config(**{"amplifier.sign": -1}), 0.5, 0.3)[-1]
    assert flipped == pytest.approx(-base, abs=2e-3)
    gained = run_constant(config(**{"amplifier.gain": 2.0, "safety.voltage_limit": 10.0}),
                          0.25, 0.3)[-1]
    assert gained == pytest.approx(base, abs=3e-3)
    off = config(**{"channels.amplifier_enable": 0})
    assert run_constant(off, 0.5, 0.3, enabled=False)[-1] == 0.0
    assert run_constant(off, 0.5, 0.3)[-1] == pytest.approx(base, abs=2e-3)


def test_injected_read_error(tmp_path):
    log = tmp_path / "card.jsonl"
    cfg = config(**{"fake.fail_read_after": 0.02, "fake.log_path": str(log)})
    c = card(cfg, paced=False)
    task = reader(c)
    c.task_start(task, 0, 1000.0, INFINITE)
    v, n = array.array("d", [0.0]), array.array("i", [0])
    k = 0
    with pytest.raises(FakeHILError, match="injected read error"):
        while True:
            c.task_read(task, 1, v, n, None, None)
            k += 1
    assert k == 20
    c.close()
    assert [e["call"] for e in read_log(str(log))][-2:] == ["task_read_error", "close"]


def closed_loop_through_the_card(controller, duration, delay=0):
    """The driver's tick (core) with the real control law and injector, the card unpaced.
    delay 0: each sample's torque arrives before the driver writes (on time, as the
    simulated plant's tick); delay 1: it arrives one sample late."""
    cfg = config()
    api = HilApi(lambda: FakeHIL(cfg.fake, cfg.wiring, cfg.motor, cfg.period, paced=False),
                 FakeHILError, 0, INFINITE)
    session = CardSession(api, "fake", "0", cfg.wiring)
    session.open()
    offset, _ = session.measure_offset(200)
    session.create_task(100)
    session.start(cfg.frequency)
    core = DriverCore(cfg.wiring, cfg.motor, cfg.safety, cfg.period_ns,
                      cfg.velocity_cutoff_hz)
    core.start(offset, 0)
    ctrl = make_controller(controller, None, sample_period=cfg.period, xi_d=math.pi / 4)
    inj = make_injector({}, cfg.period)
    pending, xi, c_l, modes = [], [], [], []
    for _ in range(round(duration / cfg.period) + 1):
        m = core.measure(*session.read())
        t_ns = core.t_ns()
        out = ctrl.update(Sample(t_ns / 1e9, m.xi, m.xi_dot, m.c_l))
        pending.append((t_ns, inj.apply(t_ns, out.u).varpi))
        if len(pending) > delay:
            core.receive(*pending.pop(0), t_ns)
        a, _ = core.actuate(t_ns, m)
        session.write(a.daq_volts)
        xi.append(m.xi)
        c_l.append(m.c_l)
        modes.append(a.mode)
    assert session.close() == []
    return np.array(xi), np.array(c_l), modes, core.status_values()


def rms(x):
    return float(np.sqrt(np.mean(np.square(x))))


def windows(t, T, width=0.5):
    return [(t >= a) & (t < a + width) for a in np.arange(0.0, T, width)]


def test_closed_loop_through_the_card_follows_the_simulated_loop():
    T = 3.0
    xi, c_l, modes, status = closed_loop_through_the_card("diftc", T)
    sim = run(Scenario(controller="diftc", duration=T,
                       plant=PlantConfig(initial_state="rest", sensors="rig")))
    assert set(modes) == {"drive"} and status["on_time"] == len(xi)
    # same law, physics and sensor model; what differs: the gauge noise draws, the offset
    # removal, and the back-EMF compensation from the filtered rate
    assert np.max(np.abs(xi - sim.xi)) < 5e-3
    for w in windows(sim.t, T):
        assert rms(c_l[w]) < 2 * rms(sim.c_l[w]) + 5e-4


def test_closed_loop_one_sample_late_still_settles_as_in_simulation():
    T = 3.0
    xi, c_l, modes, status = closed_loop_through_the_card("diftc", T, delay=1)
    sim = run(Scenario(controller="diftc", duration=T,
                       plant=PlantConfig(initial_state="rest", sensors="rig")))
    assert status["late"] >= len(xi) - 1
    # one period of delay: the hub still follows; DIFTC's residual vibration about doubles
    assert np.max(np.abs(xi - sim.xi)) < 0.02
    assert np.max(np.abs(c_l)) < 0.03
    for w in windows(sim.t, T):
        assert rms(c_l[w]) < 4 * rms(sim.c_l[w]) + 1e-3


# -- the Quanser API, imported lazily -------------------------------------------------
def test_missing_quanser_sdk_says_how_to_install(monkeypatch):
    import flexlink_hardware.hil as hil

    monkeypatch.setitem(sys.modules, "quanser", None)  # import quanser → ImportError
    monkeypatch.setitem(sys.modules, "quanser.hardware", None)
    with pytest.raises(hil.HardwareUnavailable) as e:
        hil.load_quanser()
    text = str(e.value)
    assert "quanser.hardware" in text and "Quanser SDK" in text
    assert "install_quanser_sdk" in text and "python3-quanser-apis" in text
    assert "card_type: fake" in text


def test_the_real_api_is_used_when_installed(monkeypatch):
    """With a module standing in for quanser.hardware, load_quanser takes its HIL, HILError,
    Clock.HARDWARE_CLOCK_0 and HIL.INFINITE, and the session drives it like the fake."""
    import types

    import flexlink_hardware.hil as hil

    cfg = config()
    calls = []

    class HIL(FakeHIL):
        INFINITE = INFINITE

        def __init__(self):
            super().__init__(cfg.fake, cfg.wiring, cfg.motor, cfg.period, paced=False)

        def open(self, card_type, card_identifier="0"):
            calls.append((card_type, card_identifier))
            super().open(card_type, card_identifier)

    class HILError(Exception):
        pass

    module = types.ModuleType("quanser.hardware")
    module.HIL, module.HILError = HIL, HILError
    module.Clock = types.SimpleNamespace(HARDWARE_CLOCK_0=0)
    monkeypatch.setitem(sys.modules, "quanser", types.ModuleType("quanser"))
    monkeypatch.setitem(sys.modules, "quanser.hardware", module)
    api = hil.load_quanser()
    assert api.HILError is HILError and api.infinite == INFINITE
    session = CardSession(api, "q8_usb", "1", cfg.wiring)
    session.open()
    session.create_task(10)
    session.start(1000.0)
    assert session.read() is not None
    assert session.close() == []
    assert calls == [("q8_usb", "1")]
