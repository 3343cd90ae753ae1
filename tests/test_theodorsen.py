"""Tests of the flap aerodynamics (fmu_src/rotorflap/theodorsen.c) and of the analytic
section loads (fmu_src/rotorflap/airfoil.c) through rotorflap_fmu.aero.

Independent references:
* Theodorsen, NACA Report 496 (1935): the T-functions T1..T20 (re-implemented here in
  Python) and its lift, pitching-moment and hinge-moment expressions with C(k) = 1, which
  the C code does not use for the hinge moment (it integrates the source-kernel potentials
  numerically, docs/AERODYNAMICS.md);
* Glauert's thin-airfoil flap results: lift slope 2 (pi - theta_h + sin theta_h) with the
  hinge at x/c = (1 - cos theta_h)/2, and the steady chordwise loading of a plain flap
  (Fourier series summed in closed form), integrated with scipy over the movable surface
  for the hinge moment of a balanced flap;
* scipy quadrature of the defining integrals of a few T-functions.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import quad

from rotorflap_fmu import aero


def t496(c: float, a: float) -> list[float]:
    """T1..T20 of NACA Report 496 (T[0] unused), hinge c and axis a in semichords."""
    s = math.sqrt(1 - c * c)
    ac = math.acos(c)
    T = [0.0] * 21
    T[1] = -s * (2 + c * c) / 3 + c * ac
    T[2] = c * (1 - c * c) - s * (1 + c * c) * ac + c * ac**2
    T[3] = -(1 / 8 + c * c) * ac**2 + c * s * ac * (7 + 2 * c * c) / 4 - (1 - c * c) * (
        5 * c * c + 4
    ) / 8
    T[4] = -ac + c * s
    T[5] = -(1 - c * c) - ac**2 + 2 * c * s * ac
    T[6] = T[2]
    T[7] = -(1 / 8 + c * c) * ac + c * s * (7 + 2 * c * c) / 8
    T[8] = -s * (2 * c * c + 1) / 3 + c * ac
    T[9] = (s**3 / 3 + a * T[4]) / 2
    T[10] = s + ac
    T[11] = ac * (1 - 2 * c) + s * (2 - c)
    T[12] = s * (2 + c) - ac * (2 * c + 1)
    T[13] = (-T[7] - (c - a) * T[1]) / 2
    T[14] = 1 / 16 + a * c / 2
    T[15] = T[4] + T[10]
    T[16] = T[1] - T[8] - (c - a) * T[4] + T[11] / 2
    T[17] = -2 * T[9] - T[1] + (a - 0.5) * T[4]
    T[18] = T[5] - T[4] * T[10]
    T[19] = T[4] * T[11]
    T[20] = -s + ac
    return T


def report496_coeffs(chord: float, a: float, ratio: float) -> dict[str, float]:
    """Report 496 loads with C(k) = 1 in the dimensional form of theodorsen.h
    (lift up +, h up +, moments nose up / flap down +)."""
    b = chord / 2
    c = 1 - 2 * ratio
    T = t496(c, a)
    pi = math.pi
    return {
        "cl_d": 2 * b * T[10],
        "cl_dd": b**2 * (T[11] - T[4]),
        "cl_ddd": -(b**3) * T[1],
        "cm_d": b**2 * (-T[4] + 2 * a * T[10]),
        "cm_dd": b**3 * (-T[16] + (a + 0.5) * T[11]),
        "cm_ddd": -2 * b**4 * T[13],
        "ch_d": -(b**2) * (T[18] + T[10] * T[12]) / pi,
        "ch_dd": b**3 * (T[19] - T[11] * T[12]) / (2 * pi),
        "ch_ddd": b**4 * T[3] / pi,
        "ch_h": -(b**2) * T[12],
        "ch_hh": b**3 * T[1],
        "ch_a": -(b**2) * T[12],
        "ch_ad": -(b**3) * (T[17] + T[12] * (0.5 - a)),
        "ch_add": -2 * b**4 * T[13],
    }


@pytest.mark.parametrize("c", [-0.4, 0.0, 0.3, 0.6, 0.8])
def test_T_functions_match_report_496(c: float) -> None:
    """T1..T20 of the library equal Report 496's closed forms (a = -1/2)."""
    T = aero.theodorsen_T(c, c)
    ref = t496(c, -0.5)
    for i in range(1, 21):
        assert T[i] == pytest.approx(ref[i], rel=1e-12, abs=1e-12), f"T{i}"


