"""Peters-He finite-state dynamic wake (inflow.model = 4; fmu_src/rotorflap/peters_he.[ch]).

Independent references:
* linear actuator-disk theory in axial flow (Peters, Boyd & He 1989, JAHS 34(4); Peters & He
  1991, JAHS 36(3)): the velocity at the disk is the local ``w = dP / (2 V)``; its Galerkin
  projection, weighted by nu = sqrt(1 - r^2) (the weight that makes the shapes orthonormal),
  is the hover L matrix ``L_jn = int_0^1 phi_j^m phi_n^m (1 - r^2) r dr`` (quadrature here);
* Pitt & Peters (1981), Vertica 5 (the constants of inflow.h): in Pitt-Peters units
  (lambda0 = disk mean, lambdaC/S = first moments) the converged Peters-He field has the same
  L entries 1/2, -15 pi/64 tan(chi/2), 4 cos chi/(1 + cos chi), 4/(1 + cos chi) and the same
  first-harmonic apparent mass 16/(45 pi); the one-state truncation has the closed-form
  factor 9/8 on the mean (the nu-weighted mean of the elliptic inflow);
* momentum theory (Glauert): hover lambda = sqrt(CT/2), forward flight
  lambda_i = CT / (2 sqrt(mu^2 + lambda^2)); local (blade-element) momentum
  lambda(r) = sqrt(Nb Fz(r) / (4 pi rho r (Omega R)^2)) from the FMU's own loads;
* Drees (1949), Leishman eq. 3.165: kx = 4/3 (1 - cos chi - 1.8 mu^2) / sin chi.
"""

from __future__ import annotations

import ctypes
import math
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from scipy.integrate import quad

TESTS = Path(__file__).resolve().parent
if str(TESTS) not in sys.path:
    sys.path.insert(0, str(TESTS))

import fmi_checks as fc
from rotor_sim import REV, FMUError, RotorSim

from rotorflap_fmu.paths import lib_path

R, OMEGA, RHO, NB = 5.1816, 392.0 * 2.0 * math.pi / 60.0, 1.225, 5
_D = ctypes.c_double
PH_MAX_COS, PH_MAX_SIN = 13 * 6, 12 * 6


@pytest.fixture(scope="module")
def lib() -> ctypes.CDLL:
    lb = ctypes.CDLL(str(lib_path("rfphys")))
    for f in ("ph_H", "ph_shape"):
        getattr(lb, f).restype = _D
        getattr(lb, f).argtypes = [ctypes.c_int, ctypes.c_int] + ([_D] if f == "ph_shape" else [])
    lb.ph_gamma.restype = _D
    lb.ph_gamma.argtypes = [ctypes.c_int] * 4
    lb.ph_matrices.argtypes = [ctypes.c_int, ctypes.c_int, _D, ctypes.c_void_p, ctypes.c_void_p,
                               ctypes.c_void_p]
    return lb


def matrices(lib: ctypes.CDLL, M: int, S: int, X: float) -> tuple[np.ndarray, np.ndarray,
                                                                   np.ndarray]:
    nc, ns = (M + 1) * S, M * S
    Lc, Ls, K = (_D * (nc * nc))(), (_D * max(ns * ns, 1))(), (_D * nc)()
    lib.ph_matrices(M, S, X, Lc, Ls, K)
    return (np.array(Lc).reshape(nc, nc), np.array(Ls)[: ns * ns].reshape(ns, ns), np.array(K))


def states(M: int, S: int, cos: bool = True) -> list[tuple[int, int]]:
    return [(m, m + 1 + 2 * s) for m in range(0 if cos else 1, M + 1) for s in range(S)]


# --------------------------------------------------------------------------------------------
# (d) closed forms of the shapes and of the L matrix


def test_shapes_orthonormal(lib: ctypes.CDLL) -> None:
    """int_0^1 phi_n^m phi_j^m sqrt(1 - r^2) r dr = delta_nj (phi = Pbar_n^m(nu)/nu)."""
    for m in range(7):
        ns = [m + 1 + 2 * s for s in range(4)]
        for n in ns:
            for j in ns:
                v = quad(lambda r, n=n, j=j, m=m: lib.ph_shape(m, n, r) * lib.ph_shape(m, j, r)
                         * math.sqrt(1.0 - r * r) * r, 0.0, 1.0, limit=200)[0]
                assert v == pytest.approx(1.0 if n == j else 0.0, abs=1e-9), (m, n, j)


