"""Tests of the flap/blade inertial coupling (fmu_src/rotorflap/flap_dyn.c).

Independent references used here:
* a direct numerical evaluation of the exact (untruncated) kinetic energy
  T = 1/2 sum m_k |rdot + Omega x r|^2 of a few discrete flap mass points, with
  the blade-FE section kinematics of docs/FLAP_DERIVATION.md, differentiated by
  central finite differences (no SymPy, no series expansion);
* limit cases stated in the task: Omega = 0, theta = beta_p = 0
  (K_ff = Omega^2 (i_f + d s_f), the propeller moment of a flat plate), a flap
  with s_f = 0 and d = 0;
* the paper's eqs. 11-12 (Shen & Chopra, "Aeroelastic Modeling of Trailing-
  Edge-Flap Helicopter Rotors Including Actuator Dynamics"), with the sign
  convention discussion of docs/FLAP_DERIVATION.md;
* a time-domain integration (scipy solve_ivp) of the single-DOF flap equation
  for the closed-form frequency response.
"""

from __future__ import annotations

import ctypes
import importlib
import math
import os
import shutil
import subprocess
import sys
from pathlib import Path

import mpmath
import numpy as np
import pytest

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO / "tools"))

derive_flap = importlib.import_module("derive_flap")

N = 7
U, V, W, V1, W1, PHI, D = range(N)


class FlapSectionMatrices(ctypes.Structure):
    _fields_ = [
        ("M", (ctypes.c_double * N) * N),
        ("G", (ctypes.c_double * N) * N),
        ("K", (ctypes.c_double * N) * N),
        ("F", ctypes.c_double * N),
    ]


def _find_library(tmp_dir: Path) -> Path:
    """librfphys.so via rotorflap_fmu.lib_path, else ROTORFLAP_LIB_DIR, else a
    library built here from flap_dyn.c."""
    try:
        import rotorflap_fmu  # type: ignore[import-not-found]

        p = Path(rotorflap_fmu.lib_path("rfphys"))
        if p.is_dir():
            p = p / "librfphys.so"
        if p.is_file():
            return p
    except (ImportError, AttributeError, OSError, LookupError, ValueError):
        pass
    env = os.environ.get("ROTORFLAP_LIB_DIR")
    if env:
        p = Path(env) / "librfphys.so"
        if p.is_file():
            return p
    cc = shutil.which("gcc") or shutil.which("cc")
    if cc is None:
        pytest.skip("no librfphys.so and no C compiler")
    src = REPO / "fmu_src" / "rotorflap"
    out = tmp_dir / "libflapdyn.so"
    subprocess.run(
        [
            cc,
            "-std=c11",
            "-Wall",
            "-Wextra",
            "-Werror",
            "-O2",
            "-fPIC",
            "-shared",
            f"-I{src}",
            str(src / "flap_dyn.c"),
            "-o",
            str(out),
            "-lm",
        ],
        check=True,
    )
    return out


@pytest.fixture(scope="module")
def cfun(tmp_path_factory: pytest.TempPathFactory):
    lib = ctypes.CDLL(str(_find_library(tmp_path_factory.mktemp("flapdyn"))))
    f = lib.flap_section_matrices
    f.restype = None
    f.argtypes = [ctypes.c_double] * 7 + [ctypes.POINTER(FlapSectionMatrices)]

    def call(
        x: float, theta: float, precone: float, d: float, s_f: float, i_f: float, omega: float
    ) -> dict[str, np.ndarray]:
        out = FlapSectionMatrices()
        f(x, theta, precone, d, s_f, i_f, omega, ctypes.byref(out))
        return {
            "M": np.array(out.M),
            "G": np.array(out.G),
            "K": np.array(out.K),
            "F": np.array(out.F),
        }

    return call


@pytest.fixture(scope="module")
def sympy_num():
    """Numerical evaluators of the SymPy-derived matrices (section_matrices, not
    the hand-simplified forms the C code is generated from)."""
    import sympy as sp

    sm = derive_flap.section_matrices()
    args = (
        derive_flap.x,
        derive_flap.theta,
        derive_flap.beta,
        derive_flap.d,
        derive_flap.s_f,
        derive_flap.i_f,
        derive_flap.Om,
    )
    funcs = {name: sp.lambdify(args, getattr(sm, name).tolist(), "math") for name in "MGKF"}

    def call(*p: float) -> dict[str, np.ndarray]:
        r = {name: np.array(fn(*p), dtype=float) for name, fn in funcs.items()}
        r["F"] = r["F"].reshape(N)
        return r

    return call


