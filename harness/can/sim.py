"""The simulation side of the HIL loop: something that, once per loop period, takes the
measured flap angles and returns the actuator commands and the hinge-moment loads.

The load of a period is a ``HingeLoad``: the linearised hinge moment
H(delta, delta') = H_cmd - K_h (delta - delta_ref) - C_h (delta' - delta'_ref), which the bench applies
continuously within the period (impedance feed-forward, docs/HIL.md).  Closing the hinge
stiffness K_h through the sampled loop instead (a plain H_cmd computed from the measured angle)
makes it a delayed stiffness, i.e. negative damping of about K_h times the loop delay, which
for the rotor's aerodynamic + centrifugal K_h (~100 N m/rad) exceeds every damping in the loop.

* ``ReferenceSimulation``: the Fig. 5 actuator input (delta_a = A cos(4 psi - 240 deg) per blade)
  and a prescribed hinge moment H_i = q_i(psi) (H0 - k_h delta_f,i) with the dynamic-pressure
  factor q_i = ((x + mu sin psi_i) / x)^2 of the flap station x = r/R at advance ratio mu.  It is a
  surrogate of the rotor (no blade motion), chosen so that the closed loop (H depends on the
  flap angle) can be compared with ``software_reference``, the all-software solution of the
  same flap/actuator ODE with a continuous input.  With feed-forward it sends K_h = q_i k_h,
  C_h = 0; without, H_i of the measured angle (the sampled, delayed stiffness).
* ``FmuSimulation``: RotorFlap.fmu in hardware-in-the-loop mode (flap.model = 3): measured delta_f
  into flap.deflectionInput[i]; flap.hingeMoment[i] (aero + inertial, without the actuator
  spring/damper), flap.hingeStiffness[i], flap.hingeDamping[i] and the angle and rate they were
  evaluated at (flap.deflection[i], flap.rate[i]) out; commands from the same Fig. 5 generator.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Protocol

import numpy as np
from scipy.integrate import solve_ivp

from .config import BenchConfig, SimConfig


@dataclass
class HingeLoad:
    """Linearised hinge moment per blade: H = moment - stiffness (delta - delta_ref)
    - damping (delta' - rate_ref); stiffness = -dH/d(delta), damping = -dH/d(delta')."""

    moment: np.ndarray
    stiffness: np.ndarray
    damping: np.ndarray
    delta_ref: np.ndarray
    rate_ref: np.ndarray

    @classmethod
    def constant(cls, moment: np.ndarray) -> HingeLoad:
        """A load that does not depend on the flap motion (K_h = C_h = 0)."""
        m = np.asarray(moment, dtype=float)
        z = np.zeros_like(m)
        return cls(m, z, z.copy(), z.copy(), z.copy())

    def offset(self) -> np.ndarray:
        """The load at delta = 0, delta' = 0: moment + stiffness delta_ref + damping rate_ref."""
        return self.moment + self.stiffness * self.delta_ref + self.damping * self.rate_ref

    def at(self, delta: np.ndarray, rate: np.ndarray) -> np.ndarray:
        return (
            self.moment
            - self.stiffness * (np.asarray(delta) - self.delta_ref)
            - self.damping * (np.asarray(rate) - self.rate_ref)
        )

    @staticmethod
    def mean(a: HingeLoad, b: HingeLoad) -> HingeLoad:
        """The average of two linear loads (e.g. the start and end of a period: the midpoint
        value to second order), expressed about the mean reference point."""
        dr, rr = 0.5 * (a.delta_ref + b.delta_ref), 0.5 * (a.rate_ref + b.rate_ref)
        k, c = 0.5 * (a.stiffness + b.stiffness), 0.5 * (a.damping + b.damping)
        off = 0.5 * (a.offset() + b.offset())
        return HingeLoad(off - k * dr - c * rr, k, c, dr, rr)


