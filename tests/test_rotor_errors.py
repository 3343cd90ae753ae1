"""RotorFlap.fmu error paths, loaded the way users load it (fmi2 calls on the FMU binary).

Every bad parameter must give fmi2Error -- from the fmi2Set* call (the declared min/max of the
modelDescription, NaN) or from fmi2ExitInitializationMode (checks that need several values or
a file) -- with a logged message that names the parameter, the value and the allowed range,
and the FMU must never crash the importer: after the error the instance can be freed, or
reset and initialized with good values, and then runs exactly like a fresh instance.

Each case runs in a child Python process (this file is also a script: ``python
test_rotor_errors.py FUNCTION JSON``), so a crash fails one test instead of killing pytest.
Expected ranges are computed here from the defaults and the documented rules, not copied from
the C code: the flap must lie on the blade (root offset 0.25908 m, R = 5.1816 m, span 0.9144
m, DESIGN.md); a cantilevered 15-DOF element has 9 free DOFs (docs/BLADE.md); the declared
ranges come from the FMU's own modelDescription.xml.  FMI rules: FMI 2.0.4 sections 2.1.3
(status codes, error state), 2.1.5 (logging), 2.1.8 (FMU state), 4.2.4 (state machine).
"""

from __future__ import annotations

import ctypes
import json
import math
import re
import sys
from pathlib import Path
from typing import Any

import pytest

TESTS = Path(__file__).resolve().parent
if str(TESTS) not in sys.path:
    sys.path.insert(0, str(TESTS))

import fmi_checks as fc

REPO = TESTS.parent
DATA = REPO / "scenarios" / "data"
OK, WARNING, DISCARD, ERROR, FATAL = fc.OK, fc.WARNING, fc.DISCARD, fc.ERROR, fc.FATAL

# fast but complete: coupled flap (flap.model = 1), elastic modes, analytic aero, inflow
FAST: dict[str, Any] = {"blade.nModes": 4, "aero.stations": 8, "solver.stepsPerRev": 72}
GOOD: dict[str, Any] = dict(FAST, **{"flight.advanceRatio": 0.2, "control.collective": 0.1,
                                      "actuator.input[1]": 0.02})
N_GOOD = 6  # steps run after a recovery, compared with a fresh instance

R, E_ROOT, SPAN = 5.1816, 0.25908, 0.9144  # defaults: rotor.radius, blade.root.offset, flap span


def fmu_file() -> Path:
    import rotorflap_fmu

    return Path(rotorflap_fmu.fmu_path("RotorFlap"))


# ---------------------------------------------------------------------------------------------
# child side: a list of fmi2 operations, run without raising; statuses and log recorded


def _set(s: fc.Slave, name: str, value: Any) -> int:
    v = s.un.variable(name)
    vr = s.vr_array([v.valueReference])
    one = ctypes.c_size_t(1)
    if v.type == "Real":
        return s.call("fmi2SetReal", vr, one, (ctypes.c_double * 1)(float(value)))
    if v.type == "Integer":
        return s.call("fmi2SetInteger", vr, one, (ctypes.c_int * 1)(int(value)))
    if v.type == "Boolean":
        return s.call("fmi2SetBoolean", vr, one, (ctypes.c_int * 1)(1 if value else 0))
    return s.call("fmi2SetString", vr, one, (ctypes.c_char_p * 1)(str(value).encode()))


def _get(s: fc.Slave, name: str) -> tuple[int, float]:
    v = s.un.variable(name)
    vr = s.vr_array([v.valueReference])
    one = ctypes.c_size_t(1)
    if v.type == "Real":
        buf: Any = (ctypes.c_double * 1)()
        st = s.call("fmi2GetReal", vr, one, buf)
    else:
        buf = (ctypes.c_int * 1)()
        st = s.call("fmi2GetInteger" if v.type == "Integer" else "fmi2GetBoolean", vr, one, buf)
    return st, float(buf[0])


def _last_time(s: fc.Slave) -> float | None:
    t = ctypes.c_double()
    st = s.call("fmi2GetRealStatus", fc.fmi2LastSuccessfulTime, ctypes.byref(t))
    return t.value if st == OK else None


