"""Outputs on demand (ModelInfo.updateOutputs, docs/ARCHITECTURE.md): RotorFlap.fmu computes
its outputs when a value is read, not in every doStep.

The independent answer is the FMI 2.0 definition of a co-simulation output without direct
feedthrough (every RotorFlap output has dependencies=""): at a communication point it is a
function of the state reached, whatever was read before, and an input set after the step does
not change it.  So an instance read after every step and one read only every tenth step must
agree bit for bit at the common points, and so must one whose inputs change between the step
and the read.
"""

from __future__ import annotations

import math

import numpy as np
from rotor_sim import REV, RotorSim

FLIGHT = {"flight.advanceRatio": 0.3, "flight.shaftAngle": math.radians(8.8),
          "control.collective": math.radians(14.0)}


def _outputs(sim: RotorSim) -> tuple[list[int], list[int]]:
    real = [v.valueReference for v in sim.md.modelVariables
            if v.causality == "output" and v.type == "Real"]
    ints = [v.valueReference for v in sim.md.modelVariables
            if v.causality == "output" and v.type == "Integer"]
    return real, ints


def _read(sim: RotorSim, real: list[int], ints: list[int]) -> np.ndarray:
    return np.concatenate([np.array(sim.fmu.getReal(real)),
                           np.array(sim.fmu.getInteger(ints), dtype=float)])


def test_reading_every_step_or_every_tenth_gives_identical_outputs() -> None:
    h = REV / 360
    with RotorSim(dict(FLIGHT)) as every, RotorSim(dict(FLIGHT)) as tenth:
        every.initialize()
        tenth.initialize()
        real, ints = _outputs(every)
        assert len(real) > 100
        for k in range(1, 181):
            every.step(h)
            tenth.step(h)
            a = _read(every, real, ints)
            if k % 10 == 0:
                b = _read(tenth, real, ints)
                assert np.array_equal(a, b), f"step {k}: {np.flatnonzero(a != b)[:5]}"
        assert np.all(np.isfinite(a))
        assert abs(every.get("hub.force[3]")) > 1e3  # a loaded rotor, not an idle one


def test_inputs_set_after_a_step_do_not_change_its_outputs() -> None:
    h = REV / 360
    with RotorSim(dict(FLIGHT)) as ref, RotorSim(dict(FLIGHT)) as late:
        ref.initialize()
        late.initialize()
        real, ints = _outputs(ref)
        for _ in range(40):
            ref.step(h)
            late.step(h)
        before = _read(ref, real, ints)
        # the late reader changes the inputs first; the pending outputs are those of the step
        late.set("control.collective", math.radians(10.0))
        late.set("actuator.input[1]", math.radians(2.0))
        late.set("flight.advanceRatio", 0.25)  # enters flap.hingeStiffness directly
        after = _read(late, real, ints)
        assert np.array_equal(before, after)
        # and the next step sees the new inputs
        ref.set("control.collective", math.radians(10.0))
        ref.set("actuator.input[1]", math.radians(2.0))
        ref.set("flight.advanceRatio", 0.25)
        ref.step(h)
        late.step(h)
        assert np.array_equal(_read(ref, real, ints), _read(late, real, ints))
        assert not np.array_equal(before, _read(ref, real, ints))


# one element of each output group (RotorFlap's model.c: output_group), read alone
SINGLE = ["hub.force[3]", "hub.moment[2]", "hub.force[1]", "flap.hingeMoment[2]",
          "flap.hingeStiffness[4]", "actuator.power[5]", "aero.inflow[7]",
          "loads.flapMoment[2]", "blade.tipTwist", "rotor.jacobiIntegral", "rotor.thrust",
          "rotor.azimuth", "trim.iterations", "wake.diskInflow"]


def test_each_output_read_alone_equals_a_full_read() -> None:
    """Whatever else is read at a communication point, an output has the same value (the
    FMI definition above): one instance reads every output after every step, the other one
    element of one output group only (the vertical hub force alone, a moment, a flap output,
    a station, ...), in turn, and everything every ninth step.  The inputs change between the
    step and the read in both (the outputs are those of the step's inputs), and 3 gauges are
    on (blade 1's moments)."""
    h = REV / 360
    params = {**FLIGHT, "loads.nGauges": 3}
    with RotorSim(dict(params)) as full, RotorSim(dict(params)) as one:
        full.initialize()
        one.initialize()
        real, ints = _outputs(full)
        names = {v.valueReference: v.name for v in full.md.modelVariables}
        seen = set()
        for k in range(1, 100):
            for sim in (full, one):
                sim.set("actuator.input[2]", math.radians(1.5) * math.sin(0.4 * k))
                sim.step(h)
                sim.set("flight.advanceRatio", 0.3 + 0.01 * (k % 4))
            a = _read(full, real, ints)
            name = SINGLE[k % len(SINGLE)]
            x = one.get(name)
            vr = one.vars[name].valueReference
            ref = a[real.index(vr)] if vr in real else a[len(real) + ints.index(vr)]
            assert x == ref, f"step {k}: {name} = {x!r}, with every output read {ref!r}"
            seen.add(name)
            if k % 9 == 0:
                b = _read(one, real, ints)
                assert np.array_equal(a, b), [names.get(real[i]) for i in
                                              np.flatnonzero(a[:len(real)] != b[:len(real)])[:5]]
            for sim in (full, one):
                sim.set("flight.advanceRatio", 0.3)
        assert seen == set(SINGLE)
        assert abs(full.get("loads.flapMoment[2]")) > 1.0  # gauges on, a loaded blade


def test_fmu_state_carries_the_pending_outputs_and_the_inputs_of_their_step() -> None:
    """An FMU state taken after a step and an input change, before any read, restores the
    same outputs (FMI 2.0, 2.1.8: the state holds everything the outputs depend on): read
    from the restored state after the instance moved on, and after a deserialization, they
    equal the ones read right after the state was taken, bit for bit, also when one
    element (hub.force[3]) was read before the state was taken."""
    h = REV / 360
    with RotorSim(dict(FLIGHT)) as sim:
        sim.initialize()
        real, ints = _outputs(sim)
        for _ in range(30):
            sim.step(h)
        for first in (None, "hub.force[3]"):
            sim.step(h)
            if first:
                sim.get(first)
            sim.set("flight.advanceRatio", 0.2)  # enters flap.hingeStiffness of the read
            state, t_state = sim.fmu.getFMUstate(), sim.time
            blob = sim.fmu.serializeFMUstate(state)
            ref = _read(sim, real, ints)
            for _ in range(3):
                sim.step(h)
            moved = _read(sim, real, ints)
            assert not np.array_equal(moved, ref)
            sim.fmu.setFMUstate(state)
            sim.time = t_state
            assert np.array_equal(_read(sim, real, ints), ref)
            sim.step(h)
            restored = sim.fmu.deSerializeFMUstate(blob)
            sim.fmu.setFMUstate(restored)
            sim.time = t_state
            assert np.array_equal(_read(sim, real, ints), ref)
            sim.fmu.freeFMUstate(restored)
            sim.fmu.freeFMUstate(state)
            sim.set("flight.advanceRatio", 0.3)
