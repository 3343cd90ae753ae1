"""Run-report helpers: fault coverage table (injected kind -> the counters that detect it)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

# fault kind -> (side, detection counter) pairs; a fault counts as detected if any is > 0
DETECTION: dict[str, list[tuple[str, str]]] = {
    "drop": [("bench", "lost"), ("harness", "lost")],
    "delay": [("harness", "late"), ("bench", "stale"), ("harness", "stale")],
    "corrupt": [("bench", "crc"), ("harness", "crc")],
    "length": [("bench", "length"), ("harness", "length")],
    "duplicate": [("bench", "repeated"), ("harness", "repeated")],
    "reorder": [("bench", "stale"), ("harness", "stale")],
    "replay": [("bench", "stale"), ("harness", "stale"), ("bench", "repeated")],
    "mute": [("bench", "watchdog_trips"), ("harness", "feedback_timeout")],
    "babble": [("bench", "unknown_id"), ("harness", "unknown_id"), ("bench", "crc")],
}


def fault_table(
    injected: dict[str, int], detected: dict[str, dict[str, int]]
) -> dict[str, dict[str, Any]]:
    out: dict[str, dict[str, Any]] = {}
    for kind, n in injected.items():
        det = {
            f"{side}.{name}": int(detected.get(side, {}).get(name, 0))
            for side, name in DETECTION.get(kind, [])
        }
        out[kind] = {
            "injected": int(n),
            "detected_by": det,
            "detected": any(v > 0 for v in det.values()),
        }
    return out


def write_json(path: str | Path, obj: Any) -> None:
    p = Path(path)
    tmp = p.with_suffix(p.suffix + ".tmp")
    tmp.write_text(json.dumps(obj, indent=2, default=str))
    tmp.replace(p)
