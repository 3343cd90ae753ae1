"""Derivation of the trailing-edge-flap / blade inertial coupling (SymPy).

Reproduces, from the kinetic energy of a sectionally rigid flap in the rotating
blade frame, the incremental Lagrangian per unit span

    Delta L = L_f(Q, delta_f) - L_f(Q, 0)
            = 1/2 Qdot^T M Qdot + Qdot^T G Q - 1/2 Q^T K Q + F^T Q  (+ total derivatives)

with Q = (u, v, w, v', w', phi, delta_f), expanded to second order in Q and its
rates, pitch theta and precone beta_p exact.  This is the content of the paper's
eqs. 7-15 (eq. 15, the flap equation, is missing from the reference text).

Usage:
    python tools/derive_flap.py              # print matrices, flap equation, paper comparison
    python tools/derive_flap.py --emit-c     # rewrite fmu_src/rotorflap/flap_dyn_generated.h
    python tools/derive_flap.py --check-c    # exit 1 if the committed header differs

Importable helpers: ``section_matrices()`` (SymPy matrices), ``generate_c_header()``
(text of flap_dyn_generated.h), ``single_dof_response()`` (closed-form rigid-blade
flap response in vacuum, plain floats).
"""

from __future__ import annotations

import argparse
import cmath
import math
import sys
from dataclasses import dataclass
from functools import cache
from pathlib import Path

import sympy as sp

REPO = Path(__file__).resolve().parent.parent
GENERATED_HEADER = REPO / "fmu_src" / "rotorflap" / "flap_dyn_generated.h"

Q_NAMES = ("u", "v", "w", "v1", "w1", "phi", "delta")
Q_C_ENUM = ("FQ_U", "FQ_V", "FQ_W", "FQ_V1", "FQ_W1", "FQ_PHI", "FQ_D")

# Parameters (all real).  theta = total pitch at x, beta = precone.
x, theta, beta, d, s_f, i_f, Om = sp.symbols("x theta beta_p d s_f i_f Omega", real=True)
m_f = sp.Symbol("m_f", real=True)  # flap mass per span: must cancel in Delta L
y_f = sp.Symbol("y_f", real=True)  # distance of a flap mass point aft of the hinge
t = sp.Symbol("t", real=True)
eps = sp.Symbol("epsilon", positive=True)  # bookkeeping parameter of the small quantities

q_sym = sp.symbols("u v w v1 w1 phi delta_f", real=True)
qd_sym = sp.symbols("ud vd wd v1d w1d phid delta_fd", real=True)


def _position(qf: list[sp.Expr], exact: bool) -> sp.Matrix:
    """Position of the flap mass point in the rotating blade frame.

    qf are the (time-dependent) generalized coordinates.  With exact=False the
    trigonometric functions of the small angles phi, delta_f are replaced by
    their Taylor polynomials up to the order needed for a second-order
    Lagrangian (third order in delta_f and phi: they are multiplied at most by
    O(1) quantities)."""
    u, v, w, v1, w1, phi, dl = qf
    if exact:
        cd, sd = sp.cos(dl), sp.sin(dl)
        ct = sp.cos(theta + phi)
        st = sp.sin(theta + phi)
    else:
        cd, sd = 1 - dl**2 / 2, dl - dl**3 / 6
        cp, spp = 1 - phi**2 / 2, phi - phi**3 / 6
        ct = sp.cos(theta) * cp - sp.sin(theta) * spp
        st = sp.sin(theta) * cp + sp.cos(theta) * spp
    eta = -(d + y_f * cd)
    zeta = -y_f * sd
    ys = eta * ct - zeta * st
    zs = eta * st + zeta * ct
    return sp.Matrix([x + u - v1 * ys - w1 * zs, v + ys, w + zs])


def _kinetic_density(qf: list[sp.Expr], exact: bool) -> sp.Expr:
    """1/2 |rdot + Omega x r|^2 of one mass point (per unit mass)."""
    r = _position(qf, exact)
    rdot = r.diff(t)
    omega = Om * sp.Matrix([sp.sin(beta), 0, sp.cos(beta)])
    vel = rdot + omega.cross(r)
    return sp.Rational(1, 2) * vel.dot(vel)


