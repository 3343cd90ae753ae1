"""Speed of RotorFlap.fmu: real-time factor and where the time goes.

    python benchmarks/bench_rotor.py [--repeats 5] [--revs 10] [--write]

Every variant runs in this one process invocation, `--repeats` times, interleaved, and the
median is reported, so the ratios are side by side on the same machine state. The C driver
(benchmarks/fmu_driver.c, compiled here against fmpy's FMI headers) steps the FMU binary with
no Python in the loop; the fmpy rows step the same binary through fmpy's FMU2Slave, so their
difference is the importer (FMI + Python) overhead. With `--callgrind` the default case also
runs under valgrind's callgrind and the instruction share of each function is listed
(instructions, not seconds: repeatable whatever else the machine does). `--write` replaces the
generated section of benchmarks/README.md.
"""

from __future__ import annotations

import argparse
import math
import os
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
import zipfile
from pathlib import Path

import fmpy
from fmpy import read_model_description
from fmpy.fmi2 import FMU2Slave

HERE = Path(__file__).resolve().parent
REPO = HERE.parent
sys.path.insert(0, str(REPO))
import rotorflap_fmu

OMEGA = 392.0 * 2.0 * math.pi / 60.0
REV = 2.0 * math.pi / OMEGA
FLIGHT = {"control.collective": math.radians(14.0), "flight.advanceRatio": 0.3,
          "flight.shaftAngle": math.radians(8.8)}
# what the harness's closed loop reads from the rotor at every communication point
# (harness/cosim.py): rotor.azimuth, hub.force[1..3], hub.moment[1..2]
COUPLING = ("rotor.azimuth", "hub.force[1]", "hub.force[2]", "hub.force[3]", "hub.moment[1]",
            "hub.moment[2]")
# and what it sets after every step (the controller's flap commands)
COMMANDS = tuple(f"actuator.input[{i}]" for i in range(1, 6))


def write_readme(tag: str, title: str, text: str) -> None:
    """Replaces the block between <!-- tag:begin --> and <!-- tag:end --> of
    benchmarks/README.md with text (appends a section with title when it is not there)."""
    readme = HERE / "README.md"
    old = readme.read_text() if readme.exists() else ""
    begin, end = f"<!-- {tag}:begin -->", f"<!-- {tag}:end -->"
    block = f"{begin}\n{text}\n{end}"
    if begin in old:
        new = re.sub(re.escape(begin) + ".*?" + re.escape(end), lambda _m: block, old,
                     flags=re.DOTALL)
    else:
        new = old + ("\n" if old else "") + f"## {title}\n\n" + block + "\n"
    tmpf = readme.with_suffix(".tmp")
    tmpf.write_text(new)
    os.replace(tmpf, readme)


def build_driver(tmp: Path) -> Path:
    exe = tmp / "fmu_driver"
    inc = Path(fmpy.__file__).parent / "c-code"
    subprocess.run(["cc", "-std=c11", "-O2", "-Wall", "-Wextra", "-Werror", f"-I{inc}",
                    str(HERE / "fmu_driver.c"), "-o", str(exe), "-ldl", "-lm"], check=True)
    return exe


class Unpacked:
    def __init__(self, fmu: Path, tmp: Path):
        self.dir = tmp / fmu.stem
        with zipfile.ZipFile(fmu) as z:
            z.extractall(self.dir)
        self.md = read_model_description(str(fmu))
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.binary = self.dir / "binaries" / "linux64" / f"{fmu.stem}.so"

    def args(self, params: dict[str, float | int]) -> list[str]:
        out = []
        for k, v in params.items():
            var = self.vars[k]
            if var.type == "Integer":
                out.append(f"{var.valueReference}:i={int(v)}")
            elif var.type == "Boolean":
                out.append(f"{var.valueReference}:b={int(bool(v))}")
            else:
                out.append(f"{var.valueReference}={float(v)!r}")
        return out


def reads_arg(un: Unpacked, names: tuple[str, ...] | None, sets: bool = False) -> list[str]:
    """fmu_driver's reads=VR,... for these outputs (None: its default, hub.force[3]); with
    sets, sets=VR,... for the COMMANDS after every step."""
    out = ["sets=" + ",".join(str(un.vars[n].valueReference) for n in COMMANDS)] if sets else []
    if names:
        out.append("reads=" + ",".join(str(un.vars[n].valueReference) for n in names))
    return out