def child_ops(ops: list[list[Any]], resource_uri: str | None | bool = True,
              logging_on: bool = False) -> dict[str, Any]:
    """Runs ``ops`` on one instance.  Ops: ["setup"], ["enter"], ["exit"], ["reset"],
    ["terminate"], ["set", name, value], ["get", name], ["outputs"], ["step", n] (n steps of
    the default size from the FMU time, stopping at the first non-OK status), ["save", key],
    ["restore", key].  Returns one record per op: status, value, new log messages."""
    un = fc.unpack(fmu_file())
    h = fc.default_step(un.fmu)
    s = fc.Slave(un, resource_uri=resource_uri, logging_on=logging_on)
    out: dict[str, Any] = {"instantiated": s.ok, "log": list(s.messages), "ops": []}
    if not s.ok:
        s.free()
        return out
    states: dict[str, Any] = {}
    t = 0.0
    for op in ops:
        n0 = len(s.messages)
        rec: dict[str, Any] = {"op": op, "status": None, "value": None}
        kind = op[0]
        if kind == "setup":
            rec["status"] = s.call("fmi2SetupExperiment", 0, ctypes.c_double(0.0),
                                   ctypes.c_double(0.0), 0, ctypes.c_double(0.0))
        elif kind == "enter":
            rec["status"] = s.call("fmi2EnterInitializationMode")
        elif kind == "exit":
            rec["status"] = s.call("fmi2ExitInitializationMode")
            t = 0.0
        elif kind == "reset":
            rec["status"] = s.call("fmi2Reset")
            t = 0.0
        elif kind == "terminate":
            rec["status"] = s.call("fmi2Terminate")
        elif kind == "set":
            rec["status"] = _set(s, op[1], op[2])
        elif kind == "get":
            rec["status"], rec["value"] = _get(s, op[1])
        elif kind == "outputs":
            rec["status"], rec["value"] = OK, [float(x) for x in s.read_outputs()]
        elif kind == "step":
            rows, st = [], OK
            for _ in range(int(op[1])):
                st = s.call("fmi2DoStep", ctypes.c_double(t), ctypes.c_double(h), 1)
                if st != OK:
                    break
                t += h
                rows.append([float(x) for x in s.read_outputs()])
            rec["status"], rec["value"] = st, rows
        elif kind == "save":
            st_ = fc.fmi2FMUstate()
            rec["status"] = s.call("fmi2GetFMUstate", ctypes.byref(st_))
            states[op[1]] = st_
        elif kind == "restore":
            rec["status"] = s.call("fmi2SetFMUstate", states[op[1]])
            t = _last_time(s) or 0.0
        else:
            raise ValueError(f"unknown op {op!r}")
        rec["log"] = s.messages[n0:]
        out["ops"].append(rec)
    for st_ in states.values():
        s.call("fmi2FreeFMUstate", ctypes.byref(st_))
    s.free()  # must not crash whatever state the instance is in
    out["freed"] = True
    return out


def in_child(func: str, **kwargs: Any) -> Any:
    """``func(**kwargs)`` of this file in a child process (fmi_checks.run_in_child)."""
    return fc.run_in_child(__file__, func, timeout=300, **kwargs)


# ---------------------------------------------------------------------------------------------
# parent side helpers


def sets(values: dict[str, Any]) -> list[list[Any]]:
    return [["set", k, v] for k, v in values.items()]


def good_init() -> list[list[Any]]:
    return [["setup"], *sets(GOOD), ["enter"], ["exit"], ["step", N_GOOD]]


@pytest.fixture(scope="module")
def reference() -> list[list[float]]:
    """Outputs of a fresh instance over N_GOOD steps with GOOD values."""
    res = in_child("child_ops", ops=good_init())
    assert res["ops"][-1]["status"] == OK, res["ops"][-1]["log"]
    return res["ops"][-1]["value"]


def error_texts(rec: dict[str, Any]) -> list[str]:
    return [m[2] for m in rec["log"] if m[0] >= ERROR]


def assert_error(rec: dict[str, Any], *fragments: str) -> str:
    """The op returned fmi2Error (not fatal) and one logged error holds every fragment."""
    assert rec["status"] == ERROR, f"{rec['op']} returned {rec['status']}, expected fmi2Error"
    texts = error_texts(rec)
    hit = [t for t in texts if all(f in t for f in fragments)]
    assert hit, f"{rec['op']}: no logged error contains {fragments}; logged: {texts}"
    return hit[0]


def declared_range(name: str) -> str:
    """'[min, max]' as the glue prints the declared range of the modelDescription."""
    v = fc.unpack(fmu_file()).variable(name)
    return f"[{float(v.min):.17g}, {float(v.max):.17g}]"


def run_bad_then_recover(bad: dict[str, Any], where: str) -> tuple[dict[str, Any], dict]:
    """Sets FAST, then the bad values (in instantiated or initialization mode), exits
    initialization; then resets and initializes with GOOD values.  Returns (record of the
    failing op, whole result)."""
    ops: list[list[Any]] = [["setup"], *sets(FAST)]
    if where == "initializationMode":
        ops.append(["enter"])
    first_bad = len(ops)
    ops += sets(bad)
    if where != "initializationMode":
        ops.append(["enter"])
    ops.append(["exit"])
    ops += [["reset"], *good_init()]
    res = in_child("child_ops", ops=ops)
    assert res["freed"]
    recs = res["ops"]
    failing = next((r for r in recs[first_bad:] if r["status"] != OK), None)
    assert failing is not None, f"no call failed with {bad}: {[r['log'] for r in recs]}"
    return failing, res