def test_hover_L_is_the_galerkin_of_axial_momentum(lib: ctypes.CDLL) -> None:
    """chi = 0: L^c = L^s, harmonics decoupled, and every entry equals the nu-weighted
    projection of the local axial-flow relation w = dP/(2V):
    L_jn^mm = int phi_j^m phi_n^m (1 - r^2) r dr (symmetric)."""
    M, S = 6, 4
    Lc, Ls, _ = matrices(lib, M, S, 0.0)
    ic = states(M, S)
    for a, (r_, j) in enumerate(ic):
        for b, (m, n) in enumerate(ic):
            if r_ != m:
                assert Lc[a, b] == 0.0
                continue
            ref = quad(lambda x, j=j, n=n, m=m: lib.ph_shape(m, j, x) * lib.ph_shape(m, n, x)
                       * (1 - x * x) * x, 0.0, 1.0, limit=200)[0]
            assert Lc[a, b] == pytest.approx(ref, rel=1e-10, abs=1e-12), (m, j, n)
    assert np.allclose(Lc, Lc.T, atol=1e-14)
    assert np.allclose(Lc[S:, S:], Ls, atol=1e-14)
    # the two entries quoted in docs/AERODYNAMICS.md
    assert Lc[0, 0] == pytest.approx(0.75, abs=1e-15)
    assert Lc[S, S] == pytest.approx(0.625, abs=1e-15)


@pytest.mark.parametrize("chi", [0.4, 0.9, 1.3])
def test_skew_dependence(lib: ctypes.CDLL, chi: float) -> None:
    """X = tan(chi/2) factors of Peters & He (1991): the first-harmonic diagonal terms carry
    (1 -+ X^2) = 2 (cos chi, 1)/(1 + cos chi) (Pitt-Peters' d and g shapes); the coupling of a
    harmonic m with the mean carries X^m; sine and cosine sets differ only by (-1)^l X^(m+r)."""
    X = math.tan(chi / 2)
    Lc0, Ls0, _ = matrices(lib, 3, 2, 0.0)
    Lc, Ls, _ = matrices(lib, 3, 2, X)
    S = 2
    assert Lc[S, S] / Lc0[S, S] == pytest.approx(2 * math.cos(chi) / (1 + math.cos(chi)), rel=1e-12)
    assert Ls[0, 0] / Ls0[0, 0] == pytest.approx(2 / (1 + math.cos(chi)), rel=1e-12)
    for m in range(1, 4):
        g = lib.ph_gamma(0, m, 1, m + 1)
        assert Lc[0, m * S] == pytest.approx(X ** m * g, rel=1e-12, abs=1e-15)


# --------------------------------------------------------------------------------------------
# (a) reduction to Pitt-Peters


def _projected(lib: ctypes.CDLL, S: int, chi: float) -> dict[str, float]:
    """Steady alpha = L tau/(2V) (V = 1) for unit Pitt-Peters loads, projected onto Pitt-Peters'
    (mean, first moments): returns lambda0/CT, lambdaC/CT, lambda0/CMd, lambdaC/CMd, lambdaS/CL."""
    Lc, Ls, _ = matrices(lib, 1, S, math.tan(chi / 2))
    ic, is_ = states(1, S), states(1, S, cos=False)
    mean = [2 * quad(lambda r, n=n: lib.ph_shape(0, n, r) * r, 0, 1)[0] for m, n in ic if m == 0]
    mom = [4 * quad(lambda r, n=n: lib.ph_shape(1, n, r) * r * r, 0, 1)[0]
           for m, n in ic if m == 1]
    c1, c2 = math.sqrt(3.0), math.sqrt(7.5)  # phi_1^0, phi_2^1 / r
    out = {}
    for name, k, scale in (("CT", 0, c1 / 2), ("CMd", S, c2)):
        tau = np.zeros(len(ic))
        tau[k] = scale
        a = Lc @ tau / 2
        out["l0/" + name] = float(np.dot(mean, a[:S]))
        out["lc/" + name] = float(np.dot(mom, a[S:]))
    tau = np.zeros(len(is_))
    tau[0] = c2
    out["ls/CL"] = float(np.dot(mom, (Ls @ tau / 2)[:S]))
    return out


