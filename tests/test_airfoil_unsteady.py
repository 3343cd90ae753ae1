"""Quasi-steady Theodorsen terms of the basic section (C(k) = 1), against Theodorsen's
closed forms (NACA Report 496, eqs. for L and M_alpha; Bisplinghoff, Ashley & Halfman,
Aeroelasticity, sec. 5-6): pitch-rate downwash at the three-quarter chord, apparent mass,
and the pitch damping about the elastic axis."""

from __future__ import annotations

import math

import pytest

from rotorflap_fmu import aero

RHO = 1.225


def _diff(g, **kw: float) -> dict[str, float]:
    af = aero.analytic_airfoil(2 * math.pi, 0.0, 0.0, 0.0, 0.0)
    base = {"UT": 100.0, "UP": 0.0, "theta": 0.0, "rho": RHO, "soundSpeed": 1e12}
    a = aero.section_loads(af, g, **base)
    b = aero.section_loads(af, g, **{**base, **kw})
    return {k: b[k] - a[k] for k in ("Fz", "Mx")}


@pytest.mark.parametrize("a_ea", [-0.5, -0.2, 0.0])
def test_pitch_rate_lift_and_moment(a_ea: float) -> None:
    c, U, qd = 0.3, 100.0, 0.5
    b = c / 2
    d = _diff(aero.section_geom(c, a_ea), thetaDot=qd)
    # L = 2 pi rho U b (U alpha_3/4) + pi rho b^2 U theta', alpha_3/4 = (1/2 - a) b theta'/U
    lift = 2 * math.pi * RHO * U * b * (0.5 - a_ea) * b * qd + math.pi * RHO * b * b * U * qd
    # M_ea = b (1/2 + a) L_circ - pi rho b^3 U (1/2 - a) theta'
    lc = 2 * math.pi * RHO * U * b * (0.5 - a_ea) * b * qd
    mom = b * (0.5 + a_ea) * lc - math.pi * RHO * b**3 * U * (0.5 - a_ea) * qd
    assert d["Fz"] == pytest.approx(lift, rel=2e-3)
    assert d["Mx"] == pytest.approx(mom, rel=2e-3, abs=1e-6)
    if a_ea == -0.5:
        assert d["Mx"] < 0.0  # quarter-chord axis: pure aerodynamic pitch damping


def test_apparent_mass_of_plunge_and_pitch_acceleration() -> None:
    c, a_ea = 0.3, -0.2
    b = c / 2
    g = aero.section_geom(c, a_ea)
    d = _diff(g, hDDot=10.0)  # upward acceleration: apparent mass force downward
    assert d["Fz"] == pytest.approx(-math.pi * RHO * b * b * 10.0, rel=1e-9)
    assert d["Mx"] == pytest.approx(-math.pi * RHO * b**3 * a_ea * 10.0, rel=1e-9)
    d = _diff(g, thetaDDot=100.0)
    assert d["Fz"] == pytest.approx(-math.pi * RHO * b**3 * a_ea * 100.0, rel=1e-9)
    assert d["Mx"] == pytest.approx(-math.pi * RHO * b**4 * (0.125 + a_ea**2) * 100.0, rel=1e-9)
