"""solver.scheme: the time integration of the blade and flap DOFs (docs/ROTOR.md, "Time
integration").

Independent answers:
- the flap on a rigid blade in vacuum is a single undamped oscillator (closed form of
  tools/derive_flap.py, `single_dof_response`, docs/FLAP_DERIVATION.md), so its sampled free
  response obeys the two-step recurrence y[k+1] + y[k-1] = 2 C y[k] exactly, with
  C = cos(w h) for the exact propagator (solver.scheme = 1 and 2: the matrix exponential of
  the linear structure) and C = (1 - (w h / 2)^2) / (1 + (w h / 2)^2), i.e. the frequency warped
  to (2 / h) atan(w h / 2), for the Newmark average-acceleration rule (solver.scheme = 0;
  Hughes, The Finite Element Method, 1987, sec. 9.3, period elongation of the trapezoidal
  rule);
- a step-refinement study for the forward-flight 5/rev hub loads (the work-precision set-up of
  benchmarks/bench_precision.py: the converged answer is the 2880-step run, on which both
  schemes agree to about 1e-4).
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest
from rotor_sim import OMEGA, REV, RotorSim

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tools"))
import derive_flap

I_F, S_F = 9.7e-4, 0.0137
CHORD = 0.0492 * 5.1816
HINGE_D = (1.0 - 0.35 - 0.25) * CHORD  # hinge aft of the elastic axis (docs/FLAP_DERIVATION.md)


@pytest.mark.parametrize("scheme", [0, 1, 2])
def test_flap_free_vibration_recurrence_matches_closed_form(scheme: int) -> None:
    """72 steps per revolution, the flap at 8.4/rev: w h = 0.73, where the two schemes' C
    differ by 2e-2; each must be its closed form to round-off."""
    theta = math.radians(8.0)
    spr = 72
    params = {"air.density": 0.0, "rotor.twist": 0.0, "flap.inertia": I_F,
              "flap.firstMoment": S_F, "blade.nModes": 0, "actuator.damping": 0.0,
              "flap.initialDeflection": 0.02, "solver.stepsPerRev": spr,
              "control.collective": theta, "solver.scheme": scheme}
    with RotorSim(params) as sim:
        sim.initialize()
        ka = sim.get("actuator.stiffness")
        res = sim.run(REV, REV / spr, ["flap.deflection[1]"])
    ref = derive_flap.single_dof_response(ka, 0.0, I_F, S_F, HINGE_D, theta, OMEGA, 1.0)
    y = res["flap.deflection[1]"] - ref.steady_offset
    assert np.ptp(y) > 0.03  # it really oscillates
    c_fit = float(np.dot(y[1:-1], y[2:] + y[:-2]) / (2.0 * np.dot(y[1:-1], y[1:-1])))
    wh = ref.natural_frequency * REV / spr
    expected = math.cos(wh) if scheme >= 1 else (1.0 - wh * wh / 4.0) / (1.0 + wh * wh / 4.0)
    assert abs(c_fit - expected) < 1e-9, (c_fit, expected, math.cos(wh))


def test_bad_scheme_is_an_error_naming_it() -> None:
    """solver.scheme outside {0, 1, 2}: the FMU refuses it with a message naming the
    parameter."""
    with RotorSim({"solver.scheme": 3}) as sim, pytest.raises(Exception) as exc:
        sim.initialize()
    text = str(exc.value) + " ".join(getattr(exc.value, "messages", []))
    assert "solver.scheme" in text, text


def _hub5(params: dict[str, float], revs: int = 16) -> np.ndarray:
    """5/rev complex amplitudes of the hub loads over the revolution after `revs`, the Fourier
    integral by the trapezoidal rule over its spr + 1 samples (second order also for the
    non-periodic part of the signal, as in bench_precision.py)."""
    spr = int(params["solver.stepsPerRev"])
    names = ["hub.force[1]", "hub.force[2]", "hub.force[3]", "hub.moment[1]", "hub.moment[2]"]
    with RotorSim(params) as sim:
        sim.initialize()
        res = sim.run((revs + 1) * REV, REV / spr, names)
    t = res["time"]
    keep = t > revs * REV - 0.5 * REV / spr
    assert keep.sum() == spr + 1
    psi = 2.0 * np.pi * np.arange(spr + 1) / spr
    e = np.exp(-5j * psi) * (2.0 / spr)
    e[0] *= 0.5
    e[-1] *= 0.5
    return np.array([(res[n][keep] * e).sum() for n in names])


@pytest.mark.slow
def test_exact_scheme_meets_one_percent_at_a_third_of_the_steps() -> None:
    """mu = 0.3 (bench_precision.py's rotor): the exact scheme at 120 steps per revolution is
    within 1 % of the converged 5/rev hub loads (measured 0.69 %), the Newmark rule at 120 is
    not (9.2 %), and the exact scheme at 120 steps is closer than the Newmark rule at 360 (1.0
    %); with the quadratic forcing (scheme 2) 90 steps are within 1 % (0.73 %)."""
    base = {"control.collective": math.radians(14.0), "flight.advanceRatio": 0.3,
            "flight.shaftAngle": math.radians(8.8)}
    ref = _hub5({**base, "solver.stepsPerRev": 2880, "solver.maxIterations": 3,
                 "solver.tolerance": 1e-10, "solver.scheme": 1})
    ref0 = _hub5({**base, "solver.stepsPerRev": 2880, "solver.maxIterations": 3,
                  "solver.tolerance": 1e-10, "solver.scheme": 0})
    assert np.max(np.abs(ref0 - ref) / np.abs(ref)) < 1e-3  # the reference is converged

    def err(spr: int, scheme: int) -> float:
        x = _hub5({**base, "solver.stepsPerRev": spr, "solver.scheme": scheme})
        return float(np.max(np.abs(x - ref) / np.abs(ref)))

    e1 = err(120, 1)
    assert e1 < 0.01, e1
    assert err(120, 0) > 0.03
    assert err(360, 0) > e1
    e2 = err(90, 2)
    assert e2 < 0.01, e2
