"""Work-precision table of RotorFlap.fmu: work per revolution against the error of the 5/rev
hub loads, for the solver settings a user can pick.

    python benchmarks/bench_precision.py                 # mu = 0.3 and 0.1, prints the table
    python benchmarks/bench_precision.py --write         # also into benchmarks/README.md
    python benchmarks/bench_precision.py --mu 0.3 --revs 16 --callgrind

Flight condition: the bench rotor of bench_rotor.py (5 blades, default modes, Pitt-Peters,
collective 14 deg, shaft 8.8 deg at mu = 0.3 / 1.1 deg at mu = 0.1, flap inputs zero),
untrimmed, run --revs revolutions from rest and then one more recorded at every internal
step.  The 5/rev complex amplitude of each hub load (F_x, F_y, F_z, M_x, M_y in the hub frame)
is the Fourier integral over that revolution by the trapezoidal rule (both ends: second order
also for the non-periodic part, see harmonic5); the error of a setting is |X5 - X5_ref| / |X5_ref| against the
reference at the same station count: 2880 steps per revolution, solver.scheme = 1,
solver.maxIterations = 3, solver.tolerance = 1e-10 (the reference is the same whichever the
default scheme).  The same run with solver.scheme = 0
(Newmark) is printed as the reference's own uncertainty (the two schemes' converged answers
agree to about 1e-4; the 720-step Newmark run used before issue 10 item 1 is itself 2.5e-3
off).  The periodicity floor is the same measure between the last two revolutions of the
reference.

Work: instructions per revolution under callgrind (--callgrind: (3 revolutions - 1) / 2 through
benchmarks/fmu_driver.c, deterministic) and wall time per revolution of the C driver (one doStep
per internal step, the hub force read after every tenth; median of --repeats runs of 10
revolutions; the machine's load average is printed with it: 2 shared cores, noisy).
"""

from __future__ import annotations

import argparse
import math
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
from fmpy.fmi1 import FMICallException

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
import bench_rotor as br

SHAFT_DEG = {0.1: 1.1, 0.3: 8.8}
LOADS = ("hub.force[1]", "hub.force[2]", "hub.force[3]", "hub.moment[1]", "hub.moment[2]")
LABELS = ("F_x5", "F_y5", "F_z5", "M_x5", "M_y5")
REF = {"solver.stepsPerRev": 2880, "solver.maxIterations": 3, "solver.tolerance": 1e-10,
       "solver.scheme": 1}


def flight(mu: float) -> dict[str, float]:
    return {"control.collective": math.radians(14.0), "flight.advanceRatio": mu,
            "flight.shaftAngle": math.radians(SHAFT_DEG.get(round(mu, 2), 8.8))}


def harmonic5(un: br.Unpacked, params: dict, revs: int) -> tuple[np.ndarray, np.ndarray]:
    """5/rev complex amplitudes of LOADS over the last and the last-but-one revolution, by the
    trapezoidal rule over the spr + 1 samples of each (both ends): second order also for the
    part of the signal that is not periodic (a decaying transient), where the rectangle rule
    over spr samples is first order in the step and would add an error of its own that falls
    only as h."""
    spr = int(params.get("solver.stepsPerRev", 360))
    fmu = br.open_fmpy(un, params, "p")
    h = br.REV / spr
    vrs = [un.vars[n].valueReference for n in LOADS]
    t = 0.0
    for _ in range((revs - 1) * spr - 1):
        fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        t += h
    rec = np.empty((2 * spr + 1, len(LOADS)))
    for k in range(2 * spr + 1):
        fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        t += h
        rec[k] = fmu.getReal(vrs)
    fmu.terminate()
    fmu.freeInstance()
    psi = 2.0 * np.pi * np.arange(spr + 1) / spr
    e = np.exp(-5j * psi) * (2.0 / spr)
    e[0] *= 0.5
    e[-1] *= 0.5
    e = e[:, None]
    return (rec[spr:] * e).sum(axis=0), (rec[:spr + 1] * e).sum(axis=0)


def wall_per_rev(exe: Path, un: br.Unpacked, params: dict, repeats: int) -> float:
    spr = int(params.get("solver.stepsPerRev", 360))
    out = []
    for _ in range(repeats):
        cmd = [str(exe), str(un.binary), str(un.dir), un.md.guid, "10", str(spr),
               *un.args(params), f"read={max(spr // 36, 1)}"]
        res = subprocess.run(cmd, check=True, capture_output=True, text=True)
        out.append(float(res.stdout.split()[0]))
    return statistics.median(out)


