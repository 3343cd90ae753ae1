"""``rotorflap export-ssp``: an SSP 1.0 archive of the rotor + controller system.

The ``.ssp`` is a zip with ``SystemStructure.ssd`` at its root and both FMUs under
``resources/``.  The SSD holds:

* two components, ``rotor`` (RotorFlap.fmu) and ``controller`` (MulticyclicController.fmu),
  with ``ssd:Connectors`` for every coupled variable and every bound parameter;
* the connections of :mod:`harness.names` (hub loads and azimuth to the controller,
  ``control.output[i]`` to ``actuator.input[i]`` for flap.model = 1 or
  ``flap.deflectionInput[i]`` for flap.model = 2);
* inline ``ssd:ParameterBindings`` (``ssv:ParameterSet``) with the scenario's parameter
  values (and the flight-condition inputs, which libcosim accepts in parameter sets);
* ``ssd:DefaultExperiment`` with the OSP annotation ``osp:FixedStepAlgorithm`` whose
  ``baseStepSize`` is the harness's communication step, so libcosim
  (``CosimExecution.from_ssp_file``) runs it as the harness would.

The element prefixes ``ssd:``, ``ssc:``, ``ssv:`` are the ones the standard uses, and
libcosim's parser matches them literally.
"""

from __future__ import annotations

import io
import math
import zipfile
from pathlib import Path
from typing import Any
from xml.sax.saxutils import quoteattr

from harness import names as N
from harness.results import atomic_write_bytes
from harness.scenario import (
    Scenario,
    check_against_model,
    parameter_table,
    rotor_inputs,
    scenario_source,
)

NS = {
    "ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
    "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
    "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
    "osp": "http://opensimulationplatform.com/SSP/OSPAnnotations",
}


def _q(v: Any) -> str:
    return quoteattr(str(v))


def _type_of(md_vars: dict[str, Any], name: str) -> str:
    t = str(md_vars[name].type)
    return "Integer" if t == "Enumeration" else t


def _value_text(t: str, v: Any) -> str:
    if t == "Boolean":
        return "true" if v else "false"
    if t == "Real":
        return repr(float(v))
    if t == "Integer":
        return str(int(v))
    return str(v)


def _component(
    name: str,
    source: str,
    md_vars: dict[str, Any],
    connectors: list[tuple[str, str]],
    params: dict[str, Any],
    step_hint: float | None,
) -> str:
    out = [
        f'      <ssd:Component name={_q(name)} type="application/x-fmu-sharedlibrary" source={_q(source)}>',
        "        <ssd:Connectors>",
    ]
    seen = set()
    for cname, kind in connectors:
        if cname in seen:
            continue
        seen.add(cname)
        t = _type_of(md_vars, cname)
        unit = getattr(md_vars[cname], "unit", None)
        attrs = f" unit={_q(unit)}" if (unit and t == "Real") else ""
        out.append(
            f"          <ssd:Connector name={_q(cname)} kind={_q(kind)}><ssc:{t}{attrs}/></ssd:Connector>"
        )
    out.append("        </ssd:Connectors>")
    if params:
        out += [
            "        <ssd:ParameterBindings>",
            "          <ssd:ParameterBinding>",
            "            <ssd:ParameterValues>",
            f'              <ssv:ParameterSet version="1.0" name={_q(name + "-parameters")}>',
            "                <ssv:Parameters>",
        ]
        for pname, val in params.items():
            t = _type_of(md_vars, pname)
            out.append(
                f"                  <ssv:Parameter name={_q(pname)}><ssv:{t} value={_q(_value_text(t, val))}/></ssv:Parameter>"
            )
        out += [
            "                </ssv:Parameters>",
            "              </ssv:ParameterSet>",
            "            </ssd:ParameterValues>",
            "          </ssd:ParameterBinding>",
            "        </ssd:ParameterBindings>",
        ]
    if step_hint:
        out += [
            '        <ssd:Annotations><ssc:Annotation type="com.opensimulationplatform">',
            f"          <osp:StepSizeHint value={_q(repr(step_hint))}/>",
            "        </ssc:Annotation></ssd:Annotations>",
        ]
    out.append("      </ssd:Component>")
    return "\n".join(out)