@pytest.mark.parametrize("c", [-0.2, 0.3, 0.7])
def test_T_function_integrals(c: float) -> None:
    """T4, T10, T11, T20 from their defining integrals (scipy quad):
    T4 = -2 int_c^1 sqrt(1-x^2), T10 = int_c^1 sqrt((1+x)/(1-x)),
    T11 = 2 int_c^1 (x-c) sqrt((1+x)/(1-x)), T20 = int_c^1 sqrt((1-x)/(1+x))."""
    T = aero.theodorsen_T(c, c)
    w = lambda x: math.sqrt((1 + x) / (1 - x))
    assert T[4] == pytest.approx(-2 * quad(lambda x: math.sqrt(1 - x * x), c, 1)[0], rel=1e-9)
    assert T[10] == pytest.approx(quad(w, c, 1, limit=200)[0], rel=1e-7)
    assert T[11] == pytest.approx(2 * quad(lambda x: (x - c) * w(x), c, 1, limit=200)[0], rel=1e-7)
    assert T[20] == pytest.approx(quad(lambda x: 1 / w(x), c, 1)[0], rel=1e-9)


@pytest.mark.parametrize("ratio", [0.1, 0.25, 0.35, 0.5])
def test_flap_lift_slope_is_glauert(ratio: float) -> None:
    """dcl/ddelta = 2 T10 = 2 (pi - theta_h + sin theta_h), cos(theta_h) = 1 - 2 x_h/c
    = -c (hinge c in semichords aft of midchord).  Glauert, 'The Elements of Aerofoil and
    Airscrew Theory', ch. on flaps; Abbott & von Doenhoff sec. 8.8."""
    chord = 0.3
    k = aero.flap_aero_coeffs(chord, -0.5, ratio, 0.0)
    xh = 1 - ratio
    th = math.acos(1 - 2 * xh)
    glauert = 2 * (math.pi - th + math.sin(th))
    # dL = rho cl_d U^2 delta = q c dcl -> dcl/ddelta = 2 cl_d / c
    assert 2 * k["cl_d"] / chord == pytest.approx(glauert, rel=1e-12)


def test_35_percent_flap_lift_increment() -> None:
    """35 % chord flap: thin-airfoil dcl/ddelta = 4.4401 /rad (= 0.07749 /deg), from
    Glauert's formula with theta_h = arccos(-0.3)."""
    k = aero.flap_aero_coeffs(1.0, -0.5, 0.35, 0.10)
    assert 2 * k["cl_d"] == pytest.approx(4.44009, abs=2e-5)
    assert math.radians(2 * k["cl_d"]) == pytest.approx(0.077493, abs=2e-6)


@pytest.mark.parametrize("a", [-0.5, -0.3, 0.0])
@pytest.mark.parametrize("ratio", [0.2, 0.35])
def test_no_overhang_reduces_to_report_496(a: float, ratio: float) -> None:
    """With e = c every coefficient equals Report 496 with C(k) = 1 (hinge-moment terms:
    numerical source-kernel integrals in C vs. the T-function closed forms)."""
    chord = 0.4
    got = aero.flap_aero_coeffs(chord, a, ratio, 0.0)
    ref = report496_coeffs(chord, a, ratio)
    for n, v in ref.items():
        assert got[n] == pytest.approx(v, rel=1e-7, abs=1e-12), n


def glauert_steady_dcp(x: float, c: float) -> float:
    """Steady pressure-difference coefficient (lower - upper) per unit flap deflection of a
    plain flap hinged at c (semichords), x in semichords: Glauert's Fourier solution
    A0 = (pi - th_h)/pi, An = 2 sin(n th_h)/(n pi), summed in closed form."""
    th = math.acos(-x)
    thh = math.acos(-c)
    a0 = (math.pi - thh) / math.pi
    series = math.log(abs(math.sin((th + thh) / 2) / math.sin((th - thh) / 2))) / math.pi
    return 4 * (a0 * (1 + math.cos(th)) / math.sin(th) + series)


