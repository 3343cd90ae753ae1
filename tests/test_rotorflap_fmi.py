"""RotorFlap.fmu (and MulticyclicController.fmu) the way users load them: the FMI "done when"
of the issue, through the reusable checks of tests/fmi_checks.py.

* `python -m fmpy validate` finds no problem in either FMU;
* RotorFlap runs 1 s at its defaults in fmpy and in libcosim (libcosimpy, child process) with
  the same outputs: libcosim counts time in integer nanoseconds, so its communication points
  differ from fmpy's in the last bits and the comparison has a tolerance,
  |libcosim - fmpy| <= RTOL * max|output| + ATOL per output (values below);
* two instances in one process, and two instances stepped from two threads, are
  bit-identical to one; FMU-state rollback and serialize -> deserialize into a fresh instance
  continue bit-identically; truncated, foreign and corrupted state bytes give fmi2Error;
* `fmpy compile` rebuilds the binary from sources/ and gives the same results;
* the resources are found through every resourceLocation URI spelling (file:/, file:///,
  file://localhost/, percent-encoded directory names), and the file parameters
  (blade.propertiesFile, aero.airfoilFile) accept a path or a file: URI.

Every check that loads the FMU binary runs in a child process (`fc.isolated`, or this file run
as a script for the checks written here), so a crash fails one test instead of pytest.  The
compliance runs use a reduced but complete model (4 modes, 8 stations, 72 steps/rev, forward
flight, actuated flaps: coupled flap/actuator and aerodynamics both active, see
test_compliance_configuration_is_coupled); one run at the defaults covers fmpy vs libcosim.
Reference: FMI 2.0.4 standard sections 2.1.8 (FMU state), 2.2.6 (resources URI), 4.2.4.
"""

from __future__ import annotations

import ctypes
import json
import shutil
import sys
from pathlib import Path
from typing import Any
from urllib.parse import quote

import numpy as np
import pytest

TESTS = Path(__file__).resolve().parent
if str(TESTS) not in sys.path:
    sys.path.insert(0, str(TESTS))

import fmi_checks as fc

DATA = TESTS.parent / "scenarios" / "data"

FAST: dict[str, Any] = {"blade.nModes": 4, "aero.stations": 8, "solver.stepsPerRev": 72}
# forward flight with collective, flaps of blades 1 and 3 actuated (coupled flap model)
FLIGHT: dict[str, Any] = dict(FAST, **{"flight.advanceRatio": 0.2, "control.collective": 0.1,
                                        "actuator.input[1]": 0.02, "actuator.input[3]": -0.02})
C81: dict[str, Any] = dict(FLIGHT, **{"aero.model": 2})  # the C81 table from resources/
EXACT: dict[str, Any] = dict(FLIGHT, **{"solver.scheme": 2})  # exact structural propagator

# fmpy vs libcosim: relative to each output's largest magnitude, plus an absolute floor for
# outputs that are pure cancellation noise (e.g. a hub yaw moment of 1e-9 N m)
RTOL, ATOL = 1e-7, 1e-6


def fmu_path(name: str) -> Path:
    import rotorflap_fmu

    return Path(rotorflap_fmu.fmu_path(name))


@pytest.fixture(scope="module")
def rotorflap() -> Path:
    return fmu_path("RotorFlap")


# ---------------------------------------------------------------------------------------------
# child processes for the checks written here


def child_run(start_values: dict[str, Any], n: int, resource_uri: str | bool = True,
              step: float | None = None) -> dict[str, Any]:
    """n steps of a fresh RotorFlap instance: outputs after each step, names, log."""
    un = fc.unpack(fmu_path("RotorFlap"))
    h = step or fc.default_step(un.fmu)
    s = fc.Slave(un, resource_uri=resource_uri)
    try:
        s.initialize(start_values)
        rows = s.run(0.0, n, h)
        return {"names": s.output_names(), "rows": rows.tolist(), "log": s.messages}
    finally:
        s.free()