def build_ssd(
    scn: Scenario,
    rotor_md: Any,
    controller_md: Any,
    step_size: float,
    stop_time: float,
    omega: float | None = None,
    T: Any = None,
) -> str:
    """SystemStructure.ssd text for a scenario (FMU model descriptions from fmpy); with ``T``
    (10 x 6, row-major into controller.T) the controller runs in mode 2 with that T."""
    rvars = {v.name: v for v in rotor_md.modelVariables}
    cvars = {v.name: v for v in controller_md.modelVariables}
    rparams = check_against_model(scn, parameter_table(rotor_md), scenario_source(scn))
    for k, v in rotor_inputs(scn).items():
        if k in rvars:
            rparams[k] = v
    rparams = {k: v for k, v in rparams.items() if not (isinstance(v, str) and v == "")}
    nb = 1
    while (
        N.idx(N.ACTUATOR_INPUT, nb + 1) in rvars or N.idx(N.FLAP_DEFLECTION_INPUT, nb + 1) in rvars
    ):
        nb += 1
    flap_model = int(rparams.get(N.FLAP_MODEL, 1))
    conns: list[tuple[str, str, str, str]] = []
    for a, b in N.ROTOR_TO_CONTROLLER:
        if a in rvars and b in cvars:
            conns.append(("rotor", a, "controller", b))
    for a, b in N.controller_to_rotor(flap_model, nb):
        if a in cvars and b in rvars:
            conns.append(("controller", a, "rotor", b))
    from harness.runs import controller_parameters

    explicit = {N.CTRL_MODE, *scn.controller.parameters}
    cparams = {
        k: v for k, v in controller_parameters(scn, omega, T).items() if k in cvars or k in explicit
    }
    # libcosim runs both FMUs from t = 0: the controller ignores the trim revolutions the
    # harness runs before it couples the controller (so both see the same trimmed rotor)
    if N.CTRL_START_REVS in cvars:
        cparams[N.CTRL_START_REVS] = (
            int(scn.controller.parameters.get(N.CTRL_START_REVS, 0)) + scn.simulation.trim_revs
        )
    missing = [k for k in cparams if k not in cvars]
    if missing:
        raise KeyError(f"MulticyclicController.fmu has no variable(s) {missing}")

    def connectors(
        comp: str, md_vars: dict[str, Any], params: dict[str, Any]
    ) -> list[tuple[str, str]]:
        cs: list[tuple[str, str]] = []
        for se, sc, ee, ec in conns:
            if se == comp:
                cs.append((sc, "output"))
            if ee == comp:
                cs.append((ec, "input"))
        for p in params:
            caus = str(md_vars[p].causality)
            cs.append((p, "input" if caus == "input" else "parameter"))
        return cs

    lines = [
        '<?xml version="1.0" encoding="UTF-8"?>',
        "<ssd:SystemStructureDescription "
        + " ".join(f'xmlns:{k}="{v}"' for k, v in NS.items())
        + f' version="1.0" name={_q(scn.name)}>',
        f'  <ssd:System name="RotorFlapSystem" description={_q("RotorFlap.fmu with MulticyclicController.fmu, scenario " + scn.name)}>',
        "    <ssd:Elements>",
        _component(
            "rotor",
            f"resources/{N.ROTOR_FMU}.fmu",
            rvars,
            connectors("rotor", rvars, rparams),
            rparams,
            None,
        ),
        _component(
            "controller",
            f"resources/{N.CONTROLLER_FMU}.fmu",
            cvars,
            connectors("controller", cvars, cparams),
            cparams,
            None,
        ),
        "    </ssd:Elements>",
        "    <ssd:Connections>",
    ]
    for se, sc, ee, ec in conns:
        lines.append(
            f"      <ssd:Connection startElement={_q(se)} startConnector={_q(sc)} endElement={_q(ee)} endConnector={_q(ec)}/>"
        )
    lines += [
        "    </ssd:Connections>",
        "  </ssd:System>",
        f'  <ssd:DefaultExperiment startTime="0.0" stopTime={_q(repr(stop_time))}>',
        '    <ssd:Annotations><ssc:Annotation type="com.opensimulationplatform">',
        f"      <osp:Algorithm><osp:FixedStepAlgorithm baseStepSize={_q(repr(step_size))}/></osp:Algorithm>",
        "    </ssc:Annotation></ssd:Annotations>",
        "  </ssd:DefaultExperiment>",
        "</ssd:SystemStructureDescription>",
        "",
    ]
    return "\n".join(lines)


def export_ssp(
    scn: Scenario,
    out_file: str | Path,
    rotor_fmu: str | Path | None = None,
    controller_fmu: str | Path | None = None,
    T: Any = None,
) -> Path:
    """Write the ``.ssp`` archive atomically; returns its path.

    The experiment runs ``trim_revs + loop_revs`` revolutions: the controller's
    ``startRevs`` is raised by ``trim_revs``, so its identification / updates start at the
    trimmed state, and the last revolution is the one :func:`harness.runs.run_closed_loop`
    records (``record_revs = 1``) with ``source = "fmu"``.  ``T`` (optional): mode 2 with
    that T instead of the scenario's mode."""
    from fmpy import read_model_description

    from harness.cosim import find_fmu

    rotor_fmu = Path(rotor_fmu or find_fmu(N.ROTOR_FMU))
    controller_fmu = Path(controller_fmu or find_fmu(N.CONTROLLER_FMU))
    rmd = read_model_description(str(rotor_fmu))
    cmd = read_model_description(str(controller_fmu))
    omega = scn.rotor.get(N.OMEGA)
    if omega is None:
        start = next((v.start for v in rmd.modelVariables if v.name == N.OMEGA), None)
        omega = float(start) if start is not None else 2 * math.pi
    h = 2 * math.pi / (float(omega) * scn.simulation.steps_per_rev)
    revs = scn.simulation.trim_revs + scn.controller.loop_revs
    ssd = build_ssd(scn, rmd, cmd, h, revs * 2 * math.pi / float(omega), float(omega), T)
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr("SystemStructure.ssd", ssd)
        z.write(rotor_fmu, f"resources/{N.ROTOR_FMU}.fmu")
        z.write(controller_fmu, f"resources/{N.CONTROLLER_FMU}.fmu")
    return atomic_write_bytes(out_file, buf.getvalue())


