"""Results folders: atomic writes (an interrupted write never leaves half a file)."""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from harness import results as R


def test_exception_inside_write_keeps_old_file(tmp_path: Path) -> None:
    p = tmp_path / "summary.json"
    R.write_json(p, {"a": 1})
    with pytest.raises(RuntimeError), R.atomic_open(p) as f:
        f.write('{"a": ')
        raise RuntimeError("interrupted")
    assert json.loads(p.read_text()) == {"a": 1}
    assert [q.name for q in tmp_path.iterdir()] == ["summary.json"]


def test_killed_writer_never_leaves_half_file(tmp_path: Path) -> None:
    """SIGKILL a process that rewrites a large JSON file in a loop: every time we look, the
    file is absent or a complete document (os.replace is atomic on POSIX)."""
    target = tmp_path / "big.json"
    code = (
        "import sys, itertools\n"
        "from harness.results import write_json\n"
        "for i in itertools.count():\n"
        "    write_json(sys.argv[1], {'i': i, 'data': list(range(200000))})\n"
    )
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parent.parent)}
    checked = 0
    for delay in (0.4, 0.7, 1.0, 1.5):
        proc = subprocess.Popen([sys.executable, "-c", code, str(target)], env=env)
        time.sleep(delay)
        proc.send_signal(signal.SIGKILL)
        proc.wait()
        if target.exists():
            doc = json.loads(target.read_text())
            assert len(doc["data"]) == 200000
            checked += 1
    assert checked >= 1  # the writer got at least one file out before some kill
    # leftovers are only temporaries, which a ResultsFolder removes
    R.ResultsFolder(tmp_path)
    assert {p.name for p in tmp_path.iterdir()} <= {"big.json"}


def test_csv_round_trip(tmp_path: Path) -> None:
    cols = {"psi_deg": np.arange(5.0) * 3.0, "Fz_N": np.array([1.0, -2.5, math.pi, 0.0, 1e-300])}
    R.write_csv(tmp_path / "h.csv", cols, comments=["test"])
    back = R.read_csv(tmp_path / "h.csv")
    assert list(back) == ["psi_deg", "Fz_N"]
    np.testing.assert_array_equal(back["Fz_N"], cols["Fz_N"])


def test_csv_column_lengths(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="different lengths"):
        R.write_csv(tmp_path / "x.csv", {"a": [1.0], "b": [1.0, 2.0]})
    assert not (tmp_path / "x.csv").exists()


def test_json_numpy_and_nan(tmp_path: Path) -> None:
    R.write_json(
        tmp_path / "s.json", {"x": np.float64(2.5), "v": np.arange(3), "bad": float("nan")}
    )
    assert json.loads((tmp_path / "s.json").read_text()) == {"x": 2.5, "v": [0, 1, 2], "bad": None}
