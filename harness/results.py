"""Results folders: ``scenario.toml`` (as run), ``summary.json``, CSV time histories, PNG.

Every file is written atomically: to a temporary file in the same folder, flushed and
fsynced, then ``os.replace``-d onto its name, so an interrupted run leaves either the old file
or the new one, never half a file.  Temporary files start with ``.tmp-`` and are ignored (and
cleaned up) by readers.
"""

from __future__ import annotations

import contextlib
import io
import json
import math
import os
import tempfile
from collections.abc import Iterator, Mapping, Sequence
from pathlib import Path
from typing import IO, Any

import numpy as np

TMP_PREFIX = ".tmp-"


@contextlib.contextmanager
def atomic_open(path: str | Path, mode: str = "w") -> Iterator[IO[Any]]:
    """Open a temporary file beside ``path``; on clean exit it replaces ``path``."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=TMP_PREFIX + path.name + ".", dir=path.parent)
    try:
        with os.fdopen(
            fd, mode, **({} if "b" in mode else {"encoding": "utf-8", "newline": ""})
        ) as f:
            yield f
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


def atomic_write_bytes(path: str | Path, data: bytes) -> Path:
    with atomic_open(path, "wb") as f:
        f.write(data)
    return Path(path)


def atomic_write_text(path: str | Path, text: str) -> Path:
    with atomic_open(path, "w") as f:
        f.write(text)
    return Path(path)


def _jsonable(x: Any) -> Any:
    if isinstance(x, Mapping):
        return {str(k): _jsonable(v) for k, v in x.items()}
    if isinstance(x, np.ndarray):
        return _jsonable(x.tolist())
    if isinstance(x, list | tuple):
        return [_jsonable(v) for v in x]
    if isinstance(x, np.generic):
        return _jsonable(x.item())
    if isinstance(x, float) and not math.isfinite(x):
        return None
    if isinstance(x, Path):
        return str(x)
    return x


def write_json(path: str | Path, data: Any) -> Path:
    return atomic_write_text(path, json.dumps(_jsonable(data), indent=2, sort_keys=False) + "\n")


def read_json(path: str | Path) -> Any:
    return json.loads(Path(path).read_text(encoding="utf-8"))


def write_csv(
    path: str | Path,
    columns: Mapping[str, Sequence[float] | np.ndarray],
    comments: Sequence[str] = (),
) -> Path:
    """One header row of column names (units in the names, e.g. ``psi_deg``), then rows."""
    names = list(columns)
    arrays = [np.asarray(columns[n]) for n in names]
    n = {len(a) for a in arrays}
    if len(n) > 1:
        raise ValueError(
            f"CSV columns have different lengths: {dict(zip(names, map(len, arrays), strict=True))}"
        )
    buf = io.StringIO()
    for c in comments:
        buf.write(f"# {c}\n")
    buf.write(",".join(names) + "\n")
    rows = np.column_stack(arrays) if arrays and len(arrays[0]) else np.empty((0, len(names)))
    for row in rows:
        buf.write(",".join(_fmt(v) for v in row) + "\n")
    return atomic_write_text(path, buf.getvalue())


def _fmt(v: Any) -> str:
    if isinstance(v, float | np.floating):
        return repr(float(v))
    return str(v)


def read_csv(path: str | Path) -> dict[str, np.ndarray]:
    lines = [
        ln for ln in Path(path).read_text(encoding="utf-8").splitlines() if not ln.startswith("#")
    ]
    names = lines[0].split(",")
    data = (
        np.array([[float(x) for x in ln.split(",")] for ln in lines[1:]])
        if len(lines) > 1
        else np.empty((0, len(names)))
    )
    return {n: data[:, i] for i, n in enumerate(names)}


def save_figure(fig: Any, path: str | Path, dpi: int = 120) -> Path:
    """Save a matplotlib figure atomically as PNG."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi, bbox_inches="tight")
    return atomic_write_bytes(path, buf.getvalue())


class ResultsFolder:
    """One folder per run."""

    def __init__(self, root: str | Path) -> None:
        self.root = Path(root)
        self.root.mkdir(parents=True, exist_ok=True)
        self.clean_temporaries()

    def path(self, name: str) -> Path:
        return self.root / name

    def clean_temporaries(self) -> None:
        for p in self.root.glob(TMP_PREFIX + "*"):
            with contextlib.suppress(OSError):
                p.unlink()

    def write_scenario(self, toml_text: str) -> Path:
        return atomic_write_text(self.path("scenario.toml"), toml_text)

    def write_summary(self, summary: Mapping[str, Any]) -> Path:
        return write_json(self.path("summary.json"), summary)

    def write_csv(
        self, name: str, columns: Mapping[str, Any], comments: Sequence[str] = ()
    ) -> Path:
        return write_csv(self.path(name), columns, comments)

    def save_figure(self, fig: Any, name: str) -> Path:
        return save_figure(fig, self.path(name))