def _to_symbols(expr: sp.Expr, qf: list[sp.Expr]) -> sp.Expr:
    subs = {}
    for f, qds in zip(qf, qd_sym, strict=True):
        subs[sp.Derivative(f, t)] = qds
    expr = expr.subs(subs)
    return expr.subs({f: qs for f, qs in zip(qf, q_sym, strict=True)})


def _integrate_over_flap(expr: sp.Expr) -> sp.Expr:
    """Replace int (.) dm over the chord by the moments m_f, s_f, i_f.

    Raises if the integrand is not a polynomial of degree <= 2 in y_f (then
    higher moments of the mass distribution would appear)."""
    poly = sp.Poly(sp.expand(expr), y_f)
    if poly.degree() > 2:
        raise AssertionError(f"moment of order {poly.degree()} of the flap mass appears")
    c = [poly.coeff_monomial(y_f**k) for k in range(3)]
    return m_f * c[0] + s_f * c[1] + i_f * c[2]


@cache
def higher_moments_absent() -> bool:
    """True if the *exact* (untruncated) kinetic energy density is at most
    quadratic in y_f, i.e. only m_f, s_f, i_f can appear at any order."""
    qf = [sp.Function(n)(t) for n in Q_NAMES]
    T = _to_symbols(_kinetic_density(qf, exact=True), qf)
    return sp.Poly(sp.expand(T), y_f).degree() <= 2


@cache
def incremental_lagrangian() -> sp.Expr:
    """Delta L to second order in the small quantities (eps bookkeeping)."""
    qf = [eps * sp.Function(n)(t) for n in Q_NAMES]
    T = sp.expand(_kinetic_density(qf, exact=False))
    T2 = sum(T.coeff(eps, k) for k in range(3))
    T2 = _to_symbols(T2.subs(eps, 1), [sp.Function(n)(t) for n in Q_NAMES])
    Lf = _integrate_over_flap(T2)
    dL = Lf - Lf.subs({q_sym[6]: 0, qd_sym[6]: 0})
    dL = sp.expand(dL)
    if dL.has(m_f):
        raise AssertionError("flap mass m_f does not cancel in Delta L")
    return dL


@dataclass(frozen=True)
class SectionMatrices:
    M: sp.Matrix
    G: sp.Matrix
    K: sp.Matrix
    F: sp.Matrix
    total_derivative: sp.Matrix  # coefficients of terms linear in Qdot only (dropped)


def _simp(e: sp.Expr) -> sp.Expr:
    """Canonical form: polynomial in sin/cos of theta and beta_p, collected in i_f, s_f."""
    e = sp.expand(sp.expand_trig(sp.expand(e)))
    return sp.collect(e, [i_f, s_f], func=sp.factor)


@cache
def section_matrices() -> SectionMatrices:
    """M, G, K, F of flap_dyn.h (SymPy, exact in theta and beta_p).

    G is the raw coefficient of qdot_i q_j in Delta L (its symmetric part is a
    total time derivative and does not enter the equations of motion)."""
    dL = incremental_lagrangian()
    n = len(q_sym)
    zero = {s: 0 for s in (*q_sym, *qd_sym)}
    M = sp.zeros(n, n)
    G = sp.zeros(n, n)
    K = sp.zeros(n, n)
    F = sp.zeros(n, 1)
    lin_rate = sp.zeros(n, 1)
    for i in range(n):
        F[i] = _simp(dL.diff(q_sym[i]).subs(zero))
        lin_rate[i] = _simp(dL.diff(qd_sym[i]).subs(zero))
        for j in range(n):
            M[i, j] = _simp(dL.diff(qd_sym[i], qd_sym[j]))
            G[i, j] = _simp(dL.diff(qd_sym[i], q_sym[j]))
            K[i, j] = _simp(-dL.diff(q_sym[i], q_sym[j]))
    # consistency: the quadratic form reproduces Delta L exactly
    Qv = sp.Matrix(q_sym)
    Qd = sp.Matrix(qd_sym)
    rebuilt = (Qd.T * M * Qd / 2 + Qd.T * G * Qv - Qv.T * K * Qv / 2)[0] + (F.T * Qv)[0]
    rebuilt += (lin_rate.T * Qd)[0]
    if sp.simplify(sp.expand(rebuilt - dL)) != 0:
        raise AssertionError("quadratic form does not reproduce Delta L")
    return SectionMatrices(M=M, G=G, K=K, F=F, total_derivative=lin_rate)


