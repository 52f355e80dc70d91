"""Gains: the paper's values; validation refuses bad values by name."""

import math

import pytest

from flexlink_control.gains import (
    BcGains,
    DiftcGains,
    FtcGains,
    PdcGains,
    validate_gains,
)


def test_paper_values():
    d = DiftcGains()
    assert (d.eta, d.delta, d.gamma, d.k_xi, d.r, d.k, d.k1) == (1, 0.05, 0.8, 4.5, 0.17, 1, 0.2)
    assert (d.phi_aleph, d.phi_omega, d.aleph_hat0, d.omega_hat0) == (0.1, 0.1, 0.3, 1.0)
    assert d.sigma_hat0 == (1.1, 0.22, 1.2, -0.23)
    assert (d.rho_h, d.Gamma_sigma, d.omega_leak, d.T, d.I) == (50, 0.1, "zero", 0.01, 0.0038)
    assert (PdcGains().k_d, PdcGains().k_p) == (2, 8)
    b = BcGains()
    assert (b.k, b.k1, b.delta, b.k_xi, b.eta) == (0.09, 0.1, 0.05, 5, 1)
    f = FtcGains()
    assert (f.k, f.phi_omega, f.omega_hat0) == (0.09, 0.1, 1.0)


def test_partial_values_override():
    g = validate_gains("diftc", {"gamma": 2.0, "Gamma_sigma": [0.1, 0.2, 0.3, 0.4]})
    assert g.gamma == 2.0 and g.k_xi == 4.5
    assert list(g.Gamma_diag) == [0.1, 0.2, 0.3, 0.4]
    assert list(DiftcGains().Gamma_diag) == [0.1] * 4


@pytest.mark.parametrize(
    "name, values, match",
    [
        ("diftc", {"kappa": 1.0}, "kappa"),
        ("pdc", {"k_i": 1.0}, "k_i"),
        ("diftc", {"gamma": -0.8}, "gamma"),
        ("diftc", {"r": 0.0}, " r=0.0"),
        ("pdc", {"k_p": -8.0}, "k_p"),
        ("bc", {"k_xi": 0.0}, "k_xi"),
        ("ftc", {"phi_omega": -0.1}, "phi_omega"),
        ("diftc", {"aleph_hat0": -0.1}, "aleph_hat0"),
        ("diftc", {"Gamma_sigma": -0.1}, "Gamma_sigma"),
        ("diftc", {"Gamma_sigma": [0.1, 0.1, 0.0, 0.1]}, "Gamma_sigma\\[2\\]"),
        ("diftc", {"Gamma_sigma": [0.1, 0.1]}, "Gamma_sigma"),
        ("diftc", {"k": math.nan}, " k=nan"),
        ("bc", {"T": math.inf}, "T=inf"),
        ("diftc", {"sigma_hat0": [1.1, math.nan, 1.2, -0.23]}, "sigma_hat0\\[1\\]"),
        ("diftc", {"eta": "1"}, "eta='1'"),
        ("diftc", {"eta": True}, "eta=True"),
        ("diftc", {"omega_leak": "half"}, "omega_leak"),
        # inverted Omega: upper of (d_r rho_r)^ below its lower
        ("diftc", {"Omega_upper": [1.2, 0.16, 1.2, -0.18]}, "Omega_lower/Omega_upper.*inverted"),
        # empty Omega: no bounds, or a zero-width side
        ("diftc", {"Omega_lower": [], "Omega_upper": []}, "Omega_lower"),
        (
            "diftc",
            {
                "Omega_lower": [0.8, 0.17, 0.8, -0.25],
                "Omega_upper": [0.8, 0.23, 1.2, -0.18],
                "sigma_hat0": [0.8, 0.2, 1.0, -0.2],
            },
            "Omega_lower/Omega_upper.*empty",
        ),
        ("diftc", {"Omega_lower": [0.0, 0.17, 0.8, -0.25]}, "Omega_lower/Omega_upper.*lower"),
        ("diftc", {"sigma_hat0": [1.3, 0.22, 1.2, -0.23]}, "sigma_hat0.*outside Omega"),
    ],
)
def test_validation_refuses(name, values, match):
    with pytest.raises(ValueError, match=match):
        validate_gains(name, values)


def test_unknown_controller_name_refused():
    with pytest.raises(ValueError, match="'smc'.*allowed: diftc, pdc, bc, ftc"):
        validate_gains("smc", {})
