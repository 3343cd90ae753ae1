"""Parameter sweeps on Dask, resumable.

* :func:`expand_points` turns a ``[sweep]`` section into points (product of ``grid`` lists x
  the ``zip`` lists).
* :func:`run_points` runs a picklable point function on a Dask cluster: by default a
  ``LocalCluster`` of processes with one single-threaded worker per core; with ``scheduler``
  an existing cluster is used unchanged.  Each finished point is written atomically to
  ``<out>/points/<hash>.json`` as soon as it arrives (on the client side, so workers need no
  shared file system).  ``hash`` is a SHA-256 of the point's parameters (and the sweep's base
  context), so an interrupted sweep resumed with the same inputs recomputes nothing it had
  finished.  ``workers = 0`` runs the points serially in this process, without Dask.
* :func:`run_sweep` is the scenario sweep: every point is the base scenario with the point's
  values applied, run by the point kind's function of :mod:`harness.runs`.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import os
from collections.abc import Callable, Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from harness import results as R

PointFn = Callable[[dict[str, Any]], dict[str, Any]]


def expand_points(
    grid: Mapping[str, Sequence[Any]], zipped: Mapping[str, Sequence[Any]]
) -> list[dict[str, Any]]:
    keys = list(grid)
    combos = list(itertools.product(*(grid[k] for k in keys))) if keys else [()]
    zkeys = list(zipped)
    zrows = list(zip(*(zipped[k] for k in zkeys), strict=True)) if zkeys else [()]
    pts = []
    for g in combos:
        for z in zrows:
            p = dict(zip(keys, g, strict=True))
            p.update(dict(zip(zkeys, z, strict=True)))
            pts.append(p)
    return pts


def _canonical(x: Any) -> Any:
    if isinstance(x, Mapping):
        return {str(k): _canonical(v) for k, v in sorted(x.items(), key=lambda kv: str(kv[0]))}
    if isinstance(x, list | tuple):
        return [_canonical(v) for v in x]
    if isinstance(x, float):
        return repr(x)  # exact: 0.1 and 0.1000000001 differ, 1 and 1.0 differ from int
    if isinstance(x, np.generic):
        return _canonical(x.item())
    return x


def point_hash(point: Mapping[str, Any], context: Any = "") -> str:
    blob = json.dumps({"point": _canonical(point), "context": _canonical(context)}, sort_keys=True)
    return hashlib.sha256(blob.encode()).hexdigest()[:20]


def point_file(out: Path, h: str) -> Path:
    return out / "points" / f"{h}.json"


def finished_points(out: Path, retry_failed: bool = False) -> dict[str, dict[str, Any]]:
    """hash -> record of every point file that parses (atomic writes: no half files)."""
    d = out / "points"
    done: dict[str, dict[str, Any]] = {}
    if not d.is_dir():
        return done
    for p in d.glob("*.json"):
        try:
            rec = json.loads(p.read_text(encoding="utf-8"))
        except (OSError, json.JSONDecodeError):
            continue
        if retry_failed and rec.get("status") != "ok":
            continue
        done[p.stem] = rec
    return done


def _call(fn: PointFn, point: dict[str, Any]) -> dict[str, Any]:
    """Run one point, turning exceptions into an error record (so one bad point does not end
    the sweep)."""
    import time

    t0 = time.perf_counter()
    try:
        return {"status": "ok", "result": fn(point), "elapsed_s": time.perf_counter() - t0}
    except Exception as e:  # noqa: BLE001 - reported per point
        return {
            "status": "error",
            "error": f"{type(e).__name__}: {e}",
            "elapsed_s": time.perf_counter() - t0,
        }


def _progress(total: int, initial: int, enabled: bool) -> Any:
    from tqdm import tqdm

    return tqdm(
        total=total,
        initial=initial,
        disable=not enabled,
        unit="pt",
        desc="sweep",
        dynamic_ncols=True,
    )


def run_points(
    points: Sequence[dict[str, Any]],
    fn: PointFn,
    out: str | Path,
    *,
    context: Any = "",
    scheduler: str | None = None,
    workers: int | None = None,
    progress: bool = True,
    retry_failed: bool = False,
) -> list[dict[str, Any]]:
    """Run every point not finished yet; return the records of all points in input order."""
    out = Path(out)
    (out / "points").mkdir(parents=True, exist_ok=True)
    R.ResultsFolder(out / "points")  # clears stale temporaries
    hashes = [point_hash(p, context) for p in points]
    if len(set(hashes)) != len(hashes):
        raise ValueError("the sweep has duplicate points")
    done = finished_points(out, retry_failed)
    todo = [(h, p) for h, p in zip(hashes, points, strict=True) if h not in done]
    bar = _progress(len(points), len(points) - len(todo), progress)

    def store(h: str, p: dict[str, Any], rec: dict[str, Any]) -> None:
        rec = {"hash": h, "point": p, **rec}
        R.write_json(point_file(out, h), rec)
        done[h] = json.loads(json.dumps(R._jsonable(rec)))
        bar.update(1)

    try:
        if not todo:
            pass
        elif workers == 0 and scheduler is None:
            for h, p in todo:
                store(h, p, _call(fn, p))
        else:
            from dask.distributed import Client, LocalCluster, as_completed

            cluster = None
            if scheduler is None:
                n = workers or os.cpu_count() or 1
                cluster = LocalCluster(
                    n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None
                )
                client = Client(cluster)
            else:
                client = Client(scheduler)
            try:
                futs = {
                    client.submit(_call, fn, p, key=f"point-{h}", pure=False): (h, p)
                    for h, p in todo
                }
                for fut in as_completed(futs):
                    h, p = futs[fut]
                    try:
                        rec = fut.result()
                    except Exception as e:  # noqa: BLE001 - worker lost etc.
                        rec = {"status": "error", "error": f"{type(e).__name__}: {e}"}
                    store(h, p, rec)
            finally:
                client.close()
                if cluster is not None:
                    cluster.close()
    finally:
        bar.close()
    return [done[h] for h in hashes]


# ---- scenario sweeps -----------------------------------------------------------------------


def flatten(d: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    """Nested summary -> flat scalar columns (``controlled.Fz_5P``); lists are dropped."""
    out: dict[str, Any] = {}
    for k, v in d.items():
        key = f"{prefix}{k}"
        if isinstance(v, Mapping):
            out.update(flatten(v, key + "."))
        elif isinstance(v, bool | int | float | str) or v is None:
            out[key] = v
    return out


class ScenarioPoint:
    """Picklable point function: the base scenario (as data) + the point kind."""

    def __init__(self, scenario_data: dict[str, Any], source: str, kind: str) -> None:
        self.data = scenario_data
        self.source = source
        self.kind = kind

    def __call__(self, point: dict[str, Any]) -> dict[str, Any]:
        from harness.runs import RUNNERS
        from harness.scenario import parse_scenario, with_overrides

        base = parse_scenario(self.data, self.source)
        base.__dict__["_source"] = self.source
        scn = with_overrides(base, point, kind=self.kind)
        res = RUNNERS[self.kind](scn)
        return flatten(res.summary)


def run_sweep(
    scn: Any,
    out: str | Path,
    *,
    scheduler: str | None = None,
    workers: int | None = None,
    progress: bool = True,
    plots: bool = True,
) -> dict[str, Any]:
    """Run a ``kind = "sweep"`` scenario into the results folder ``out``."""
    from harness.scenario import scenario_source, to_toml

    sw = scn.sweep
    assert sw is not None
    points = expand_points(sw.grid, sw.zip)
    data = scn.model_dump(mode="python")
    data["sweep"] = None
    data["scenario"]["kind"] = sw.point_kind
    fn = ScenarioPoint(data, scenario_source(scn), sw.point_kind)
    folder = R.ResultsFolder(out)
    folder.write_scenario(to_toml(scn))
    # the hash covers everything that changes a point's physics, not the [output] choices
    context = {k: v for k, v in data.items() if k != "output"}
    recs = run_points(
        points, fn, out, context=context, scheduler=scheduler, workers=workers, progress=progress
    )
    rows = []
    for rec in recs:
        row = {**rec["point"], "status": rec["status"], "hash": rec["hash"]}
        if rec["status"] == "ok":
            row.update(rec["result"])
        else:
            row["error"] = rec.get("error", "")
        rows.append(row)
    write_rows_csv(folder.path("sweep.csv"), rows)
    written = []
    if plots and scn.output.plots:
        from harness import plots as P

        written = P.plot_sweep(rows, sw.figure, folder)
    n_ok = sum(r["status"] == "ok" for r in rows)
    summary = {
        "scenario": scn.name,
        "kind": "sweep",
        "point_kind": sw.point_kind,
        "points": len(rows),
        "ok": n_ok,
        "failed": len(rows) - n_ok,
        "rows": rows,
        "figures": [p.name for p in written],
    }
    folder.write_summary(summary)
    return summary


def write_rows_csv(path: Path, rows: Iterable[Mapping[str, Any]]) -> Path:
    """One row per point; numeric and boolean columns only (others go to summary.json)."""
    rows = list(rows)
    cols: list[str] = []
    for r in rows:
        for k, v in r.items():
            if k not in cols and isinstance(v, bool | int | float) and not isinstance(v, str):
                cols.append(k)
    data = {
        c: np.array([float(r.get(c, np.nan)) if r.get(c) is not None else np.nan for r in rows])
        for c in cols
    }
    return R.write_csv(path, data)
