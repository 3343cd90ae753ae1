"""Thin test driver for RotorFlap.fmu through fmpy's FMU2Slave (the way users load it).

Keeps the tests independent of the harness: set parameters by name, step, read outputs, and
collect the FMU's log messages so tests can check that an error names the parameter.
"""

from __future__ import annotations

import ctypes
import math
import shutil
import tempfile
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from fmi_checks import _LOGGER6 as LOGGER6
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE

import rotorflap_fmu

OMEGA = 392.0 * 2.0 * math.pi / 60.0
REV = 2.0 * math.pi / OMEGA


class FMUError(RuntimeError):
    """An FMI call failed; `messages` holds what the FMU logged."""

    def __init__(self, what: str, messages: list[str]):
        super().__init__(f"{what}: " + " | ".join(messages))
        self.messages = messages


@dataclass
class RotorSim:
    """One instance of an FMU, with values set by variable name."""

    params: dict[str, float | int | bool | str] = field(default_factory=dict)
    name: str = "RotorFlap"
    fmu_file: Path | None = None

    def __post_init__(self) -> None:
        self.fmu_file = Path(self.fmu_file or rotorflap_fmu.fmu_path(self.name))
        self.md = read_model_description(str(self.fmu_file))
        self.vars = {v.name: v for v in self.md.modelVariables}
        self._dir = extract(str(self.fmu_file), unzipdir=tempfile.mkdtemp(prefix="rf_test_"))
        self.messages: list[str] = []

        def log(_env, _inst, status, _cat, message, arg):
            text = message or b""
            if text == b"%s" and arg:  # the glue logs (fmt "%s", text): see fmi_checks
                text = ctypes.string_at(arg)
            self.messages.append(text.decode(errors="replace"))

        self._logger = LOGGER6(log)
        # no memory callbacks: the FMU must cope with NULL (canNotUseMemoryManagementFunctions)
        cb = fmi2CallbackFunctions()
        cb.logger = ctypes.cast(self._logger, fmi2CallbackLoggerTYPE)
        self._cb = cb
        self.fmu = FMU2Slave(
            guid=self.md.guid,
            unzipDirectory=self._dir,
            modelIdentifier=self.md.coSimulation.modelIdentifier,
            instanceName="test",
        )
        self.fmu.instantiate(callbacks=cb, loggingOn=True)
        self.time = 0.0
        self.initialized = False

    # -- values ------------------------------------------------------------------------------
    def _vr(self, name: str) -> tuple[int, str]:
        v = self.vars[name]
        return v.valueReference, v.type

    def set(self, name: str, value: float | bool | str) -> None:
        vr, typ = self._vr(name)
        try:
            if typ == "Real":
                self.fmu.setReal([vr], [float(value)])
            elif typ == "Integer":
                self.fmu.setInteger([vr], [int(value)])
            elif typ == "Boolean":
                self.fmu.setBoolean([vr], [bool(value)])
            else:
                self.fmu.setString([vr], [str(value)])
        except Exception as exc:  # fmpy raises on fmi2Error
            raise FMUError(f"set {name}={value}", self.messages) from exc

    def get(self, name: str) -> float:
        vr, typ = self._vr(name)
        if typ == "Real":
            return self.fmu.getReal([vr])[0]
        if typ == "Integer":
            return self.fmu.getInteger([vr])[0]
        if typ == "Boolean":
            return float(self.fmu.getBoolean([vr])[0])
        raise TypeError(name)

    def get_array(self, name: str, n: int) -> np.ndarray:
        return np.array([self.get(f"{name}[{i}]") for i in range(1, n + 1)])

    # -- life cycle --------------------------------------------------------------------------
    def initialize(self) -> None:
        try:
            self.fmu.setupExperiment(startTime=0.0)
            self.fmu.enterInitializationMode()
            for k, v in self.params.items():
                self.set(k, v)
            self.fmu.exitInitializationMode()
        except FMUError:
            raise
        except Exception as exc:
            raise FMUError("initialization", self.messages) from exc
        self.initialized = True

    def step(self, h: float) -> None:
        try:
            self.fmu.doStep(currentCommunicationPoint=self.time, communicationStepSize=h)
        except Exception as exc:
            raise FMUError(f"doStep at t={self.time}", self.messages) from exc
        self.time += h

    def run(
        self,
        t_end: float,
        h: float,
        outputs: Sequence[str],
        inputs: Callable[[float, RotorSim], None] | None = None,
    ) -> dict[str, np.ndarray]:
        """Steps to t_end with communication step h; records outputs after each step."""
        rec: dict[str, list[float]] = {k: [] for k in ["time", *outputs]}
        n = round((t_end - self.time) / h)
        for _ in range(n):
            if inputs is not None:
                inputs(self.time, self)
            self.step(h)
            rec["time"].append(self.time)
            for k in outputs:
                rec[k].append(self.get(k))
        return {k: np.asarray(v) for k, v in rec.items()}

    def close(self) -> None:
        try:
            if self.initialized:
                self.fmu.terminate()
        finally:
            self.fmu.freeInstance()
            shutil.rmtree(self._dir, ignore_errors=True)

    def __enter__(self) -> RotorSim:  # noqa: PYI034
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def harmonic(t: np.ndarray, y: np.ndarray, omega: float) -> tuple[float, float, float]:
    """Least-squares fit y = a0 + a cos(wt) + b sin(wt): returns (amplitude, phase, mean)
    with y ~ mean + amplitude cos(w t + phase)."""
    A = np.column_stack([np.ones_like(t), np.cos(omega * t), np.sin(omega * t)])
    c, *_ = np.linalg.lstsq(A, y, rcond=None)
    amp = math.hypot(c[1], c[2])
    phase = math.atan2(-c[2], c[1])
    return amp, phase, c[0]