def run_c(exe: Path, un: Unpacked, params: dict, revs: int, comm: int,
          wrap: list[str] | None = None, read: int = 1,
          names: tuple[str, ...] | None = None, sets: bool = False) -> float:
    """Wall seconds per revolution; hub.force[3] (or `names`) read after every read-th
    doStep (with sets: the COMMANDS set after every doStep)."""
    cmd = [*(wrap or []), str(exe), str(un.binary), str(un.dir), un.md.guid, str(revs),
           str(comm), *un.args(params), f"read={read}", *reads_arg(un, names, sets)]
    res = subprocess.run(cmd, check=True, capture_output=True, text=True)
    return float(res.stdout.split()[0])


def instructions_per_rev(exe: Path, un: Unpacked, params: dict, comm: int, read: int,
                         tmp: Path, names: tuple[str, ...] | None = None,
                         sets: bool = False) -> float:
    """Instructions per revolution under callgrind: (3 revolutions - 1) / 2, so the
    initialization drops out (deterministic, whatever else the machine does)."""
    counts = []
    for revs in (3, 1):
        out = tmp / f"ir{revs}.out"
        cmd = ["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}", str(exe),
               str(un.binary), str(un.dir), un.md.guid, str(revs), str(comm),
               *un.args(params), f"read={read}", *reads_arg(un, names, sets)]
        res = subprocess.run(cmd, check=True, capture_output=True, text=True)
        counts.append(int(re.search(r"Collected : (\d+)", res.stderr).group(1)))
    return (counts[0] - counts[1]) / 2.0


def open_fmpy(un: Unpacked, params: dict, name: str = "b") -> FMU2Slave:
    """An instance through fmpy, initialized with params (names), ready to step."""
    fmu = FMU2Slave(guid=un.md.guid, unzipDirectory=str(un.dir),
                    modelIdentifier=un.md.coSimulation.modelIdentifier, instanceName=name)
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    for k, v in params.items():
        var = un.vars[k]
        if var.type == "Integer":
            fmu.setInteger([var.valueReference], [int(v)])
        elif var.type == "Boolean":
            fmu.setBoolean([var.valueReference], [bool(v)])
        else:
            fmu.setReal([var.valueReference], [float(v)])
    fmu.exitInitializationMode()
    return fmu


def run_fmpy(un: Unpacked, params: dict, revs: int, comm: int) -> float:
    fmu = open_fmpy(un, params)
    h = REV / comm
    vr = [un.vars["hub.force[3]"].valueReference]
    t = 0.0
    t0 = time.perf_counter()
    for _ in range(revs * comm):
        fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        t += h
        fmu.getReal(vr)
    wall = (time.perf_counter() - t0) / revs
    fmu.terminate()
    fmu.freeInstance()
    return wall


