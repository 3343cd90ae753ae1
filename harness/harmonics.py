"""Harmonic analysis of periodic rotor signals sampled over whole revolutions.

For a signal x(psi) sampled at psi_k = psi_0 + k*dpsi over an integer number of revolutions,
the n/rev cosine and sine coefficients are the discrete Fourier projections
``a_n = (2/K) sum x_k cos(n psi_k)``, ``b_n = (2/K) sum x_k sin(n psi_k)`` (a_0 is the mean),
exact for trigonometric polynomials of degree < K/2.  Half peak-to-peak is
``(max - min) / 2`` over the record, the paper's measure for Figs. 3, 6b, 7b.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np


def _check_whole_revs(psi: np.ndarray) -> None:
    if psi.ndim != 1 or psi.size < 2:
        raise ValueError("need a 1-D azimuth array with at least two samples")


def harmonic(
    psi: Sequence[float] | np.ndarray, x: Sequence[float] | np.ndarray, n: int
) -> tuple[float, float]:
    """(cosine, sine) coefficient of the n/rev harmonic of x(psi).

    ``psi`` must cover whole revolutions with uniform spacing, end point excluded."""
    psi = np.asarray(psi, dtype=float)
    x = np.asarray(x, dtype=float)
    _check_whole_revs(psi)
    k = psi.size
    if n == 0:
        return float(np.mean(x)), 0.0
    return float(2.0 / k * np.sum(x * np.cos(n * psi))), float(
        2.0 / k * np.sum(x * np.sin(n * psi))
    )


def amplitude(psi: Sequence[float] | np.ndarray, x: Sequence[float] | np.ndarray, n: int) -> float:
    """Amplitude sqrt(a_n^2 + b_n^2) of the n/rev harmonic."""
    c, s = harmonic(psi, x, n)
    return float(np.hypot(c, s))


def half_peak_to_peak(x: Sequence[float] | np.ndarray, axis: int = 0) -> np.ndarray | float:
    x = np.asarray(x, dtype=float)
    r = 0.5 * (np.max(x, axis=axis) - np.min(x, axis=axis))
    return float(r) if np.ndim(r) == 0 else r


def hub_vector(psi: np.ndarray, loads: np.ndarray, n: int) -> np.ndarray:
    """z of eq. 39: [cos, sin] of the n/rev harmonic of each load column, interleaved
    (Fx_c, Fx_s, Fy_c, Fy_s, ...).  ``loads`` has shape (samples, n_loads)."""
    loads = np.atleast_2d(np.asarray(loads, dtype=float))
    if loads.shape[0] != np.size(psi):
        loads = loads.T
    out = []
    for j in range(loads.shape[1]):
        out.extend(harmonic(psi, loads[:, j], n))
    return np.asarray(out)


def objective(z: np.ndarray, weights: Sequence[float]) -> float:
    """J = z^T W_z z with W_z = diag(weights) applied to both the cos and sin entry of each load."""
    w = np.repeat(np.asarray(weights, dtype=float), 2)
    z = np.asarray(z, dtype=float)
    return float(z @ (w * z))


def trig_fit(
    psi: np.ndarray, x: np.ndarray, harmonics: Sequence[int]
) -> dict[int, tuple[float, float]]:
    """Several harmonics at once (see :func:`harmonic`)."""
    return {n: harmonic(psi, x, n) for n in harmonics}