def readable_matrices() -> SectionMatrices:
    """Hand-simplified closed forms of section_matrices() (a = i_f + d s_f).

    These are the formulas quoted in docs/FLAP_DERIVATION.md and the ones the C
    code is generated from; check_readable() proves them equal to the derivation."""
    n = len(q_sym)
    U, V, W, V1, W1, PHI, D = range(n)
    st, ct = sp.sin(theta), sp.cos(theta)
    sb, cb = sp.sin(beta), sp.cos(beta)
    s2t, c2t = sp.sin(2 * theta), sp.cos(2 * theta)
    a = i_f + d * s_f
    M = sp.zeros(n, n)
    G = sp.zeros(n, n)
    K = sp.zeros(n, n)
    F = sp.zeros(n, 1)
    for i, val in ((V, s_f * st), (W, -s_f * ct), (PHI, a)):
        M[i, D] = M[D, i] = val
    M[D, D] = i_f
    G[U, D] = -Om * s_f * st * cb
    G[D, U] = Om * s_f * st * cb
    G[V, D] = Om * s_f * sb * ct
    G[D, V] = -Om * s_f * sb * ct
    G[W, D] = Om * s_f * sb * st
    G[D, W] = -Om * s_f * sb * st
    G[V1, D] = -Om * a * cb * s2t
    G[W1, D] = Om * a * cb * c2t
    G[D, W1] = Om * a * cb
    G[PHI, D] = G[D, PHI] = G[D, D] = Om * x * s_f * cb * ct
    w2 = Om**2
    for i, val in (
        (U, -w2 * s_f * sb * cb * ct),
        (V, -w2 * s_f * st),
        (W, w2 * s_f * sb**2 * ct),
        (V1, w2 * (x * s_f * st * cb**2 - a * sb * cb * c2t)),
        (W1, -w2 * (x * s_f * ct * cb**2 + a * sb * cb * s2t)),
        (PHI, w2 * (a * cb**2 * c2t + x * s_f * sb * cb * st)),
    ):
        K[i, D] = K[D, i] = val
    K[D, D] = w2 * (i_f * cb**2 * c2t + d * s_f * (1 - cb**2 * st**2) + x * s_f * sb * cb * st)
    F[D] = w2 * ct * cb * (x * s_f * sb - a * st * cb)
    lin = sp.zeros(n, 1)
    lin[D] = Om * (a * sb + x * s_f * st * cb)
    return SectionMatrices(M=M, G=G, K=K, F=F, total_derivative=lin)


def check_readable() -> bool:
    """True if readable_matrices() equals section_matrices() identically."""
    sm, rd = section_matrices(), readable_matrices()
    for name in ("M", "G", "K", "F", "total_derivative"):
        diff = getattr(sm, name) - getattr(rd, name)
        for e in diff:
            if sp.simplify(sp.expand(sp.expand_trig(e))) != 0:
                return False
    return True


def equations_of_motion() -> tuple[sp.Matrix, sp.Matrix]:
    """Generalized forces -(d/dt dL/dqdot - dL/dq) of Delta L for constant theta:
    returns (lhs, rhs) with lhs = M Qddot + (G - G^T) Qdot + K Q and rhs = F
    (readable forms, equal to the derivation by check_readable())."""
    sm = readable_matrices()
    qdd = sp.Matrix(sp.symbols("udd vdd wdd v1dd w1dd phidd delta_fdd", real=True))
    lhs = sm.M * qdd + (sm.G - sm.G.T) * sp.Matrix(qd_sym) + sm.K * sp.Matrix(q_sym)
    return lhs.applyfunc(
        lambda e: sp.collect(sp.expand(e), [*qdd, *qd_sym, *q_sym], func=sp.factor)
    ), sm.F


