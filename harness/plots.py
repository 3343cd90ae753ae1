"""Figures in the paper's form (matplotlib, Agg backend), written atomically as PNG.

Fig. 3 spanwise half-peak-to-peak structural moments; Fig. 5 delta_f(psi) for several actuator
stiffnesses; Fig. 6 J / control input / actuation power vs flap midspan; Fig. 7 the same vs
advance ratio; Figs. 8-9 Nb/rev hub forces and moments with and without control; fan plot.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from harness import names as N
from harness.results import ResultsFolder

MODEL_LABEL = {1: "coupled (with actuator)", 2: "prescribed flap motion", 3: "hardware in the loop"}


def _save(fig: Any, folder: ResultsFolder, name: str) -> Path:
    p = folder.save_figure(fig, name)
    plt.close(fig)
    return p


def fig3_spanwise(
    span: Mapping[str, Sequence[float]], folder: ResultsFolder, title: str = ""
) -> Path:
    fig, axs = plt.subplots(3, 1, figsize=(6, 8), sharex=True)
    r = np.asarray(span["r_R"])
    for ax, kind, lab in zip(
        axs, ("flap", "chord", "torsion"), ("flap bending", "chord bending", "torsion"), strict=True
    ):
        ax.plot(r, np.asarray(span[f"{kind}_moment_hpp_Nm"]), "o-")
        ax.set_ylabel(f"{lab} moment\nhalf peak-to-peak, N m")
        ax.grid(True, alpha=0.3)
    axs[-1].set_xlabel("r/R")
    axs[0].set_title(title or "Structural moments (half peak-to-peak), Fig. 3")
    return _save(fig, folder, "fig3_spanwise_moments.png")


def fig5_flap_deflection(table: Mapping[str, np.ndarray], folder: ResultsFolder) -> Path:
    fig, ax = plt.subplots(figsize=(7, 4))
    psi = np.asarray(table["psi_deg"])
    psi = psi - 360.0 * np.floor(psi[0] / 360.0)
    ax.plot(psi, table["delta_a_deg"], "k--", label="actuator input $\\delta_a$")
    for k, v in table.items():
        if k.startswith("delta_f_deg_k"):
            ax.plot(psi, v, label=f"$\\delta_f$, {k.removeprefix('delta_f_deg_k')} x stiffness")
    ax.set_xlabel("azimuth $\\psi$, deg")
    ax.set_ylabel("deflection, deg")
    ax.set_title("Flap deflection with different actuator stiffness (Fig. 5)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    return _save(fig, folder, "fig5_flap_deflection.png")


TYPE_COLOR = {"flap": "tab:blue", "lag": "tab:orange", "torsion": "tab:green", "axial": "tab:red"}


def fan_plot(
    fan: Mapping[str, np.ndarray],
    folder: ResultsFolder,
    max_harmonic: int = 8,
    types: Sequence[str] | None = None,
) -> Path:
    """Frequencies against rotor speed; `types` (mode type of each ascending mode at the
    nominal speed) colours the lines and labels them."""
    fig, ax = plt.subplots(figsize=(6, 5))
    om = np.asarray(fan["omega_rad_s"])
    labelled: set[str] = set()
    for i, (k, v) in enumerate((k, v) for k, v in fan.items() if k.startswith("mode")):
        t = types[i] if types is not None and i < len(types) else None
        label = t if t is not None and t not in labelled else None
        if label:
            labelled.add(label)
        ax.plot(om, v, "o-", ms=3, color=TYPE_COLOR.get(t or "", None), label=label)
    top = np.nanmax(om) if om.size else 1.0
    x = np.linspace(0, top, 2)
    for n in range(1, max_harmonic + 1):
        ax.plot(x, n * x, color="0.7", lw=0.7)
        ax.annotate(f"{n}/rev", (x[-1], n * x[-1]), fontsize=7, color="0.5")
    finite = np.concatenate(
        [np.asarray(v)[np.isfinite(v)] for k, v in fan.items() if k.startswith("mode")]
        or [np.zeros(1)]
    )
    ax.set_ylim(0, 1.1 * max(float(np.max(finite)) if finite.size else 1.0, 1.0))
    ax.set_xlabel("rotor speed $\\Omega$, rad/s")
    ax.set_ylabel("natural frequency, rad/s")
    ax.set_title("Fan plot")
    ax.grid(True, alpha=0.3)
    if labelled:
        ax.legend(title="mode type at nominal speed", fontsize=8, title_fontsize=8)
    return _save(fig, folder, "fan_plot.png")


def closed_loop_history(
    unc: Mapping[str, np.ndarray], ctl: Mapping[str, np.ndarray], folder: ResultsFolder
) -> Path:
    fig, axs = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
    for rec, lab in ((unc, "without control"), (ctl, "with control")):
        axs[0].plot(rec["psi_deg"], rec["Fz_N"], label=lab)
        axs[1].plot(rec["psi_deg"], rec["command1_deg"], label=lab)
    axs[0].set_ylabel("hub vertical force, N")
    axs[1].set_ylabel("control input (blade 1), deg")
    axs[1].set_xlabel("azimuth, deg")
    axs[0].legend()
    for a in axs:
        a.grid(True, alpha=0.3)
    return _save(fig, folder, "closed_loop_history.png")


def _by_model(rows: Sequence[Mapping[str, Any]], x: str) -> dict[int, list[Mapping[str, Any]]]:
    out: dict[int, list[Mapping[str, Any]]] = {}
    for r in rows:
        if r.get("status", "ok") != "ok":
            continue
        out.setdefault(int(r.get("flap.model", r.get("flap_model", 1))), []).append(r)
    for v in out.values():
        v.sort(key=lambda r: float(r[x]))
    return out


def _panel3(
    rows: Sequence[Mapping[str, Any]],
    x: str,
    xlabel: str,
    title: str,
    name: str,
    folder: ResultsFolder,
    j_absolute: bool,
) -> Path:
    fig, axs = plt.subplots(3, 1, figsize=(6, 9), sharex=True)
    for model, rs in sorted(_by_model(rows, x).items()):
        xs = [float(r[x]) for r in rs]
        lab = MODEL_LABEL.get(model, f"flap.model {model}")
        if j_absolute:
            (line,) = axs[0].plot(
                xs, [r["J_controlled"] for r in rs], "o-", label=f"{lab}, controlled"
            )
            axs[0].plot(
                xs,
                [r["J_uncontrolled"] for r in rs],
                "s--",
                color=line.get_color(),
                label=f"{lab}, uncontrolled",
            )
        else:
            axs[0].plot(xs, [r["J_ratio"] for r in rs], "o-", label=lab)
        axs[1].plot(xs, [r["control_hpp_deg"] for r in rs], "o-", label=lab)
        axs[2].plot(xs, [r.get("actuation_power_peak_W", np.nan) for r in rs], "o-", label=lab)
    axs[0].set_ylabel("objective J" if j_absolute else "J controlled / J uncontrolled")
    if j_absolute:
        axs[0].set_yscale("log")  # J spans orders of magnitude over forward speed
    axs[1].set_ylabel("control input\nhalf peak-to-peak, deg")
    axs[2].set_ylabel("actuation power (peak), W")
    axs[2].set_xlabel(xlabel)
    axs[0].set_title(title)
    for a in axs:
        a.grid(True, alpha=0.3)
        a.legend(fontsize=7)
    return _save(fig, folder, name)


def fig6_flap_location(rows: Sequence[Mapping[str, Any]], folder: ResultsFolder) -> Path:
    return _panel3(
        rows,
        "flap.midspan",
        "flap midspan, r/R",
        "Flap models vs flap location (Fig. 6)",
        "fig6_flap_location.png",
        folder,
        False,
    )


def fig7_forward_speed(rows: Sequence[Mapping[str, Any]], folder: ResultsFolder) -> Path:
    return _panel3(
        rows,
        "flight.advance_ratio",
        "advance ratio $\\mu$",
        "Flap models vs forward speed (Fig. 7)",
        "fig7_forward_speed.png",
        folder,
        True,
    )


def fig8_9_hub_loads(
    rows: Sequence[Mapping[str, Any]],
    folder: ResultsFolder,
    x: str = "flight.advance_ratio",
    nb: int | None = None,
) -> list[Path]:
    groups = _by_model(rows, x)
    if not groups:
        return []
    nb = nb or int(next(iter(groups.values()))[0].get("Nb", 5))
    paths = []
    for fname, labs, titles in (
        (
            "fig8_hub_forces.png",
            ("Fx", "Fy", "Fz"),
            ("longitudinal force", "lateral force", "vertical force"),
        ),
        ("fig9_hub_moments.png", ("Mx", "My"), ("rolling moment", "pitching moment")),
    ):
        fig, axs = plt.subplots(len(labs), 1, figsize=(6, 3 * len(labs)), sharex=True)
        for ax, lab, ttl in zip(axs, labs, titles, strict=True):
            key = f"{lab}_{nb}P"
            for model, rs in sorted(groups.items()):
                xs = [float(r[x]) for r in rs]
                name = MODEL_LABEL.get(model, f"flap.model {model}")
                (line,) = ax.plot(
                    xs, [r[f"controlled.{key}"] for r in rs], "o-", label=f"with control, {name}"
                )
                ax.plot(
                    xs,
                    [r[f"uncontrolled.{key}"] for r in rs],
                    "s--",
                    color=line.get_color(),
                    mfc="none",
                    label=f"without control, {name}",
                )
            ax.set_ylabel(f"{nb}/rev {ttl}, {'N' if lab.startswith('F') else 'N m'}")
            ax.grid(True, alpha=0.3)
            ax.legend(fontsize=7)
        axs[-1].set_xlabel("advance ratio $\\mu$" if x == "flight.advance_ratio" else x)
        axs[0].set_title(
            f"{nb}/rev hub {'forces (Fig. 8)' if lab.startswith('F') else 'moments (Fig. 9)'}"
        )
        paths.append(_save(fig, folder, fname))
    return paths


def plot_result(res: Any, folder: ResultsFolder) -> list[Path]:
    """The figures of one run's result (dispatch on kind)."""
    out: list[Path] = []
    if res.kind == "trim_loads" and "spanwise_moments.csv" in res.tables:
        out.append(fig3_spanwise(res.tables["spanwise_moments.csv"], folder))
    elif res.kind == "fig5_actuator":
        out.append(fig5_flap_deflection(res.tables["flap_deflection.csv"], folder))
    elif res.kind == "modes":
        types = [m["type"] for m in res.summary.get("modes", [])]
        out.append(fan_plot(res.tables["fan.csv"], folder, types=types))
    elif res.kind == "closed_loop":
        out.append(
            closed_loop_history(
                res.tables["uncontrolled.csv"], res.tables["controlled.csv"], folder
            )
        )
    return out


def plot_sweep(rows: Sequence[Mapping[str, Any]], figure: str, folder: ResultsFolder) -> list[Path]:
    if figure == "fig6":
        return [fig6_flap_location(rows, folder)]
    if figure == "fig7":
        return [fig7_forward_speed(rows, folder), *fig8_9_hub_loads(rows, folder)]
    return []


__all__ = ["N", "plot_result", "plot_sweep"]