def settings() -> list[tuple[str, dict]]:
    """(label: scheme | steps/rev | iterations | stations, parameters)"""
    rows = []
    for spr in (90, 120, 180, 360, 720):
        rows.append((f"0 | {spr} | 1 | 20", {"solver.stepsPerRev": spr, "solver.scheme": 0}))
    rows.append(("0 | 360 | 2 | 20", {"solver.stepsPerRev": 360, "solver.maxIterations": 2,
                                     "solver.scheme": 0}))
    for st in (10, 40):
        rows.append((f"0 | 360 | 1 | {st}", {"solver.stepsPerRev": 360, "aero.stations": st,
                                             "solver.scheme": 0}))
    for spr in (90, 120, 180, 360):
        rows.append((f"1 | {spr} | 1 | 20", {"solver.stepsPerRev": spr, "solver.scheme": 1}))
    for spr in (72, 90, 120, 180, 360):
        rows.append((f"2 | {spr} | 1 | 20", {"solver.stepsPerRev": spr, "solver.scheme": 2}))
    rows.append(("2 | 72 | 2 | 20", {"solver.stepsPerRev": 72, "solver.scheme": 2,
                                     "solver.maxIterations": 2}))
    rows.append(("2 | 90 | 1 | 10", {"solver.stepsPerRev": 90, "solver.scheme": 2,
                                     "aero.stations": 10}))
    return rows


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--mu", type=float, nargs="+", default=[0.3, 0.1])
    ap.add_argument("--revs", type=int, default=16, help="revolutions before the recorded one")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--callgrind", action="store_true",
                    help="also instructions per revolution under valgrind's callgrind")
    ap.add_argument("--write", action="store_true", help="update benchmarks/README.md")
    a = ap.parse_args(argv)
    import rotorflap_fmu

    tmp = Path(tempfile.mkdtemp(prefix="rf_prec_"))
    exe = br.build_driver(tmp)
    un = br.Unpacked(rotorflap_fmu.fmu_path("RotorFlap"), tmp)
    load = os.getloadavg()[0]
    cg = " --callgrind" if a.callgrind else ""
    lines = [
        (f"Machine: {os.cpu_count()} cores, load average {load:.1f} at the start; "
         f"`python benchmarks/bench_precision.py --revs {a.revs} --repeats {a.repeats}{cg}`. "
         "Error: |X5 - X5_ref| / |X5_ref| of the complex 5/rev amplitude; reference 2880 "
         "steps/rev, solver.scheme = 1, 3 iterations, tolerance 1e-10, same stations. Scheme "
         "0: Newmark average acceleration (the default before issue 10 item 1); 1: the exact "
         "structural propagator, forcing linear over the step; 2: the same, forcing quadratic "
         "(docs/ROTOR.md, The exact structural propagator). Default: scheme 2, 360 steps, 1 "
         "iteration (one forcing evaluation per step), 20 stations. M instr / rev: callgrind "
         "instructions per revolution (deterministic); ms per rev: wall, noisy."),
    ]
    for mu in a.mu:
        base = flight(mu)
        refs: dict[int, np.ndarray] = {}
        floor: dict[int, float] = {}
        lines += ["", f"mu = {mu}:", "",
                  "| scheme \\| steps/rev \\| iterations \\| stations | M instr / rev | "
                  "ms per rev | RTF | " + " | ".join(f"{x} err" for x in LABELS) + " | max err |",
                  "|---|---|---|---|" + "---|" * len(LABELS) + "---|"]
        for label, s in settings():
            st = int(s.get("aero.stations", 20))
            if st not in refs:
                x, prev = harmonic5(un, {**base, **REF, "aero.stations": st}, a.revs)
                refs[st] = x
                floor[st] = float(np.max(np.abs(x - prev) / np.abs(x)))
            try:
                x, _ = harmonic5(un, {**base, **s}, a.revs)
            except FMICallException:  # the step is beyond the scheme's stability
                lines.append(f"| {label} | - | - | - | " + " | ".join("diverged" for _ in LABELS)
                             + " | diverged |")
                print(lines[-1], flush=True)
                continue
            err = np.abs(x - refs[st]) / np.abs(refs[st])
            w = wall_per_rev(exe, un, {**base, **s}, a.repeats)
            ins = "-"
            if a.callgrind:
                spr = int(s.get("solver.stepsPerRev", 360))
                n = br.instructions_per_rev(exe, un, {**base, **s}, spr, max(spr // 36, 1), tmp)
                ins = f"{n / 1e6:.1f}"
            lines.append(f"| {label} | {ins} | {w * 1e3:.2f} | {br.REV / w:.0f} | "
                         + " | ".join(f"{e:.2e}" for e in err) + f" | {err.max():.2e} |")
            print(lines[-1], flush=True)
        ref20 = refs[20]
        x0, _ = harmonic5(un, {**base, **REF, "solver.scheme": 0}, a.revs)
        unc = float(np.max(np.abs(x0 - ref20) / np.abs(ref20)))
        lines += ["", (f"Reference 5/rev amplitudes at mu = {mu} (20 stations): "
                       + ", ".join(f"{n} {abs(v):.1f}" for n, v in zip(LABELS, ref20))
                       + " (N, N m); the same 2880-step run with scheme 0 differs by "
                       f"{unc:.1e} (max over the five); periodicity floor (last two revolutions "
                       f"of the reference) {max(floor.values()):.1e}.")]
    text = "\n".join(lines)
    print(text)
    if a.write:
        br.write_readme("bench_precision", "Work-precision (`benchmarks/bench_precision.py`)", text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