class SimulationSide(Protocol):
    n_blades: int
    t: float

    def step(
        self, dt: float, measured_delta: np.ndarray
    ) -> tuple[np.ndarray, HingeLoad | np.ndarray]:
        """Advance by dt with the measured flap angles; return (delta_a commands, hinge load) to
        apply during the next period.  A plain array is a load with K_h = C_h = 0."""
        ...

    def azimuth(self) -> float: ...

    def close(self) -> None: ...


class Fig5Input:
    def __init__(self, cfg: SimConfig, n_blades: int = 5) -> None:
        self.cfg = cfg
        self.nb = n_blades
        self.offsets = 2.0 * math.pi * np.arange(n_blades) / n_blades

    def psi(self, t: float) -> np.ndarray:
        return self.cfg.omega * t + self.offsets

    def delta_a(self, t: float) -> np.ndarray:
        c = self.cfg
        return math.radians(c.amplitude_deg) * np.cos(
            c.harmonic * self.psi(t) - math.radians(c.phase_deg)
        )

    def delta_a_rate(self, t: float) -> np.ndarray:
        c = self.cfg
        return (
            -math.radians(c.amplitude_deg)
            * c.harmonic
            * c.omega
            * np.sin(c.harmonic * self.psi(t) - math.radians(c.phase_deg))
        )


class ReferenceSimulation:
    def __init__(self, cfg: SimConfig, n_blades: int = 5) -> None:
        self.cfg = cfg
        self.n_blades = n_blades
        self.inp = Fig5Input(cfg, n_blades)
        self.t = 0.0

    def dynamic_pressure(self, t: float) -> np.ndarray:
        x = self.cfg.hinge_station
        return ((x + self.cfg.advance_ratio * np.sin(self.inp.psi(t))) / x) ** 2

    def hinge_moment(self, t: float, delta_f: np.ndarray) -> np.ndarray:
        return self.dynamic_pressure(t) * (self.cfg.hinge_mean - self.cfg.hinge_stiffness * delta_f)

    def commands_at(self, t: float, dt: float) -> np.ndarray:
        ts = t + 0.5 * dt if self.cfg.command_sampling == "midpoint" else t
        return self.inp.delta_a(ts)

    def step(self, dt: float, measured_delta: np.ndarray) -> tuple[np.ndarray, HingeLoad]:
        cmd = self.commands_at(self.t, dt)
        if self.cfg.feed_forward:
            # q sampled like the commands; the stiffness q k_h is applied by the bench
            ts = self.t + 0.5 * dt if self.cfg.command_sampling == "midpoint" else self.t
            q = self.dynamic_pressure(ts)
            z = np.zeros(self.n_blades)
            load = HingeLoad(q * self.cfg.hinge_mean, q * self.cfg.hinge_stiffness, z, z, z)
        else:
            # the sampled load of the measured angle: the stiffness closed through the loop
            load = HingeLoad.constant(
                self.hinge_moment(self.t, np.asarray(measured_delta, dtype=float))
            )
        self.t += dt
        return cmd, load

    def azimuth(self) -> float:
        return (self.cfg.omega * self.t) % (2.0 * math.pi)

    def close(self) -> None:
        pass


def software_reference(
    sim: SimConfig, bench: BenchConfig, t_eval: np.ndarray, n_blades: int = 5
) -> np.ndarray:
    """All-software solution: I_f dd + c_a (d - d_a') + k_a (d - d_a) = H(psi, d), continuous
    delta_a(t), zero initial state; returns delta_f[len(t_eval), n_blades]."""
    ref = ReferenceSimulation(sim, n_blades)
    k, c, inertia = bench.stiffness, bench.damping, bench.flap_inertia

    def rhs(t: float, y: np.ndarray) -> np.ndarray:
        d, v = y[:n_blades], y[n_blades:]
        da, dda = ref.inp.delta_a(t), ref.inp.delta_a_rate(t)
        acc = (ref.hinge_moment(t, d) - c * (v - dda) - k * (d - da)) / inertia
        return np.concatenate([v, acc])

    sol = solve_ivp(
        rhs,
        (0.0, float(t_eval[-1])),
        np.zeros(2 * n_blades),
        t_eval=t_eval,
        method="DOP853",
        rtol=1e-10,
        atol=1e-12,
        max_step=1e-3,
    )
    if not sol.success:
        raise RuntimeError(sol.message)
    return sol.y[:n_blades].T