def assert_recovered(res: dict[str, Any], reference: list[list[float]]) -> None:
    """After the error: reset OK, good initialization OK, outputs = fresh instance."""
    recs = res["ops"]
    reset_i = max(i for i, r in enumerate(recs) if r["op"] == ["reset"])
    for r in recs[reset_i:]:
        assert r["status"] == OK, f"{r['op']} after reset returned {r['status']}: {r['log']}"
    got = recs[-1]["value"]
    assert got == reference, "the instance recovered by fmi2Reset differs from a fresh one"


# ---------------------------------------------------------------------------------------------
# rejected by fmi2Set* (declared range, finite)


@pytest.mark.parametrize("name, value", [
    ("actuator.stiffness", -1.0),
    ("blade.root.flapSpring", -1.0),
    ("aero.liftSlope", -1.0),
    ("solver.scheme", -1),
])
@pytest.mark.parametrize("where", ["instantiated", "initializationMode"])
def test_negative_value_rejected_by_set(name: str, value: float, where: str,
                                        reference: list[list[float]]) -> None:
    """fmi2Set* of a value below the declared minimum: fmi2Error naming variable, value and
    the declared [min, max]; the rejected call changes nothing (initialization with the
    value left as it was succeeds), and the instance recovers."""
    ops: list[list[Any]] = [["setup"], *sets(FAST)]
    if where == "initializationMode":
        ops.append(["enter"])
    ops.append(["set", name, value])
    if where != "initializationMode":
        ops.append(["enter"])
    ops += [["exit"], ["get", name], ["reset"], *good_init()]
    res = in_child("child_ops", ops=ops)
    recs = res["ops"]
    rec = next(r for r in recs if r["op"] == ["set", name, value])
    assert_error(rec, name, f"{value:g}", declared_range(name))
    exit1 = next(r for r in recs if r["op"] == ["exit"])
    assert exit1["status"] == OK, exit1["log"]
    start = float(fc.unpack(fmu_file()).variable(name).start)
    got = next(r for r in recs if r["op"] == ["get", name])
    assert got["value"] == start, "a rejected fmi2Set* changed the value"
    assert_recovered(res, reference)


@pytest.mark.parametrize("name", ["actuator.input[1]", "flight.advanceRatio"])
@pytest.mark.parametrize("where", ["instantiated", "initializationMode"])
def test_nan_input_before_initialization(name: str, where: str,
                                         reference: list[list[float]]) -> None:
    """NaN input before initialization: fmi2Error naming the input and the value; the
    instance stays usable and initializes as if the call had not been made."""
    ops: list[list[Any]] = [["setup"]]
    if where == "initializationMode":
        ops.append(["enter"])
    ops.append(["set", name, math.nan])
    ops += sets(GOOD)
    if where != "initializationMode":
        ops.append(["enter"])
    ops += [["exit"], ["step", N_GOOD]]
    res = in_child("child_ops", ops=ops)
    rec = next(r for r in res["ops"] if r["op"][0] == "set" and r["op"][1] == name)
    assert_error(rec, name, "nan", "finite")
    assert res["ops"][-1]["status"] == OK, res["ops"][-1]["log"]
    assert res["ops"][-1]["value"] == reference


@pytest.mark.parametrize("name", ["actuator.input[1]", "flight.advanceRatio"])
def test_nan_input_after_initialization(name: str, reference: list[list[float]]) -> None:
    """NaN input between steps: fmi2Error naming the input; the instance stays in
    stepComplete and continues bit-identically to a run without the bad call."""
    k = N_GOOD // 2
    ops = [["setup"], *sets(GOOD), ["enter"], ["exit"], ["step", k], ["set", name, math.nan],
           ["get", name], ["step", N_GOOD - k]]
    res = in_child("child_ops", ops=ops)
    recs = res["ops"]
    assert_error(recs[-3], name, "nan", "finite")
    assert recs[-2]["value"] == float(GOOD.get(name, 0.0)), "the rejected NaN was stored"
    assert recs[-1]["status"] == OK, recs[-1]["log"]
    assert recs[-4]["value"] + recs[-1]["value"] == reference


def test_nan_message_states_allowed_range() -> None:
    ops = [["setup"], ["set", "actuator.input[1]", math.nan]]
    rec = in_child("child_ops", ops=ops)["ops"][-1]
    assert_error(rec, "actuator.input[1]", "nan", declared_range("actuator.input[1]"))


# ---------------------------------------------------------------------------------------------
# rejected by fmi2ExitInitializationMode


