"""docs/VARIABLES.md is the current list of the built FMUs' variables (regenerate it with
`python tools/list_variables.py` after changing a variable table)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def test_variables_doc_is_current() -> None:
    res = subprocess.run(
        [sys.executable, str(REPO / "tools" / "list_variables.py"), "--check"],
        capture_output=True, text=True, check=False,
    )
    assert res.returncode == 0, res.stderr
