"""Sweep throughput on a local Dask cluster: 1 worker vs 2 workers (measured, not asserted).

    python benchmarks/bench_sweep.py                       # synthetic CPU-bound points
    python benchmarks/bench_sweep.py --scenario scenarios/fig6_flap_location.toml --limit 4
                                                           # real scenario points (needs the FMUs)

Writes the measured table to benchmarks/SWEEP.md.  Each configuration runs into a fresh
temporary results folder (nothing is resumed), and the wall time includes starting the local
cluster, as a user running `rotorflap run --workers N` sees it.
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))

from harness.sweep import ScenarioPoint, expand_points, run_points


def cpu_point(point: dict[str, Any]) -> dict[str, Any]:
    """Pure-Python CPU work of a fixed size (about as long as a short rotor point)."""
    n = int(point["n"])
    acc = 0.0
    for i in range(n):
        acc += (i % 7) * 1e-9
    return {"acc": acc, "x": point["x"]}


def measure(
    points: list[dict[str, Any]], fn: Any, workers: int, context: Any
) -> tuple[float, float]:
    """(wall time, summed per-point compute time)."""
    with tempfile.TemporaryDirectory(prefix="bench-sweep-") as d:
        t0 = time.perf_counter()
        recs = run_points(points, fn, Path(d), workers=workers, progress=False, context=context)
        dt = time.perf_counter() - t0
    bad = [r for r in recs if r["status"] != "ok"]
    if bad:
        raise SystemExit(f"{len(bad)} points failed, first: {bad[0].get('error')}")
    return dt, sum(float(r.get("elapsed_s", 0.0)) for r in recs)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument(
        "--scenario", help="a kind = 'sweep' scenario to time instead of synthetic points"
    )
    ap.add_argument(
        "--limit", type=int, default=None, help="use only the first N points of the scenario"
    )
    ap.add_argument("--points", type=int, default=16, help="synthetic points (default 16)")
    ap.add_argument(
        "--work", type=int, default=20_000_000, help="loop iterations per synthetic point"
    )
    ap.add_argument("--out", default=str(HERE / "SWEEP.md"))
    args = ap.parse_args(argv)

    if args.scenario:
        from harness.scenario import load_scenario, scenario_source

        scn = load_scenario(args.scenario)
        assert scn.sweep is not None, "need a kind = 'sweep' scenario"
        points = expand_points(scn.sweep.grid, scn.sweep.zip)[: args.limit]
        data = scn.model_dump(mode="python")
        data["sweep"] = None
        data["scenario"]["kind"] = scn.sweep.point_kind
        fn: Any = ScenarioPoint(data, scenario_source(scn), scn.sweep.point_kind)
        what = f"scenario `{args.scenario}`, {len(points)} points ({scn.sweep.point_kind})"
    else:
        points = [{"x": i, "n": args.work} for i in range(args.points)]
        fn = cpu_point
        what = f"synthetic CPU-bound points: {len(points)} x {args.work:,} Python loop iterations"

    load0 = os.getloadavg()
    t_serial, c0 = measure(points, fn, 0, "serial")
    t1, c1 = measure(points, fn, 1, "w1")
    t2, c2 = measure(points, fn, 2, "w2")
    load1 = os.getloadavg()
    section = "synthetic" if not args.scenario else f"scenario {Path(args.scenario).name}"
    lines = [
        f"## {section}",
        "",
        f"- workload: {what}",
        f"- machine: {platform.machine()}, {os.cpu_count()} logical cores, Python {platform.python_version()}",
        f"- date (UTC): {time.strftime('%Y-%m-%d %H:%M', time.gmtime())}",
        (
            f"- 1-min load average before / after: {load0[0]:.2f} / {load1[0]:.2f} (other jobs on the "
            "machine compete for the cores; a load near the core count hides the second worker's gain)"
        ),
        "- wall time includes starting the local cluster (`LocalCluster`, processes, 1 thread per worker)",
        "",
        "| configuration | wall time, s | summed point compute time, s | points/s | speed-up vs 1 worker |",
        "|---|---:|---:|---:|---:|",
        (
            f"| in-process, no Dask (`--workers 0`) | {t_serial:.2f} | {c0:.2f} | {len(points) / t_serial:.2f} "
            f"| {t1 / t_serial:.2f} |"
        ),
        f"| Dask, 1 worker | {t1:.2f} | {c1:.2f} | {len(points) / t1:.2f} | 1.00 |",
        f"| Dask, 2 workers | {t2:.2f} | {c2:.2f} | {len(points) / t2:.2f} | {t1 / t2:.2f} |",
        "",
        "Summed compute time above the serial one means the workers were slowed down (shared cores).",
        "",
    ]
    write_section(Path(args.out), section, "\n".join(lines))
    print("\n".join(lines))
    return 0


HEADER = (
    "# Sweep benchmark: 1 vs 2 Dask workers\n\nMeasured by `benchmarks/bench_sweep.py` (numbers are "
    "not asserted by any test); one section per workload, rewritten when that workload is rerun.\n"
)


def write_section(path: Path, section: str, text: str) -> None:
    """Replace (or append) the ``## section`` part of the report."""
    old = path.read_text(encoding="utf-8") if path.is_file() else HEADER
    if not old.startswith("# "):
        old = HEADER
    parts = old.split("\n## ")
    head, rest = parts[0], parts[1:]
    rest = [r for r in rest if not r.startswith(section + "\n")]
    rest.append(text.removeprefix("## "))
    path.write_text(
        head.rstrip("\n") + "\n\n## " + "\n\n## ".join(r.strip("\n") for r in rest) + "\n",
        encoding="utf-8",
    )


if __name__ == "__main__":
    raise SystemExit(main())
