"""Tests of the inflow models (fmu_src/rotorflap/inflow.c).

Independent references:
* momentum theory (Glauert 1926; Leishman, 'Principles of Helicopter Aerodynamics',
  2nd ed., eqs. 2.14 and 2.126): hover lambda = sqrt(CT/2); forward flight
  lambda = mu tan(alpha) + CT / (2 sqrt(mu^2 + lambda^2)), high-speed limit
  lambda_i -> CT/(2 mu);
* Drees (1949) as quoted by Leishman eq. 3.165: kx = 4/3 (1 - cos chi - 1.8 mu^2)/sin chi,
  ky = -2 mu, tan chi = mu / lambda;
* Pitt & Peters (1981), 'Theoretical prediction of dynamic-inflow derivatives',
  Vertica 5: apparent masses 128/(75 pi) and 16/(45 pi), L matrix with the mass-flow
  parameters V_T = sqrt(mu^2 + lambda^2) (thrust) and
  V = (mu^2 + lambda (lambda + lambda_i)) / V_T (moments); its hover time constant of the
  uniform state is m11 / (2 V) with V = 2 lambda.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from rotorflap_fmu import aero


@pytest.mark.parametrize("CT", [0.001, 0.005, 0.008, 0.012])
def test_hover_momentum(CT: float) -> None:
    """Hover: lambda = sqrt(CT / 2) (momentum theory)."""
    assert aero.inflow_momentum(CT, 0.0, 0.0) == pytest.approx(math.sqrt(CT / 2), rel=1e-12)
    assert aero.inflow_momentum(-CT, 0.0, 0.0) == pytest.approx(-math.sqrt(CT / 2), rel=1e-12)


@pytest.mark.parametrize("mu", [0.5, 0.8, 1.2])
def test_high_speed_limit(mu: float) -> None:
    """High mu, zero disk angle: lambda_i -> CT/(2 mu), the error is O((lambda/mu)^2)."""
    CT = 0.008
    lam = aero.inflow_momentum(CT, mu, 0.0)
    ref = CT / (2 * mu)
    assert lam == pytest.approx(ref, rel=2 * (ref / mu) ** 2 + 1e-12)


@pytest.mark.parametrize(
    "CT, mu, alpha", [(0.006, 0.05, 0.0), (0.008, 0.2, 0.05), (0.007, 0.35, -0.08),
                      (0.004, 0.1, 0.1), (0.009, 0.02, -0.02)]
)
def test_glauert_equation_satisfied(CT: float, mu: float, alpha: float) -> None:
    """The returned lambda solves Glauert's equation (alpha positive nose down)."""
    lam = aero.inflow_momentum(CT, mu, alpha)
    assert lam - mu * math.tan(alpha) - CT / (2 * math.hypot(mu, lam)) == pytest.approx(
        0.0, abs=1e-13)
    assert lam - mu * math.tan(alpha) > 0


def test_drees_coefficients() -> None:
    """Drees gradients on the induced part: lambdaC = kx lambda_i, lambdaS = ky lambda_i."""
    CT, mu, alpha = 0.007, 0.2, 0.04
    lam0, lc, ls = aero.inflow_drees(CT, mu, alpha)
    lam = aero.inflow_momentum(CT, mu, alpha)
    li = lam - mu * math.tan(alpha)
    chi = math.atan2(mu, lam)
    kx = 4 / 3 * (1 - math.cos(chi) - 1.8 * mu * mu) / math.sin(chi)
    assert lam0 == pytest.approx(lam, rel=1e-14)
    assert lc == pytest.approx(kx * li, rel=1e-12)
    assert ls == pytest.approx(-2 * mu * li, rel=1e-12)
    # more inflow aft (psi = 0) than ahead, less on the advancing side (psi = 90 deg)
    assert aero.inflow_at((lam0, lc, ls), 1.0, 0.0) > aero.inflow_at((lam0, lc, ls), 1.0, math.pi)
    assert aero.inflow_at((lam0, lc, ls), 1.0, math.pi / 2) < lam0


def test_drees_hover_uniform() -> None:
    assert aero.inflow_drees(0.006, 0.0, 0.0)[1:] == (0.0, 0.0)


def rk4(f, y0: np.ndarray, t_end: float, dt: float) -> np.ndarray:
    y = y0.copy()
    for _ in range(round(t_end / dt)):
        k1 = f(y)
        k2 = f(y + 0.5 * dt * k1)
        k3 = f(y + 0.5 * dt * k2)
        k4 = f(y + dt * k3)
        y = y + dt * (k1 + 2 * k2 + 2 * k3 + k4) / 6
    return y