@pytest.mark.parametrize("chi", [0.0, 0.8, 1.2])
def test_converged_field_equals_pitt_peters(lib: ctypes.CDLL, chi: float) -> None:
    """With enough radial shapes the Peters-He steady field, projected on Pitt-Peters' states,
    gives Pitt-Peters' L (inflow.h) for the mean and for the moment loads; the one-state mean
    is the closed form 9/8 of momentum theory."""
    X = math.tan(chi / 2)
    k, d, g = 15 * math.pi / 64 * X, 4 * math.cos(chi) / (1 + math.cos(chi)), 4 / (1 + math.cos(chi))
    p = _projected(lib, 10, chi)
    assert p["l0/CT"] == pytest.approx(0.5, rel=2e-4)
    assert p["l0/CMd"] == pytest.approx(-k, rel=1e-9, abs=1e-12)
    assert p["lc/CMd"] == pytest.approx(d, rel=1e-3)
    assert p["ls/CL"] == pytest.approx(g, rel=1e-3)
    p1 = _projected(lib, 1, chi)
    assert p1["l0/CT"] == pytest.approx(9 / 16, rel=1e-12)
    # recorded (docs/AERODYNAMICS.md): lambdaC/CT = (3 pi/8) X, 8/5 of Pitt-Peters' k
    assert p["lc/CT"] == pytest.approx(3 * math.pi / 8 * X, rel=1e-9, abs=1e-12)


def test_apparent_mass_against_pitt_peters(lib: ctypes.CDLL) -> None:
    """K_n^m = (2/pi) H_n^m: in Pitt-Peters units (lambdaS = sqrt(15/2) beta_2^1,
    tau = sqrt(15/2) CL) the (1, 2) apparent mass 2 K / (15/2) is Pitt-Peters' 16/(45 pi);
    the (0, 1) one is 4 K/3 = 8/(3 pi) (Pitt-Peters: 128/(75 pi), its own pressure shape)."""
    _, _, K = matrices(lib, 1, 1, 0.0)
    assert 2 * K[1] / 7.5 == pytest.approx(16 / (45 * math.pi), rel=1e-14)
    assert 4 * K[0] / 3 == pytest.approx(8 / (3 * math.pi), rel=1e-14)


# --------------------------------------------------------------------------------------------
# FMU runs


def _trimmed(params: dict[str, Any], max_revs: int = 30, avg_revs: int = 1) -> dict[str, Any]:
    p = {"trim.mode": 1, "trim.targetCTsigma": 0.075, "flap.enabled": False, **params}
    with RotorSim(p) as sim:
        sim.initialize()
        for _ in range(max_revs):
            sim.run(sim.time + REV, REV / 10, [])
            if sim.get("trim.converged"):
                break
        assert sim.get("trim.converged"), sim.get("trim.residual")
        out: dict[str, Any] = {"revs": int(sim.get("rotor.revolutions"))}
        ns = int(sim.get("aero.stations"))
        lam, fz = np.zeros(ns), np.zeros(ns)
        n = 10 * avg_revs
        acc = {k: 0.0 for k in ("inflow.lambda0", "inflow.lambdaC", "inflow.lambdaS", "rotor.CT")}
        for _ in range(n):
            sim.run(sim.time + REV / 10, REV / 10, [])
            lam += sim.get_array("aero.inflow", ns) / n
            fz += sim.get_array("aero.normalForce", ns) / n
            for key in acc:
                acc[key] += sim.get(key) / n
        out.update(acc)
        out["r"] = sim.get_array("aero.stationRadius", ns) / R
        out["lam"], out["fz"] = lam, fz
    return out


