"""Reading an FMU's modelDescription.xml (through fmpy)."""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path
from typing import Any

from rotorflap_fmu.paths import fmu_path


def _resolve(fmu: str | Path) -> Path:
    p = Path(fmu)
    return p if p.suffix == ".fmu" and p.exists() else fmu_path(str(fmu))


@lru_cache(maxsize=16)
def _read(path: str, mtime: float) -> Any:
    from fmpy import read_model_description

    return read_model_description(path, validate=False)


def model_description(fmu: str | Path) -> Any:
    """fmpy ``ModelDescription`` of an FMU given by name ("RotorFlap") or path."""
    p = _resolve(fmu)
    return _read(str(p), p.stat().st_mtime)


def variables(fmu: str | Path) -> dict[str, Any]:
    """``{name: fmpy ScalarVariable}`` in modelDescription order."""
    return {v.name: v for v in model_description(fmu).modelVariables}


def value_reference(fmu: str | Path, name: str) -> int:
    """Value reference of the variable ``name``; KeyError naming close matches if absent."""
    table = variables(fmu)
    if name not in table:
        close = [n for n in table if n.split("[")[0] == name.split("[")[0]][:5]
        raise KeyError(f"{name!r} is not a variable of {fmu}" + (f" (did you mean {close})" if close else ""))
    return int(table[name].valueReference)


def start_values(fmu: str | Path) -> dict[str, Any]:
    """Start values declared in the modelDescription, converted to Python types."""
    out: dict[str, Any] = {}
    for v in model_description(fmu).modelVariables:
        if v.start is None:
            continue
        if v.type == "Real":
            out[v.name] = float(v.start)
        elif v.type in ("Integer", "Enumeration"):
            out[v.name] = int(v.start)
        elif v.type == "Boolean":
            out[v.name] = v.start in (True, "true", "1", 1)
        else:
            out[v.name] = v.start
    return out
