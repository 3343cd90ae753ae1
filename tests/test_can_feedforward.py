"""Impedance feed-forward of the hinge load (docs/HIL.md): the bench applies
H(t) = H0 - K_h delta_f(t) - C_h delta_f'(t) continuously, instead of a load sampled from the
measured angle, which closes the hinge stiffness through the loop delay."""

from __future__ import annotations

import math
from pathlib import Path

import control
import numpy as np
import pytest
import scipy.linalg
from can_fakes import ListBus

from harness.can.bench import Bench
from harness.can.bridge import Bridge
from harness.can.config import BenchConfig, HilConfig, SimConfig
from harness.can.dbc import Codec
from harness.can.physics import BenchPhysics
from harness.can.sim import HingeLoad, ReferenceSimulation, software_reference


def test_discretisation_without_load_impedance_is_control_c2d() -> None:
    """K_h = C_h = 0: the per-blade Van Loan exponential equals python-control's c2d (zoh), for
    the ideal and the second-order servo."""
    for bw in (0.0, 60.0):
        ph = BenchPhysics(BenchConfig(servo_bandwidth_hz=bw), 3)
        ad, bd = ph.discretise(np.zeros(3), np.zeros(3), ph.dt)
        ref = control.c2d(ph.sys_c, ph.dt, method="zoh")
        for i in range(3):
            np.testing.assert_allclose(ad[i], np.asarray(ref.A), rtol=1e-12, atol=1e-14)
            np.testing.assert_allclose(bd[i], np.asarray(ref.B), rtol=1e-10, atol=1e-14)


def test_damped_step_response_with_hinge_stiffness_and_damping() -> None:
    """Step load H0 with K_h, C_h on the ideal-servo bench (delta_a = 0): closed form of the
    damped oscillator I x'' + (c_a + C_h) x' + (k_a + K_h) x = H0, x(0) = x'(0) = 0:
    x = x_s (1 - e^(-z w t) (cos(w_d t) + z / sqrt(1 - z^2) sin(w_d t))),
    w = sqrt((k_a + K_h) / I), z = (c_a + C_h) / (2 sqrt((k_a + K_h) I))."""
    cfg = BenchConfig(physics_hz=4000)
    ph = BenchPhysics(cfg, 2)
    ph.loop_dt = 2e-3
    k_h = np.array([130.0, -40.0])
    c_h = np.array([0.15, 0.05])
    h0 = 7.5
    for i in range(2):
        ph.command(i, 0.0, h0, float(k_h[i]), float(c_h[i]))
    ktot = cfg.stiffness + k_h
    ctot = cfg.damping + c_h
    w = np.sqrt(ktot / cfg.flap_inertia)
    z = ctot / (2.0 * np.sqrt(ktot * cfg.flap_inertia))
    wd = w * np.sqrt(1.0 - z * z)
    xs = h0 / ktot
    for _ in range(100):
        ph.advance(2e-3)
        t = ph.t
        x = xs * (
            1 - np.exp(-z * w * t) * (np.cos(wd * t) + z / np.sqrt(1 - z * z) * np.sin(wd * t))
        )
        np.testing.assert_allclose(ph.flap_angle, x, rtol=0, atol=1e-10)
    np.testing.assert_allclose(ph.load(), h0 - k_h * ph.flap_angle - c_h * ph.flap_rate)


def test_bench_applies_stiffness_from_the_can_frame() -> None:
    """Static equilibrium through the DBC and the bench's checks, 2nd-order servo settled:
    k_a (delta_f - delta_a) = H0 - K_h delta_f, i.e. delta_f = (k_a delta_a + H0) / (k_a + K_h)."""
    cfg = HilConfig.model_validate(
        {"bench": {"servo_bandwidth_hz": 50.0, "damping": 0.5, "watchdog_periods": 0}}
    )
    bench = Bench(cfg, ListBus(), clock=lambda: 0.0)  # type: ignore[arg-type]
    h = Codec("HARNESS")
    bench.handle(h.encode("BENCH_CTRL", Request=1, Key=0xA5), 0.0)
    da, h0, kh, ch = 0.02, 4.0, 150.0, 0.2
    for i in range(1, 6):
        bench.handle(
            h.encode(
                f"ACT_CMD_B{i}",
                ActuatorCmd=da,
                HingeMomentCmd=h0,
                HingeStiffness=kh,
                HingeDamping=ch,
            ),
            0.0,
        )
    bench.phys.advance(2.0)
    k = cfg.bench.stiffness
    np.testing.assert_allclose(bench.phys.flap_angle, (k * da + h0) / (k + kh), atol=1e-7)


def test_load_signals_keep_the_load_at_the_reference_point(tmp_path: Path) -> None:
    """The harness rounds K_h, C_h to the DBC resolution (and clips them to its range) and forms
    the offset with the values it sends: at (delta_ref, rate_ref) the bench's load is the
    simulation's H_cmd to the offset's resolution (0.001 N m), whatever K_h and C_h were."""
    cfg = HilConfig()
    br = Bridge(cfg, sim=ReferenceSimulation(cfg.sim), out_dir=tmp_path)
    nb = 5
    load = HingeLoad(
        moment=np.array([5.0, -3.0, 12.0, 0.0, 1.0]),
        stiffness=np.array([123.456, 250.0, -17.77, 0.0, 88.0]),  # 250 is above the DBC's 200
        damping=np.array([0.1234, 0.1, 0.4, 0.0, -0.3]),  # 0.4 and -0.3 beyond +-0.25
        delta_ref=np.array([0.1, -0.05, 0.02, 0.0, 0.2]),
        rate_ref=np.array([3.0, -10.0, 1.0, 0.0, 5.0]),
    )
    tx, rx = Codec("HARNESS"), Codec("BENCH")
    for i in range(nb):
        h0, k, c = br.load_signals(i, load)
        res = rx.check(
            tx.encode(
                f"ACT_CMD_B{i + 1}",
                ActuatorCmd=0.0,
                HingeMomentCmd=h0,
                HingeStiffness=k,
                HingeDamping=c,
            )
        )
        assert res.accepted
        s = res.signals
        applied = (
            s["HingeMomentCmd"]
            - s["HingeStiffness"] * load.delta_ref[i]
            - s["HingeDamping"] * load.rate_ref[i]
        )
        assert applied == pytest.approx(load.moment[i], abs=6e-4), i
    assert br.detected["command_clipped"] == 3


