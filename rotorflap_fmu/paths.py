"""Where the built FMUs and physics libraries are.

Search order for ``fmu_path(name)``: ``$ROTORFLAP_FMU_DIR/<name>.fmu`` when that variable is
set (developer builds: ``ROTORFLAP_FMU_DIR=build/fmus``), else ``fmus/<name>.fmu`` inside this
package, else inside the installed ``rotorflap`` distribution (so a source checkout on
``sys.path`` still finds what ``pip install .`` built).  ``lib_path`` works the same way with
``$ROTORFLAP_LIB_DIR`` and ``lib/``.
"""

from __future__ import annotations

import os
import sys
from importlib import metadata
from pathlib import Path

_PACKAGE_DIR = Path(__file__).resolve().parent
_DIST = "rotorflap"


def _lib_file_name(name: str) -> str:
    if sys.platform == "win32":
        return f"{name}.dll"
    if sys.platform == "darwin":
        return f"lib{name}.dylib"
    return f"lib{name}.so"


def _installed(relative: str) -> Path | None:
    """The file ``relative`` (posix, below site-packages) of the installed distribution."""
    try:
        dist = metadata.distribution(_DIST)
    except metadata.PackageNotFoundError:
        return None
    candidate = Path(str(dist.locate_file(relative)))
    return candidate if candidate.is_file() else None


def _find(name: str, file_name: str, env_var: str, subdir: str, what: str) -> Path:
    env = os.environ.get(env_var)
    if env:
        candidate = Path(env) / file_name
        if candidate.is_file():
            return candidate
        raise FileNotFoundError(
            f"{what} {name!r}: {candidate} does not exist ({env_var}={env!r}); "
            f"build it (cmake --build <build dir>) or unset {env_var}"
        )
    candidate = _PACKAGE_DIR / subdir / file_name
    if candidate.is_file():
        return candidate
    installed = _installed(f"rotorflap_fmu/{subdir}/{file_name}")
    if installed is not None:
        return installed
    raise FileNotFoundError(
        f"{what} {name!r} not found: looked for {candidate} and in the installed "
        f"{_DIST!r} distribution; run `python -m pip install .` or set {env_var} "
        f"to a build directory that holds {file_name}"
    )


def fmu_path(name: str) -> Path:
    """Path of the FMU ``<name>.fmu`` (e.g. ``fmu_path("RotorFlap")``)."""
    base = name.removesuffix(".fmu")
    return _find(base, f"{base}.fmu", "ROTORFLAP_FMU_DIR", "fmus", "FMU")


def lib_path(name: str) -> Path:
    """Path of the shared library ``lib<name>.so`` (e.g. ``lib_path("rfphys")``)."""
    base = name.removeprefix("lib")
    return _find(base, _lib_file_name(base), "ROTORFLAP_LIB_DIR", "lib", "library")
