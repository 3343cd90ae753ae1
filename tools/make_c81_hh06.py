#!/usr/bin/env python3
"""Generate the shipped default airfoil table ``hh06.c81`` (synthesized, NOT measured).

An HH-06-like section: 9.5 % thick rotorcraft airfoil with a 35 % chord plain trailing-edge
flap and a 10 % chord overhang (aerodynamic balance), as the MD-900 flap of the paper
(Table 3, Fig. 4).  The wind-tunnel data of the paper's reference 22 (NASA Langley 0.3-m
TCT test of the HH-06 / HH-10 flapped airfoils) are not public here, so every number in
this file comes from the simple models below; docs/C81.md describes them.

* attached flow: lift slope ``ETA_A * 2 pi / beta`` (Prandtl-Glauert, ``beta`` held at the
  drag-divergence Mach), zero-lift angle ``ALPHA0``, flap increments of thin-airfoil /
  quasi-steady Theodorsen theory (``rotorflap_fmu.aero.flap_aero_coeffs``: the same C code
  the FMU uses) times an empirical flap efficiency ``ETA_F``;
* drag: ``CD0 + K_CL cl^2 + K_DF delta^2`` plus Lock's fourth-power rise beyond the critical
  Mach ``M_dd - (0.1/20)^(1/3)`` (``M_dd`` from the Korn relation);
* stall: logistic blend (width ``STALL_WIDTH``) from attached flow to a flat plate at the
  Mach-dependent stall angle; flat plate ``cn = CN_FP sin(alpha)``, centre of pressure
  ``0.5 - 0.25 cos(alpha)`` chords (quarter chord at 0, half chord at 90 deg, 3/4 chord in
  reverse flow), hinge moment of a uniform separated loading on the movable surface;
* Ch is referenced to the blade chord: ``H = q c^2 Ch`` (flap down +).

Usage: ``python tools/make_c81_hh06.py [--out FILE ...]`` (default: both shipped copies,
``scenarios/data/hh06.c81`` and ``fmu_src/rotorflap/resources/hh06.c81``).  Needs the
built physics library (``pip install .`` or ``ROTORFLAP_LIB_DIR``).
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
if str(REPO) not in sys.path:
    sys.path.insert(0, str(REPO))

from rotorflap_fmu import aero

TITLE = "HH06-LIKE SYNTH 35%FLAP 10%OH"
THICKNESS = 0.095
FLAP_CHORD_RATIO = 0.35
OVERHANG = 0.10
ELASTIC_AXIS = -0.5  # quarter chord: Theodorsen moments are then about c/4
ETA_A = 0.95  # lift-slope factor (thickness + boundary layer) on 2 pi
ETA_F = 0.85  # flap efficiency (hinge gap, boundary layer) on the thin-airfoil increments
ETA_H = 0.80  # hinge-moment factor (boundary layer at the flap) on the theory
ALPHA0 = math.radians(-0.3)  # zero-lift angle of the section
CM0 = -0.008
CD0 = 0.0080
K_CL = 0.0060
K_DF = 0.25  # flap profile drag per rad^2
CN_FP = 1.95  # flat-plate normal-force coefficient at 90 deg
STALL_WIDTH = math.radians(1.5)
KORN_KAPPA = 0.87

ALPHA_DEG = (
    list(range(-180, -30, 10))
    + list(range(-30, -16, 2))
    + list(range(-16, 17, 1))
    + list(range(18, 31, 2))
    + list(range(40, 181, 10))
)
MACH = [0.0, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.75, 0.8, 0.85, 0.9]
DELTA_DEG = [-8.0, -4.0, 0.0, 4.0, 8.0]


def flap_theory() -> dict[str, float]:
    """Nondimensional incompressible flap derivatives per rad (chord 1, c/4 reference)."""
    chord = 1.0
    k = aero.flap_aero_coeffs(chord, ELASTIC_AXIS, FLAP_CHORD_RATIO, OVERHANG)
    # dL = rho cl_d U^2 delta -> dcl = 2 cl_d / c delta; dM = rho cm_d U^2 delta -> /(q c^2)
    return {
        "cl_delta": 2.0 * k["cl_d"] / chord,
        "cm_delta": 2.0 * k["cm_d"] / chord**2,
        "ch_delta": 2.0 * k["ch_d"] / chord**2,
        "ch_alpha": 2.0 * k["ch_a"] / chord**2,
    }


def drag_divergence_mach(cl: float) -> float:
    return KORN_KAPPA - THICKNESS - 0.1 * abs(cl)


def stall_angle(mach: float) -> float:
    deg = 15.0 - 12.0 * (mach - 0.3)
    return math.radians(min(16.0, max(6.0, deg)))


def coefficients(alpha: float, mach: float, delta: float, th: dict[str, float]) -> tuple:
    """(cl, cd, cm, ch) at alpha, delta (rad) and Mach."""
    # Prandtl-Glauert, held at the drag-divergence Mach of the attached section
    m_pg = min(mach, drag_divergence_mach(0.3))
    beta = math.sqrt(1.0 - m_pg * m_pg)
    a0 = ETA_A * 2.0 * math.pi / beta
    cl_att = a0 * math.sin(alpha - ALPHA0) * math.cos(alpha - ALPHA0) / math.cos(ALPHA0)
    cl_att += ETA_F * th["cl_delta"] * delta / beta
    cm_att = CM0 + ETA_F * th["cm_delta"] * delta / beta
    ch_att = ETA_H * (th["ch_delta"] * delta + th["ch_alpha"] * alpha) / beta
    mdd = drag_divergence_mach(cl_att)
    mcrit = mdd - (0.1 / 20.0) ** (1.0 / 3.0)
    cd_att = CD0 + K_CL * cl_att**2 + K_DF * delta**2
    if mach > mcrit:
        cd_att += 20.0 * (mach - mcrit) ** 4
    if mach > mdd:  # Mach tuck: nose-down moment beyond drag divergence
        cm_att -= 0.6 * (mach - mdd) ** 2
    # flat plate (all angles, reverse flow included)
    cn = CN_FP * math.sin(alpha)
    cl_fp = cn * math.cos(alpha)
    cd_fp = CD0 + cn * math.sin(alpha)
    x_cp = 0.5 - 0.25 * math.cos(alpha)
    cm_fp = -cn * (x_cp - 0.25)
    # uniform separated loading on the movable surface [-overhang, flap] about the hinge
    ch_fp = -cn * 0.5 * (FLAP_CHORD_RATIO**2 - OVERHANG**2)
    a_s = stall_angle(mach)
    f = 1.0 / (1.0 + math.exp((abs(alpha) - a_s) / STALL_WIDTH))
    return (
        f * cl_att + (1.0 - f) * cl_fp,
        f * cd_att + (1.0 - f) * cd_fp,
        f * cm_att + (1.0 - f) * cm_fp,
        f * ch_att + (1.0 - f) * ch_fp,
    )


def _fields(values: list[float], fmt: str) -> str:
    out = []
    for v in values:
        s = format(v, fmt)
        if float(s) == 0.0:  # no "-0.0000"
            s = format(0.0, fmt)
        if len(s) != 7:
            raise ValueError(f"value {v} does not fit a 7-character C81 field ({s!r})")
        out.append(s)
    return "".join(out)


def _table(lines: list[str], grid: list[list[float]]) -> None:
    """Mach row (7x,9F7.0 continued) and alpha rows (F7.0 + 9F7.0, then 7x,9F7.0)."""
    for i in range(0, len(MACH), 9):
        lines.append(" " * 7 + _fields(MACH[i : i + 9], "7.3f"))
    for ia, a in enumerate(ALPHA_DEG):
        row = grid[ia]
        lines.append(_fields([float(a)], "7.1f") + _fields(row[:9], "7.4f"))
        for i in range(9, len(row), 9):
            lines.append(" " * 7 + _fields(row[i : i + 9], "7.4f"))


def generate() -> str:
    th = flap_theory()
    nm, na = len(MACH), len(ALPHA_DEG)
    lines = [
        "# hh06.c81 -- SYNTHESIZED airfoil table, not measured data (tools/make_c81_hh06.py).",
        "# HH-06-like 9.5 % thick section, 35 % chord plain flap, 10 % chord overhang.",
        "# Multi-block extension of C81 (docs/C81.md): DELTA_F <deg> before each block,",
        "# CH <nMach> <nAlpha> table (hinge moment, blade-chord reference, flap down +).",
        (
            f"# theory per rad: cl_delta {th['cl_delta']:.4f}  cm_delta {th['cm_delta']:.4f}  "
            f"ch_delta {th['ch_delta']:.4f}  ch_alpha {th['ch_alpha']:.4f}"
        ),
    ]
    for dd in DELTA_DEG:
        d = math.radians(dd)
        coef = [
            [coefficients(math.radians(a), m, d, th) for m in MACH] for a in ALPHA_DEG
        ]
        lines.append(f"DELTA_F {dd:g}")
        lines.append(f"{TITLE:<30.30}" + "".join(f"{n:2d}" for n in (nm, na) * 3))
        for q in range(3):
            _table(lines, [[c[q] for c in row] for row in coef])
        lines.append(f"CH {nm} {na}")
        _table(lines, [[c[3] for c in row] for row in coef])
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument(
        "--out", nargs="*", type=Path,
        default=[REPO / "scenarios/data/hh06.c81", REPO / "fmu_src/rotorflap/resources/hh06.c81"],
        help="files to write (default: both shipped copies)",
    )
    args = p.parse_args(argv)
    text = generate()
    for path in args.out:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix(path.suffix + ".tmp")
        tmp.write_text(text)
        tmp.replace(path)
        print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