def test_hover_mean_and_radial_distribution() -> None:
    """Hover, steady: disk-mean inflow against momentum sqrt(CT/2) (measured 0.5 %), and the
    radial distribution of blade 1 (azimuth mean) against local momentum from the FMU's own
    section loads over 0.3-0.9 R (measured RMS 14 % of the mean there: the linear theory's
    smooth polynomial field vs the local square root, docs/AERODYNAMICS.md)."""
    o = _trimmed({"inflow.model": 4})
    mom = math.sqrt(o["rotor.CT"] / 2)
    assert o["inflow.lambda0"] == pytest.approx(mom, rel=0.015)
    bem = np.sqrt(np.maximum(NB * o["fz"], 0) / (4 * math.pi * RHO * o["r"] * R * (OMEGA * R) ** 2))
    m = (o["r"] > 0.3) & (o["r"] < 0.9)
    rms = float(np.sqrt(np.mean((o["lam"][m] - bem[m]) ** 2)) / np.mean(bem[m]))
    print(f"hover: lambda0 {o['inflow.lambda0']:.5f} vs momentum {mom:.5f}; radial RMS {rms:.3f}")
    assert rms < 0.25
    # the one-state truncation (M = S = 1): uniform up to the trimmed first harmonic, above momentum (9/8 for an elliptic load)
    o1 = _trimmed({"inflow.model": 4, "inflow.petersHe.maxHarmonic": 1,
                   "inflow.petersHe.radialShapes": 1})
    assert np.ptp(o1["lam"]) < 1e-3 * np.mean(o1["lam"])  # (residual first harmonic)
    assert 1.0 < o1["inflow.lambda0"] / math.sqrt(o1["rotor.CT"] / 2) < 9 / 8 + 0.01


@pytest.mark.parametrize("mu, shaft_deg", [(0.15, 2.6), (0.30, 8.8)])
def test_forward_flight_against_momentum_drees_pitt_peters(mu: float, shaft_deg: float) -> None:
    """Forward flight: the disk mean of the induced inflow within 10 % of momentum theory; the
    longitudinal gradient kx = lambdaC / lambda_i between Drees' and 1.6 x Pitt-Peters' (the
    measured ratio to Pitt-Peters is 1.2-1.3, from the 8/5 of the (0,1)->(1,2) coupling)."""
    a = math.radians(shaft_deg)
    res = {}
    for model in (3, 4):
        o = _trimmed({"inflow.model": model, "flight.advanceRatio": mu,
                      "flight.shaftAngle": a})
        lf = mu * math.tan(a)
        li = o["inflow.lambda0"] - lf
        lam = o["inflow.lambda0"]
        for _ in range(50):  # momentum with the FMU's thrust
            lam = lf + o["rotor.CT"] / (2 * math.hypot(mu, lam))
        res[model] = (li, o["inflow.lambdaC"] / li, lam - lf)
    li, kx, li_mom = res[4]
    chi = math.atan2(mu, li + mu * math.tan(a))
    drees = 4 / 3 * (1 - math.cos(chi) - 1.8 * mu * mu) / math.sin(chi)
    print(f"mu {mu}: lambda_i {li:.5f} (momentum {li_mom:.5f}), kx PH {kx:.3f} "
          f"PP {res[3][1]:.3f} Drees {drees:.3f}")
    assert li == pytest.approx(li_mom, rel=0.10)
    assert min(drees, res[3][1]) < kx < 1.6 * res[3][1]


def test_steady_response_close_to_pitt_peters() -> None:
    """The FMU's steady trimmed inflow with model 4 against model 3 (mu, CT/sigma): the mean
    within 4 % (measured 2.2 % at mu = 0.1), the longitudinal gradient of the same sign."""
    for mu, sh, cts in ((0.1, 1.1, 0.06), (0.25, 6.9, 0.09)):
        p = {"flight.advanceRatio": mu, "flight.shaftAngle": math.radians(sh),
             "trim.targetCTsigma": cts}
        o3, o4 = _trimmed({**p, "inflow.model": 3}), _trimmed({**p, "inflow.model": 4})
        assert o4["inflow.lambda0"] == pytest.approx(o3["inflow.lambda0"], rel=0.04)
        assert o4["inflow.lambdaC"] > 0 and o3["inflow.lambdaC"] > 0


# --------------------------------------------------------------------------------------------
# (e) the Nb/rev harmonic


