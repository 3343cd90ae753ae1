"""RotorFlap.fmu aerodynamics and rotor dynamics against closed forms, run through fmpy.

Independent answers (each test names its own):
- hover blade-element/momentum thrust (Johnson, Helicopter Theory, 1980, ch. 2, secs. 2.4-2.6);
- first-harmonic flapping of an articulated blade in forward flight (Johnson, Helicopter
  Theory, sec. 5.4: uniform inflow, hinge offset 0, nu = 1), cross-checked by a numerical
  multi-harmonic balance of the same rigid-flap ODE (`_flap_harmonic_balance`);
- the fixed-frame filtering of identical blades: only multiples of Nb/rev reach the hub
  (Johnson, Helicopter Theory, sec. 10.1; Bramwell, Helicopter Dynamics, sec. 9.2).

Compressibility: the analytic section applies Prandtl-Glauert (docs/AERODYNAMICS.md), which
the incompressible closed forms do not have; the closed-form tests run the rotor slowly
(rotor.omega = 10 rad/s, air.speedOfSound = 2000 m/s: tip Mach 0.026, 1/beta - 1 < 4e-4) --
every quantity compared is nondimensional, so only the Mach number changes.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from rotor_sim import REV, RotorSim

NB = 5
SLOW = {"rotor.omega": 10.0, "air.speedOfSound": 2000.0}
LINEAR_AERO = {"aero.model": 1, "aero.liftSlope": 5.73, "aero.cd0": 0.0, "aero.cd2": 0.0,
               "aero.tipLoss": 1.0, "inflow.model": 1}


# --------------------------------------------------------------------------------------------
# 1. hover thrust: blade element + momentum
def _bem_hover_ct(theta0: float, twist: float, e: float, sigma: float, a: float) -> tuple[
        float, float]:
    """CT = (sigma a / 2) int_e^1 (theta(r) r^2 - lambda r) dr with lambda = sqrt(CT/2) and
    theta(r) = theta0 + twist (r - e)/(1 - e) (Johnson ch. 2): a quadratic in lambda."""
    # int_e^1 theta r^2 dr in closed form
    k = twist / (1.0 - e)
    a_int = theta0 * (1.0 - e**3) / 3.0 + k * ((1.0 - e**4) / 4.0 - e * (1.0 - e**3) / 3.0)
    b_int = (1.0 - e**2) / 2.0
    c = 0.5 * sigma * a
    # 2 lambda^2 = c (A - lambda B)
    lam = (-c * b_int + math.sqrt((c * b_int) ** 2 + 8.0 * c * a_int)) / 4.0
    return 2.0 * lam * lam, lam


@pytest.mark.parametrize("collective_deg", [10.0, 16.0])
def test_hover_thrust_matches_blade_element_momentum(collective_deg: float) -> None:
    """Hover, rigid blade (blade.nModes = 0), no flap, uniform momentum inflow, linear lift,
    no drag, no tip loss: rotor.CT against the blade-element/momentum closed form of Johnson,
    Helicopter Theory, ch. 2 (CT = sigma a/2 int_e^1 (theta r^2 - lambda r) dr, lambda =
    sqrt(CT/2)), default MD-900 geometry (-10 deg twist, root offset 0.05 R), within 1 %.
    Measured: +0.29 % at 10 deg, +0.25 % at 16 deg (the FMU keeps the exact inflow angle and
    cl = a sin(alpha) cos(alpha), which the closed form linearizes); the inflow also matches
    momentum theory, lambda = sqrt(CT/2)."""
    theta0 = math.radians(collective_deg)
    params = {**SLOW, **LINEAR_AERO, "blade.nModes": 0, "flap.enabled": False,
              "control.collective": theta0}
    with RotorSim(params) as sim:
        sim.initialize()
        rev = 2.0 * math.pi / sim.get("rotor.omega")
        res = sim.run(6 * rev, rev / 36, ["rotor.CT", "inflow.lambda0"])
        sigma = sim.get("rotor.solidity")
        e = sim.get("blade.root.offset") / sim.get("rotor.radius")
        twist = sim.get("rotor.twist")
    ct_ref, lam_ref = _bem_hover_ct(theta0, twist, e, sigma, 5.73)
    ct = float(np.mean(res["rotor.CT"][-36:]))
    assert np.ptp(res["rotor.CT"][-36:]) < 1e-6 * ct  # steady (axisymmetric) state reached
    assert abs(ct / ct_ref - 1.0) < 0.01, (ct, ct_ref)
    lam = float(res["inflow.lambda0"][-1])
    assert abs(lam / math.sqrt(ct / 2.0) - 1.0) < 1e-3, (lam, math.sqrt(ct / 2.0))
    assert abs(lam / lam_ref - 1.0) < 0.01


# --------------------------------------------------------------------------------------------
# 2. articulated-blade flapping in forward flight
R = 5.1816
CHORD = 0.02   # m: narrow, see the docstring (apparent mass)
MASS = 0.27    # kg/m: Lock number about 8 with the narrow chord


def _johnson_flapping(mu: float, theta0: float, lam: float, gamma: float) -> tuple[
        float, float, float]:
    """Johnson, Helicopter Theory, sec. 5.4, hub-plane flapping of an articulated blade with
    hinge offset 0 (nu = 1), uniform inflow lambda (total, positive down), no twist, no
    cyclic: beta0 = gamma [theta0 (1 + mu^2)/8 - lambda/6],
    beta1c = -(8/3) mu (theta0 - 3/4 lambda) / (1 - mu^2/2),
    beta1s = -(4/3) mu beta0 / (1 + mu^2/2)."""
    b0 = gamma * (theta0 * (1.0 + mu * mu) / 8.0 - lam / 6.0)
    b1c = -(8.0 / 3.0) * mu * (theta0 - 0.75 * lam) / (1.0 - 0.5 * mu * mu)
    b1s = -(4.0 / 3.0) * mu * b0 / (1.0 + 0.5 * mu * mu)
    return b0, b1c, b1s


def _flap_harmonic_balance(mu: float, theta0: float, lam: float, gamma: float,
                           n_harm: int, n_psi: int = 256) -> tuple[float, float, float]:
    """Periodic solution of the rigid-flap ODE behind the closed form (hinge at the axis,
    nu = 1, quasi-steady linear lift, small angles, ' = d/dpsi):
      beta'' + gamma/8 (1 + 4/3 mu s) beta' + (1 + gamma (mu c/6 + mu^2 s c/4)) beta
        = gamma (theta0 (1/8 + mu s/3 + mu^2 s^2/4) - lambda (1/6 + mu s/4)),
    s = sin(psi), c = cos(psi) (the moment int_0^1 r (uT^2 theta - uT uP)/2 dr with
    uT = r + mu s, uP = lambda + r beta' + mu beta c), by collocation with n_harm harmonics.
    n_harm = 1 reproduces the closed form; larger n_harm gives the exact periodic answer."""
    psi = 2.0 * np.pi * np.arange(n_psi) / n_psi
    s, c = np.sin(psi), np.cos(psi)
    cols, d1, d2 = [np.ones(n_psi)], [np.zeros(n_psi)], [np.zeros(n_psi)]
    for n in range(1, n_harm + 1):
        cols += [np.cos(n * psi), np.sin(n * psi)]
        d1 += [-n * np.sin(n * psi), n * np.cos(n * psi)]
        d2 += [-n * n * np.cos(n * psi), -n * n * np.sin(n * psi)]
    b, b1, b2 = np.array(cols).T, np.array(d1).T, np.array(d2).T
    lhs = (b2 + (gamma / 8.0) * (1.0 + 4.0 / 3.0 * mu * s)[:, None] * b1
           + (1.0 + gamma * (mu * c / 6.0 + mu * mu * s * c / 4.0))[:, None] * b)
    rhs = gamma * (theta0 * (1 / 8 + mu * s / 3 + mu * mu * s * s / 4) - lam * (1 / 6 + mu * s / 4))
    if n_harm == 1:  # Galerkin projection on 1, cos, sin: the classical first-harmonic balance
        w = np.array([np.ones(n_psi), c, s])
        x = np.linalg.solve(w @ lhs, w @ rhs)
    else:
        x = np.linalg.lstsq(lhs, rhs, rcond=None)[0]
    return float(x[0]), float(x[1]), float(x[2])


def _momentum_inflow(ct: float, mu: float, alpha: float) -> float:
    """Glauert: lambda = mu tan(alpha) + CT / (2 sqrt(mu^2 + lambda^2)) (Johnson sec. 4.1)."""
    lam = mu * math.tan(alpha) + math.sqrt(ct / 2.0)
    for _ in range(200):
        lam_new = mu * math.tan(alpha) + ct / (2.0 * math.hypot(mu, lam))
        if abs(lam_new - lam) < 1e-14:
            break
        lam = 0.5 * (lam + lam_new)
    return lam


def _stiff_blade_csv(path: Path) -> Path:
    path.write_text(
        "# uniform, practically rigid blade for the flapping closed form\n"
        "r,mass,EI_flap,EI_lag,GJ,EA,I_polar,cg_offset\n"
        f"0.0,{MASS},1e8,1e9,1e7,1e10,0.01,0.0\n"
        f"{R},{MASS},1e8,1e9,1e7,1e10,0.01,0.0\n"
    )
    return path


def test_flapping_harmonic_balance_reproduces_closed_form() -> None:
    """The first-harmonic Galerkin balance of the rigid-flap ODE is Johnson's closed form
    (sec. 5.4) exactly: guards the transcription of both."""
    for mu in (0.1, 0.2, 0.3):
        cf = _johnson_flapping(mu, 0.09, 0.02, 8.0)
        hb = _flap_harmonic_balance(mu, 0.09, 0.02, 8.0, n_harm=1)
        assert np.allclose(cf, hb, rtol=1e-10, atol=1e-13), (mu, cf, hb)


@pytest.mark.parametrize("mu,shaft_deg", [(0.1, 1.1), (0.2, 4.9), (0.3, 8.8)])
def test_articulated_flapping_matches_johnson_closed_form(tmp_path: Path, mu: float,
                                                          shaft_deg: float) -> None:
    """Articulated rigid blade (hinge at the rotation axis, no springs in flap, nu = 1),
    uniform momentum inflow, linear lift, no twist, no cyclic, collective 5 deg, Table 4 shaft
    angles: trim.flapping1c / trim.flapping1s (blade-1 tip flapping harmonics, beta =
    w_tip/(R - e)) and the coning against Johnson, Helicopter Theory, sec. 5.4 (hub plane,
    e = 0, nu = 1), within 5 %, with lambda from Glauert momentum at the FMU's mean CT (so the
    sign of mu tan(alpha) is checked too), and against the exact periodic solution of the
    same ODE (16-harmonic balance) within 3 %.

    Set-up choices, each removing an effect the closed form does not have:
    - lag and pitch held by stiff root springs (1e9 N m/rad): with a hinge at the axis the
      rigid lag mode would otherwise be the first (zero-frequency) mode;
    - narrow chord (c = 0.02 m, Lock number 8 with m = 0.27 kg/m): the FMU's apparent-mass
      lift (pi rho b^2 h'') adds pi rho c^2/(4 m) to the flap inertia, which detunes nu = 1
      relative to the aerodynamic damping gamma/8 by 2 pi c/(3 a R) (1.8 % at the MD-900
      chord) and rotates the flapping vector: beta1s then differs by 13 % (measured at
      c = 0.0492 R; the harmonic balance with the added inertia reproduces that within
      0.3 %). At c = 0.02 m the rotation is 0.14 %;
    - low collective: the FMU keeps the exact inflow angle and cl = a sin(a) cos(a).
    Measured (FMU/closed form - 1, mu = 0.1, 0.2, 0.3): beta1c +1.0, +1.2, +2.6 %; beta1s
    +0.2, +1.5, +3.8 %; beta0 -0.6, -0.6, -1.2 %. The closed form itself drops the higher
    harmonics and so underestimates beta1s by 3.6 % at mu = 0.3 (harmonic balance); against
    the latter the FMU is within 2.1 % (beta1c, the exact inflow angle) and 0.2 % (beta1s)."""
    csv = _stiff_blade_csv(tmp_path / "stiff_blade.csv")
    theta0 = math.radians(5.0)
    alpha = math.radians(shaft_deg)
    params = {
        **SLOW, **LINEAR_AERO,
        "blade.propertiesFile": str(csv), "blade.root.type": 1, "blade.root.offset": 0.0,
        "blade.root.flapSpring": 0.0, "blade.root.lagSpring": 1e9,
        "blade.root.torsionSpring": 1e9, "blade.root.lagDamping": 0.0,
        "blade.structuralDamping": 0.0, "blade.nModes": 1, "flap.enabled": False,
        "rotor.chord": CHORD, "rotor.twist": 0.0, "control.collective": theta0,
        "flight.advanceRatio": mu, "flight.shaftAngle": alpha,
    }
    with RotorSim(params) as sim:
        sim.initialize()
        omega = sim.get("rotor.omega")
        rev = 2.0 * math.pi / omega
        # the one retained mode is the rigid flap mode at 1/rev
        assert sim.get("blade.modeType[1]") == 1
        assert abs(sim.get("blade.naturalFrequency[1]") / omega - 1.0) < 1e-4
        res = sim.run(15 * rev, rev / 36, ["rotor.CT", "blade.tipFlap", "rotor.azimuth"])
        b1c, b1s = sim.get("trim.flapping1c"), sim.get("trim.flapping1s")
    gamma = 1.225 * 5.73 * CHORD * R**4 / (MASS * R**3 / 3.0)  # Lock number, e = 0
    last = slice(-36, None)
    ct = float(np.mean(res["rotor.CT"][last]))
    lam = _momentum_inflow(ct, mu, alpha)
    beta = res["blade.tipFlap"][last] / R
    psi = res["rotor.azimuth"][last]
    # own harmonic fit of the tip flapping (independent of the FMU's revolution bookkeeping)
    fit = np.linalg.lstsq(np.column_stack([np.ones_like(psi), np.cos(psi), np.sin(psi)]), beta,
                          rcond=None)[0]
    assert abs(fit[1] - b1c) < 1e-3 * abs(b1c) and abs(fit[2] - b1s) < 1e-3 * abs(b1c)
    cf = _johnson_flapping(mu, theta0, lam, gamma)
    hb = _flap_harmonic_balance(mu, theta0, lam, gamma, n_harm=16)
    fmu = (float(fit[0]), b1c, b1s)
    for name, got, ref, exact in zip(("beta0", "beta1c", "beta1s"), fmu, cf, hb):
        assert abs(got / ref - 1.0) < 0.05, (name, got, ref)
        assert abs(got / exact - 1.0) < 0.03, (name, got, exact)


# --------------------------------------------------------------------------------------------
# 3. identical blades: only Nb/rev harmonics in the fixed frame
HUB = [f"hub.force[{i}]" for i in (1, 2, 3)] + [f"hub.moment[{i}]" for i in (1, 2, 3)]


def test_hub_loads_carry_only_multiples_of_nb_per_rev() -> None:
    """MD-900 defaults (elastic blades, coupled flaps, Pitt-Peters inflow), mu = 0.2, Table 4
    shaft angle 4.9 deg, fixed controls near trim: at the periodic steady state every
    harmonic of hub.force[1..3] and hub.moment[1..3] that is not a multiple of Nb = 5 is below
    1e-3 of the 5/rev amplitude (identical blades: the fixed frame filters all other
    harmonics; Johnson, Helicopter Theory, sec. 10.1; Bramwell, Helicopter Dynamics,
    sec. 9.2). A transient (or any blade asymmetry) carries every harmonic, which is what
    the first revolutions show (checked, so the test can fail).

    Sampling: 90 points per revolution, a multiple of Nb, so that the sampled sequence of an
    Nb-periodic signal is exactly periodic and aliasing folds 5k/rev content only onto 5k/rev.
    (With 72 points per revolution the hub loads' broadband content above 36/rev, 1-2 % of
    the 5/rev amplitude, folds onto non-multiples of 5; docs/TRIM.md.) The blades get extra
    damping (structural 3 %, lag damper 4000 N m s/rad) so the lightly damped lag transient
    is gone within 45 revolutions (the symmetry property does not depend on damping).
    Measured: largest non-5k harmonic / 5/rev amplitude 3e-8 to 5e-8 (forces), 1e-8
    (roll, pitch), 1.8e-6 (yaw, the lag-dominated load); the first revolution: 4 to 11."""
    nc = 90
    n_rev = 45
    params = {
        "flight.advanceRatio": 0.2, "flight.shaftAngle": math.radians(4.9),
        "control.collective": math.radians(15.7), "control.lateralCyclic": math.radians(1.6),
        "control.longitudinalCyclic": math.radians(-3.7),
        "blade.structuralDamping": 0.03, "blade.root.lagDamping": 4000.0,
    }
    with RotorSim(params) as sim:
        sim.initialize()
        assert sim.get("rotor.Nb") == NB
        res = sim.run(n_rev * REV, REV / nc, HUB)

    def worst_ratio(y: np.ndarray) -> tuple[float, float]:
        amp = np.abs(np.fft.rfft(y)) / len(y) * 2.0
        k = np.arange(len(amp))
        n_per_rev = k * nc / len(y)  # harmonic order of each bin
        five = amp[np.isclose(n_per_rev, 5.0)][0]
        other = amp[(k > 0) & (k < len(y) // 2) & ~np.isclose(np.mod(n_per_rev, NB), 0.0)]
        return float(other.max() / five), float(five)

    for name in HUB:
        first, _ = worst_ratio(res[name][:nc])
        assert first > 1e-2, (name, first)  # the start-up transient is not Nb-periodic
        ratio, a5 = worst_ratio(res[name][-2 * nc:])  # last two revolutions
        assert a5 > 1.0, (name, a5)  # a real 5/rev load (N or N m)
        assert ratio < 1e-3, (name, ratio)