def test_zero_actuator_stiffness_with_coupled_flap(reference: list[list[float]]) -> None:
    """actuator.stiffness = 0 passes the declared range [0, 1e9] but the coupled flap needs a
    spring: the error names the value, the rule (> 0) and flap.model."""
    rec, res = run_bad_then_recover({"actuator.stiffness": 0.0}, "instantiated")
    assert rec["op"] == ["exit"]
    assert_error(rec, "actuator.stiffness = 0", "> 0", "flap.model = 1")
    assert_recovered(res, reference)


@pytest.mark.parametrize("where", ["instantiated", "initializationMode"])
def test_flap_outside_blade(where: str, reference: list[list[float]]) -> None:
    """flap.midspan = 0.99 with the default 0.9144 m span: the flap would end at 1.078 R.
    Allowed midspan range [e/R + s/2R, 1 - s/2R] = [0.138235, 0.911765]."""
    half = 0.5 * SPAN / R
    lo, hi = E_ROOT / R + half, 1.0 - half
    rec, res = run_bad_then_recover({"flap.midspan": 0.99}, where)
    assert rec["op"] == ["exit"]
    assert_error(rec, "flap.midspan = 0.99", f"[{lo:g}, {hi:g}]")
    assert_recovered(res, reference)


def test_more_modes_than_dofs(reference: list[list[float]]) -> None:
    """One cantilevered element has 15 - 6 = 9 free DOFs (docs/BLADE.md): 16 modes are
    refused with the allowed range 1..9."""
    bad = {"blade.root.type": 0, "blade.nElements": 1, "blade.nModes": 16}
    rec, res = run_bad_then_recover(bad, "instantiated")
    assert rec["op"] == ["exit"]
    text = assert_error(rec, "blade.nModes = 16", "allowed 1..")
    m = re.search(r"allowed 1\.\.(\d+)", text)
    assert m and int(m.group(1)) == 9, text
    assert_recovered(res, reference)


def test_zero_lift_slope(reference: list[list[float]]) -> None:
    """aero.liftSlope = 0 is inside the declared [0, 20] but the analytic section needs a
    positive slope: refused at initialization with the range (0, 20]."""
    rec, res = run_bad_then_recover({"aero.liftSlope": 0.0}, "instantiated")
    assert rec["op"] == ["exit"]
    assert_error(rec, "aero.liftSlope = 0", "(0, 20]")
    assert_recovered(res, reference)


def test_missing_properties_file(reference: list[list[float]]) -> None:
    rec, res = run_bad_then_recover({"blade.propertiesFile": "/nonexistent.csv"}, "instantiated")
    assert rec["op"] == ["exit"]
    assert_error(rec, "blade.propertiesFile", "/nonexistent.csv", "cannot open")
    assert_recovered(res, reference)


def _csv_lines() -> tuple[str, list[list[str]]]:
    lines = [ln for ln in (DATA / "blade_mdart.csv").read_text().splitlines()
             if ln.strip() and not ln.startswith("#")]
    return lines[0], [ln.split(",") for ln in lines[1:]]


def _malformed_csvs(tmp: Path) -> dict[str, tuple[Path, tuple[str, ...]]]:
    """name -> (file, fragments the error must hold)."""
    header, rows = _csv_lines()
    cols = header.split(",")
    out: dict[str, tuple[Path, tuple[str, ...]]] = {}

    def write(name: str, hdr: list[str], body: list[list[str]], *frag: str) -> None:
        p = tmp / f"{name}.csv"
        p.write_text("\n".join([",".join(hdr)] + [",".join(r) for r in body]) + "\n")
        out[name] = (p, frag)

    bad = [r[:] for r in rows]
    bad[2][cols.index("mass")] = "abc"
    write("non_numeric", cols, bad, "line 4", "mass", "'abc'", "not a finite number")
    gj = cols.index("GJ")
    write("missing_column", [c for c in cols if c != "GJ"],
          [[v for j, v in enumerate(r) if j != gj] for r in rows], "'GJ'", "missing")
    bad = [r[:] for r in rows]
    bad[3][cols.index("EI_flap")] = "-5"
    write("negative_EI", cols, bad, "row 4", "EI_flap = -5", "allowed > 0")
    write("not_ascending", cols, [rows[0], rows[2], rows[1], *rows[3:]],
          "row 3", f"r = {float(rows[1][0]):g}", "not ascending", "strictly increasing")
    write("single_row", cols, rows[:1], "1 data rows", "allowed 2..")
    write("header_only", cols, [], "0 data rows", "allowed 2..")
    empty = tmp / "empty.csv"
    empty.write_text("")
    out["empty"] = (empty, ("no header row",))
    return out


@pytest.mark.parametrize("case", ["non_numeric", "missing_column", "negative_EI",
                                  "not_ascending", "single_row", "header_only", "empty"])
