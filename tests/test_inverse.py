"""Smooth inverse (10), zeta_hat, and the projection onto Omega (model.md sections 3, 5)."""

import math

import numpy as np
import pytest

from flexlink_control.adaptive import bounded_step
from flexlink_control.adaptive import proj as proj_component
from flexlink_control.inverse import Sigma_l, Sigma_r, inverse, zeta_hat
from flexlink_control.ops import ARRAY, SCALAR
from flexlink_control.projection import Box
from flexlink_faults.deadzone import DeadZone

OMEGA = Box((0.8, 0.17, 0.8, -0.25), (1.2, 0.23, 1.2, -0.18))
LO, HI = np.array(OMEGA.lower), np.array(OMEGA.upper)


def proj(x, v, box):
    """Proj_Omega on the 4-vector (the array ops), checked against the float ops."""
    p = proj_component(np.asarray(x, float), np.asarray(v, float), LO, HI, ARRAY)
    assert list(p) == [proj_component(float(a), float(b), lo, hi, SCALAR)
                       for a, b, lo, hi in zip(x, v, box.lower, box.upper, strict=True)]
    return p


def sigma_hat_step(x, rate, h, box):
    return bounded_step(np.asarray(x, float), np.asarray(rate, float), h, LO, HI, ARRAY)


def _grid():
    U_d = np.linspace(-3.0, 3.0, 1201)
    return U_d[np.abs(U_d) >= 0.05]


@pytest.mark.parametrize(
    "dz", [DeadZone(), DeadZone(d_r=0.8, d_l=1.2, rho_r=0.23 / 0.8, rho_l=-0.18 / 1.2)]
)
def test_deadzone_cancels_inverse(dz):
    for U_d in _grid():
        assert abs(dz(inverse(U_d, dz.sigma, 1000.0)) - U_d) <= 1e-6


def test_indicators_sum_to_one():
    for x in np.linspace(-1.0, 1.0, 201):
        for rho_h in (1.0, 50.0, 1000.0):
            assert Sigma_r(x, rho_h) + Sigma_l(x, rho_h) == pytest.approx(1.0, abs=1e-15)
    assert Sigma_r(0.0, 50.0) == 0.5
    assert Sigma_r(1.0, 1000.0) == 1.0 and Sigma_l(1.0, 1000.0) == 0.0


def test_inverse_hand_value():
    U_d, rho_h = 0.01, 50.0
    s_r = (1.0 + math.tanh(50.0 * 0.01)) / 2.0
    s_l = (1.0 - math.tanh(50.0 * 0.01)) / 2.0
    expected = (0.01 + 0.22) / 1.1 * s_r + (0.01 - 0.23) / 1.2 * s_l
    assert inverse(U_d, [1.1, 0.22, 1.2, -0.23], rho_h) == pytest.approx(expected, rel=1e-14)


def test_zeta_hat_hand_value():
    u = -0.3
    s_r = (1.0 + math.tanh(50.0 * -0.3)) / 2.0
    s_l = 1.0 - s_r
    np.testing.assert_allclose(zeta_hat(u, 50.0), [s_r * u, -s_r, s_l * u, -s_l], rtol=1e-12)


def test_sigma_hat_times_zeta_hat_recovers_U_d():
    dz = DeadZone()
    for U_d in _grid():
        u = inverse(U_d, dz.sigma, 1000.0)
        assert dz.sigma @ zeta_hat(u, 1000.0) == pytest.approx(U_d, abs=1e-6)


def test_inverse_refuses_nonpositive_slope():
    with pytest.raises(ValueError, match="d_r_hat"):
        inverse(0.1, [0.0, 0.2, 1.0, -0.2], 50.0)


# ---- Box and Proj_Omega -------------------------------------------------------------------


def _points(rng, n):
    """Random points of Omega, a third of their components put on a face."""
    lo, hi = np.array(OMEGA.lower), np.array(OMEGA.upper)
    x = rng.uniform(lo, hi, size=(n, 4))
    face = rng.integers(0, 3, size=(n, 4))  # 0 interior, 1 lower, 2 upper
    x = np.where(face == 1, lo, x)
    return np.where(face == 2, hi, x)


def test_projection_drops_only_outward_components():
    rng = np.random.default_rng(1)
    lo, hi = np.array(OMEGA.lower), np.array(OMEGA.upper)
    for x in _points(rng, 500):
        v = rng.normal(size=4)
        p = proj(x, v, OMEGA)
        for i in range(4):
            outward = (x[i] >= hi[i] and v[i] > 0) or (x[i] <= lo[i] and v[i] < 0)
            assert p[i] == (0.0 if outward else v[i])


def test_projection_never_leaves_omega():
    rng = np.random.default_rng(2)
    for x in _points(rng, 500):
        for h in (1e-3, 0.1, 10.0):
            v = rng.normal(scale=5.0, size=4)
            x_next = sigma_hat_step(x, proj(x, v, OMEGA), h, OMEGA)
            assert OMEGA.contains(x_next)
    # a long walk along random updates, started on a corner
    x = np.array(OMEGA.upper)
    for _ in range(2000):
        x = sigma_hat_step(x, proj(x, rng.normal(size=4), OMEGA), 0.05, OMEGA)
        assert OMEGA.contains(x)


def test_face_points_get_no_outward_velocity():
    x = np.array([1.2, 0.17, 1.0, -0.18])  # upper, lower, interior, upper
    p = proj(x, [1.0, -1.0, 1.0, 1.0], OMEGA)
    np.testing.assert_array_equal(p, [0.0, 0.0, 1.0, 0.0])
    p = proj(x, [-1.0, 1.0, -1.0, -1.0], OMEGA)  # all inward: kept
    np.testing.assert_array_equal(p, [-1.0, 1.0, -1.0, -1.0])


@pytest.mark.parametrize(
    "lower, upper, match",
    [
        ((0.8, 0.17, 0.8, -0.25), (1.2, 0.15, 1.2, -0.18), "inverted"),
        ((0.8, 0.17, 0.8, -0.25), (1.2, 0.17, 1.2, -0.18), "empty"),
        ((), (), "empty"),
        ((0.0, 0.17, 0.8, -0.25), (1.2, 0.23, 1.2, -0.18), "lower\\[0\\]"),
        ((0.8, 0.17, -0.1, -0.25), (1.2, 0.23, 1.2, -0.18), "lower\\[2\\]"),
        ((0.8, 0.17, 0.8), (1.2, 0.23, 1.2), "4 entries"),
    ],
)
def test_box_validation(lower, upper, match):
    with pytest.raises(ValueError, match=match):
        Box(lower, upper)