def _random_params(rng: np.random.Generator) -> tuple[float, ...]:
    return (
        float(rng.uniform(0.5, 8.0)),  # x, m
        float(rng.uniform(-0.6, 0.6)),  # theta
        float(rng.uniform(-0.1, 0.1)),  # precone
        float(rng.uniform(-0.05, 0.2)),  # d
        float(rng.uniform(-0.05, 0.3)),  # s_f
        float(rng.uniform(0.001, 0.05)),  # i_f
        float(rng.uniform(5.0, 60.0)),  # omega
    )


# -------------------------------------------------------------------- (a) C vs SymPy
def test_c_matches_sympy_at_random_points(cfun, sympy_num) -> None:
    """flap_section_matrices() == SymPy derivation (tools/derive_flap.py) to 1e-12."""
    rng = np.random.default_rng(20261213)
    for _ in range(25):
        p = _random_params(rng)
        c, s = cfun(*p), sympy_num(*p)
        for name in "MGKF":
            scale = float(np.max(np.abs(s[name])))
            assert scale > 0.0
            np.testing.assert_allclose(
                c[name], s[name], rtol=1e-12, atol=1e-12 * scale, err_msg=f"{name} at {p}"
            )


# ------------------------------------------- independent numerical kinetic energy
def _lagrangian_exact(
    q: list, qd: list, p: tuple[float, ...], pts: list[tuple[float, float]]
) -> mpmath.mpf:
    """Exact flap kinetic energy (no expansion) of point masses (m_k, y_k), in
    40-digit arithmetic so that finite differences are not rounding-limited."""
    x, theta, beta, d, _s, _i, om = (mpmath.mpf(v) for v in p)
    u, v, w, v1, w1, phi, dl = q
    ud, vd, wd, v1d, w1d, phid, dld = qd
    ox, oz = om * mpmath.sin(beta), om * mpmath.cos(beta)
    total = mpmath.mpf(0)
    for m, y in pts:
        m, y = mpmath.mpf(m), mpmath.mpf(y)
        eta = -(d + y * mpmath.cos(dl))
        zeta = -y * mpmath.sin(dl)
        eta_d = y * mpmath.sin(dl) * dld
        zeta_d = -y * mpmath.cos(dl) * dld
        c, s = mpmath.cos(theta + phi), mpmath.sin(theta + phi)
        ys = eta * c - zeta * s
        zs = eta * s + zeta * c
        ys_d = eta_d * c - zeta_d * s - zs * phid
        zs_d = eta_d * s + zeta_d * c + ys * phid
        rx, ry, rz = x + u - v1 * ys - w1 * zs, v + ys, w + zs
        vx = ud - v1d * ys - v1 * ys_d - w1d * zs - w1 * zs_d - oz * ry
        vy = vd + ys_d + oz * rx - ox * rz
        vz = wd + zs_d + ox * ry
        total += m * (vx * vx + vy * vy + vz * vz) / 2
    return total


def _delta_lagrangian(z: list, p, pts) -> mpmath.mpf:
    q, qd = list(z[:N]), list(z[N:])
    q0, qd0 = q.copy(), qd.copy()
    q0[D] = mpmath.mpf(0)
    qd0[D] = mpmath.mpf(0)
    return _lagrangian_exact(q, qd, p, pts) - _lagrangian_exact(q0, qd0, p, pts)


