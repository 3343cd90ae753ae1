"""RotorFlap FMUs as a Python package: the built ``.fmu`` files, the physics library and
helpers that know them.

>>> from rotorflap_fmu import fmu_path, lib_path
>>> fmu_path("RotorFlap")          # .../rotorflap_fmu/fmus/RotorFlap.fmu
>>> lib_path("rfphys")             # .../rotorflap_fmu/lib/librfphys.so

``$ROTORFLAP_FMU_DIR`` / ``$ROTORFLAP_LIB_DIR`` point both at a developer build instead.
"""

from __future__ import annotations

from rotorflap_fmu.description import model_description, start_values, value_reference, variables
from rotorflap_fmu.paths import fmu_path, lib_path

__all__ = [
    "fmu_path",
    "lib_path",
    "model_description",
    "start_values",
    "value_reference",
    "variables",
]