def test_malformed_properties_csv(case: str, tmp_path: Path,
                                  reference: list[list[float]]) -> None:
    """A malformed sectional-property CSV: the error names blade.propertiesFile, the file,
    the line/row and column, the bad value and what is allowed."""
    path, frag = _malformed_csvs(tmp_path)[case]
    rec, res = run_bad_then_recover({"blade.propertiesFile": str(path)}, "initializationMode")
    assert rec["op"] == ["exit"]
    assert_error(rec, "blade.propertiesFile", str(path), *frag)
    assert_recovered(res, reference)


def _bad_c81(tmp: Path, case: str) -> tuple[Path, tuple[str, ...]]:
    text = (DATA / "hh06.c81").read_text()
    lines = text.splitlines()
    p = tmp / f"{case}.c81"
    if case == "truncated_half":
        p.write_text("\n".join(lines[: len(lines) // 2]) + "\n")
        return p, ("unexpected end of file",)
    if case == "truncated_header":
        first = next(i for i, ln in enumerate(lines) if ln.startswith("DELTA_F"))
        p.write_text("\n".join(lines[: first + 3]) + "\n")
        return p, ("unexpected end of file",)
    if case == "garbage":  # binary: the first line holds a NUL byte (rf_file.c)
        p.write_bytes(bytes(range(256)) * 16)
        return p, ("NUL byte",)
    if case == "garbage_text":
        p.write_text("this is not a table\n" * 20)
        return p, ("C81 header",)
    if case == "empty":
        p.write_text("")
        return p, ("no C81 table",)
    raise ValueError(case)


@pytest.mark.parametrize("case", ["truncated_half", "truncated_header", "garbage", "garbage_text",
                                  "empty"])
def test_malformed_c81(case: str, tmp_path: Path, reference: list[list[float]]) -> None:
    """aero.model = 2 with a truncated copy of hh06.c81 or garbage: the error names
    aero.airfoilFile, the file (FILE:LINE) and the problem."""
    path, frag = _bad_c81(tmp_path, case)
    rec, res = run_bad_then_recover({"aero.model": 2, "aero.airfoilFile": str(path)},
                                    "instantiated")
    assert rec["op"] == ["exit"]
    assert_error(rec, "aero.airfoilFile", f"{path}:", *frag)
    assert_recovered(res, reference)


def test_missing_c81(reference: list[list[float]]) -> None:
    rec, res = run_bad_then_recover({"aero.model": 2, "aero.airfoilFile": "/nonexistent.c81"},
                                    "instantiated")
    assert_error(rec, "aero.airfoilFile", "/nonexistent.c81", "cannot open")
    assert_recovered(res, reference)


@pytest.mark.parametrize("value", ["/work/x%zz.csv", "/work/x.csv%00.txt", "file://host/x.csv"])
def test_undecodable_file_names(value: str, reference: list[list[float]]) -> None:
    """A file parameter that cannot name a local file (invalid or NUL percent escape, a
    remote host) is an error naming the parameter, never silently another file."""
    rec, res = run_bad_then_recover({"blade.propertiesFile": value}, "instantiated")
    assert rec["op"] == ["exit"]
    assert_error(rec, "blade.propertiesFile", value)
    assert_recovered(res, reference)


def test_percent_escape_is_error_not_other_file(tmp_path: Path) -> None:
    """'blade_mdart.csv%00.txt' once opened blade_mdart.csv (the escape truncated the path):
    with the real file beside it, the bad name must still be refused."""
    good = tmp_path / "blade_mdart.csv"
    good.write_text((DATA / "blade_mdart.csv").read_text())
    for bad in (f"{good}%00.txt", f"{good}%zz", f"file://{good}%0"):
        rec, _ = run_bad_then_recover({"blade.propertiesFile": bad}, "instantiated")
        assert_error(rec, "blade.propertiesFile", bad)


@pytest.mark.parametrize("param, extra", [
    ("blade.propertiesFile", {}),
    ("aero.airfoilFile", {"aero.model": 2,
                          "blade.propertiesFile": str(DATA / "blade_mdart.csv")}),
])
def test_default_file_without_resources(param: str, extra: dict[str, Any]) -> None:
    """No resourceLocation and the file parameter left empty (= the file from resources):
    fmi2Error naming the parameter; giving the file explicitly then works after reset."""
    ops: list[list[Any]] = [["setup"], *sets(FAST), *sets(extra), ["enter"], ["exit"], ["reset"],
                            ["setup"], *sets(FAST), *sets(extra),
                            ["set", param, str(DATA / ("hh06.c81" if param == "aero.airfoilFile"
                                                       else "blade_mdart.csv"))],
                            ["enter"], ["exit"], ["step", 2]]
    res = in_child("child_ops", ops=ops, resource_uri=None)
    assert res["instantiated"], res["log"]
    recs = res["ops"]
    exit1 = next(r for r in recs if r["op"] == ["exit"])
    assert_error(exit1, param, "resources")
    assert recs[-1]["status"] == OK and len(recs[-1]["value"]) == 2, recs[-1]["log"]


def test_free_right_after_failed_initialization() -> None:
    """fmi2FreeInstance straight after a failed fmi2ExitInitializationMode (no reset), and
    every call allowed in the error state behaves: Get works, DoStep/Set are refused."""
    ops = [["setup"], ["set", "flap.midspan", 0.99], ["enter"], ["exit"],
           ["get", "hub.force[3]"], ["step", 1], ["set", "actuator.input[1]", 0.0]]
    res = in_child("child_ops", ops=ops)
    recs = res["ops"]
    assert recs[3]["status"] == ERROR
    assert recs[4]["status"] == OK
    assert_error(recs[5], "fmi2DoStep", "error")
    assert_error(recs[6], "fmi2SetReal", "error")
    assert res["freed"]


# ---------------------------------------------------------------------------------------------
# Mach beyond every table


def test_mach_beyond_tables_is_counted() -> None:
    """air.speedOfSound = 100 m/s puts the outer blade at M ~ 2 (> 0.9, the last Mach column
    of hh06.c81): the look-ups are held at the table edge, counted in aero.clampCount, and the
    outputs stay finite (docs/C81.md 'Look-up')."""
    sv = dict(FAST, **{"aero.model": 2, "air.speedOfSound": 100.0})
    ops = [["setup"], *sets(sv), ["enter"], ["exit"], ["step", 5], ["get", "aero.clampCount"]]
    res = in_child("child_ops", ops=ops)
    steps, clamps = res["ops"][-2], res["ops"][-1]
    assert steps["status"] == OK, steps["log"]
    assert all(math.isfinite(x) for row in steps["value"] for x in row)
    assert clamps["value"] > 0
    # the same rotor at the real speed of sound in forward flight: no clamping
    sv = dict(FAST, **{"aero.model": 2, "flight.advanceRatio": 0.2})
    ops = [["setup"], *sets(sv), ["enter"], ["exit"], ["step", 5], ["get", "aero.clampCount"]]
    res = in_child("child_ops", ops=ops)
    assert res["ops"][-1]["value"] == 0


def test_mach_beyond_tables_logs_warning() -> None:
    """With logging on, the first clamped look-up of a step is logged as a warning naming
    Mach, alpha and delta."""
    sv = dict(FAST, **{"aero.model": 2, "air.speedOfSound": 100.0})
    ops = [["setup"], *sets(sv), ["enter"], ["exit"], ["step", 3]]
    res = in_child("child_ops", ops=ops, logging_on=True)
    step = res["ops"][-1]
    warnings = [m for m in step["log"] if m[0] == WARNING]
    assert warnings, f"no warning logged for clamped look-ups: {step['log']}"
    text = warnings[0][2]
    for word in ("Mach", "alpha", "delta"):
        assert word in text, text
    assert len(warnings) <= 3, "more than one clamp warning per step"


# ---------------------------------------------------------------------------------------------
# a failed fmi2DoStep, then fmi2SetFMUstate


def child_failed_step_rollback(n_before: int, n_after: int) -> dict[str, Any]:
    """Runs GOOD for n_before steps, saves the state, runs n_after steps (the reference), then
    offers a state whose actuator.input[1] bytes were replaced by NaN (the old way to make a
    step fail past the glue's finite check; format 2 refuses it: checksum, and the payload's
    variables are range-checked); rolls back to the saved state and runs n_after steps again."""
    un = fc.unpack(fmu_file())
    h = fc.default_step(un.fmu)
    s = fc.Slave(un)
    out: dict[str, Any] = {}
    try:
        s.initialize(GOOD)
        s.run(0.0, n_before, h)
        t0 = n_before * h
        good = s.fmu.getFMUstate()
        out["saved_outputs"] = [float(x) for x in s.read_outputs()]
        out["saved_time"] = _last_time(s)
        out["ref"] = s.run(t0, n_after, h).tolist()
        # a state equal to `good` except actuator.input[1] = NaN
        s.fmu.setFMUstate(good)
        marker = 0.123456789012345
        assert _set(s, "actuator.input[1]", marker) == OK
        blob = bytearray(s.fmu.serializeFMUstate(s.fmu.getFMUstate()))
        mb = bytes(ctypes.c_double(marker))
        out["marker_hits"] = blob.count(mb)
        blob = blob.replace(mb, bytes(ctypes.c_double(math.nan)))
        n0 = len(s.messages)
        buf = (ctypes.c_char * len(blob)).from_buffer_copy(bytes(blob))
        bad = fc.fmi2FMUstate()
        out["deserialize_bad"] = s.call("fmi2DeSerializeFMUstate", buf, ctypes.c_size_t(len(blob)),
                                        ctypes.byref(bad))
        out["deserialize_log"] = s.messages[n0:]
        out["restore_good"] = s.call("fmi2SetFMUstate", good)
        out["restored_outputs"] = [float(x) for x in s.read_outputs()]
        out["restored_time"] = _last_time(s)
        out["again"] = s.run(t0, n_after, h).tolist()
        s.fmu.freeFMUstate(good)
    finally:
        s.free()
    return out


def test_failed_step_rolled_back_with_set_fmu_state() -> None:
    """A state with a NaN input (corrupted bytes) is refused by fmi2DeSerializeFMUstate with
    the reason logged, and the instance is untouched: fmi2SetFMUstate to a state saved before
    brings it back, and it then continues bit-identically to the run that never saw the bad
    bytes.  (A model failure inside fmi2DoStep and the rollback out of the error state are
    tested on GlueTest, test_fmi_glue.py::test_rollback_out_of_error_state, and on a
    diverging flap below.)"""
    r = in_child("child_failed_step_rollback", n_before=8, n_after=6)
    assert r["marker_hits"] >= 1
    assert r["deserialize_bad"] == ERROR
    texts = [m[2] for m in r["deserialize_log"] if m[0] >= ERROR]
    assert any("rejected" in t for t in texts), texts
    assert r["restore_good"] == OK
    assert r["restored_outputs"] == r["saved_outputs"]
    assert r["restored_time"] == r["saved_time"]
    assert r["again"] == r["ref"], "the run after the rollback differs from the reference"


def child_diverging_run(start: dict[str, Any], n: int) -> dict[str, Any]:
    """Steps until the first non-OK status; then rolls back to the state saved before that
    step and repeats it."""
    un = fc.unpack(fmu_file())
    h = fc.default_step(un.fmu)
    s = fc.Slave(un)
    out: dict[str, Any] = {"failed_at": None}
    try:
        s.initialize(start)
        st_ = s.fmu.getFMUstate()
        for k in range(n):
            assert s.call("fmi2GetFMUstate", ctypes.byref(st_)) == OK
            before = [float(x) for x in s.read_outputs()]
            n0 = len(s.messages)
            st = s.call("fmi2DoStep", ctypes.c_double(k * h), ctypes.c_double(h), 1)
            outs = [float(x) for x in s.read_outputs()]
            if st != OK:
                out.update(failed_at=k, status=st, log=s.messages[n0:], before=before,
                           after=outs)
                out["restore"] = s.call("fmi2SetFMUstate", st_)
                out["restored"] = [float(x) for x in s.read_outputs()]
                n0 = len(s.messages)
                out["repeat"] = s.call("fmi2DoStep", ctypes.c_double(k * h), ctypes.c_double(h), 1)
                out["repeat_log"] = s.messages[n0:]
                break
            out["last"] = outs
        s.fmu.freeFMUstate(st_)
    finally:
        s.free()
    return out


def test_soft_flap_either_runs_or_fails_cleanly() -> None:
    """An extreme flap (I_f = 1e-7 kg m2, k_a = 1e-3 N m/rad, 72 steps/rev: the aerodynamic
    hinge stiffness is ~1e5 times the spring) must either run with finite outputs or fail with
    fmi2Error and a message naming solver.stepsPerRev -- never return NaN with fmi2OK; after
    a failure the pre-step state is restored by fmi2SetFMUstate and the repeated step fails
    the same way (deterministic)."""
    sv = dict(GOOD, **{"flap.inertia": 1e-7, "actuator.stiffness": 1e-3,
                       "actuator.damping": 0.0})
    r = in_child("child_diverging_run", start=sv, n=60)
    if r["failed_at"] is None:
        assert all(math.isfinite(x) for x in r["last"])
        return
    assert r["status"] == ERROR
    texts = [m[2] for m in r["log"] if m[0] >= ERROR]
    assert any("solver.stepsPerRev" in t for t in texts), texts
    assert all(math.isfinite(x) for x in r["after"]), "failed step published non-finite outputs"
    assert r["restore"] == OK
    assert r["restored"] == r["before"]
    assert r["repeat"] == ERROR
    assert [m[2] for m in r["repeat_log"]] == [m[2] for m in r["log"]]


# ---------------------------------------------------------------------------------------------
# issue 11: file readers, flap longer than the blade, huge start times, dependencies


def _fast_exit(rec_ops: list[list[Any]], timeout: float = 60) -> dict[str, Any]:
    return fc.run_in_child(__file__, "child_ops", timeout=timeout, ops=rec_ops)


@pytest.mark.parametrize("param, extra", [
    ("blade.propertiesFile", {}),
    ("aero.airfoilFile", {"aero.model": 2}),
])
@pytest.mark.parametrize("kind", ["device", "nul", "oversize"])
def test_file_readers_refuse_binary_and_huge_files(param: str, extra: dict[str, Any], kind: str,
                                                   tmp_path: Path) -> None:
    """/dev/zero (never returned: NUL bytes, no newline, no end), a 64 kB file of NUL bytes,
    and a 17 MiB file (above the documented 16 MiB limit, rf_file.h) given as a file
    parameter: fmi2ExitInitializationMode returns fmi2Error within the child's 60 s, naming
    the parameter and the reason (not a regular file / NUL byte / larger than the allowed)."""
    if kind == "device":
        path, why = "/dev/zero", "not a regular file"
    elif kind == "nul":
        path, why = str(tmp_path / "zeros.dat"), "NUL byte"
        Path(path).write_bytes(bytes(65536))
    else:
        path, why = str(tmp_path / "huge.csv"), "larger than the allowed"
        with open(path, "wb") as f:
            f.truncate(17 * 1024 * 1024)
    res = _fast_exit([["setup"], *sets(FAST), *sets(extra), ["set", param, path], ["enter"], ["exit"]])
    assert_error(res["ops"][-1], param, why)


def test_flap_longer_than_blade() -> None:
    """flap.spanLength = 6 m on a blade of R - e = 5.1816 - 0.25908 = 4.92252 m: the error
    names the span and its allowed range (0, 4.92252] m (it printed an inverted midspan
    range [5.44, -4.39] before)."""
    rec, _res = run_bad_then_recover({"flap.spanLength": 6.0}, "instantiated")
    text = assert_error(rec, "flap.spanLength = 6", f"(0, {R - E_ROOT:g}] m")
    assert "midspan range" not in text, text


def child_start_time(t0: float, n: int) -> dict[str, Any]:
    un = fc.unpack(fmu_file())
    h = fc.default_step(un.fmu)
    s = fc.Slave(un)
    s.call("fmi2SetupExperiment", 0, ctypes.c_double(0.0), ctypes.c_double(t0), 0, ctypes.c_double(0.0))
    for k, v in GOOD.items():
        _set(s, k, v)
    s.call("fmi2EnterInitializationMode")
    out: dict[str, Any] = {"exit": s.call("fmi2ExitInitializationMode"), "codes": []}
    t = t0
    for _ in range(n):
        st = s.call("fmi2DoStep", ctypes.c_double(t), ctypes.c_double(h), 1)
        out["codes"].append(st)
        if st != OK:
            break
        t += h
    out["outputs"] = [float(x) for x in s.read_outputs()]
    out["log"] = [m[2] for m in s.messages if m[0] >= ERROR]
    s.free()
    return out


def test_huge_start_time_exact_or_clear_error() -> None:
    """The rotor keeps its time relative to the start: 100 steps from startTime = 1e12 s give
    exactly the outputs of 100 steps from 0 (they drifted: F_z -71.6 kN instead of -63.5 kN
    after 200 steps).  From 1e13 s the default step (4.25e-4 s) is below the resolution of
    the time (ulp(1e13) = 2e-3 s): fmi2DoStep returns fmi2Error naming the start time and the
    allowed range, not "step size 0 s"."""
    a = in_child("child_start_time", t0=0.0, n=100)
    b = in_child("child_start_time", t0=1e12, n=100)
    assert a["codes"] == [OK] * 100 and b["codes"] == [OK] * 100, (a["log"], b["log"])
    assert b["outputs"] == a["outputs"]
    c = in_child("child_start_time", t0=1e13, n=2)
    assert c["codes"][0] == ERROR, c
    assert any("start time 1e+13" in t or "start time 10000000000000" in t for t in c["log"]), c["log"]
    assert not any("step size 0 s" in t for t in c["log"]), c["log"]


def test_output_dependencies_empty() -> None:
    """RotorFlap updates its outputs only in fmi2DoStep (no output follows an input at the
    same communication point): every <Outputs> entry declares dependencies="" so importers
    do not iterate an algebraic loop (FMI 2.0.4 section 2.2.8); fmpy validates the file."""
    import xml.etree.ElementTree as ET
    import zipfile

    with zipfile.ZipFile(fmu_file()) as z:
        root = ET.fromstring(z.read("modelDescription.xml"))
    unknowns = root.findall("./ModelStructure/Outputs/Unknown")
    assert unknowns and all(u.get("dependencies") == "" for u in unknowns)
    from fmpy.validation import validate_fmu

    assert validate_fmu(str(fmu_file())) == []


# ---------------------------------------------------------------------------------------------


if __name__ == "__main__":
    result = globals()[sys.argv[1]](**json.loads(sys.argv[2]))
    print("RESULT " + json.dumps(result))