@pytest.mark.parametrize("overhang", [0.0, 0.05, 0.10, 0.15])
def test_balanced_steady_hinge_moment_from_glauert_loading(overhang: float) -> None:
    """Steady ch_d of the balanced flap = hinge moment about c of Glauert's plain-flap
    loading integrated over the movable surface [e, 1] (sealed overhang): H = -q b^2
    int_e^1 dcp (x - c) dx per delta; also ch_a from the flat-plate loading 4 sqrt((1-x)/(1+x))
    (per alpha).  Independent of the C code's potential-kernel quadrature."""
    chord, ratio = 2.0, 0.35
    b = chord / 2
    c = 1 - 2 * ratio
    e = c - 2 * overhang
    k = aero.flap_aero_coeffs(chord, -0.5, ratio, overhang)
    f = lambda x: glauert_steady_dcp(x, c) * (x - c)
    integral = quad(f, e, c, limit=200)[0] + quad(f, c, 1, limit=200)[0] if e < c else quad(
        f, c, 1, limit=200
    )[0]
    # H = rho ch_d U^2 delta = -(1/2 rho U^2) b^2 integral delta
    assert k["ch_d"] == pytest.approx(-0.5 * b * b * integral, rel=1e-5)
    g = lambda x: 4 * math.sqrt((1 - x) / (1 + x)) * (x - c)
    assert k["ch_a"] == pytest.approx(-0.5 * b * b * quad(g, e, 1)[0], rel=1e-5)


def test_aerodynamic_balance_lowers_hinge_moment() -> None:
    """An overhang ahead of the hinge lowers |C_h delta| and |C_h alpha| monotonically
    (Abbott & von Doenhoff sec. 8.9, overhang balance) while lift and pitching moment of
    the sealed balance stay those of the plain flap."""
    prev_d, prev_a = math.inf, math.inf
    plain = aero.flap_aero_coeffs(0.5, -0.5, 0.35, 0.0)
    for oh in (0.0, 0.05, 0.10, 0.15, 0.20):
        k = aero.flap_aero_coeffs(0.5, -0.5, 0.35, oh)
        assert k["ch_d"] < 0 and k["ch_a"] < 0
        assert abs(k["ch_d"]) < prev_d and abs(k["ch_a"]) < prev_a
        prev_d, prev_a = abs(k["ch_d"]), abs(k["ch_a"])
        for n in ("cl_d", "cl_dd", "cl_ddd", "cm_d", "cm_dd", "cm_ddd"):
            assert k[n] == pytest.approx(plain[n], rel=1e-12)
    k10 = aero.flap_aero_coeffs(0.5, -0.5, 0.35, 0.10)
    assert abs(k10["ch_d"]) < 0.85 * abs(plain["ch_d"])


def test_hinge_moment_sign_convention() -> None:
    """H is positive flap (trailing edge) down: a flap deflected down is pushed back up
    (ch_d < 0), a positive angle of attack loads the flap upward (ch_a < 0), and the
    apparent mass resists a flap acceleration (ch_ddd < 0)."""
    k = aero.flap_aero_coeffs(0.3, -0.5, 0.35, 0.10)
    assert k["ch_d"] < 0 and k["ch_a"] < 0 and k["ch_ddd"] < 0
    af = aero.analytic_airfoil()
    g = aero.section_geom(0.3, -0.5, 0.35, 0.10)
    r = aero.section_loads(af, g, UT=100.0, delta=math.radians(2), soundSpeed=1e9)
    assert r["H"] < 0 and r["Fz"] > 0


@pytest.mark.parametrize("args", [(0.3, -0.5, 1.2, 0.0), (0.3, -0.5, 0.35, 0.7),
                                  (-1.0, -0.5, 0.35, 0.0), (0.3, 1.5, 0.35, 0.0)])
def test_impossible_geometry_is_reported(args: tuple[float, ...]) -> None:
    """Impossible geometry -> error naming the parameter and the allowed range."""
    with pytest.raises(aero.AeroError, match=r"must be"):
        aero.flap_aero_coeffs(*args)


# ------------------------------------------------------------- section loads


def test_symmetric_section_zero_alpha_zero_lift() -> None:
    """Symmetric analytic section, alpha = 0, no flap: no lift, no moment; pure drag
    along -y (opposite to the lead direction) for air coming at the leading edge."""
    af = aero.analytic_airfoil(cd0=0.01)
    g = aero.section_geom(0.3, -0.5)
    r = aero.section_loads(af, g, UT=150.0)
    assert r["Fz"] == pytest.approx(0.0, abs=1e-12)
    assert r["Mx"] == pytest.approx(0.0, abs=1e-12)
    assert r["Fy"] == pytest.approx(-0.5 * 1.225 * 150.0**2 * 0.3 * 0.01, rel=1e-12)