def _fd_matrices(p, pts) -> dict[str, np.ndarray]:
    """Second-order Taylor coefficients of Delta L at Q = Qdot = 0 by central
    differences (step 1e-12 in 40-digit arithmetic: truncation ~1e-24)."""
    n2 = 2 * N
    with mpmath.workdps(40):
        h = mpmath.mpf("1e-12")

        def f(*pairs: tuple[int, int]) -> mpmath.mpf:
            z = [mpmath.mpf(0)] * n2
            for k, sgn in pairs:
                z[k] += sgn * h
            return _delta_lagrangian(z, p, pts)

        f0 = f()
        hess = np.zeros((n2, n2))
        grad = np.zeros(n2)
        for i in range(n2):
            fp, fm = f((i, 1)), f((i, -1))
            grad[i] = float((fp - fm) / (2 * h))
            hess[i, i] = float((fp - 2 * f0 + fm) / h**2)
            for j in range(i + 1, n2):
                val = (
                    f((i, 1), (j, 1))
                    - f((i, 1), (j, -1))
                    - f((i, -1), (j, 1))
                    + f((i, -1), (j, -1))
                ) / (4 * h * h)
                hess[i, j] = hess[j, i] = float(val)
    return {
        "M": hess[N:, N:],
        "G": hess[N:, :N],
        "K": -hess[:N, :N],
        "F": grad[:N],
        "lin": grad[N:],
    }


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_c_matches_exact_kinetic_energy(cfun, seed: int) -> None:
    """C matrices == finite-difference Taylor coefficients of the exact kinetic
    energy of three discrete flap masses (with overhang), i.e. an evaluation
    independent of the SymPy expansion.  Only s_f, i_f of the distribution
    matter (m_f and third moments do not)."""
    rng = np.random.default_rng(seed)
    x, theta, beta, d, _s, _i, om = _random_params(rng)
    pts = [(float(rng.uniform(0.5, 2.0)), float(y)) for y in (-0.02, 0.05, 0.12)]
    s_f = sum(m * y for m, y in pts)
    i_f = sum(m * y * y for m, y in pts)
    p = (x, theta, beta, d, s_f, i_f, om)
    fd = _fd_matrices(p, pts)
    c = cfun(*p)
    for name in ("M", "K", "F"):
        scale = float(np.max(np.abs(c[name])))
        np.testing.assert_allclose(fd[name], c[name], rtol=0, atol=1e-10 * scale, err_msg=name)
    # G itself is defined up to a symmetric part (total derivative); G - G^T is unique
    ga_fd, ga_c = fd["G"] - fd["G"].T, c["G"] - c["G"].T
    np.testing.assert_allclose(ga_fd, ga_c, rtol=0, atol=1e-10 * float(np.max(np.abs(ga_c))))


# ------------------------------------------------------------------- (b) limit cases
def test_zero_rotor_speed_has_no_flap_stiffness(cfun) -> None:
    """Omega = 0: no centrifugal stiffness, no gyroscopic terms, no forcing."""
    c = cfun(4.0, 0.3, 0.05, 0.04, 0.1, 0.01, 0.0)
    assert np.all(c["K"][D, :] == 0.0) and np.all(c["K"][:, D] == 0.0)
    assert np.all(c["G"] == 0.0)
    assert c["F"][D] == 0.0
    assert c["M"][D, D] == 0.01


def test_flat_pitch_propeller_stiffness(cfun) -> None:
    """theta = 0, beta_p = 0: K_ff = Omega^2 (i_f + d s_f) and F = 0 (flat
    plate in the rotation plane: propeller moment restores to the plane)."""
    om, d, s_f, i_f = 27.0, 0.06, 0.12, 0.015
    c = cfun(5.0, 0.0, 0.0, d, s_f, i_f, om)
    assert c["K"][D, D] == pytest.approx(om**2 * (i_f + d * s_f), rel=1e-14)
    assert c["F"][D] == 0.0


def test_propeller_stiffness_general_pitch(cfun) -> None:
    """beta_p = 0: K_ff = Omega^2 [(i_f + d s_f) cos^2 th - i_f sin^2 th],
    F_f = -Omega^2 (i_f + d s_f) sin th cos th (task statement / docs)."""
    om, d, s_f, i_f, th = 30.0, 0.05, 0.1, 0.012, 0.35
    c = cfun(3.0, th, 0.0, d, s_f, i_f, om)
    k = om**2 * ((i_f + d * s_f) * math.cos(th) ** 2 - i_f * math.sin(th) ** 2)
    f = -(om**2) * (i_f + d * s_f) * math.sin(th) * math.cos(th)
    assert c["K"][D, D] == pytest.approx(k, rel=1e-13)
    assert c["F"][D] == pytest.approx(f, rel=1e-13)