# ----------------------------------------------------------------------------
# C code generation
# ----------------------------------------------------------------------------
_C_ARGS = {x: "x", theta: "theta", beta: "precone", d: "d", s_f: "s_f", i_f: "i_f", Om: "omega"}


def generate_c_header() -> str:
    """Text of fmu_src/rotorflap/flap_dyn_generated.h (deterministic).

    Generated from readable_matrices() after proving them equal to the derivation."""
    if not check_readable():
        raise AssertionError("readable closed forms differ from the derivation")
    sm = readable_matrices()
    entries: list[tuple[str, sp.Expr]] = []
    n = len(q_sym)
    for name, mat in (("M", sm.M), ("G", sm.G), ("K", sm.K)):
        for i in range(n):
            for j in range(n):
                if mat[i, j] != 0:
                    entries.append((f"out->{name}[{Q_C_ENUM[i]}][{Q_C_ENUM[j]}]", mat[i, j]))
    for i in range(n):
        if sm.F[i] != 0:
            entries.append((f"out->F[{Q_C_ENUM[i]}]", sm.F[i]))
    c_syms = {s: sp.Symbol(nm, real=True) for s, nm in _C_ARGS.items()}
    exprs = [e.subs(c_syms) for _, e in entries]
    repl, reduced = sp.cse(exprs, symbols=sp.numbered_symbols("c"), optimizations="basic")
    lines = [
        "/* flap_dyn_generated.h -- GENERATED by tools/derive_flap.py --emit-c; do not edit.",
        " * Nonzero entries of the flap/blade section matrices (see flap_dyn.h).",
        " * Included only by flap_dyn.c, after it has zeroed *out. */",
        "#ifndef FLAP_DYN_GENERATED_H",
        "#define FLAP_DYN_GENERATED_H",
        "",
        "#include <math.h>",
        '#include "flap_dyn.h"',
        "",
        "static void flap_generated_fill(double x, double theta, double precone, double d,",
        "                                double s_f, double i_f, double omega,",
        "                                FlapSectionMatrices *out)",
        "{",
    ]
    used = set().union(*(e.free_symbols for e in reduced)) | set().union(
        *(e.free_symbols for _, e in repl)
    )
    for nm in _C_ARGS.values():
        if sp.Symbol(nm, real=True) not in used:
            lines.append(f"    (void){nm};")
    for sym, e in repl:
        lines.append(f"    const double {sym} = {sp.ccode(e)};")
    for (lhs, _), e in zip(entries, reduced, strict=True):
        lines.append(f"    {lhs} = {sp.ccode(e)};")
    lines += ["}", ""]
    lines += _vertical_coupling_lines(entries, repl, reduced)
    lines += ["", "#endif", ""]
    return "\n".join(lines)


def _vertical_coupling_lines(entries: list[tuple[str, sp.Expr]],
                             repl: list[tuple[sp.Symbol, sp.Expr]],
                             reduced: list[sp.Expr]) -> list[str]:
    """flap_generated_vertical: the w-row entries M[W][D], G[W][D] - G[D][W], K[W][D] alone
    (the hub-force read of the outputs on demand), with the very subexpressions of
    flap_generated_fill that they need, so the two agree bit for bit."""
    by_lhs = {lhs: e for (lhs, _), e in zip(entries, reduced, strict=True)}
    want = {
        "m": by_lhs["out->M[FQ_W][FQ_D]"],
        "gp": by_lhs["out->G[FQ_W][FQ_D]"],
        "gm": by_lhs["out->G[FQ_D][FQ_W]"],
        "k": by_lhs["out->K[FQ_W][FQ_D]"],
    }
    defs = dict(repl)
    need: set[sp.Symbol] = set()
    todo = [s for e in want.values() for s in e.free_symbols if s in defs]
    while todo:
        sym = todo.pop()
        if sym not in need:
            need.add(sym)
            todo += [t for t in defs[sym].free_symbols if t in defs]
    args = ("theta", "precone", "s_f", "omega")
    free = {s.name for sym in need for s in defs[sym].free_symbols if s not in defs}
    free |= {s.name for e in want.values() for s in e.free_symbols if s not in defs}
    assert free <= set(args), free
    lines = [
        "/* the w-row entries alone: M[W][D], G[W][D] - G[D][W], K[W][D] (flap_vertical_coupling),",
        " * with flap_generated_fill's own subexpressions */",
        "static void flap_generated_vertical(double theta, double precone, double s_f,",
        "                                    double omega, double *m, double *g, double *k)",
        "{",
    ]
    lines += [f"    (void){a};" for a in args if a not in free]
    for sym, e in repl:
        if sym in need:
            lines.append(f"    const double {sym} = {sp.ccode(e)};")
    lines += [
        f"    *m = {sp.ccode(want['m'])};",
        f"    *g = ({sp.ccode(want['gp'])}) - ({sp.ccode(want['gm'])});",
        f"    *k = {sp.ccode(want['k'])};",
        "}",
    ]
    return lines


