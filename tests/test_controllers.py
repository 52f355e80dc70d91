"""DIFTC (19)-(24), PDC, BC, FTC (model.md sections 5-6): hand-computed samples, Euler steps,
invariant sets, determinism. Expected numbers are written out from the formulas."""

import math

import numpy as np
import pytest

from flexlink_control.base import Controller, Sample
from flexlink_control.factory import CONTROLLERS, make_controller

H = 1e-3
PI4 = math.pi / 4
S = Sample(t=0.0, xi=0.3, xi_dot=0.2, c_l=0.01)
DIFTC_KEYS = ["U_b", "iota", "U_d", "u", "omega_hat", "aleph_hat"] + [
    f"sigma_hat_{i}" for i in range(4)
]


def tanh_r(x, rho_h=50.0):
    return (1.0 + math.tanh(rho_h * x)) / 2.0


def diftc_by_hand(sigma0, omega0=1.0, aleph0=0.3, omega_rest=0.0, lower=None, upper=None):
    """One DIFTC sample at S with the paper's gains, written out."""
    xi_e = 0.3 - PI4
    U_b = 1.0 * 0.2 + 0.05 * xi_e
    iota = (
        1.0
        + (0.01 * 0.01**2 + (0.2 + 0.0038 * 0.05) * 0.2**2 + 4.5 * xi_e**2) / (4 * 0.8)
        + aleph0**2 / math.sqrt(U_b**2 * aleph0**2 + 0.17**2)
    )
    U_d = -omega0 * iota * U_b
    s_r, s_l = tanh_r(U_d), 1.0 - tanh_r(U_d)
    u = (U_d + sigma0[1]) / sigma0[0] * s_r + (U_d + sigma0[3]) / sigma0[2] * s_l
    z_r, z_l = tanh_r(u), 1.0 - tanh_r(u)
    zeta = [z_r * u, -z_r, z_l * u, -z_l]
    omega1 = omega0 + H * (0.1 * iota * U_b * U_b - 0.1 * (omega0 - omega_rest))
    aleph1 = aleph0 + H * (0.1 * abs(U_b) - 0.1 * aleph0)
    sigma1 = []
    for i in range(4):
        rate = 0.1 * U_b * zeta[i]
        if (sigma0[i] >= upper[i] and rate > 0) or (sigma0[i] <= lower[i] and rate < 0):
            rate = 0.0
        sigma1.append(sigma0[i] + H * rate)
    return dict(U_b=U_b, iota=iota, U_d=U_d, u=u), omega1, aleph1, sigma1


LOWER, UPPER = (0.8, 0.17, 0.8, -0.25), (1.2, 0.23, 1.2, -0.18)


def test_diftc_hand_sample_and_euler_step():
    c = make_controller("diftc")
    out = c.update(S)
    exp, omega1, aleph1, sigma1 = diftc_by_hand((1.1, 0.22, 1.2, -0.23), lower=LOWER, upper=UPPER)
    assert list(out.state) == DIFTC_KEYS
    for key, value in exp.items():
        assert out.state[key] == pytest.approx(value, rel=1e-12), key
    assert out.u == out.state["u"]
    assert out.state["omega_hat"] == 1.0 and out.state["aleph_hat"] == 0.3
    assert [out.state[f"sigma_hat_{i}"] for i in range(4)] == [1.1, 0.22, 1.2, -0.23]
    assert c.omega_hat == pytest.approx(omega1, rel=1e-13)
    assert c.aleph_hat == pytest.approx(aleph1, rel=1e-13)
    np.testing.assert_allclose(c.sigma_hat, sigma1, rtol=1e-13)
    # the next output uses the advanced states
    out2 = c.update(S)
    assert out2.state["omega_hat"] == pytest.approx(omega1, rel=1e-13)


def test_diftc_projection_drops_outward_step_on_a_face():
    sigma0 = (1.1, 0.17, 1.2, -0.25)  # (d_r rho_r)^ and (d_l rho_l)^ on their lower faces
    c = make_controller("diftc", {"sigma_hat0": list(sigma0)})
    c.update(S)
    exp, _, _, sigma1 = diftc_by_hand(sigma0, lower=LOWER, upper=UPPER)
    assert exp["U_b"] > 0  # so the updates of components 1 and 3 point out of Omega
    np.testing.assert_allclose(c.sigma_hat, sigma1, rtol=1e-13)
    assert c.sigma_hat[1] == 0.17 and c.sigma_hat[3] == -0.25


def test_diftc_omega_leak_initial():
    c = make_controller("diftc", {"omega_leak": "initial", "omega_hat0": 2.0})
    c.update(S)
    _, omega1, _, _ = diftc_by_hand(
        (1.1, 0.22, 1.2, -0.23), omega0=2.0, omega_rest=2.0, lower=LOWER, upper=UPPER
    )
    assert c.omega_hat == pytest.approx(omega1, rel=1e-13)


def test_pdc_hand_sample():
    out = make_controller("pdc").update(S)
    assert out.u == pytest.approx(-2.0 * 0.2 - 8.0 * (0.3 - PI4), rel=1e-14)
    assert list(out.state) == ["u"]