class FmuSimulation:
    """RotorFlap.fmu in HIL mode (flap.model = 3) through fmpy."""

    def __init__(
        self, cfg: SimConfig, dt: float, fmu_path: str | Path | None = None, n_blades: int = 5
    ) -> None:
        from fmpy import extract, read_model_description
        from fmpy.fmi2 import FMU2Slave

        path = Path(fmu_path or cfg.fmu or default_fmu_path())
        if not path.is_file():
            raise FileNotFoundError(f"RotorFlap.fmu not found: {path}")
        self.cfg = cfg
        self.inp = Fig5Input(cfg, n_blades)
        self.n_blades = n_blades
        md = read_model_description(str(path))
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        self.unzip = extract(str(path))
        self.fmu = FMU2Slave(
            guid=md.guid,
            unzipDirectory=self.unzip,
            modelIdentifier=md.coSimulation.modelIdentifier,
            instanceName="rotor_hil",
        )
        self.fmu.instantiate()
        self.fmu.setupExperiment(startTime=0.0)
        # parameters before initialization (FMI 2.0: allowed in the instantiated state)
        self.fmu.setInteger([self.vr["flap.model"]], [3])
        if "flight.advanceRatio" in self.vr:
            self.fmu.setReal([self.vr["flight.advanceRatio"]], [cfg.advance_ratio])
        if "rotor.omega" in self.vr:
            self.fmu.setReal([self.vr["rotor.omega"]], [cfg.omega])
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()
        self.vr_in = [self.vr[f"flap.deflectionInput[{i + 1}]"] for i in range(n_blades)]
        self.vr_h = [self.vr[f"flap.hingeMoment[{i + 1}]"] for i in range(n_blades)]
        names = ("flap.hingeStiffness", "flap.hingeDamping", "flap.deflection", "flap.rate")
        # feed-forward needs the FMU's local slopes and the point they were evaluated at
        self.has_impedance = all(f"{n}[{i + 1}]" in self.vr for n in names for i in range(n_blades))
        self.vr_imp = (
            [self.vr[f"{n}[{i + 1}]"] for n in names for i in range(n_blades)]
            if self.has_impedance
            else []
        )
        if cfg.feed_forward and not self.has_impedance:
            raise ValueError(
                "sim.feed_forward = true needs flap.hingeStiffness/hingeDamping in the FMU; "
                "rebuild RotorFlap.fmu or set sim.feed_forward = false"
            )
        # the load at the start time (outputs are defined after initialization): the first
        # period's midpoint value needs it
        self.prev_load: HingeLoad | None = self.load_now()
        self.vr_act = [
            self.vr[f"actuator.input[{i + 1}]"]
            for i in range(n_blades)
            if f"actuator.input[{i + 1}]" in self.vr
        ]
        self.t = 0.0
        self.dt = dt

    def flap_inertia(self) -> float:
        return float(self.fmu.getReal([self.vr["flap.inertia"]])[0])

    def load_now(self) -> HingeLoad:
        """The FMU's hinge load at its current time, linearised about the flap angle and rate it
        used (flap.deflection, flap.rate: the measured input extrapolated to this time)."""
        h = np.array(self.fmu.getReal(self.vr_h))
        if not self.has_impedance:
            return HingeLoad.constant(h)
        v = np.array(self.fmu.getReal(self.vr_imp)).reshape(4, self.n_blades)
        return HingeLoad(h, v[0], v[1], v[2], v[3])

    def step(self, dt: float, measured_delta: np.ndarray) -> tuple[np.ndarray, HingeLoad]:
        ts = self.t + 0.5 * dt if self.cfg.command_sampling == "midpoint" else self.t
        cmd = self.inp.delta_a(ts)
        self.fmu.setReal(self.vr_in, [float(x) for x in measured_delta])
        if len(self.vr_act) == self.n_blades:
            self.fmu.setReal(self.vr_act, [float(x) for x in cmd])
        self.fmu.doStep(currentCommunicationPoint=self.t, communicationStepSize=dt)
        self.t += dt
        load = self.load_now()
        if not self.cfg.feed_forward:
            return cmd, HingeLoad.constant(load.moment)
        prev = self.prev_load
        self.prev_load = load
        if self.cfg.load_sampling == "midpoint" and prev is not None:
            # the period the bench applies this load to ends at self.t: the mean of the
            # linearisations at its start and end is its midpoint value to second order
            return cmd, HingeLoad.mean(prev, load)
        return cmd, load

    def azimuth(self) -> float:
        return (
            float(self.fmu.getReal([self.vr["rotor.azimuth"]])[0])
            if "rotor.azimuth" in self.vr
            else 0.0
        )

    def close(self) -> None:
        import shutil

        try:
            self.fmu.terminate()
            self.fmu.freeInstance()
        finally:
            shutil.rmtree(self.unzip, ignore_errors=True)