# ----------------------------------------------------------------------------
# single-DOF rigid-blade flap in vacuum
# ----------------------------------------------------------------------------
@dataclass(frozen=True)
class SingleDofResponse:
    natural_frequency: float  # rad/s, undamped, sqrt((k_a + K_cf)/I_f); nan if k_a+K_cf <= 0
    damping_ratio: float  # c_a / (2 sqrt((k_a + K_cf) I_f))
    amplitude_ratio: float  # |delta_f / delta_a| at omega_input
    phase: float  # rad, arg(delta_f / delta_a) at omega_input (negative = flap lags)
    steady_offset: float  # rad, static delta_f for delta_a = delta_a_mean
    k_cf: float  # N m/rad, centrifugal (propeller) flap stiffness
    f_cf: float  # N m, centrifugal (propeller) hinge moment at delta_f = 0


def single_dof_coefficients(
    I_f: float,
    S_f: float,
    d: float,
    theta: float,
    omega_rotor: float,
    precone: float = 0.0,
    x_f: float = 0.0,
) -> tuple[float, float]:
    """(K_cf, F_cf) of the rigid-blade flap equation (whole flap, totals over span)

        I_f dd_f + c_a d_f' + (k_a + K_cf) d_f = k_a d_a + c_a d_a' + F_cf

        K_cf = Om^2 [I_f cos2th cos^2 b + d S_f (1 - cos^2 b sin^2 th)
                     + x_f S_f sin b cos b sin th]
        F_cf = Om^2 cos th cos b [ x_f S_f sin b - (I_f + d S_f) sin th cos b ]

    (b = precone).  For b = 0: K_cf = Om^2 [(I_f + d S_f) cos^2 th - I_f sin^2 th],
    F_cf = -Om^2 (I_f + d S_f) sin th cos th.  x_f is the radius of the flap's
    first-moment centroid (int x s_f dx / S_f); it matters only with precone.
    These are K[6][6] and F[6] of flap_section_matrices() integrated over the
    flap span (checked against the SymPy matrices in tests/test_flap_dyn.py)."""
    ct, st = math.cos(theta), math.sin(theta)
    cb, sb = math.cos(precone), math.sin(precone)
    w2 = omega_rotor**2
    k_cf = w2 * (
        I_f * (ct * ct - st * st) * cb * cb
        + d * S_f * (1.0 - cb * cb * st * st)
        + x_f * S_f * sb * cb * st
    )
    f_cf = w2 * ct * cb * (x_f * S_f * sb - (I_f + d * S_f) * st * cb)
    return k_cf, f_cf