@pytest.mark.parametrize("mu, alpha", [(0.0, 0.0), (0.15, 0.03), (0.3, 0.06)])
def test_pitt_peters_steady_state_is_momentum(mu: float, alpha: float) -> None:
    """Integrating the Pitt-Peters equations for a constant CT (no moments) from zero
    inflow converges to momentum theory's lambda0, and lambdaC to the steady L-matrix
    value 15 pi/64 tan(chi/2) CT / V_T."""
    CT = 0.007

    def f(y: np.ndarray) -> np.ndarray:
        return np.array(aero.pitt_peters_rates(tuple(y), CT, 0.0, 0.0, mu, alpha))

    y = rk4(f, np.array([mu * math.tan(alpha) + 0.01, 0.0, 0.0]), 60.0, 0.01)
    lam = aero.inflow_momentum(CT, mu, alpha)
    assert y[0] == pytest.approx(lam, rel=1e-8)
    chi = math.atan2(mu, lam)
    assert y[1] == pytest.approx(15 * math.pi / 64 * math.tan(chi / 2) * CT / math.hypot(mu, lam),
                                 rel=1e-6, abs=1e-12)
    assert y[2] == pytest.approx(0.0, abs=1e-12)
    assert np.allclose(f(y), 0.0, atol=1e-10)


def test_pitt_peters_hover_time_constant() -> None:
    """Hover, uniform state linearized about momentum lambda: d(dlambda)/dpsi =
    -dlambda / tau with tau = m11 / (2 V), V = 2 lambda, m11 = 128/(75 pi)
    (Pitt & Peters 1981; with Peters-HaQuang's m11 = 8/(3 pi) it would read 4/(3 pi V))."""
    CT = 0.006
    lam = math.sqrt(CT / 2)
    h = 1e-7
    rp = aero.pitt_peters_rates((lam + h, 0, 0), CT, 0, 0, 0.0, 0.0)[0]
    rm = aero.pitt_peters_rates((lam - h, 0, 0), CT, 0, 0, 0.0, 0.0)[0]
    slope = (rp - rm) / (2 * h)
    V = 2 * lam
    tau = (128 / (75 * math.pi)) / (2 * V)
    assert -1 / slope == pytest.approx(tau, rel=1e-6)


def test_pitt_peters_moment_signs_and_hover_gains() -> None:
    """Steady state in hover: lambdaS = 2 CL / V and lambdaC = -2 CM / V (L22 = 4/(1+cos 0)/V
    and L33 = -4 cos 0/(1+cos 0)/V); a roll moment with the advancing side up (CL > 0) gives
    more inflow on the advancing side, a nose-up moment more inflow in front (psi = 180)."""
    CT, CL, CM = 0.006, 2e-4, 1e-4
    lam = math.sqrt(CT / 2)

    def f(y: np.ndarray) -> np.ndarray:
        return np.array(aero.pitt_peters_rates(tuple(y), CT, CL, CM, 0.0, 0.0))

    y = rk4(f, np.array([lam, 0.0, 0.0]), 40.0, 0.01)
    V = 2 * lam  # hover: (lam (lam + lam)) / lam
    assert y[0] == pytest.approx(lam, rel=1e-9)
    assert y[2] == pytest.approx(2 * CL / V, rel=1e-7)
    assert y[1] == pytest.approx(-2 * CM / V, rel=1e-7)
    st = tuple(y)
    assert aero.inflow_at(st, 1.0, math.pi / 2) > aero.inflow_at(st, 1.0, -math.pi / 2)
    assert aero.inflow_at(st, 1.0, math.pi) > aero.inflow_at(st, 1.0, 0.0)


def test_pitt_peters_forward_flight_mass_flow() -> None:
    """Forward flight: the lateral state's rate sensitivity is -V (1 + cos chi) / (4 m22),
    V = (mu^2 + lambda (lambda + lambda_i)) / sqrt(mu^2 + lambda^2)."""
    CT, mu, alpha = 0.007, 0.3, 0.05
    lam = aero.inflow_momentum(CT, mu, alpha)
    li = lam - mu * math.tan(alpha)
    V = (mu * mu + lam * (lam + li)) / math.hypot(mu, lam)
    chi = math.atan2(mu, lam)
    h = 1e-6
    rp = aero.pitt_peters_rates((lam, 0, h), CT, 0, 0, mu, alpha)[2]
    rm = aero.pitt_peters_rates((lam, 0, -h), CT, 0, 0, mu, alpha)[2]
    m22 = 16 / (45 * math.pi)
    assert (rp - rm) / (2 * h) == pytest.approx(-V * (1 + math.cos(chi)) / (4 * m22), rel=1e-7)
