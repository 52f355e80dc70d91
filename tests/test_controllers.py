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
S1 = Sample(t=H, xi=0.3, xi_dot=0.2, c_l=0.01)  # the same values one period later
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
    assert c.omega_hat == 1.0  # the states advance when the next sample comes
    # the next output (one period later) uses the states advanced over that period
    out2 = c.update(S1)
    assert c.omega_hat == pytest.approx(omega1, rel=1e-13)
    assert c.aleph_hat == pytest.approx(aleph1, rel=1e-13)
    np.testing.assert_allclose(c.sigma_hat, sigma1, rtol=1e-13)
    assert out2.state["omega_hat"] == pytest.approx(omega1, rel=1e-13)


def test_diftc_projection_drops_outward_step_on_a_face():
    sigma0 = (1.1, 0.17, 1.2, -0.25)  # (d_r rho_r)^ and (d_l rho_l)^ on their lower faces
    c = make_controller("diftc", {"sigma_hat0": list(sigma0)})
    c.update(S)
    c.update(S1)
    exp, _, _, sigma1 = diftc_by_hand(sigma0, lower=LOWER, upper=UPPER)
    assert exp["U_b"] > 0  # so the updates of components 1 and 3 point out of Omega
    np.testing.assert_allclose(c.sigma_hat, sigma1, rtol=1e-13)
    assert c.sigma_hat[1] == 0.17 and c.sigma_hat[3] == -0.25


def test_diftc_omega_leak_initial():
    c = make_controller("diftc", {"omega_leak": "initial", "omega_hat0": 2.0})
    c.update(S)
    c.update(S1)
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
    out2 = c.update(S1)
    assert c.omega_hat == pytest.approx(omega1, rel=1e-14)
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


# ---- the step functions: one float or a batch of arrays, the same law --------------------
def _batch_samples(seed, n, B):
    rng = np.random.default_rng(seed)
    return rng.normal(size=(n, 3, B)) * np.array([2.0, 5.0, 0.2])[None, :, None]


def test_diftc_step_on_arrays_equals_the_float_path():
    from flexlink_control.diftc import diftc_coeffs, diftc_initial, diftc_step
    from flexlink_control.gains import DiftcGains
    from flexlink_control.ops import ARRAY, SCALAR

    B, n = 5, 400
    c = diftc_coeffs(DiftcGains(Gamma_sigma=20.0), 10.0)
    xs = _batch_samples(3, n, B)
    xa = diftc_initial(DiftcGains(Gamma_sigma=20.0))
    xa = type(xa)(np.full(B, xa.omega_hat), np.full(B, xa.aleph_hat),
                  tuple(np.full(B, v) for v in xa.sigma_hat))
    singles = [diftc_initial(DiftcGains(Gamma_sigma=20.0)) for _ in range(B)]
    for k in range(n):
        ua, xa, sa = diftc_step(c, PI4, xa, *xs[k], 0.01, ARRAY)
        for b in range(B):
            u, singles[b], sig = diftc_step(c, PI4, singles[b], *xs[k, :, b], 0.01, SCALAR)
            assert u == ua[b] and sig["iota"] == sa["iota"][b]
            assert singles[b].omega_hat == xa.omega_hat[b]
            assert singles[b].sigma_hat == tuple(v[b] for v in xa.sigma_hat)


def test_ftc_step_on_arrays_equals_the_float_path():
    from flexlink_control.ftc import ftc_coeffs, ftc_step
    from flexlink_control.gains import FtcGains
    from flexlink_control.ops import ARRAY, SCALAR

    B, n = 4, 300
    c = ftc_coeffs(FtcGains(), 2.0)  # a small range, so the limit is exercised
    xs = _batch_samples(5, n, B)
    wa, ws = np.ones(B), [1.0] * B
    clipped = 0
    for k in range(n):
        ua, wa, _ = ftc_step(c, PI4, wa, *xs[k], 0.01, ARRAY)
        for b in range(B):
            u, ws[b], _ = ftc_step(c, PI4, ws[b], *xs[k, :, b], 0.01, SCALAR)
            assert u == ua[b] and ws[b] == wa[b]
            clipped += abs(u) == 2.0
    assert clipped > 0


def test_batched_gains_broadcast():
    """Each member its own gains (arrays in the coefficients), as a tuning batch needs."""
    from flexlink_control.ftc import ftc_coeffs, ftc_step
    from flexlink_control.gains import FtcGains
    from flexlink_control.ops import ARRAY, SCALAR

    ks = np.array([0.05, 0.09, 0.5])
    c = ftc_coeffs(FtcGains(), 10.0)._replace(k=ks)
    u, w, _ = ftc_step(c, PI4, np.ones(3), 0.3, 0.2, 0.01, H, ARRAY)
    for b, k in enumerate(ks):
        ub, wb, _ = ftc_step(ftc_coeffs(FtcGains(k=float(k)), 10.0), PI4, 1.0, 0.3, 0.2, 0.01,
                             H, SCALAR)
        assert ub == u[b] and wb == w[b]