def test_mean_of_two_linear_loads() -> None:
    """HingeLoad.mean is the pointwise mean of the two linear functions (an identity)."""
    rng = np.random.default_rng(3)
    a, b = (HingeLoad(*rng.normal(size=(5, 4))) for _ in range(2))
    m = HingeLoad.mean(a, b)
    for _ in range(5):
        d, r = rng.normal(size=4), rng.normal(size=4)
        np.testing.assert_allclose(m.at(d, r), 0.5 * (a.at(d, r) + b.at(d, r)), atol=1e-12)


def _closed_loop(
    feed_forward: bool, revolutions: float
) -> tuple[np.ndarray, np.ndarray, HilConfig]:
    """The bridge's lock-step loop without the bus: the simulation side sees the flap angle at
    the start of each period (the bench's feedback of the previous command)."""
    cfg = HilConfig.model_validate(
        {"sim": {"hinge_stiffness": 100.0, "hinge_mean": 1.0, "feed_forward": feed_forward}}
    )
    sim = ReferenceSimulation(cfg.sim)
    ph = BenchPhysics(cfg.bench, 5)
    ph.loop_dt = cfg.period
    n = round(revolutions * 2 * math.pi / cfg.sim.omega / cfg.period)
    out = np.zeros((n, 5))
    meas = np.zeros(5)
    for k in range(n):
        cmd, load = sim.step(cfg.period, meas)
        for i in range(5):
            ph.command(i, float(cmd[i]), float(load.offset()[i]), float(load.stiffness[i]), 0.0)
        ph.advance(cfg.period)
        meas = ph.flap_angle
        out[k] = meas
        if np.abs(meas).max() > 1.0:  # diverged: stop
            return out[: k + 1], (np.arange(k + 1) + 1) * cfg.period, cfg
    return out, (np.arange(n) + 1) * cfg.period, cfg


def _sampled_loop_spectral_radius(k_h: float, cfg: HilConfig) -> float:
    """One period of the sampled loop with a constant stiffness k_h on the angle measured at the
    start of the period: x+ = (Phi - Gamma k_h e1^T) x, Phi, Gamma of the flap ODE over T
    (Van Loan exponential)."""
    b = cfg.bench
    a = np.array([[0.0, 1.0], [-b.stiffness / b.flap_inertia, -b.damping / b.flap_inertia]])
    m = np.zeros((3, 3))
    m[:2, :2] = a
    m[1, 2] = 1.0 / b.flap_inertia
    e = scipy.linalg.expm(m * cfg.period)
    phi, gam = e[:2, :2], e[:2, 2:]
    return float(np.abs(np.linalg.eigvals(phi - gam @ np.array([[k_h, 0.0]]))).max())


def test_feed_forward_stabilises_a_delayed_stiff_hinge_load() -> None:
    """Hinge stiffness q(psi) k_h, k_h = 100 N m/rad (about the rotor's aerodynamic + centrifugal
    value), Table 3 actuator (c_a = 0.0068 N m s/rad), 500 Hz.  Sampled from the measured
    angle it is a stiffness delayed by about T/2: negative damping k_h T / 2 = 0.1 N m s/rad
    >> c_a, and the one-period map of the loop has an eigenvalue outside the unit circle (even
    for the smallest q k_h = 54 N m/rad over the revolution).  The bench that applies K_h
    itself follows the all-software ODE (scipy DOP853, harness.can.sim.software_reference)."""
    cfg = HilConfig.model_validate({"sim": {"hinge_stiffness": 100.0}})
    q_min = ((0.75 - 0.2) / 0.75) ** 2
    assert _sampled_loop_spectral_radius(q_min * 100.0, cfg) > 1.0
    assert _sampled_loop_spectral_radius(0.0, cfg) < 1.0
    plain, _, _ = _closed_loop(False, 3.0)
    assert np.abs(plain).max() > 0.5  # diverged (the loop reached the 0.6 rad feedback range)
    ff, t, cfg = _closed_loop(True, 3.0)
    assert len(ff) == len(t) and np.abs(ff).max() < 0.1
    ref = software_reference(cfg.sim, cfg.bench, t)
    err = np.degrees(np.abs(ff - ref)).max()
    assert err < 0.1, err
    assert np.degrees(np.abs(ref)).max() > 1.0


def test_reference_side_without_stiffness_is_unchanged_by_feed_forward() -> None:
    """k_h = 0: the feed-forward load is the prescribed q(psi) H0 with K_h = C_h = 0."""
    sc = SimConfig(hinge_stiffness=0.0)
    sim = ReferenceSimulation(sc)
    _, load = sim.step(2e-3, np.full(5, 0.05))
    assert np.all(load.stiffness == 0.0) and np.all(load.damping == 0.0)
    np.testing.assert_allclose(load.offset(), sim.dynamic_pressure(1e-3) * sc.hinge_mean)