def single_dof_response(
    k_a: float,
    c_a: float,
    I_f: float,
    S_f: float,
    d: float,
    theta: float,
    omega_rotor: float,
    omega_input: float,
    precone: float = 0.0,
    x_f: float = 0.0,
    delta_a_mean: float = 0.0,
) -> SingleDofResponse:
    """Closed-form response of the flap on a rigid blade in vacuum (flap_dyn row 6
    with all blade DOFs zero, constant pitch theta):

        I_f dd_f + c_a d_f' + (k_a + K_cf) d_f = k_a d_a + c_a d_a' + F_cf

    delta_a = delta_a_mean + A cos(omega_input t) gives
        delta_f = steady_offset + A * amplitude_ratio * cos(omega_input t + phase)
    with  H(w) = (k_a + i w c_a) / (k_a + K_cf - I_f w^2 + i w c_a).
    Units: k_a N m/rad, c_a N m s/rad, I_f kg m^2, S_f kg m, d m, angles rad, rad/s."""
    k_cf, f_cf = single_dof_coefficients(I_f, S_f, d, theta, omega_rotor, precone, x_f)
    k_tot = k_a + k_cf
    if k_tot > 0.0:
        wn = math.sqrt(k_tot / I_f)
        zeta = c_a / (2.0 * math.sqrt(k_tot * I_f))
    else:
        wn = math.nan
        zeta = math.nan
    w = omega_input
    h = complex(k_a, w * c_a) / complex(k_tot - I_f * w * w, w * c_a)
    offset = (k_a * delta_a_mean + f_cf) / k_tot
    return SingleDofResponse(wn, zeta, abs(h), cmath.phase(h), offset, k_cf, f_cf)


# ----------------------------------------------------------------------------
def _report() -> None:
    sm = readable_matrices()
    print("readable closed forms == derivation:", check_readable())
    names = ["u", "v", "w", "v'", "w'", "phi", "delta_f"]
    print("higher moments absent (exact T is quadratic in y_f):", higher_moments_absent())
    for label, mat in (("M", sm.M), ("G", sm.G), ("K", sm.K)):
        print(f"\n{label}: nonzero entries")
        for i in range(7):
            for j in range(7):
                if mat[i, j] != 0:
                    print(f"  {label}[{names[i]},{names[j]}] = {mat[i, j]}")
    print("\nF: nonzero entries")
    for i in range(7):
        if sm.F[i] != 0:
            print(f"  F[{names[i]}] = {sm.F[i]}")
    print("\nterms linear in Qdot alone (total time derivatives for constant x, theta; dropped):")
    for i in range(7):
        if sm.total_derivative[i] != 0:
            print(f"  d(DeltaL)/d({names[i]}dot)|0 = {sm.total_derivative[i]}")
    lhs, rhs = equations_of_motion()
    print("\nEquations of motion (per span, add actuator/aero in the flap row):")
    for i in range(7):
        print(f"  [{names[i]}]  {lhs[i]}  =  {rhs[i]}")
    print(
        "\nFlap equation (paper eq. 15):  lhs[delta_f] + k_a(delta_f - delta_a)"
        " + c_a(delta_f' - delta_a') = F[delta_f] + H_delta^A"
    )
    print("\nBlade incremental inertial forces Delta T_q = dL/dq - d/dt dL/dqdot (linear):")
    for i in range(6):
        dt = sp.collect(sp.expand(rhs[i] - lhs[i]), [*q_sym, *qd_sym], func=sp.factor)
        print(f"  Delta T_{names[i]} = {dt}")
    print("\nPaper comparison, beta_p = 0, Omega = 1:")
    print(
        f"  derived Delta T_v' = {sp.simplify((-sm.K[3, 6]).subs({beta: 0, Om: 1}))} * delta_f"
        "   paper eq. 11: x S_f delta_f sin(theta0)"
    )
    print(
        f"  derived Delta T_w' = {sp.simplify((-sm.K[4, 6]).subs({beta: 0, Om: 1}))} * delta_f"
        "   paper eq. 12: x S_f delta_f cos(theta0)"
    )
    print("  (see docs/FLAP_DERIVATION.md: the paper's S_f is measured toward the LE)")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--emit-c", action="store_true", help="write flap_dyn_generated.h")
    ap.add_argument("--check-c", action="store_true", help="compare with committed header")
    args = ap.parse_args(argv)
    if args.emit_c:
        GENERATED_HEADER.write_text(generate_c_header())
        print(f"wrote {GENERATED_HEADER}")
        return 0
    if args.check_c:
        same = GENERATED_HEADER.read_text() == generate_c_header()
        print("up to date" if same else "OUT OF DATE")
        return 0 if same else 1
    _report()
    return 0


if __name__ == "__main__":
    sys.exit(main())