def build_nb(nb: int, tmp: Path) -> Path:
    """RotorFlap.fmu built for nb blades (CMake option ROTORFLAP_NB)."""
    bdir = tmp / f"build-nb{nb}"
    subprocess.run(["cmake", "-S", str(REPO), "-B", str(bdir), "-DCMAKE_BUILD_TYPE=Release",
                    f"-DROTORFLAP_NB={nb}"], check=True, capture_output=True)
    subprocess.run(["cmake", "--build", str(bdir), "-j2", "--target", "RotorFlap_fmu"], check=True,
                   capture_output=True)
    found = list(bdir.rglob("RotorFlap.fmu"))
    if not found:
        raise RuntimeError(f"no RotorFlap.fmu in {bdir}")
    return found[0]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--revs", type=int, default=10)
    ap.add_argument("--comm", type=int, default=36, help="communication steps per revolution")
    ap.add_argument("--blades", default="3,4,5,7", help="blade counts to build and time")
    ap.add_argument("--callgrind", action="store_true")
    ap.add_argument("--write", action="store_true", help="update benchmarks/README.md")
    a = ap.parse_args(argv)
    tmp = Path(tempfile.mkdtemp(prefix="rf_bench_"))
    try:
        exe = build_driver(tmp)
        un = Unpacked(rotorflap_fmu.fmu_path("RotorFlap"), tmp)
        cases: list[tuple[str, str, dict, str]] = [
            ("default (8 modes, 20 stations, Pitt-Peters, 360 steps/rev, 1 correction)", "c",
             FLIGHT, "default"),
            ("same through fmpy (FMI + Python overhead)", "fmpy", FLIGHT, "fmpy"),
            ("vacuum: structure + flap dynamics only", "c", {**FLIGHT, "air.density": 0.0}, "vac"),
            ("uniform inflow", "c", {**FLIGHT, "inflow.model": 1}, "unif"),
            ("Drees inflow", "c", {**FLIGHT, "inflow.model": 2}, "drees"),
            ("Peters-He wake (M = 6, S = 3: 39 states)", "c", {**FLIGHT, "inflow.model": 4},
             "ph"),
            ("Peters-He M = 5, S = 2 (22 states)", "c",
             {**FLIGHT, "inflow.model": 4, "inflow.petersHe.maxHarmonic": 5,
              "inflow.petersHe.radialShapes": 2}, "ph52"),
            ("Peters-He M = 12, S = 6 (150 states, the capacity)", "c",
             {**FLIGHT, "inflow.model": 4, "inflow.petersHe.maxHarmonic": 12,
              "inflow.petersHe.radialShapes": 6}, "ph126"),
            ("2 corrections", "c", {**FLIGHT, "solver.maxIterations": 2}, "it2"),
            ("180 steps/rev", "c", {**FLIGHT, "solver.stepsPerRev": 180}, "s180"),
            ("720 steps/rev", "c", {**FLIGHT, "solver.stepsPerRev": 720}, "s720"),
            ("prescribed flap", "c", {**FLIGHT, "flap.model": 2}, "presc"),
            ("aero.unsteady = 1: attached-flow indicial", "c", {**FLIGHT, "aero.unsteady": 1},
             "ua1"),
            ("aero.unsteady = 2: dynamic stall (analytic section)", "c",
             {**FLIGHT, "aero.unsteady": 2}, "ua2"),
            ("C81 table (aero.model = 2), quasi-steady", "c", {**FLIGHT, "aero.model": 2}, "c81"),
            ("C81 table, aero.unsteady = 2: dynamic stall", "c",
             {**FLIGHT, "aero.model": 2, "aero.unsteady": 2}, "c81ua2"),
        ]
        cases += [
            (("communication at every internal step (360 per revolution), hub.force[3] read "
             "after each"), "c360r1", FLIGHT, "every"),
            ("communication at every internal step, hub.force[3] read after every tenth",
             "c360r10", FLIGHT, "tenth"),
            (("communication at every internal step, the harness's coupling outputs (azimuth, "
             "3 hub forces, 2 moments) read after each"), "c360r1h", FLIGHT, "everyh"),
            (("communication at every internal step, the coupling outputs read after every "
             "tenth"), "c360r10h", FLIGHT, "tenthh"),
            (("communication at every internal step, the 5 actuator inputs set after each, the "
             "coupling outputs read after each (the closed loop)"), "c360r1hs", FLIGHT,
             "everyhs"),
            (("communication at every internal step, the actuator inputs set after each, the "
             "coupling outputs read after every tenth"), "c360r10hs", FLIGHT, "tenthhs"),
        ]
        for m in (2, 4, 12, 16):
            cases.append((f"{m} modes", "c", {**FLIGHT, "blade.nModes": m}, f"m{m}"))
        for s in (10, 40):
            cases.append((f"{s} stations", "c", {**FLIGHT, "aero.stations": s}, f"st{s}"))
        nb_fmus = {}
        for nb in [int(x) for x in a.blades.split(",") if x]:
            if nb == 5:
                continue
            nb_fmus[nb] = Unpacked(build_nb(nb, tmp / f"nb{nb}"), tmp / f"nb{nb}")
            cases.append((f"{nb} blades", f"nb{nb}", FLIGHT, f"nb{nb}"))
        times: dict[str, list[float]] = {key: [] for *_, key in cases}
        for _ in range(a.repeats):
            for _label, how, params, key in cases:
                if how == "fmpy":
                    times[key].append(run_fmpy(un, params, a.revs, a.comm))
                elif how.startswith("c360r"):
                    mode = how[5:].lstrip("0123456789")
                    times[key].append(run_c(exe, un, params, a.revs, 360,
                                            read=int(how[5:len(how) - len(mode)]),
                                            names=COUPLING if "h" in mode else None,
                                            sets="s" in mode))
                elif how.startswith("nb"):
                    times[key].append(run_c(exe, nb_fmus[int(how[2:])], params, a.revs, a.comm))
                else:
                    times[key].append(run_c(exe, un, params, a.revs, a.comm))
        med = {k: statistics.median(v) for k, v in times.items()}
        base = med["default"]
        lines = [
            (f"Machine: {os.cpu_count()} cores; `python benchmarks/bench_rotor.py --repeats "
             f"{a.repeats} --revs {a.revs}`; mu = 0.3, shaft 8.8 deg, {a.comm} communication "
             "steps per revolution; medians of interleaved repeats."),
            "",
            "| case | wall per revolution (ms) | real-time factor | time vs default |",
            "|---|---|---|---|",
        ]
        for label, _how, _p, key in cases:
            lines.append(f"| {label} | {med[key] * 1e3:.2f} | {REV / med[key]:.1f} | "
                         f"{med[key] / base:.2f} |")
        aero_share = 1.0 - med["vac"] / base
        lines += [
            "",
            (f"Where the time goes (default case): structure + flap dynamics + FMI glue "
             f"{med['vac'] / base:.0%} (the vacuum run), aerodynamics and inflow "
             f"{aero_share:.0%}; Pitt-Peters vs uniform inflow "
             f"{med['default'] / med['unif']:.2f}x; Peters-He (default) vs Pitt-Peters "
             f"{med['ph'] / med['default']:.2f}x; the importer (fmpy + Python) adds "
             f"{(med['fmpy'] - base) / base:.0%} at {a.comm} steps per revolution."),
            "",
            (f"Communicating every internal step (360 doSteps per revolution) costs "
             f"{med['every'] / med['tenth']:.2f}x communicating every tenth when hub.force[3] "
             f"is read after each, {med['everyh'] / med['tenthh']:.2f}x when the harness's "
             f"coupling outputs are, {med['everyhs'] / med['tenthhs']:.2f}x with the actuator "
             "inputs set after every step (outputs on demand: a read computes only its "
             "output's group, at the state reached, with the step's air loads; a set keeps "
             "the step's inputs)."),
        ]
        if a.callgrind and shutil.which("valgrind"):
            ir = {k: instructions_per_rev(exe, un, FLIGHT, c, rd, tmp, names)
                  for k, c, rd, names in (("d", a.comm, 1, None), ("e", 360, 1, None),
                                          ("t", 360, 10, None), ("n", 360, 0, None),
                                          ("eh", 360, 1, COUPLING), ("th", 360, 10, COUPLING))}
            ir["ehs"] = instructions_per_rev(exe, un, FLIGHT, 360, 1, tmp, COUPLING, sets=True)
            ir["ths"] = instructions_per_rev(exe, un, FLIGHT, 360, 10, tmp, COUPLING, sets=True)
            lines += ["", (f"Instructions per revolution (callgrind): default "
                           f"{ir['d'] / 1e6:.1f} M ({a.comm} reads of hub.force[3] per "
                           f"revolution); 360 doSteps with hub.force[3] read after each "
                           f"{ir['e'] / 1e6:.1f} M, after every tenth {ir['t'] / 1e6:.1f} M "
                           f"(ratio {ir['e'] / ir['t']:.2f}), never {ir['n'] / 1e6:.1f} M: a "
                           f"read of hub.force[3] costs {(ir['e'] - ir['n']) / 360 / 1e3:.0f} k "
                           f"instructions, one internal step {ir['n'] / 360 / 1e3:.0f} k; with "
                           f"the coupling outputs read {ir['eh'] / 1e6:.1f} M against "
                           f"{ir['th'] / 1e6:.1f} M (ratio {ir['eh'] / ir['th']:.2f}; "
                           f"{(ir['eh'] - ir['n']) / 360 / 1e3:.0f} k per read); the closed "
                           f"loop (the 5 actuator inputs set after every step) {ir['ehs'] / 1e6:.1f}"
                           f" M against {ir['ths'] / 1e6:.1f} M (ratio "
                           f"{ir['ehs'] / ir['ths']:.2f}).")]
            out = tmp / "cg.out"
            run_c(exe, un, FLIGHT, 2, a.comm,
                  wrap=["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}"])
            ann = subprocess.run(["callgrind_annotate", str(out)], check=True,
                                 capture_output=True, text=True).stdout
            rows = []
            for line in ann.splitlines():
                mm = re.match(r"\s*([\d,]+)\s+\(\s*([\d.]+)%\)\s+(\S+)", line)
                if mm and "PROGRAM TOTALS" not in line:
                    fn = mm.group(3).split(":")[-1].split(" ")[0]
                    rows.append((float(mm.group(2)), fn))
            lines += ["", ("Instruction share by function (callgrind, default case, 2 "
                           "revolutions including initialization):"), "", "| function | share |",
                      "|---|---|"]
            for share, fn in rows[:12]:
                lines.append(f"| `{fn}` | {share:.1f} % |")
        text = "\n".join(lines)
        print(text)
        if a.write:
            write_readme("bench_rotor", "RotorFlap.fmu speed", text)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