def test_lift_slope_recovered() -> None:
    """dFz/dtheta / (q c) at small angle = the lift slope times Prandtl-Glauert 1/beta."""
    slope = 5.7
    af = aero.analytic_airfoil(lift_slope=slope)
    g = aero.section_geom(0.3, -0.5)
    UT, a_snd, h = 120.0, 340.0, 1e-5
    q = 0.5 * 1.225 * UT**2
    fp = aero.section_loads(af, g, UT=UT, theta=h, soundSpeed=a_snd)["Fz"]
    fm = aero.section_loads(af, g, UT=UT, theta=-h, soundSpeed=a_snd)["Fz"]
    beta = math.sqrt(1 - (UT / a_snd) ** 2)
    assert (fp - fm) / (2 * h) / (q * 0.3) == pytest.approx(slope / beta, rel=1e-6)


def test_quarter_chord_lift_moment_about_elastic_axis() -> None:
    """Lift acts at the quarter chord: moment about an elastic axis at midchord (a = 0) is
    L b / 2 nose up."""
    af = aero.analytic_airfoil()
    g = aero.section_geom(0.3, 0.0)
    r = aero.section_loads(af, g, UT=100.0, theta=0.02, soundSpeed=1e9)
    assert r["Mx"] == pytest.approx(r["Fz"] * 0.15 * 0.5 * math.cos(0.02)
                                    + r["Fy"] * -math.sin(0.02) * 0.075, rel=1e-9)
    assert r["Mx"] > 0


def test_reverse_flow_sign() -> None:
    """Reverse flow (UT < 0): the air meets the trailing edge first, so a nose-up pitch is a
    negative incidence for that flow (force down) and drag points toward +y."""
    af = aero.analytic_airfoil(cd0=0.01)
    g = aero.section_geom(0.3, -0.5)
    fwd = aero.section_loads(af, g, UT=50.0, theta=0.05, soundSpeed=1e9)
    rev = aero.section_loads(af, g, UT=-50.0, theta=0.05, soundSpeed=1e9)
    assert fwd["Fz"] > 0 and rev["Fz"] < 0
    assert rev["Fz"] == pytest.approx(-fwd["Fz"], rel=1e-9)
    assert fwd["Fy"] < 0 and rev["Fy"] > 0
    assert abs(rev["alpha"]) > math.pi / 2


def test_flap_increment_equals_theodorsen() -> None:
    """Analytic section, alpha = 0, UP = 0: the whole lift is the Theodorsen flap
    increment rho (cl_d UT^2 delta + cl_dd UT deltaDot + cl_ddd deltaDDot)."""
    af = aero.analytic_airfoil()
    g = aero.section_geom(0.25, -0.5, 0.35, 0.10)
    k = aero.flap_aero_coeffs(0.25, -0.5, 0.35, 0.10)
    UT, d, dd, ddd = 90.0, 0.03, 2.0, -300.0
    r = aero.section_loads(af, g, UT=UT, delta=d, deltaDot=dd, deltaDDot=ddd, soundSpeed=1e12)
    ref = 1.225 * (k["cl_d"] * UT**2 * d + k["cl_dd"] * UT * dd + k["cl_ddd"] * ddd)
    assert r["Fz"] == pytest.approx(ref, rel=1e-12)
    refM = 1.225 * (k["cm_d"] * UT**2 * d + k["cm_dd"] * UT * dd + k["cm_ddd"] * ddd)
    assert r["Mx"] == pytest.approx(refM, rel=1e-12)


def test_small_velocity_guard() -> None:
    """No air speed: zero loads, no NaN."""
    af = aero.analytic_airfoil()
    g = aero.section_geom(0.3, -0.5, 0.35, 0.1)
    r = aero.section_loads(af, g, UT=0.0, UP=0.0, delta=0.1, deltaDDot=5.0)
    assert all(np.isfinite(v) for v in r.values())
    assert r["Fz"] == 0.0 and r["H"] == 0.0