def _state(lib: ctypes.CDLL) -> ctypes.Structure:
    """A PetersHeState for the module's functions (its head mirrored, the rest opaque)."""
    lib.ph_state_size.restype = ctypes.c_size_t
    head = 4 * ctypes.sizeof(ctypes.c_int) + (PH_MAX_COS + PH_MAX_SIN) * ctypes.sizeof(_D)

    class State(ctypes.Structure):
        _fields_ = [("M", ctypes.c_int), ("S", ctypes.c_int), ("nc", ctypes.c_int),
                    ("ns", ctypes.c_int), ("alpha", _D * PH_MAX_COS), ("beta", _D * PH_MAX_SIN),
                    ("rest", ctypes.c_char * (lib.ph_state_size() - head))]

    s = State()
    assert ctypes.sizeof(s) == lib.ph_state_size()
    lib.ph_init.argtypes = [ctypes.c_void_p, ctypes.c_int, ctypes.c_int, _D]
    lib.ph_pressure.argtypes = [ctypes.c_void_p, ctypes.c_int, ctypes.c_void_p, ctypes.c_int,
                                ctypes.c_void_p, ctypes.c_void_p, ctypes.c_void_p, ctypes.c_size_t,
                                ctypes.c_void_p, ctypes.c_void_p]
    lib.ph_step.argtypes = [ctypes.c_void_p, ctypes.c_void_p, ctypes.c_void_p, _D, _D, _D]
    lib.ph_induced.restype = _D
    lib.ph_induced.argtypes = [ctypes.c_void_p, _D, _D]
    lib.ph_mean_induced.restype = _D
    lib.ph_mean_induced.argtypes = [ctypes.c_void_p]
    lib.ph_set_points.argtypes = [ctypes.c_void_p, ctypes.c_int, ctypes.c_void_p]
    lib.ph_fill.argtypes = [ctypes.c_void_p, ctypes.c_int, ctypes.c_void_p, ctypes.c_int,
                            ctypes.c_void_p, _D, _D, ctypes.c_void_p, ctypes.c_size_t]
    return s


def test_time_march_steady_state_and_order(lib: ctypes.CDLL) -> None:
    """The time march (peters_he.h): with constant pressure coefficients it settles on the
    steady solution alpha = L V^-1 tau / 2 (L, V at the settled mean inflow, from the closed
    forms); under a 5/rev forcing the error at a fixed time falls 4x per halved step (second
    order, against a 16x finer run)."""
    M, S, mu, lf = 5, 2, 0.2, 0.01
    nc, ns = (M + 1) * S, M * S
    rng = np.random.default_rng(1)
    tc0 = (_D * PH_MAX_COS)(*rng.uniform(-1e-3, 1e-3, PH_MAX_COS))
    ts0 = (_D * PH_MAX_SIN)(*rng.uniform(-1e-3, 1e-3, PH_MAX_SIN))
    tc0[0] = 0.005
    s = _state(lib)
    lib.ph_init(ctypes.byref(s), M, S, 0.02)
    for _ in range(4000):
        assert lib.ph_step(ctypes.byref(s), tc0, ts0, mu, lf, 0.05) == 0
    li = lib.ph_mean_induced(ctypes.byref(s))
    lam = li + lf
    VT = math.hypot(mu, lam)
    V = (mu * mu + lam * (lam + li)) / VT
    Lc, Ls, _ = matrices(lib, M, S, math.tan(math.atan2(mu, lam) / 2))
    Vc = np.full(nc, V)
    Vc[0] = VT
    ac = Lc @ (np.array(tc0)[:nc] / 2 / Vc)
    bs = Ls @ (np.array(ts0)[:ns] / 2 / V)
    assert np.allclose(np.array(s.alpha)[:nc], ac, rtol=1e-9, atol=1e-13)
    assert np.allclose(np.array(s.beta)[:ns], bs, rtol=1e-9, atol=1e-13)

    settled = bytes(s)  # the steady state above: the forced run starts without a transient

    def run(nsteps: int) -> np.ndarray:
        st = type(s).from_buffer_copy(settled)
        h = 2 * math.pi / nsteps
        for k in range(nsteps):
            f = 1 + 0.5 * math.sin(5 * (k + 1) * h)
            tc = (_D * PH_MAX_COS)(*(f * v for v in tc0))
            ts = (_D * PH_MAX_SIN)(*(f * v for v in ts0))
            lib.ph_step(ctypes.byref(st), tc, ts, mu, lf, h)
        return np.concatenate([np.array(st.alpha)[:nc], np.array(st.beta)[:ns]])

    ref = run(360 * 16)
    e = [np.abs(run(n) - ref).max() for n in (90, 180, 360)]
    print("time-march errors at 90/180/360 steps per rev:", e)
    assert 3.0 < e[0] / e[1] < 5.0 and 3.0 < e[1] / e[2] < 5.0