# ---- running an exported archive in libcosim (no harness code) -------------------------

#: A stand-alone libcosimpy program (only libcosimpy, numpy and the standard library): runs
#: an .ssp archive for a number of steps and prints JSON with the last ``spr`` samples of the
#: rotor's azimuth and hub loads, their Nb/rev harmonics z, and the controller's outputs.
LIBCOSIM_RUNNER = r"""
import json, sys
import numpy as np
from libcosimpy.CosimEnums import CosimVariableType
from libcosimpy.CosimExecution import CosimExecution
from libcosimpy.CosimObserver import CosimObserver

ssp, n_steps, spr, nb = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), int(sys.argv[4])
ex = CosimExecution.from_ssp_file(ssp)
idx = {s.name.decode(): s.index for s in ex.slave_infos()}
r, c = idx["rotor"], idx["controller"]
rv = {v.name.decode(): v.reference for v in ex.slave_variables(r)}
cv = {v.name.decode(): v.reference for v in ex.slave_variables(c)}
loads = ["rotor.azimuth", "hub.force[1]", "hub.force[2]", "hub.force[3]",
         "hub.moment[1]", "hub.moment[2]"]
ts = CosimObserver.create_time_series(buffer_size=spr + 8)
ex.add_observer(ts)
for nm in loads:
    ts.start_time_series(r, rv[nm], CosimVariableType.REAL)
last = CosimObserver.create_last_value()
ex.add_observer(last)
done = 0
while done < n_steps:
    k = min(1000, n_steps - done)
    if not ex.step(k):
        raise SystemExit("libcosim step failed")
    done += k
series = {}
steps_ref = None
for nm in loads:
    _times, steps, vals = ts.time_series_real_samples(r, rv[nm], n_steps - spr, spr)
    steps = [int(s) for s in steps]
    if steps_ref is None:
        steps_ref = steps
    series[nm] = [float(v) for v in vals]
psi = np.unwrap(np.asarray(series["rotor.azimuth"]))
z = []
for nm in loads[1:]:
    x = np.asarray(series[nm])
    z += [float(2.0 / x.size * np.sum(x * np.cos(nb * psi))),
          float(2.0 / x.size * np.sum(x * np.sin(nb * psi)))]
cnames = ["controller.objective"] + [f"controller.harmonic[{i}]" for i in range(1, 11)] + [
    f"controller.theta[{i}]" for i in range(1, 7)]
cvals = last.last_real_values(c, [cv[n] for n in cnames])
ints = {n: int(v) for n, v in zip(["controller.phase", "controller.revolution"],
        last.last_integer_values(c, [cv["controller.phase"], cv["controller.revolution"]]))}
print("LIBCOSIM_RESULT " + json.dumps({"steps": steps_ref, "series": series, "z": z,
                  "controller": {**dict(zip(cnames, map(float, cvals))), **ints}}), flush=True)
"""


def run_in_libcosim(
    ssp_file: str | Path, n_steps: int, steps_per_rev: int, nb: int, timeout: float = 600.0
) -> dict[str, Any]:
    """Run an exported archive in libcosim in a fresh Python process (:data:`LIBCOSIM_RUNNER`,
    no harness code) for ``n_steps`` fixed steps; returns its JSON (last revolution of the
    rotor's azimuth and hub loads, their z, the controller's last outputs)."""
    import json
    import subprocess
    import sys

    proc = subprocess.run(
        [
            sys.executable,
            "-c",
            LIBCOSIM_RUNNER,
            str(ssp_file),
            str(n_steps),
            str(steps_per_rev),
            str(nb),
        ],
        capture_output=True,
        text=True,
        timeout=timeout,
        check=False,
    )
    if proc.returncode != 0:
        raise RuntimeError(
            f"libcosim run of {ssp_file} failed ({proc.returncode}):\n{proc.stderr[-3000:]}"
        )
    lines = [ln for ln in proc.stdout.splitlines() if ln.startswith("LIBCOSIM_RESULT ")]
    if not lines:
        raise RuntimeError(f"libcosim run of {ssp_file} printed no result:\n{proc.stdout[-3000:]}")
    return json.loads(lines[-1][len("LIBCOSIM_RESULT ") :])