def child_foreign_states() -> dict[str, int]:
    """A serialized MulticyclicController state given to RotorFlap and the reverse."""
    out: dict[str, int] = {}
    blobs: dict[str, bytes] = {}
    for name, sv in (("RotorFlap", FAST), ("MulticyclicController", {})):
        un = fc.unpack(fmu_path(name))
        s = fc.Slave(un)
        try:
            s.initialize(sv)
            s.run(0.0, 2, fc.default_step(un.fmu))
            st = s.fmu.getFMUstate()
            blobs[name] = bytes(s.fmu.serializeFMUstate(st))
            s.fmu.freeFMUstate(st)
        finally:
            s.free()
    for name, other in (("RotorFlap", "MulticyclicController"),
                        ("MulticyclicController", "RotorFlap")):
        un = fc.unpack(fmu_path(name))
        s = fc.Slave(un)
        try:
            s.initialize(FAST if name == "RotorFlap" else {})
            data = blobs[other]
            buf = (ctypes.c_char * len(data)).from_buffer_copy(data)
            st = fc.fmi2FMUstate()
            out[f"{other} state into {name}"] = s.call(
                "fmi2DeSerializeFMUstate", buf, ctypes.c_size_t(len(data)), ctypes.byref(st))
            # also the foreign bytes padded/cut to this FMU's own state size
            own = blobs[name]
            fitted = (data + bytes(len(own)))[: len(own)]
            buf = (ctypes.c_char * len(fitted)).from_buffer_copy(fitted)
            out[f"{other} state resized into {name}"] = s.call(
                "fmi2DeSerializeFMUstate", buf, ctypes.c_size_t(len(fitted)), ctypes.byref(st))
            out[f"{name} still steps"] = s.call(
                "fmi2DoStep", ctypes.c_double(0.0), ctypes.c_double(fc.default_step(un.fmu)), 1)
        finally:
            s.free()
    return out


def in_child(func: str, **kwargs: Any) -> Any:
    """``func(**kwargs)`` of this file in a child process (fmi_checks.run_in_child)."""
    return fc.run_in_child(__file__, func, timeout=600, **kwargs)


# ---------------------------------------------------------------------------------------------
# validation


@pytest.mark.parametrize("name", ["RotorFlap", "MulticyclicController"])
def test_validate(name: str) -> None:
    """fmpy's validation (in-process, XML only) and `python -m fmpy validate` find nothing."""
    fc.check_validate(fmu_path(name))