@pytest.mark.parametrize("n_points, cache", [(24, True), (24, False), (45, False), (64, True)])
def test_projection_and_field_against_their_definitions(lib: ctypes.CDLL, n_points: int,
                                                        cache: bool) -> None:
    """ph_pressure and ph_fill (blocked sums over the points, cached or not) against the sums of
    their definitions (peters_he.h) with the closed-form shapes ph_shape:
    tau_n^0 = 1/(2 pi) sum_q sum_i L phi_n^0 dr, tau_n^mc,ms = 1/pi sum ... (cos, sin)(m psi_q),
    lambda = lambdaFree + sum phi_n^m (alpha cos m psi + beta sin m psi)."""
    M, S, nb = 6, 3, 5
    nc, ns = (M + 1) * S, M * S
    rng = np.random.default_rng(n_points)
    r = np.sort(rng.uniform(0.05, 1.0, n_points))
    dr = rng.uniform(0.005, 0.05, n_points)
    psi = 0.3 + 2 * math.pi * np.arange(nb) / nb
    load = rng.uniform(-1e-3, 3e-3, (nb, n_points))
    s = _state(lib)
    lib.ph_init(ctypes.byref(s), M, S, 0.03)
    if cache:
        lib.ph_set_points(ctypes.byref(s), n_points, (_D * n_points)(*r))
    s.alpha[:nc] = rng.uniform(-0.01, 0.01, nc)
    s.beta[:ns] = rng.uniform(-0.01, 0.01, ns)
    tc, ts = (_D * PH_MAX_COS)(), (_D * PH_MAX_SIN)()
    lib.ph_pressure(ctypes.byref(s), nb, (_D * nb)(*psi), n_points, (_D * n_points)(*r),
                    (_D * n_points)(*dr), (_D * (nb * n_points))(*load.ravel()), n_points, tc, ts)
    phi = {(m, n): np.array([lib.ph_shape(m, n, x) for x in r]) for m, n in states(M, S)}
    ref_c = [sum(float(np.sum(load[q] * phi[m, n] * dr)) * math.cos(m * psi[q]) for q in range(nb))
             / (2 * math.pi if m == 0 else math.pi) for m, n in states(M, S)]
    ref_s = [sum(float(np.sum(load[q] * phi[m, n] * dr)) * math.sin(m * psi[q]) for q in range(nb))
             / math.pi for m, n in states(M, S, cos=False)]
    assert np.allclose(np.array(tc)[:nc], ref_c, rtol=1e-12, atol=1e-15)
    assert np.allclose(np.array(ts)[:ns], ref_s, rtol=1e-12, atol=1e-15)
    out = (_D * (nb * n_points))()
    lib.ph_fill(ctypes.byref(s), nb, (_D * nb)(*psi), n_points, (_D * n_points)(*r), 0.01, 0.0,
                out, n_points)
    a, b = np.array(s.alpha), np.array(s.beta)
    for q in range(nb):
        ref = 0.01 + sum(phi[m, n] * (a[k] * math.cos(m * psi[q])
                                      + (b[k - S] * math.sin(m * psi[q]) if m else 0.0))
                         for k, (m, n) in enumerate(states(M, S)))
        assert np.allclose(np.array(out)[q * n_points:(q + 1) * n_points], ref, rtol=1e-12,
                           atol=1e-15)


def test_time_march_at_vanishing_mass_flow(lib: ctypes.CDLL) -> None:
    """Limit case mu = 0, no inflow (V_T = V = 0, the march divides by the mass flow, which it
    floors at 1e-9): the equations reduce to K alpha' = tau/2, so one trapezoidal step with
    constant pressure coefficients from rest gives alpha = h tau / (2 K) (closed form)."""
    M, S, h = 2, 2, 0.01
    nc, ns = (M + 1) * S, M * S
    rng = np.random.default_rng(3)
    tc = (_D * PH_MAX_COS)(*rng.uniform(-1e-3, 1e-3, PH_MAX_COS))
    ts = (_D * PH_MAX_SIN)(*rng.uniform(-1e-3, 1e-3, PH_MAX_SIN))
    s = _state(lib)
    lib.ph_init(ctypes.byref(s), M, S, 0.0)
    assert lib.ph_step(ctypes.byref(s), tc, ts, 0.0, 0.0, h) == 0
    _, _, K = matrices(lib, M, S, 0.0)
    assert np.allclose(np.array(s.alpha)[:nc], h * np.array(tc)[:nc] / (2 * K), rtol=1e-8)
    assert np.allclose(np.array(s.beta)[:ns], h * np.array(ts)[:ns] / (2 * K[S:]), rtol=1e-8)