def test_balanced_flap_at_elastic_axis_has_no_translation_coupling(cfun) -> None:
    """s_f = 0 and d = 0: no coupling with u, v, w (M, G, K) and no forcing."""
    c = cfun(4.5, 0.4, 0.06, 0.0, 0.0, 0.02, 35.0)
    for name in "MGK":
        for i in (U, V, W):
            assert c[name][i, D] == 0.0 and c[name][D, i] == 0.0, (name, i)
    # rotational coupling remains (i_f with phi, slopes)
    assert c["M"][PHI, D] == pytest.approx(0.02)


def test_symmetry_and_sparsity(cfun) -> None:
    """M and K symmetric; only the flap row/column is nonzero (Delta L only
    holds terms with delta_f)."""
    rng = np.random.default_rng(7)
    for _ in range(5):
        c = cfun(*_random_params(rng))
        for name in "MK":
            np.testing.assert_array_equal(c[name], c[name].T)
        for name in "MGK":
            blade = c[name][:D, :D]
            assert np.all(blade == 0.0), name
        assert np.all(c["F"][:D] == 0.0)


def test_paper_eqs_11_12_signs(cfun) -> None:
    """Paper eqs. 11-12 (beta_p = 0, Omega = 1 there): the centrifugal terms of
    the slope equations.  Derived: Delta T_w' = +x S_f delta_f cos(theta)
    Omega^2 (same sign as eq. 12) and Delta T_v' = -x S_f delta_f sin(theta)
    Omega^2 (opposite to eq. 11 as printed; docs/FLAP_DERIVATION.md explains:
    the paper's S_f is measured toward the leading edge, and eq. 12 is then
    the one inconsistent with eqs. 8-11).  Delta T_q = dDeltaL/dq = -K[q, D] delta_f."""
    x, th, om, s_f = 4.2, 0.2, 20.0, 0.11
    c = cfun(x, th, 0.0, 0.05, s_f, 0.01, om)
    assert -c["K"][W1, D] == pytest.approx(om**2 * x * s_f * math.cos(th), rel=1e-13)
    assert -c["K"][V1, D] == pytest.approx(-(om**2) * x * s_f * math.sin(th), rel=1e-13)


def test_higher_moments_cancel() -> None:
    """The exact (untruncated) kinetic energy is at most quadratic in y_f, and
    the flap mass m_f cancels in Delta L (checked symbolically)."""
    assert derive_flap.higher_moments_absent()
    assert not derive_flap.incremental_lagrangian().has(derive_flap.m_f)


def test_readable_forms_equal_derivation() -> None:
    """The hand-simplified formulas of the docs (and of the C code) equal the
    raw SymPy derivation identically."""
    assert derive_flap.check_readable()


# --------------------------------------------------------------- single-DOF response
def test_single_dof_coefficients_match_section_row(cfun) -> None:
    """K_cf, F_cf of single_dof_response() == K[D][D], F[D] of the C function
    integrated over a flap span (uniform sections), including precone."""
    span, xc = 0.4, 4.0
    s_sec, i_sec, d, th, om, bp = 0.1, 0.012, 0.05, 0.25, 30.0, 0.05
    xs = xc + span * (np.arange(200) + 0.5) / 200 - span / 2
    k = sum(cfun(float(xx), th, bp, d, s_sec, i_sec, om)["K"][D, D] for xx in xs) * span / 200
    f = sum(cfun(float(xx), th, bp, d, s_sec, i_sec, om)["F"][D] for xx in xs) * span / 200
    k_cf, f_cf = derive_flap.single_dof_coefficients(
        i_sec * span, s_sec * span, d, th, om, precone=bp, x_f=xc
    )
    assert k_cf == pytest.approx(k, rel=1e-12)
    assert f_cf == pytest.approx(f, rel=1e-12)


