#!/usr/bin/env python3
"""Calibrate the MDART-like default blade against Table 2 (UMARC) of the paper.

The sectional properties are a physically motivated baseline for a ~17 ft
composite bearingless blade (docs/BLADE.md explains every choice); a few scale
factors on the baseline stiffness distributions and the equivalent root
(offset hinge + springs standing in for flexbeam, pitch case and snubber) are
fitted by scipy least squares so that the rotating frequencies at the
calibration collective match Table 2:

    flap 1.04, 2.68, 4.62 /rev; lag 0.68, 4.33 /rev; torsion 6.18 /rev.

Usage:
    python tools/calibrate_mdart.py            # fit, print the table, write nothing
    python tools/calibrate_mdart.py --write    # also write the two CSV copies

The fitted root values are printed; they are the FMU parameter defaults and are
mirrored in ``rotorflap_fmu.phys.MDART_SETUP`` (the test suite checks them).
Requires the built librfphys (``pip install .`` or ROTORFLAP_LIB_DIR).
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import least_squares

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from rotorflap_fmu import phys

# Table 1 (MDART rotor properties)
RADIUS = 34.0 * 0.3048 / 2.0  # 5.1816 m
OMEGA = 392.0 * 2.0 * math.pi / 60.0  # 41.05 rad/s
CHORD = 0.0492 * RADIUS  # 0.2549 m
TWIST = math.radians(-10.0)
THETA_CAL = math.radians(8.0)  # calibration collective
N_ELEMENTS = 10
N_MODES = 10

# Table 2, UMARC column (/rev)
TARGETS: dict[str, list[float]] = {"flap": [1.04, 2.68, 4.62], "lag": [0.68, 4.33],
                                   "torsion": [6.18]}

CSV_PATHS = (ROOT / "scenarios/data/blade_mdart.csv",
             ROOT / "fmu_src/rotorflap/resources/blade_mdart.csv")

# Radial stations (x/R).  Pairs 1e-3 apart model the steps at the ends of the
# trailing-edge-flap region (0.74-0.92 R, Table 3: 0.83 R midspan, 0.18 R span)
# and of the tip weight (0.95-1.0 R).
STATIONS = np.array([0.040, 0.100, 0.160, 0.220, 0.260, 0.300, 0.400, 0.500, 0.600, 0.700,
                     0.739, 0.740, 0.920, 0.921, 0.949, 0.950, 1.000])


def _pw(xr: NDArray[np.float64], pts: list[tuple[float, float]]) -> NDArray[np.float64]:
    xs, ys = zip(*pts)
    return np.interp(xr, xs, ys)


def baseline(xr: NDArray[np.float64]) -> dict[str, NDArray[np.float64]]:
    """Unscaled property distributions (SI) at x/R."""
    flap = (xr >= 0.7395) & (xr <= 0.9205)
    tipw = xr >= 0.9495
    # mass: flexbeam + pitch case + attachment inboard, 6.2 kg/m aerodynamic blade,
    # +1.2 kg/m trailing-edge flap with its actuator, tip weight 9.5 kg/m
    mass = _pw(xr, [(0.04, 14.0), (0.16, 13.0), (0.22, 9.5), (0.26, 6.6), (0.30, 6.2),
                    (1.0, 6.2)])
    mass = np.where(flap, 7.4, mass)
    mass = np.where(tipw, 9.5, mass)
    # chordwise mass radius of gyration about the elastic axis ~0.27 c outboard
    kg = 0.27 * CHORD
    i_polar = mass * kg**2
    i_polar = np.where(xr < 0.26, _pw(xr, [(0.04, 0.060), (0.22, 0.045), (0.26, 0.03)]),
                       i_polar)
    i_polar = np.where(flap, 0.042, i_polar)  # flap + actuator aft of the axis
    i_polar = np.where(tipw, 0.040, i_polar)
    # cg: on the elastic axis (quarter chord) except the flap region (aft) and the
    # tip weight (forward, mass balance)
    cg = np.zeros_like(xr)
    cg = np.where(flap, -0.008, cg)
    cg = np.where(tipw, 0.010, cg)
    ei_flap = _pw(xr, [(0.04, 6.0e4), (0.16, 5.0e4), (0.22, 2.5e4), (0.26, 1.0e4), (0.90, 9.0e3),
                       (1.0, 7.5e3)])
    ei_lag = _pw(xr, [(0.04, 8.0e5), (0.16, 6.5e5), (0.22, 4.0e5), (0.26, 2.6e5), (0.90, 2.5e5),
                      (1.0, 2.0e5)])
    gj = _pw(xr, [(0.04, 1.0e5), (0.16, 8.0e4), (0.22, 5.0e4), (0.26, 3.0e4), (1.0, 2.6e4)])
    ea = _pw(xr, [(0.04, 3.0e8), (0.22, 2.0e8), (0.26, 1.2e8), (1.0, 1.0e8)])
    return {"mass": mass, "EI_flap": ei_flap, "EI_lag": ei_lag, "GJ": gj, "EA": ea,
            "I_polar": i_polar, "cg_offset": cg}


# Equivalent hinge offset of the bearingless root, fixed (offset and flap spring
# trade against each other for the first flap frequency, so only one is fitted).
OFFSET_R = 0.05
# Lag damping suggestion: elastomeric snubber-damper giving this fraction of
# critical damping in the first lag mode.
LAG_DAMPING_RATIO = 0.03

# fit parameters: scale EI_flap (outboard of 0.26 R and inboard separately),
# EI_lag, GJ, root springs
PARAM_NAMES = ("s_EIflap", "s_EIflap_root", "s_EIlag", "s_GJ", "flapSpring", "lagSpring",
               "torsionSpring")
X0 = np.array([1.0, 1.0, 1.0, 1.0, 2.0e4, 2.5e5, 1.0e4])
LO = np.array([0.3, 0.3, 0.3, 0.3, 0.0, 0.0, 0.0])
HI = np.array([3.0, 3.0, 3.0, 3.0, 5.0e5, 2.0e6, 5.0e5])
XSCALE = np.array([1.0, 1.0, 1.0, 1.0, 1.0e4, 1.0e5, 1.0e4])


def make_props(x: NDArray[np.float64]) -> phys.BladeProps:
    xr = STATIONS
    b = baseline(xr)
    inboard = xr < 0.26
    ei_f = b["EI_flap"] * np.where(inboard, x[1], x[0])
    return phys.props_from_arrays(xr * RADIUS, b["mass"], ei_f, b["EI_lag"] * x[2],
                                  b["GJ"] * x[3], b["EA"], b["I_polar"], b["cg_offset"], 0.0)


def make_setup(x: NDArray[np.float64], theta0: float = THETA_CAL) -> phys.BladeSetup:
    return phys.BladeSetup(radius=RADIUS, omega=OMEGA, theta0=theta0, twist=TWIST,
                           root_type=phys.ROOT_HINGED, root_offset=OFFSET_R * RADIUS,
                           flap_spring=float(x[4]), lag_spring=float(x[5]),
                           torsion_spring=float(x[6]), n_elements=N_ELEMENTS, n_modes=N_MODES)


def pick_modes(res: phys.ModalResult) -> dict[str, list[float]]:
    """Frequencies (/rev) of the first modes of each type, ascending."""
    out: dict[str, list[float]] = {"flap": [], "lag": [], "torsion": [], "axial": []}
    for f, name in zip(res.freq, res.type_names):
        out[name].append(f / OMEGA)
    return out


def residuals(x: NDArray[np.float64]) -> NDArray[np.float64]:
    res = phys.modal_analysis(make_props(x), make_setup(x))
    got = pick_modes(res)
    r: list[float] = []
    for kind, tgt in TARGETS.items():
        for i, t in enumerate(tgt):
            v = got[kind][i] if i < len(got[kind]) else 0.0
            r.append(v / t - 1.0)
    # weak regularization: prefer the physically motivated baseline
    r.extend(0.01 * np.log(x[:4]))
    return np.array(r)


def write_csv(path: Path, props: phys.BladeProps, x: NDArray[np.float64]) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    lines = [
        "# MDART-like bearingless blade (5 blades, R = 5.1816 m, 392 rpm, c = 0.0492 R),",
        "# generated by tools/calibrate_mdart.py -- see docs/BLADE.md.",
        "# Sectional properties of the whole section: mass includes the trailing-edge flap",
        "# and its actuator over 0.74-0.92 R (flap section mass, +1.2 kg/m) and a tip weight",
        "# over 0.95-1.0 R.  Inboard of 0.26 R: flexbeam + pitch case + attachment.",
        "# Equivalent root (FMU defaults): blade.root.type = 1 (hinged),",
        (f"# blade.root.offset = {OFFSET_R * RADIUS:.6g} m ({OFFSET_R:.4f} R),"
         f" flapSpring = {x[4]:.6g}, lagSpring = {x[5]:.6g},"),
        (f"# torsionSpring = {x[6]:.6g} N m/rad; rotor.twist = -10 deg linear (not in the"
         " twist column)."),
        ("# Units: r m, mass kg/m, EI_flap EI_lag GJ N m2, EA N, I_polar kg m, cg_offset m"
         " (+ forward), twist rad"),
        "r,mass,EI_flap,EI_lag,GJ,EA,I_polar,cg_offset,twist",
    ]
    for i in range(len(props.r)):
        lines.append(",".join(f"{v:.6g}" for v in (
            props.r[i], props.mass[i], props.EI_flap[i], props.EI_lag[i], props.GJ[i],
            props.EA[i], props.I_polar[i], props.cg_offset[i], props.twist[i])))
    tmp = path.with_suffix(".tmp")
    tmp.write_text("\n".join(lines) + "\n")
    tmp.replace(path)


def table(x: NDArray[np.float64], props: phys.BladeProps) -> str:
    res = phys.modal_analysis(props, make_setup(x))
    got = pick_modes(res)
    rows = [f"{'mode':<10}{'UMARC /rev':>12}{'this /rev':>12}{'error %':>10}"]
    for kind, tgt in TARGETS.items():
        for i, t in enumerate(tgt):
            v = got[kind][i]
            rows.append(f"{kind + ' ' + str(i + 1):<10}{t:>12.2f}{v:>12.3f}"
                        f"{100 * (v / t - 1):>10.2f}")
    rows.append("all modes: " + ", ".join(
        f"{f / OMEGA:.3f} {n}" for f, n in zip(res.freq, res.type_names)))
    return "\n".join(rows)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--write", action="store_true", help="write the CSV files")
    args = ap.parse_args()
    sol = least_squares(residuals, X0, bounds=(LO, HI), x_scale=XSCALE, diff_step=1e-4)
    x = sol.x
    print("fitted parameters:")
    for n, v in zip(PARAM_NAMES, x):
        print(f"  {n:<15} = {v:.6g}")
    props = make_props(x)
    if args.write:
        for p in CSV_PATHS:
            write_csv(p, props, x)
            print(f"wrote {p}")
        props = phys.read_props_csv(CSV_PATHS[0])  # table from the file as written
    m_tot = float(np.trapezoid(props.mass, props.r))
    i_b = float(np.trapezoid(props.mass * (props.r - OFFSET_R * RADIUS) ** 2, props.r))
    print(f"blade mass (table span) = {m_tot:.2f} kg, flap inertia about the hinge = {i_b:.1f}"
          " kg m2")
    print(table(x, props))
    res = phys.modal_analysis(props, make_setup(x))
    k_lag = next(i for i, n in enumerate(res.type_names) if n == "lag")
    slope = res.phi[k_lag, 2]  # v' at the root hinge, mass-normalized mode
    c_lag = 2.0 * LAG_DAMPING_RATIO * res.freq[k_lag] / slope**2
    print("root (FMU defaults): blade.root.type = 1 (hinged)")
    print(f"  blade.root.offset = {OFFSET_R * RADIUS:.6g} m  ({OFFSET_R:.4f} R)")
    print(f"  blade.root.flapSpring = {x[4]:.6g} N m/rad")
    print(f"  blade.root.lagSpring = {x[5]:.6g} N m/rad")
    print(f"  blade.root.torsionSpring = {x[6]:.6g} N m/rad")
    print(f"  blade.root.lagDamping = {c_lag:.6g} N m s/rad (suggested: "
          f"{100 * LAG_DAMPING_RATIO:.0f} % critical in lag 1)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