def test_array_fault_is_per_member():
    from flexlink_control.diftc import DiftcState, diftc_coeffs, diftc_step
    from flexlink_control.gains import DiftcGains
    from flexlink_control.ops import ARRAY

    c = diftc_coeffs(DiftcGains(), 10.0)
    x = DiftcState(np.ones(3), np.full(3, 0.3), tuple(np.full(3, v) for v in (1.1, 0.22, 1.2,
                                                                             -0.23)))
    with np.errstate(all="ignore"):
        u, x1, sig = diftc_step(c, PI4, x, np.array([0.3, 1e300, 0.3]), np.full(3, 0.2),
                                np.full(3, 0.01), H, ARRAY)
    assert list(sig["fault"]) == [0.0, 1.0, 0.0]
    assert u[1] == 0.0 and u[0] == u[2] != 0.0
    assert x1.omega_hat[1] == 1.0 and x1.aleph_hat[1] == 0.3  # held


# ---- real time between samples, gaps, bounds, arithmetic faults -------------------------
def test_states_integrate_over_the_real_time_between_samples():
    """A dropped sample: the step is 2 h; the same as two steps of h to first order."""
    c = make_controller("ftc")
    c.update(S)
    c.update(Sample(2 * H, 0.3, 0.2, 0.01))  # sample at H missing
    xi_e = 0.3 - PI4
    U_b = 0.2 + 0.05 * xi_e
    v = 0.09 * U_b + (0.1 + 0.01) * 0.01 + 0.0038 * 0.05 * 0.2 + 5.0 * xi_e
    assert c.omega_hat == pytest.approx(1.0 + 2 * H * (0.1 * U_b * v - 0.1), rel=1e-14)
    assert c.held == 0


@pytest.mark.parametrize("name", ["diftc", "ftc"])
def test_gap_late_or_backwards_holds_the_states(name):
    c = make_controller(name)
    c.update(S)
    w0 = c.omega_hat
    c.update(Sample(6 * H, 0.3, 0.2, 0.01))  # 6 periods > max_gap (5 periods): held
    assert c.omega_hat == w0 and c.held == 1
    c.update(Sample(7 * H, 0.3, 0.2, 0.01), late=True)  # late: not integrated up to it...
    assert c.omega_hat == w0 and c.held == 2
    c.update(Sample(8 * H, 0.3, 0.2, 0.01))  # ...nor from it
    assert c.omega_hat == w0 and c.held == 2
    c.update(Sample(9 * H, 0.3, 0.2, 0.01))
    assert c.omega_hat != w0
    w1 = c.omega_hat
    c.update(Sample(9 * H, 0.3, 0.2, 0.01))  # the same stamp again: no step
    assert c.omega_hat == w1 and c.held == 3


@pytest.mark.parametrize("name", ["diftc", "ftc"])
def test_one_outlier_cannot_drive_omega_hat_or_u_out_of_bounds(name):
    """The attack of issue 14: one sample with xi_dot = 100 rad/s (omega_hat went 0.81 -> 514,
    u 55-60 N m for 2 s). The projection caps omega_hat; u stays within u_max."""
    c = make_controller(name, u_max=1.5)
    for k in range(200):
        c.update(Sample(k * H, 0.3, 0.2 if k != 100 else 100.0, 0.01, k * 1_000_000))
        assert 0.0 <= c.omega_hat <= c.gains.omega_hat_max
        if name == "diftc":
            assert 0.0 <= c.aleph_hat <= c.gains.aleph_hat_max
    out = c.update(Sample(0.2, 0.3, 0.2, 0.01, 200_000_000))
    assert abs(out.u) <= 1.5


@pytest.mark.parametrize("name", CONTROLLERS)
@pytest.mark.parametrize("value", [1e100, 1e300, -1.7e308])
def test_huge_finite_sample_gives_zero_and_a_counted_fault(name, value):
    """1e100 made the states NaN for ever; 1e300 crashed the controller (OverflowError)."""
    c = make_controller(name)
    before = c.update(S)
    for field in ("xi", "xi_dot", "c_l"):
        values = {"xi": 0.3, "xi_dot": 0.2, "c_l": 0.01, field: value}
        out = c.update(Sample(H, **values))
        assert math.isfinite(out.u) and abs(out.u) <= c.u_max
        if out.fault:
            assert out.u == 0.0
    # the states never went non-finite: the law still answers a normal sample finitely
    again = c.update(Sample(2 * H, 0.3, 0.2, 0.01))
    assert math.isfinite(again.u) and not again.fault and math.isfinite(before.u)
    if name in ("diftc", "ftc") and value != 1e100:  # squares overflow: a counted fault
        assert c.faults >= 1


def test_diftc_U_d_equals_the_value_worked_by_hand():
    """(19) at S with the paper's gains, worked on paper (not with this code):
    xi_e = 0.3 - pi/4 = -0.485398; U_b = 0.2 + 0.05 xi_e = 0.175730;
    iota = 1 + (0.01*0.01^2 + 0.20019*0.2^2 + 4.5*0.235611)/3.2 + 0.09/sqrt(0.0027793 + 0.0289)
         = 1 + 0.333831 + 0.505655 = 1.839486;  U_d = -1 * iota * U_b = -0.323253."""
    out = make_controller("diftc").update(S)
    assert out.state["U_b"] == pytest.approx(0.175730, abs=1e-6)
    assert out.state["iota"] == pytest.approx(1.839486, abs=2e-6)
    assert out.state["U_d"] == pytest.approx(-0.323253, abs=1e-6)
