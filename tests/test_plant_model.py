"""The plant library: energy identity, modes, integrators, validation (issue: plant model)."""

import dataclasses
import math

import numpy as np
import pytest

from flexlink_sim.fd_model import FDLinkModel
from flexlink_sim.fd_scheme import PAPER_DT, FDStepper, stability_limit
from flexlink_sim.params import LinkParams
from flexlink_sim.plant import Plant, PlantConfig, sanitize_torque
from flexlink_sim.zoh import ZOHStepper, zoh_discretize

UNDAMPED = LinkParams(C=0.0)


def run(stepper, x, torque, n):
    """States x_0..x_n under torque(k)."""
    xs = [x]
    for k in range(n):
        x = stepper.step(x, torque(k))
        xs.append(x)
    return np.array(xs)


def test_symmetric_form_equals_the_fd_equations():
    m = FDLinkModel()
    assert np.allclose(m.K, m.K.T)
    Minv = np.linalg.inv(m.M)
    assert np.allclose(Minv @ (-m.K), m.Aqq, rtol=1e-10, atol=1e-9 * abs(m.Aqq).max())
    assert np.allclose(Minv @ (-m.D), m.Aqv, atol=1e-12)
    assert np.allclose(Minv[:, 0], m.Bq, rtol=1e-10)


def test_paper_initial_state_and_outputs():
    m = FDLinkModel()
    x = m.paper_initial_state()
    y = m.outputs(x)
    assert y.xi == 0 and y.xi_dot == 0 and y.c_l_dot == 0
    assert y.c_l == pytest.approx(0.5 * 0.419**2)
    prof = m.profile(x)
    assert prof.shape == (20,) and prof[0] == 0.0
    assert prof[1] == pytest.approx(0.5 * (0.419 / 19) ** 2)
    # c''(0) from the clamp's fictitious node: 2 c_1/Δν² = 1 for c = ½ν²
    assert y.curvature_root == pytest.approx(1.0)


@pytest.mark.parametrize("kind", ["zoh", "fd"])
def test_energy_is_conserved_without_damping_or_torque(kind):
    m = FDLinkModel(UNDAMPED)
    st = ZOHStepper(m, 1e-3) if kind == "zoh" else FDStepper(m, 1e-3, PAPER_DT)
    xs = run(st, m.paper_initial_state(), lambda k: 0.0, 10_000)  # 10 s
    E = np.array([m.energy(x) for x in xs])
    drift = np.max(np.abs(E - E[0])) / E[0]
    # exact step: round-off only; explicit scheme: its O((ωΔt)²) energy error, bounded
    assert drift < (1e-9 if kind == "zoh" else 1e-3), drift
    assert E[0] > 0.03


def test_energy_never_increases_with_damping():
    m = FDLinkModel()
    xs = run(ZOHStepper(m, 1e-3), m.paper_initial_state(), lambda k: 0.0, 5000)
    E = np.array([m.energy(x) for x in xs])
    assert np.all(np.diff(E) <= 1e-14 * E[0])
    assert E[-1] < 0.5 * E[0]  # and the damping does remove energy


@pytest.mark.parametrize("C", [0.04, 0.4])
def test_energy_balance_under_a_torque_pulse(C):
    """ΔE = ∫ ξ̇ ϖ dt − ∫∫ C ṗ² dν dt, from rest, 0.3 N·m for 0.2 s then 0.8 s free."""
    m = FDLinkModel(LinkParams(C=C))
    h = 1e-4
    st = ZOHStepper(m, h)
    torque = lambda k: 0.3 if k < 2000 else 0.0  # noqa: E731
    xs = run(st, np.zeros(m.n_state), torque, 10_000)
    # input work: with ϖ constant on each period, ∫ ξ̇ ϖ dt = ϖ Δξ exactly
    work = sum(torque(k) * (xs[k + 1][0] - xs[k][0]) for k in range(len(xs) - 1))
    diss_rate = np.array([m.dissipation(x) for x in xs])
    dissipated = np.sum(0.5 * (diss_rate[1:] + diss_rate[:-1])) * h
    dE = m.energy(xs[-1]) - m.energy(xs[0])
    assert work > 0 and dissipated > 0
    assert abs(dE - (work - dissipated)) < 0.01 * abs(work), (dE, work, dissipated)


def test_modes_converge_and_match_the_continuous_problem():
    from flexlink_sim.modes_exact import natural_frequencies as exact

    p = UNDAMPED
    f = {N: FDLinkModel(p, N).natural_frequencies(3) for N in (40, 80, 160)}
    assert abs(f[80][0] / f[40][0] - 1) < 0.005
    assert abs(f[160][0] / f[80][0] - 1) < 0.005
    ref = exact(p.EI, p.T, p.l, p.m, p.I, 3)
    assert np.all(np.abs(f[160] / ref - 1) < 0.005), (f[160], ref)
    # the paper's grid is coarser but already close on the first mode
    assert abs(FDLinkModel(p, 19).natural_frequencies(1)[0] / ref[0] - 1) < 0.01


def _range_diff(a, b):
    return np.max(np.abs(a - b)) / (np.max(a) - np.min(a))


