"""Real-time helpers: absolute-deadline waiting and timing statistics."""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np


def stats(values: list[float] | np.ndarray, scale: float = 1e3) -> dict[str, float]:
    """median / p99 / max (and count) of a sample, scaled (default s -> ms)."""
    a = np.asarray(values, dtype=float)
    if a.size == 0:
        return {"n": 0, "median": float("nan"), "p99": float("nan"), "max": float("nan")}
    return {
        "n": int(a.size),
        "median": float(np.median(a) * scale),
        "p99": float(np.percentile(a, 99) * scale),
        "max": float(a.max() * scale),
    }


def wait_until(deadline: float, poll: Callable[[float], None], spin_s: float = 2e-4) -> None:
    """Block until perf_counter() >= deadline; poll(timeout) is called meanwhile (e.g. bus.recv
    with that timeout) so frames are handled while waiting.  The last spin_s are a busy wait."""
    while True:
        rem = deadline - time.perf_counter()
        if rem <= 0:
            return
        if rem > spin_s:
            poll(rem - spin_s)
        else:
            poll(0.0)