def test_bc_hand_sample():
    out = make_controller("bc").update(S)
    xi_e = 0.3 - PI4
    U_b = 0.2 + 0.05 * xi_e
    u = -0.09 * U_b - (0.1 + 0.01) * 0.01 - 0.0038 * 0.05 * 0.2 - 5.0 * xi_e
    assert out.u == pytest.approx(u, rel=1e-14)
    assert out.state == {"U_b": pytest.approx(U_b, rel=1e-14), "u": out.u}


def test_ftc_hand_sample_and_euler_step():
    c = make_controller("ftc")
    xi_e = 0.3 - PI4
    U_b = 0.2 + 0.05 * xi_e
    v = 0.09 * U_b + (0.1 + 0.01) * 0.01 + 0.0038 * 0.05 * 0.2 + 5.0 * xi_e
    out = c.update(S)
    assert out.u == pytest.approx(-1.0 * v, rel=1e-14)
    assert list(out.state) == ["U_b", "v", "u", "omega_hat"] and out.state["omega_hat"] == 1.0
    omega1 = 1.0 + H * (0.1 * U_b * v - 0.1 * 1.0)
    assert c.omega_hat == pytest.approx(omega1, rel=1e-14)
    out2 = c.update(S)
    assert out2.u == pytest.approx(-omega1 * v, rel=1e-13)


def test_xi_d_settable_while_running():
    c = make_controller("pdc", xi_d=0.0)
    assert c.update(S).u == pytest.approx(-2.0 * 0.2 - 8.0 * 0.3)
    c.xi_d = 0.5
    assert c.update(S).u == pytest.approx(-2.0 * 0.2 - 8.0 * (0.3 - 0.5))
    with pytest.raises(ValueError, match="xi_d"):
        c.xi_d = math.nan


def _random_samples(seed, n, scale=1.0):
    rng = np.random.default_rng(seed)
    xs = rng.normal(scale=scale, size=(n, 3)) * [2.0, 5.0, 0.2]
    return [Sample(k * H, *x) for k, x in enumerate(xs)]


@pytest.mark.parametrize("gains", [{}, {"Gamma_sigma": 50.0}, {"Gamma_sigma": [5, 50, 5, 50]}])
def test_diftc_states_stay_in_their_sets(gains):
    c = make_controller("diftc", gains, sample_period=0.05)
    box = c.gains.Omega
    hit_face = False
    for s in _random_samples(4, 3000, scale=3.0):
        out = c.update(s)
        assert math.isfinite(out.u)
        assert box.contains(c.sigma_hat)
        assert c.omega_hat >= 0.0 and c.aleph_hat >= 0.0
        hit_face |= bool(np.any(c.sigma_hat == box.lower) or np.any(c.sigma_hat == box.upper))
    assert hit_face  # the projection was exercised


@pytest.mark.parametrize("name", CONTROLLERS)
def test_deterministic_after_reset(name):
    c = make_controller(name)
    samples = _random_samples(9, 300)
    first = [c.update(s) for s in samples]
    c.reset()
    second = [c.update(s) for s in samples]
    assert first == second
    other = make_controller(name)
    assert [other.update(s) for s in samples] == first


@pytest.mark.parametrize("name", CONTROLLERS)
def test_protocol_and_defaults(name):
    c = make_controller(name)
    assert isinstance(c, Controller)
    assert c.name == name and c.sample_period == 1e-3 and c.xi_d == PI4


def test_unknown_controller_refused():
    with pytest.raises(ValueError, match="lqr.*diftc, pdc, bc, ftc"):
        make_controller("lqr")


def test_partial_gains_override_defaults():
    c = make_controller("bc", {"k": 0.5})
    assert c.gains.k == 0.5 and c.gains.k_xi == 5.0


def test_non_finite_sample_refused():
    c = make_controller("diftc")
    with pytest.raises(ValueError, match="xi_dot"):
        c.update(Sample(0.0, 0.1, math.nan, 0.0))
    assert c.omega_hat == 1.0  # states untouched


@pytest.mark.parametrize("name", ["diftc", "ftc"])
def test_too_long_sample_period_refused(name):
    with pytest.raises(ValueError, match="sample_period"):
        make_controller(name, sample_period=20.0)
    with pytest.raises(ValueError, match="sample_period"):
        make_controller(name, sample_period=-1e-3)


def test_diftc_U_d_equals_the_value_worked_by_hand():
    """(19) at S with the paper's gains, worked on paper (not with this code):
    xi_e = 0.3 - pi/4 = -0.485398; U_b = 0.2 + 0.05 xi_e = 0.175730;
    iota = 1 + (0.01*0.01^2 + 0.20019*0.2^2 + 4.5*0.235611)/3.2 + 0.09/sqrt(0.0027793 + 0.0289)
         = 1 + 0.333831 + 0.505655 = 1.839486;  U_d = -1 * iota * U_b = -0.323253."""
    out = make_controller("diftc").update(S)
    assert out.state["U_b"] == pytest.approx(0.175730, abs=1e-6)
    assert out.state["iota"] == pytest.approx(1.839486, abs=2e-6)
    assert out.state["U_d"] == pytest.approx(-0.323253, abs=1e-6)