def test_nb_per_rev_loading_excites_the_nb_harmonic(lib: ctypes.CDLL) -> None:
    """Nb identical blades: the pressure coefficients are nonzero only for harmonics that are
    multiples of Nb (0, 5 for five blades, M = 6); a 5/rev load excites the m = 5 states."""
    s = _state(lib)
    M, S = 6, 3
    lib.ph_init(ctypes.byref(s), M, S, 0.03)
    n = 20
    r = (_D * n)(*(0.1 + 0.9 * (i + 0.5) / n for i in range(n)))
    dr = (_D * n)(*([0.9 / n] * n))
    tc, ts = (_D * PH_MAX_COS)(), (_D * PH_MAX_SIN)()
    h = 2 * math.pi / 360
    for step in range(360):
        psi1 = step * h
        psi = (_D * NB)(*(psi1 + 2 * math.pi * b / NB for b in range(NB)))
        # 5/rev load on every blade (same in the rotating frame): 1 + 0.3 cos(5 psi)
        load = (_D * (NB * n))(*(0.004 * (1 + 0.3 * math.cos(5 * psi[b]))
                                 for b in range(NB) for _ in range(n)))
        lib.ph_pressure(ctypes.byref(s), NB, psi, n, r, dr, load, n, tc, ts)
        tcn = np.array(tc)[: (M + 1) * S].reshape(M + 1, S)
        assert np.abs(tcn[[1, 2, 3, 4, 6]]).max() < 1e-15
        tsn = np.array(ts)[: M * S].reshape(M, S)
        assert np.abs(tsn[[0, 1, 2, 3, 5]]).max() < 1e-15
        assert math.hypot(tcn[5, 0], tsn[4, 0]) > 1e-4
        assert lib.ph_step(ctypes.byref(s), tc, ts, 0.2, 0.01, h) == 0
    a = np.array(s.alpha)[: (M + 1) * S].reshape(M + 1, S)
    assert np.abs(a[5]).max() > 1e-2 * np.abs(a[0]).max()
    # blade 1 sees a 5/rev inflow
    lam = np.array([lib.ph_induced(ctypes.byref(s), 0.8, p) for p in
                    np.linspace(0, 2 * math.pi, 72, endpoint=False)])
    c5 = abs(np.fft.rfft(lam)[5]) / 36
    assert c5 > 1e-4


# --------------------------------------------------------------------------------------------
# (f) FMI


PH_FLIGHT: dict[str, Any] = {"blade.nModes": 4, "aero.stations": 8, "solver.stepsPerRev": 72,
                             "flight.advanceRatio": 0.2, "control.collective": 0.1,
                             "inflow.model": 4, "actuator.input[1]": 0.02}


@pytest.fixture(scope="module")
def rotorflap() -> Path:
    import rotorflap_fmu

    return Path(rotorflap_fmu.fmu_path("RotorFlap"))


def test_state_rollback_and_serialize(rotorflap: Path) -> None:
    """The Peters-He states are part of the FMU state: get/set and serialize continue
    bit-identically; two instances stay independent (tests/fmi_checks.py)."""
    fc.isolated("check_state_rollback", rotorflap, n_before=40, n_after=40, start_values=PH_FLIGHT)
    fc.isolated("check_serialize", rotorflap, n_before=40, n_after=40, start_values=PH_FLIGHT)
    fc.isolated("check_two_instances", rotorflap, n_steps=100, start_values=PH_FLIGHT)


def test_validate(rotorflap: Path) -> None:
    fc.isolated("check_validate", rotorflap)