def fmu_coupled_reference(
    cfg: SimConfig, dt: float, n_steps: int, fmu_path: str | Path | None = None, n_blades: int = 5
) -> np.ndarray:
    """All-software coupled model: RotorFlap.fmu with flap.model = 1 (blade/actuator/flap) driven by
    the same Fig. 5 actuator input; returns flap.deflection[i] after each of n_steps steps.

    The input of each step is delta_a at its communication point t_k: the FMU reconstructs a
    continuous input from those values (quadratic through the last three points), so a value
    sampled at t_k + dt/2 would lead the input by half a step (the midpoint sample is the
    zero-order-hold equivalent for the bench, whose servo holds it over the period)."""
    import shutil

    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    path = Path(fmu_path or cfg.fmu or default_fmu_path())
    md = read_model_description(str(path))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    unzip = extract(str(path))
    fmu = FMU2Slave(
        guid=md.guid,
        unzipDirectory=unzip,
        modelIdentifier=md.coSimulation.modelIdentifier,
        instanceName="rotor_sw",
    )
    inp = Fig5Input(cfg, n_blades)
    out = np.zeros((n_steps, n_blades))
    try:
        fmu.instantiate()
        fmu.setupExperiment(startTime=0.0)
        fmu.setInteger([vr["flap.model"]], [1])
        if "flight.advanceRatio" in vr:
            fmu.setReal([vr["flight.advanceRatio"]], [cfg.advance_ratio])
        if "rotor.omega" in vr:
            fmu.setReal([vr["rotor.omega"]], [cfg.omega])
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        vr_act = [vr[f"actuator.input[{i + 1}]"] for i in range(n_blades)]
        vr_df = [vr[f"flap.deflection[{i + 1}]"] for i in range(n_blades)]
        t = 0.0
        for k in range(n_steps):
            fmu.setReal(vr_act, [float(x) for x in inp.delta_a(t)])
            fmu.doStep(currentCommunicationPoint=t, communicationStepSize=dt)
            t += dt
            out[k] = fmu.getReal(vr_df)
        fmu.terminate()
    finally:
        fmu.freeInstance()
        shutil.rmtree(unzip, ignore_errors=True)
    return out


def default_fmu_path() -> Path:
    """rotorflap_fmu.fmu_path("RotorFlap") (honours ROTORFLAP_FMU_DIR); a non-existent path if the
    FMU has not been built, so callers can test ``is_file()``."""
    from rotorflap_fmu import fmu_path

    try:
        return Path(fmu_path("RotorFlap"))
    except FileNotFoundError:
        return Path(__file__).resolve().parents[2] / "rotorflap_fmu" / "fmus" / "RotorFlap.fmu"


def make_simulation(cfg: SimConfig, dt: float) -> SimulationSide:
    if cfg.kind == "fmu":
        return FmuSimulation(cfg, dt)
    return ReferenceSimulation(cfg)
