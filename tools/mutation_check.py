#!/usr/bin/env python3
"""Mutation check: apply deliberate physics faults to a scratch copy of the source tree,
rebuild, and check that the tests catch each of them (issue 11, point 16).

For every mutation: copy the checked-out files (``git ls-files``, tracked and untracked, not
ignored) to ``<work>/<name>/src``, apply one textual edit (it must match exactly once, so a
refactored source fails loudly instead of testing nothing), build RotorFlap.fmu and
librfphys there, and run the tests that should catch it with ``ROTORFLAP_FMU_DIR`` /
``ROTORFLAP_LIB_DIR`` pointing at the mutant build.  A mutation whose tests all pass is a
miss.  ``--baseline`` first runs the same tests on the unmutated copy (they must pass).
``--suite`` runs the whole default suite on each mutant instead of the targeted tests.

    python tools/mutation_check.py                 # all mutations, targeted tests
    python tools/mutation_check.py --baseline coriolis-radial-sign
    python tools/mutation_check.py --list

Exit status 0 when every mutation is caught (and the baseline passes), 1 otherwise.
The slow test tests/test_mutation_check.py runs this script.
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
LOADS_TESTS = "tests/test_rotor_inertial_loads.py"


@dataclass(frozen=True)
class Mutation:
    name: str
    file: str
    old: str
    new: str
    tests: tuple[str, ...]
    what: str


MUTATIONS = (
    Mutation(
        "coriolis-radial-sign", "fmu_src/rotorflap/rotor.c",
        "double fx = m * Om * Om * (x + u) + 2.0 * m * Om * vd - m * udd;",
        "double fx = m * Om * Om * (x + u) - 2.0 * m * Om * vd - m * udd;",
        (f"{LOADS_TESTS}::test_single_blade_lagging_hub_force_is_newton",),
        "hub-load radial Coriolis term with its sign flipped (force summation)",
    ),
    Mutation(
        "hub-transform-swap", "fmu_src/rotorflap/rotor.c",
        "const double c = cos(psi), sn = sin(psi);",
        "const double c = sin(psi), sn = cos(psi);",
        (f"{LOADS_TESTS}::test_single_blade_centrifugal_pull_follows_azimuth",
         f"{LOADS_TESTS}::test_single_blade_lagging_hub_force_is_newton"),
        "cos and sin of the azimuth swapped in the rotating-to-fixed transform",
    ),
    Mutation(
        "hub-force-transform-swap", "fmu_src/rotorflap/rotor.c",
        "out->hubForce[0] += c * F[0] - sn * F[1];\n"
        "                out->hubForce[1] += sn * F[0] + c * F[1];",
        "out->hubForce[0] += sn * F[0] - c * F[1];\n"
        "                out->hubForce[1] += c * F[0] + sn * F[1];",
        (f"{LOADS_TESTS}::test_single_blade_centrifugal_pull_follows_azimuth",
         f"{LOADS_TESTS}::test_single_blade_lagging_hub_force_is_newton"),
        "cos and sin swapped in the hub-force transform only (moments untouched)",
    ),
    Mutation(
        "hub-moment-transform-swap", "fmu_src/rotorflap/rotor.c",
        "out->hubMoment[0] += c * Mo[0] - sn * Mo[1];\n"
        "                out->hubMoment[1] += sn * Mo[0] + c * Mo[1];",
        "out->hubMoment[0] += sn * Mo[0] - c * Mo[1];\n"
        "                out->hubMoment[1] += c * Mo[0] + sn * Mo[1];",
        (f"{LOADS_TESTS}::test_single_blade_centrifugal_pull_follows_azimuth",),
        "cos and sin swapped in the hub-moment transform only",
    ),
    Mutation(
        "blade-coriolis-sign", "fmu_src/rotorflap/blade_fe.c",
        "pc->DB[f][g] = vdot(&s, A[f], OA[g]);",
        "pc->DB[f][g] = -vdot(&s, A[f], OA[g]);",
        ("tests/test_blade_fe.py::test_coriolis_forces_of_rigid_velocities",
         f"{LOADS_TESTS}::test_precone_flap_lag_coriolis_response"),
        "blade Coriolis coupling flipped consistently in the element and modal matrices",
    ),
    Mutation(
        "hinge-moment-flap-stiffness", "fmu_src/rotorflap/rotor.c",
        "Hin -= Kff * d + Dff * dd;",
        "Hin -= Dff * dd;",
        (f"{LOADS_TESTS}::test_hinge_moment_rigid_blade_closed_form",),
        "centrifugal stiffness K_cf delta dropped from flap.hingeMoment",
    ),
    Mutation(
        "hinge-moment-blade-stiffness", "fmu_src/rotorflap/rotor.c",
        "r->D[nm][j] * bs->zd[j] + r->K[nm][j] * bs->z[j];",
        "r->D[nm][j] * bs->zd[j];",
        (f"{LOADS_TESTS}::test_hinge_moment_elastic_blade_static_equilibrium",),
        "blade-flap structural stiffness coupling dropped from flap.hingeMoment",
    ),
)


def source_files(repo: Path) -> list[str]:
    out = subprocess.run(["git", "-C", str(repo), "ls-files", "-co", "--exclude-standard", "-z"],
                         check=True, capture_output=True).stdout.decode()
    return [f for f in out.split("\0") if f and (repo / f).is_file()]


def copy_tree(repo: Path, dest: Path) -> None:
    for rel in source_files(repo):
        target = dest / rel
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(repo / rel, target)


def apply(src: Path, mut: Mutation) -> None:
    path = src / mut.file
    text = path.read_text()
    count = text.count(mut.old)
    if count != 1:
        raise SystemExit(f"mutation {mut.name}: expected exactly one match of {mut.old!r} in "
                         f"{mut.file}, found {count}; update tools/mutation_check.py")
    path.write_text(text.replace(mut.old, mut.new))


def run(cmd: list[str], cwd: Path, env: dict[str, str] | None = None) -> tuple[int, str]:
    proc = subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True, check=False)
    return proc.returncode, proc.stdout + proc.stderr


def build(src: Path, build_dir: Path) -> None:
    cfg = ["cmake", "-S", str(src), "-B", str(build_dir), "-DCMAKE_BUILD_TYPE=Release",
           f"-DPython_EXECUTABLE={sys.executable}"]
    for cmd in (cfg, ["cmake", "--build", str(build_dir), "-j2", "--target", "RotorFlap_fmu",
                      "--target", "rfphys"]):
        rc, out = run(cmd, src)
        if rc != 0:
            raise SystemExit(f"build failed in {src}:\n{out[-3000:]}")


def run_tests(src: Path, build_dir: Path, tests: tuple[str, ...]) -> tuple[int, str]:
    env = dict(os.environ)
    env["ROTORFLAP_FMU_DIR"] = str(build_dir / "fmus")
    env["ROTORFLAP_LIB_DIR"] = str(build_dir / "lib")
    env["PYTHONPATH"] = os.pathsep.join([str(src), env.get("PYTHONPATH", "")]).rstrip(os.pathsep)
    return run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-rf", *tests],
               src, env)


def failure_lines(output: str) -> list[str]:
    """The `FAILED ...` summary lines and the first assertion line of each failure."""
    lines = output.splitlines()
    keep = [ln for ln in lines if ln.startswith(("FAILED ", "E   "))]
    return keep[:12]


def check(mut: Mutation | None, tests: tuple[str, ...], work: Path) -> bool:
    """True when the outcome is the expected one (mutant: some test fails; baseline: pass)."""
    name = mut.name if mut else "baseline"
    src, build_dir = work / name / "src", work / name / "build"
    copy_tree(REPO, src)
    if mut is not None:
        apply(src, mut)
    build(src, build_dir)
    rc, out = run_tests(src, build_dir, tests)
    if mut is None:
        ok = rc == 0
        print(f"baseline: {'pass' if ok else 'FAIL'} ({len(tests)} test selections)")
        if not ok:
            print(out[-3000:])
        return ok
    caught = rc != 0
    print(f"{name}: {'caught' if caught else 'MISSED'} -- {mut.what}")
    for ln in failure_lines(out) if caught else out.splitlines()[-3:]:
        print(f"    {ln}")
    return caught


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("names", nargs="*", help="mutations to run (default: all)")
    ap.add_argument("--list", action="store_true", help="list the mutations and exit")
    ap.add_argument("--baseline", action="store_true",
                    help="first check that the tests pass on the unmutated copy")
    ap.add_argument("--suite", action="store_true",
                    help="run the whole default suite on each mutant (slow)")
    ap.add_argument("--work", type=Path, help="scratch directory (default: a temporary one)")
    ap.add_argument("--keep", action="store_true", help="keep the scratch directory")
    args = ap.parse_args(argv)
    if args.list:
        for m in MUTATIONS:
            print(f"{m.name:30s} {m.file}: {m.what}")
        return 0
    by_name = {m.name: m for m in MUTATIONS}
    unknown = [n for n in args.names if n not in by_name]
    if unknown:
        ap.error(f"unknown mutation(s) {unknown}; known: {sorted(by_name)}")
    chosen = [by_name[n] for n in args.names] or list(MUTATIONS)
    work = args.work or Path(tempfile.mkdtemp(prefix="rotorflap-mut-"))
    ok = True
    try:
        if args.baseline:
            sel = ("tests",) if args.suite else tuple(sorted({t for m in chosen for t in m.tests}))
            ok = check(None, sel, work)
        for mut in chosen:
            ok = check(mut, ("tests",) if args.suite else mut.tests, work) and ok
    finally:
        if not args.keep and args.work is None:
            shutil.rmtree(work, ignore_errors=True)
    print("all mutations caught" if ok else "some mutation missed (or the baseline failed)")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
