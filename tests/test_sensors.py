"""Sensor models: ideal pass-through, and the rig-like encoder + strain gauge."""

import math

import numpy as np
import pytest

from flexlink_sim.fd_model import FDLinkModel, Outputs
from flexlink_sim.modes_exact import root_curvature_to_tip_ratio
from flexlink_sim.plant import Plant, PlantConfig
from flexlink_sim.sensors import IdealSensors, RigSensorConfig, RigSensors


def test_ideal_sensors_pass_the_outputs_through():
    y = Outputs(0.1, 0.2, 0.03, 0.4, 5.0)
    s = IdealSensors().measure(y)
    assert (s.xi, s.xi_dot, s.c_l, s.c_l_dot) == (0.1, 0.2, 0.03, 0.4)


def test_calibration_constant_is_the_first_mode_ratio_of_the_continuous_problem():
    m = FDLinkModel(n_elements=19)
    p = m.params
    exact = root_curvature_to_tip_ratio(p.EI, p.T, p.l, p.m, p.I)
    assert m.tip_per_root_curvature() == pytest.approx(exact, rel=0.01)
    assert FDLinkModel(n_elements=80).tip_per_root_curvature() == pytest.approx(exact, rel=1e-3)


def test_encoder_is_quantized_to_4096_counts_per_revolution():
    rig = RigSensors(1e-3, 0.05)
    count = 2 * math.pi / 4096
    for xi in np.linspace(-1, 1, 101):
        e = rig.encoder(xi)
        assert abs(e - xi) <= count / 2 + 1e-15
        assert abs(e / count - round(e / count)) < 1e-9


def test_strain_gauge_is_quantized_and_noisy_and_seeded():
    cfg = RigSensorConfig(noise_std_v=0.01, seed=3)
    a = RigSensors(1e-3, 0.05, cfg)
    b = RigSensors(1e-3, 0.05, cfg)
    step = 20.0 / 4096
    va = [a.gauge_volts(1.0) for _ in range(200)]
    vb = [b.gauge_volts(1.0) for _ in range(200)]
    assert va == vb  # same seed, same noise
    assert all(abs(v / step - round(v / step)) < 1e-9 for v in va)
    ideal = 0.05 * 1.0 / cfg.gauge_m_per_volt
    assert abs(np.mean(va) - ideal) < 3 * 0.01 / math.sqrt(200) + step
    assert np.std(va) > 0.005
    other = RigSensors(1e-3, 0.05, RigSensorConfig(noise_std_v=0.01, seed=4))
    assert [other.gauge_volts(1.0) for _ in range(200)] != va


def test_rig_sensors_track_the_true_signals_in_a_run():
    # from rest, driven below the first mode: the deflection is first-mode-like, which is
    # what a one-mode gauge calibration assumes (the paper's ½ν² start is not: see below)
    true_plant = Plant(PlantConfig(sensors="ideal", initial_state="rest"))
    rig_plant = Plant(PlantConfig(sensors="rig", initial_state="rest"))
    err_xi, err_rate, err_tip, tip = [], [], [], []
    for k in range(1500):
        torque = 0.3 * math.sin(2 * math.pi * 1.0 * k * 1e-3)
        t, r = true_plant.sample(), rig_plant.sample()
        if k > 300:
            err_xi.append(abs(t.xi - r.xi))
            err_rate.append(abs(t.xi_dot - r.xi_dot))
            err_tip.append(abs(t.c_l - r.c_l))
            tip.append(abs(t.c_l))
        true_plant.advance(torque)
        rig_plant.advance(torque)
    assert max(err_xi) <= math.pi / 4096 + 1e-12
    rate_scale = max(abs(true_plant.sample().xi_dot), 1.0)
    assert np.mean(err_rate) < 0.2 * rate_scale
    print('tip amplitude', max(tip), 'mean error', np.mean(err_tip))
    assert np.mean(err_tip) < 0.1 * max(tip)  # m: noise + ADC + calibration


def test_gauge_reads_the_tip_exactly_on_the_first_mode_and_not_on_higher_ones():
    m = FDLinkModel()
    xi_mode, c = m.first_mode()
    rig = RigSensors(1e-3, m.tip_per_root_curvature(), RigSensorConfig(noise_std_v=0.0))
    x = m.state_from_profile(0.02 * c[1:], xi=0.02 * xi_mode)
    assert rig.measure(m.outputs(x)).c_l == pytest.approx(0.02, abs=0.419 * 0.0606 * 20 / 4096)
    # the paper's initial shape ½ν² holds higher modes: a root gauge misreads its tip
    x = m.paper_initial_state()
    assert abs(rig.measure(m.outputs(x)).c_l - m.outputs(x).c_l) > 0.01


def test_bad_rig_parameters_refused_by_name():
    with pytest.raises(ValueError, match="encoder_counts"):
        RigSensorConfig(encoder_counts=0)
    with pytest.raises(ValueError, match="noise_std_v"):
        RigSensorConfig(noise_std_v=-1.0)
    with pytest.raises(ValueError, match="rig sensor parameter: unknown key.*bits"):
        RigSensorConfig.from_mapping({"bits": 3})