@pytest.mark.parametrize("name, value, text", [
    ("inflow.petersHe.maxHarmonic", 13, "[1, 12]"),
    ("inflow.petersHe.radialShapes", 0, "[1, 6]"),
])
def test_bad_parameters(name: str, value: int, text: str) -> None:
    """Out of range: fmi2Error with the parameter's name and the allowed range."""
    with RotorSim({"inflow.model": 4, name: value}) as sim, pytest.raises(FMUError) as exc:
        sim.initialize()
    assert any(name in m and text in m for m in exc.value.messages), exc.value.messages


TRIM_MU = [pytest.param(mu, sh, id=f"mu{mu:.2f}", marks=() if mu == 0.2 else pytest.mark.slow)
           for mu, sh in ((0.05, 0.5), (0.1, 1.1), (0.15, 2.6), (0.2, 4.9), (0.25, 6.9),
                          (0.3, 8.8), (0.35, 10.9))]


@pytest.mark.parametrize("mu, shaft_deg", TRIM_MU)
def test_trim_converges(mu: float, shaft_deg: float) -> None:
    """Wind-tunnel trim (Table 4 shaft angles, CT/sigma = 0.075) with model 4 and the flap:
    converges within 30 revolutions to the target."""
    o = _trimmed({"inflow.model": 4, "flight.advanceRatio": mu, "flap.enabled": True,
                  "flight.shaftAngle": math.radians(shaft_deg)})
    assert o["revs"] <= 30
    sigma = NB * 0.0492 * R / (math.pi * R)
    assert o["rotor.CT"] / sigma == pytest.approx(0.075, rel=0.01)


# --------------------------------------------------------------------------------------------
# (g) the Nb/rev hub loads converge with the step


def _hub5(steps_per_rev: int) -> np.ndarray:
    """Trimmed mu = 0.3 (Table 4: 8.8 deg), model 4, FMU defaults otherwise: the complex 5/rev
    harmonics of M_x, M_y, F_z over one revolution sampled 180 times (exact for 5/rev)."""
    p = {"trim.mode": 1, "trim.targetCTsigma": 0.075, "inflow.model": 4,
         "flight.advanceRatio": 0.3, "flight.shaftAngle": math.radians(8.8),
         "solver.stepsPerRev": steps_per_rev, "solver.scheme": 0}  # the Newmark rule's order
    names = ("hub.moment[1]", "hub.moment[2]", "hub.force[3]")
    with RotorSim(p) as sim:
        sim.initialize()
        for k in range(30):
            sim.run(sim.time + REV, REV / 10, [])
            if k >= 9 and sim.get("trim.converged"):
                break
        assert sim.get("trim.converged"), sim.get("trim.residual")
        rec = sim.run(sim.time + REV, REV / 180, names)
    return np.array([np.fft.rfft(rec[k])[NB] / 90 for k in names])


def test_hub_loads_converge_with_the_step() -> None:
    """Convergence study (the independent answer: the step-refined solution itself, Richardson):
    the 5/rev M_x, M_y, F_z at 180, 360, 720 steps per revolution converge at the order of the
    schemes (Newmark average acceleration, trapezoidal wake, linear extrapolation of the wake
    to the step end: 2).  The hub loads are computed at the communication points with the field
    of the current states; before the fix they saw the field one step ahead, and M_x5, M_y5
    converged at first order (measured 220/152 N m M_x5 at 360/720 steps against 92 N m).
    With the segment-integrated station inertia (docs/ROTOR.md) M_x5 fell from about 100 to
    27 N m while its step error stayed about 5 N m: the 360-step error bound is 25 % for M_x5
    (measured 18.5 %), 10 % for M_y5 and F_z5 (7.2 %, 1.5 %)."""
    z = {n: _hub5(n) for n in (180, 360, 720)}
    d1, d2 = np.abs(z[180] - z[360]), np.abs(z[360] - z[720])
    order = np.log2(d1 / d2)
    rich = z[720] + (z[720] - z[360]) / 3.0  # second-order Richardson extrapolation
    err360 = np.abs(z[360] - rich) / np.abs(rich)
    print("5/rev |Mx|, |My|, |Fz| at 180/360/720:", [np.round(np.abs(v), 2) for v in z.values()],
          "order", np.round(order, 2), "error at 360", np.round(err360, 3))
    assert np.all((order > 1.6) & (order < 2.6)), order  # measured 1.93, 2.05, 1.94
    assert np.all(err360 < np.array([0.25, 0.10, 0.10])), err360