@pytest.mark.parametrize("w_in", [20.0, 95.0, 150.0])
def test_single_dof_response_vs_time_integration(w_in: float) -> None:
    """Closed-form amplitude ratio, phase and offset vs. integrating
    I_f dd + c_a d' + (k_a + K_cf) d = k_a d_a + c_a d_a' + F_cf (solve_ivp)."""
    from scipy.integrate import solve_ivp

    k_a, c_a, I_f, S_f, d, th, om = 40.0, 0.05, 0.004, 0.03, 0.04, 0.2, 40.0
    amp, mean = 0.03, 0.01
    r = derive_flap.single_dof_response(k_a, c_a, I_f, S_f, d, th, om, w_in, delta_a_mean=mean)
    k_cf, f_cf = r.k_cf, r.f_cf
    assert r.natural_frequency == pytest.approx(math.sqrt((k_a + k_cf) / I_f))

    def rhs(t: float, y: np.ndarray) -> list[float]:
        da = mean + amp * math.cos(w_in * t)
        dad = -amp * w_in * math.sin(w_in * t)
        acc = (k_a * da + c_a * dad + f_cf - c_a * y[1] - (k_a + k_cf) * y[0]) / I_f
        return [y[1], acc]

    zeta_wn = c_a / (2 * I_f)
    t_end = 12.0 / zeta_wn  # transients decay by e^-12
    period = 2 * math.pi / w_in
    t_eval = t_end + np.linspace(0.0, period * 4, 801)
    sol = solve_ivp(
        rhs,
        (0.0, float(t_eval[-1])),
        [0.0, 0.0],
        t_eval=t_eval,
        rtol=1e-10,
        atol=1e-13,
        method="DOP853",
    )
    y = sol.y[0]
    # least-squares fit y = c0 + a cos wt + b sin wt
    A = np.column_stack([np.ones_like(t_eval), np.cos(w_in * t_eval), np.sin(w_in * t_eval)])
    c0, a, b = np.linalg.lstsq(A, y, rcond=None)[0]
    assert c0 == pytest.approx(r.steady_offset, rel=1e-5)
    assert math.hypot(a, b) / amp == pytest.approx(r.amplitude_ratio, rel=1e-5)
    assert math.atan2(-b, a) == pytest.approx(r.phase, abs=1e-5)


# ----------------------------------------------------------------- (c) generated code
def test_generated_header_is_reproducible() -> None:
    """Regenerating flap_dyn_generated.h from the SymPy derivation reproduces
    the committed file byte for byte."""
    committed = derive_flap.GENERATED_HEADER.read_text()
    assert derive_flap.generate_c_header() == committed


def test_partial_couplings_equal_the_full_matrices_bit_for_bit(
    cfun, tmp_path_factory: pytest.TempPathFactory
) -> None:
    """flap_section_coupling (the flap row and column only, the rest of the struct left as
    it was) and flap_vertical_coupling (the w row: M[W][D], G[W][D] - G[D][W], K[W][D]),
    which the hub loads on demand use, give the same bits as flap_section_matrices, the
    reference here (its own accuracy: the tests above)."""
    lib = ctypes.CDLL(str(_find_library(tmp_path_factory.mktemp("flapcoupling"))))
    coupling = lib.flap_section_coupling
    coupling.restype = None
    coupling.argtypes = [ctypes.c_double] * 7 + [ctypes.POINTER(FlapSectionMatrices)]
    vertical = lib.flap_vertical_coupling
    vertical.restype = None
    vertical.argtypes = [ctypes.c_double] * 4 + [ctypes.POINTER(ctypes.c_double)] * 3
    rng = np.random.default_rng(20261215)
    for _ in range(200):
        p = _random_params(rng)
        if rng.uniform() < 0.2:  # untwisted, zero precone, negative pitch
            p = (p[0], -abs(p[1]), 0.0, *p[3:])
        full = cfun(*p)
        out = FlapSectionMatrices()
        ctypes.memmove(ctypes.addressof(out), bytes([0xFF]) * ctypes.sizeof(out),
                       ctypes.sizeof(out))  # NaN everywhere before the call
        coupling(*p, ctypes.byref(out))
        got = {"M": np.array(out.M), "G": np.array(out.G), "K": np.array(out.K)}
        for name in "MGK":
            np.testing.assert_array_equal(got[name][:, D], full[name][:, D], err_msg=name)
            np.testing.assert_array_equal(got[name][D, :], full[name][D, :], err_msg=name)
            assert np.all(np.isnan(got[name][:D, :D]))  # the rest was left as it was
        assert np.array(out.F)[D] == full["F"][D]
        _x, theta, precone, _d, s_f, _i_f, omega = p
        m, g, k = ctypes.c_double(), ctypes.c_double(), ctypes.c_double()
        vertical(theta, precone, s_f, omega, ctypes.byref(m), ctypes.byref(g), ctypes.byref(k))
        assert m.value == full["M"][W, D]
        assert g.value == full["G"][W, D] - full["G"][D, W]
        assert k.value == full["K"][W, D]
