"""Harmonic analysis and the multicyclic optimum, against closed forms."""

from __future__ import annotations

import numpy as np
import pytest

from harness import harmonics as H
from harness.cosim import clip_peak, command_peak, harmonic_command, optimal_update


def psi_grid(revs: int = 2, k: int = 72) -> np.ndarray:
    return 2 * np.pi * np.arange(revs * k) / k


def test_harmonic_exact_for_trig_polynomial() -> None:
    """Discrete orthogonality: x = 3 + 2 cos 5psi - 1.5 sin 5psi + 4 cos psi -> a5 = 2, b5 = -1.5."""
    psi = psi_grid() + 0.3
    x = 3 + 2 * np.cos(5 * psi) - 1.5 * np.sin(5 * psi) + 4 * np.cos(psi)
    assert H.harmonic(psi, x, 5) == pytest.approx((2.0, -1.5), abs=1e-12)
    assert H.harmonic(psi, x, 0)[0] == pytest.approx(3.0)
    assert H.amplitude(psi, x, 1) == pytest.approx(4.0)
    assert H.amplitude(psi, x, 4) == pytest.approx(0.0, abs=1e-12)


def test_half_peak_to_peak_of_cosine() -> None:
    psi = psi_grid(1, 360)
    assert H.half_peak_to_peak(2.5 * np.cos(psi) + 7) == pytest.approx(2.5)
    arr = np.column_stack([np.cos(psi), 3 * np.sin(psi)])
    np.testing.assert_allclose(H.half_peak_to_peak(arr, axis=0), [1.0, 3.0], atol=1e-9)


def test_hub_vector_and_objective() -> None:
    psi = psi_grid()
    loads = np.column_stack(
        [
            c * np.cos(5 * psi) + s * np.sin(5 * psi)
            for c, s in [(1, 0), (0, 2), (3, 0), (0, 0), (1, 1)]
        ]
    )
    z = H.hub_vector(psi, loads, 5)
    np.testing.assert_allclose(z, [1, 0, 0, 2, 3, 0, 0, 0, 1, 1], atol=1e-12)
    w = [0.040, 0.023, 1.0, 0.440, 0.136]  # eq. 40
    assert H.objective(z, w) == pytest.approx(0.04 * 1 + 0.023 * 4 + 9 + 0.136 * 2)


def test_optimal_update_normal_equations() -> None:
    """dtheta = -(T^T W T)^-1 T^T W z0 (eq. 39 with W_theta = 0) and it is a minimum."""
    rng = np.random.default_rng(1)
    T = rng.normal(size=(10, 6))
    z0 = rng.normal(size=10)
    w = np.array([0.040, 0.023, 1.0, 0.440, 0.136])
    W = np.diag(np.repeat(w, 2))
    d = optimal_update(T, z0, w)
    np.testing.assert_allclose(d, -np.linalg.solve(T.T @ W @ T, T.T @ W @ z0), rtol=1e-9)
    j = H.objective(z0 + T @ d, w)
    for _ in range(20):
        assert H.objective(z0 + T @ (d + 1e-3 * rng.normal(size=6)), w) >= j


def test_harmonic_command_blade_phases() -> None:
    """u_i = c cos(n psi_i) + s sin(n psi_i) with psi_i = psi + 2 pi (i-1)/Nb."""
    fn = harmonic_command([4, 5], np.array([0.1, 0.0, 0.0, 0.2]), 5)
    psi = 0.7
    u = fn(psi)
    for i in range(5):
        pi = psi + 2 * np.pi * i / 5
        assert u[i] == pytest.approx(0.1 * np.cos(4 * pi) + 0.2 * np.sin(5 * pi))


def test_command_peak_and_clip() -> None:
    """Peak of 3 cos 4psi + 4 sin 4psi is 5 (closed form); of cos 4psi + cos 6psi it is 2 (psi = 0)."""
    assert command_peak(np.array([3.0, 4.0]), [4]) == pytest.approx(5.0, rel=1e-3)
    assert command_peak(np.array([1.0, 0.0, 1.0, 0.0]), [4, 6]) == pytest.approx(2.0)
    th = clip_peak(np.array([1.0, 0.0, 1.0, 0.0]), [4, 6], 0.5)
    np.testing.assert_allclose(th, [0.25, 0.0, 0.25, 0.0])
    small = np.array([0.1, 0.0, 0.0, 0.0])
    np.testing.assert_array_equal(clip_peak(small, [4, 6], 0.5), small)