@pytest.mark.parametrize("case", ["pulse", "initial_state"])
def test_the_two_integrators_agree(case):
    m = FDLinkModel()
    h = 1e-3
    if case == "pulse":
        x0, torque = np.zeros(m.n_state), (lambda k: 0.2 if k < 100 else 0.0)
    else:
        x0, torque = m.paper_initial_state(), (lambda k: 0.0)
    z = run(ZOHStepper(m, h), x0, torque, 2000)
    f = run(FDStepper(m, h), x0, torque, 2000)
    for i in (m.i_xi, m.i_tip):
        assert _range_diff(z[:, i], f[:, i]) < 0.01


def test_zoh_matches_scipy_cont2discrete():
    from scipy.signal import cont2discrete

    m = FDLinkModel(n_elements=6)
    Phi, Gamma = zoh_discretize(m.A, m.B, 1e-3)
    Ad, Bd, *_ = cont2discrete((m.A, m.B[:, None], np.eye(m.n_state), 0), 1e-3, "zoh")
    assert np.allclose(Phi, Ad, atol=1e-12) and np.allclose(Gamma, Bd[:, 0], atol=1e-14)


def test_fd_stability_limit_refused_with_the_limit_in_the_message():
    m = FDLinkModel()
    limit = stability_limit(m)
    assert PAPER_DT < limit
    with pytest.raises(ValueError, match=rf"stability limit .*{limit:.4g}"):
        FDStepper(m, 2 * limit, dt_max=2 * limit)
    FDStepper(m, 1e-3, dt_max=0.9 * limit)  # inside the limit is fine


@pytest.mark.parametrize(
    "field,value",
    [("EI", 0.0), ("EI", -1.0), ("m", 0.0), ("I", -0.1), ("l", 0.0), ("C", -0.01),
     ("T", -1.0), ("EI", math.nan), ("T", math.inf), ("m", "heavy")],
)
def test_bad_link_parameters_are_refused_by_name(field, value):
    with pytest.raises(ValueError, match=field):
        dataclasses.replace(LinkParams(), **{field: value})


def test_bad_grid_and_plant_config_refused_by_name():
    with pytest.raises(ValueError, match="n_elements"):
        FDLinkModel(n_elements=2)
    with pytest.raises(ValueError, match="n_elements"):
        FDLinkModel(n_elements=19.5)
    with pytest.raises(ValueError, match="integrator"):
        PlantConfig(integrator="rk4")
    with pytest.raises(ValueError, match="plant parameter: unknown key.*gird"):
        PlantConfig.from_mapping({"gird": 3})
    with pytest.raises(ValueError, match="link parameter: unknown key.*'E'"):
        LinkParams.from_mapping({"E": 1.0})
    with pytest.raises(ValueError, match="period"):
        PlantConfig(period=-1e-3)
    with pytest.raises(ValueError, match="torque_limit"):
        PlantConfig(torque_limit=0.0)


def test_torque_sanitizing():
    assert sanitize_torque(0.3, 1.0) == (0.3, "ok")
    assert sanitize_torque(3.0, 1.0) == (1.0, "clipped")
    assert sanitize_torque(-3.0, 1.0) == (-1.0, "clipped")


def test_torque_is_clipped_exactly_at_the_limit():
    """Not at twice the limit, not a little above it: the limit is the largest torque applied."""
    limit = 10.0
    up, down = math.nextafter(limit, math.inf), math.nextafter(-limit, -math.inf)
    assert sanitize_torque(limit, limit) == (limit, "ok")
    assert sanitize_torque(-limit, limit) == (-limit, "ok")
    assert sanitize_torque(up, limit) == (limit, "clipped")
    assert sanitize_torque(down, limit) == (-limit, "clipped")
    assert sanitize_torque(1.5 * limit, limit) == (limit, "clipped")
    plant = Plant(PlantConfig(torque_limit=limit))
    for requested in (1.01 * limit, -1.01 * limit, 1.99 * limit):
        plant.advance(requested)
        assert plant.varpi == math.copysign(limit, requested)
    assert plant.rejected["clipped"] == 3


def test_torque_sanitizing_refuses_non_numbers():
    for bad in (math.nan, math.inf, -math.inf, None, "x"):
        assert sanitize_torque(bad, 1.0) == (0.0, "nonfinite")


def test_plant_never_applies_a_nonfinite_torque():
    plant = Plant(PlantConfig(torque_limit=2.0))
    for value in (math.nan, math.inf, 5.0, -math.inf):
        plant.advance(value)
        assert math.isfinite(plant.varpi) and abs(plant.varpi) <= 2.0
    assert plant.rejected == {"nonfinite": 3, "clipped": 1}
    assert np.all(np.isfinite(plant.x)) and plant.k == 4


def test_plant_time_is_integer_nanoseconds():
    plant = Plant(PlantConfig(period=1e-3))
    for _ in range(1000):
        plant.advance(0.0)
    assert plant.t_ns == 1_000_000_000 and plant.t == 1.0


def test_plant_fd_and_zoh_configs_step_the_same_model():
    a = Plant(PlantConfig(integrator="zoh"))
    b = Plant(PlantConfig(integrator="fd"))
    assert b.stepper.n_sub == 27 and b.stepper.dt <= PAPER_DT
    for _ in range(200):
        a.advance(0.1)
        b.advance(0.1)
    assert abs(a.outputs().c_l - b.outputs().c_l) < 1e-3 * 0.0878