def test_compliance_configuration_is_coupled() -> None:
    """The reduced configuration of the compliance runs still exercises what they are meant
    to: aerodynamics (a thrust of kN), the coupled actuator/flap (the flap of blade 1, driven
    by actuator.input[1] = +0.02 rad, sits above that of the unactuated blade 2 and blade 3,
    driven by -0.02 rad, below), and elastic blade motion."""
    un = fc.unpack(fmu_path("RotorFlap"))
    n = round(60.0 / 392.0 / fc.default_step(un.fmu))  # one revolution of default steps
    r = in_child("child_run", start_values=FLIGHT, n=n)
    names, rows = r["names"], np.array(r["rows"])

    def col(nm: str) -> np.ndarray:
        return rows[:, names.index(nm)]

    assert np.abs(col("rotor.thrust")[n // 2:]).mean() > 1000.0
    d1, d2, d3 = (col(f"flap.deflection[{i}]")[n // 2:].mean() for i in (1, 2, 3))
    assert d1 > d2 + 0.002 and d3 < d2 - 0.002, (d1, d2, d3)
    assert np.abs(col("flap.hingeMoment[1]")).max() > 0.1
    assert np.ptp(col("blade.tipFlap")) > 1e-3


# ---------------------------------------------------------------------------------------------
# fmpy and libcosim


def test_fmpy_run_defaults(rotorflap: Path) -> None:
    fc.isolated("check_fmpy_run", rotorflap, stop_time=1.0)


def test_libcosim_matches_fmpy_defaults(rotorflap: Path) -> None:
    """1 s at the defaults (the default step, which libcosim rounds to whole ns)."""
    fc.isolated("check_libcosim_matches_fmpy", rotorflap, stop_time=1.0, rtol=RTOL, atol=ATOL)


def test_fmpy_step_off_grid_by_nanoseconds(rotorflap: Path) -> None:
    """fmpy alone, defaults, with the communication step libcosim really uses (the default
    step, a whole number of solver steps, rounded to whole ns): the solver grid is then
    missed by a fraction of a ns every step, which leaves sub-ns partial steps; 0.3 s must
    still run with finite outputs.  Pins the cause of a libcosim failure without libcosim."""
    h = round(fc.default_step(rotorflap) * 1e9) / 1e9
    assert h != fc.default_step(rotorflap)
    fc.isolated("check_fmpy_run", rotorflap, stop_time=round(0.3 / h) * h, step_size=h)


@pytest.mark.parametrize("start", [FLIGHT, C81], ids=["analytic", "c81"])
def test_libcosim_matches_fmpy_start_values(rotorflap: Path, start: dict[str, Any]) -> None:
    """Start values of every type through libcosim's initial values (Real, Integer)."""
    fc.isolated("check_libcosim_matches_fmpy", rotorflap, stop_time=0.3, start_values=start,
                rtol=RTOL, atol=ATOL)


# ---------------------------------------------------------------------------------------------
# instances, threads, FMU state


def test_two_instances(rotorflap: Path) -> None:
    fc.isolated("check_two_instances", rotorflap, n_steps=100, start_values=FLIGHT)


@pytest.mark.parametrize("start", [FLIGHT, C81], ids=["analytic", "c81"])
def test_two_threads(rotorflap: Path, start: dict[str, Any]) -> None:
    fc.isolated("check_threads", rotorflap, n_steps=150, start_values=start, n_threads=2)


@pytest.mark.parametrize("start", [FLIGHT, C81, EXACT], ids=["analytic", "c81", "scheme1"])
def test_state_rollback(rotorflap: Path, start: dict[str, Any]) -> None:
    fc.isolated("check_state_rollback", rotorflap, n_before=40, n_after=40, start_values=start)


@pytest.mark.parametrize("start", [FLIGHT, C81, EXACT], ids=["analytic", "c81", "scheme1"])
def test_serialize_into_fresh_instance(rotorflap: Path, start: dict[str, Any]) -> None:
    """The fresh instance is never initialized: the state carries modes, airfoil table and
    inflow, so it needs no file."""
    fc.isolated("check_serialize", rotorflap, n_before=40, n_after=40, start_values=start)


def test_bad_state_bytes(rotorflap: Path) -> None:
    fc.isolated("check_bad_state_bytes", rotorflap, start_values=FAST)


def test_foreign_state_bytes() -> None:
    """A real state of the other FMU (as is, or cut/padded to this FMU's state size) gives
    fmi2Error, and the instance still steps."""
    r = in_child("child_foreign_states")
    for label, st in r.items():
        expected = fc.OK if label.endswith("still steps") else fc.ERROR
        assert st == expected, f"{label}: status {st}"


def test_illegal_call_sequence(rotorflap: Path) -> None:
    fc.isolated("check_illegal_sequence", rotorflap, start_values=FAST)


def test_guid_mismatch(rotorflap: Path) -> None:
    fc.isolated("check_guid_mismatch", rotorflap)


# ---------------------------------------------------------------------------------------------
# sources and resources


def test_fmpy_compile(rotorflap: Path) -> None:
    """`fmpy compile` rebuilds the binary from sources/ alone: same outputs for 0.1 s."""
    fc.isolated("check_fmpy_compile", rotorflap, stop_time=0.1)


@pytest.mark.parametrize("start", [FAST, C81], ids=["csv", "csv+c81"])
def test_resource_uri_forms(rotorflap: Path, start: dict[str, Any]) -> None:
    """blade_mdart.csv (and with aero.model = 2 hh06.c81) found through every
    resourceLocation spelling, also under a directory name that needs percent-encoding."""
    fc.isolated("check_resource_uris", rotorflap, start_values=start)


def _file_forms(path: Path) -> dict[str, str]:
    posix = path.resolve().as_posix()
    return {
        "plain path": posix,
        "file:/": f"file:{quote(posix)}",
        "file:///": f"file://{quote(posix)}",
        "file://localhost/": f"file://localhost{quote(posix)}",
        "pathlib URI": path.resolve().as_uri(),
        "every byte but / encoded": "file://" + "".join(
            "/" if b == ord("/") else f"%{b:02X}" for b in posix.encode()),
    }


def test_file_parameter_forms(tmp_path: Path) -> None:
    """blade.propertiesFile and aero.airfoilFile given as a path or as a file: URI (in a
    directory whose name needs encoding) give the same outputs as the files from the FMU
    resources (the shipped files are copies of scenarios/data)."""
    odd = tmp_path / "data dir %41 #ü"
    odd.mkdir()
    csv, c81 = odd / "blade_mdart.csv", odd / "hh06.c81"
    shutil.copy(DATA / "blade_mdart.csv", csv)
    shutil.copy(DATA / "hh06.c81", c81)
    n = 4
    ref = in_child("child_run", start_values=C81, n=n)["rows"]
    csv_forms, c81_forms = _file_forms(csv), _file_forms(c81)
    for label in csv_forms:
        sv = dict(C81, **{"blade.propertiesFile": csv_forms[label],
                          "aero.airfoilFile": c81_forms[label]})
        got = in_child("child_run", start_values=sv, n=n)["rows"]
        assert got == ref, f"file parameters as {label!r} ({csv_forms[label]}) differ"


# ---------------------------------------------------------------------------------------------


if __name__ == "__main__":
    result = globals()[sys.argv[1]](**json.loads(sys.argv[2]))
    print("RESULT " + json.dumps(result))