def test_yawed_flow_only_drag() -> None:
    """A radial velocity component leaves the lift unchanged and scales the drag by
    U_total/U (drag along the total velocity)."""
    af = aero.analytic_airfoil(cd0=0.01)
    g = aero.section_geom(0.3, -0.5)
    a = aero.section_loads(af, g, UT=100.0, theta=0.05, soundSpeed=1e9)
    b = aero.section_loads(af, g, UT=100.0, UR=40.0, theta=0.05, soundSpeed=1e9)
    assert b["cl"] == pytest.approx(a["cl"], rel=1e-12)
    drag_a = 0.5 * 1.225 * 0.3 * 0.01 * 100.0 * 100.0
    drag_b = 0.5 * 1.225 * 0.3 * 0.01 * math.hypot(100, 40) * 100.0
    assert a["Fy"] == pytest.approx(-drag_a, rel=1e-12)
    assert b["Fy"] == pytest.approx(-drag_b, rel=1e-12)


def test_section_hinge_moment_all_terms() -> None:
    """Analytic section: H is the theodorsen.h sum of all eight terms (small angles, M ~ 0),
    with the angle of attack theta - atan(UP/UT) in the alpha term."""
    af = aero.analytic_airfoil()
    g = aero.section_geom(0.3, -0.4, 0.3, 0.05)
    k = aero.flap_aero_coeffs(0.3, -0.4, 0.3, 0.05)
    st = {"UT": 80.0, "UP": 2.0, "theta": 0.04, "thetaDot": 1.5, "thetaDDot": -40.0,
          "hDot": 0.7, "hDDot": 30.0, "delta": -0.02, "deltaDot": 3.0, "deltaDDot": 500.0}
    r = aero.section_loads(af, g, soundSpeed=1e12, **st)
    U2 = st["UT"] ** 2 + st["UP"] ** 2
    alpha = st["theta"] - math.atan2(st["UP"], st["UT"])
    ref = 1.225 * (
        k["ch_d"] * st["UT"] ** 2 * st["delta"] + k["ch_a"] * U2 * 0.5 * math.sin(2 * alpha)
        + k["ch_dd"] * st["UT"] * st["deltaDot"] + k["ch_ddd"] * st["deltaDDot"]
        - k["ch_h"] * st["UT"] * st["hDot"] - k["ch_hh"] * st["hDDot"]
        + k["ch_ad"] * st["UT"] * st["thetaDot"] + k["ch_add"] * st["thetaDDot"]
    )
    assert r["H"] == pytest.approx(ref, rel=1e-12)
    assert r["alpha"] == pytest.approx(alpha, rel=1e-14)


def theodorsen_flap_potential(x: float, c: float) -> float:
    """Report 496's non-circulatory potential of a unit flap deflection (per U b):
    (sqrt(1-x^2) arccos c - (x - c) ln N) / pi, N = |(1 - c x - sqrt(1-x^2) sqrt(1-c^2))/(x - c)|."""
    if x == c:
        return math.sqrt(1 - x * x) * math.acos(c) / math.pi
    n = abs((1 - c * x - math.sqrt(1 - x * x) * math.sqrt(1 - c * c)) / (x - c))
    return (math.sqrt(1 - x * x) * math.acos(c) - (x - c) * math.log(n)) / math.pi


@pytest.mark.parametrize("c, e", [(0.3, 0.1), (0.3, 0.25), (0.5, 0.1), (0.0, -0.3)])
def test_balance_functions_from_theodorsen_potential(c: float, e: float) -> None:
    """T28 = K[f_a](e), T29 = int_e^1 K[f_a], T23 = l T28 - T29, T22 and T26 from closed-form
    integrals: the C code's two-dimensional source-kernel quadrature reproduces Report 496's
    closed-form flap potential (integrated here with scipy in one dimension)."""
    T = aero.theodorsen_T(c, e)
    l = c - e
    p = lambda x: theodorsen_flap_potential(x, c)
    t29 = quad(p, e, c, epsrel=1e-12)[0] + quad(p, c, 1, epsrel=1e-12)[0]
    assert T[21] == pytest.approx(l, abs=1e-15)
    assert T[28] == pytest.approx(p(e), rel=1e-10)
    assert T[29] == pytest.approx(t29, rel=1e-7)
    assert T[23] == pytest.approx(l * p(e) - t29, rel=1e-6, abs=1e-9)
    assert T[22] == pytest.approx(quad(lambda x: (x - c) / math.sqrt(1 - x * x), e, 1)[0], rel=1e-9)
    assert T[26] == pytest.approx(-l * math.sqrt(1 - e * e) + quad(
        lambda x: math.sqrt(1 - x * x), e, 1)[0], rel=1e-9)
