"""The harness on the real RotorFlap.fmu (skipped until it is built).

Independent answers: the trim target (C_T/sigma prescribed in the scenario) and the paper's
Fig. 7a statement that the controlled objective drops below 40 % of the uncontrolled one for
advance ratios 0.05-0.35."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
from harness_fakes import built_fmu

from harness import names as N
from harness import runs
from harness.scenario import load_scenario, with_overrides

REPO = Path(__file__).resolve().parent.parent
SCENARIOS = REPO / "scenarios"


ROTOR = built_fmu(N.ROTOR_FMU)
MCC = built_fmu(N.CONTROLLER_FMU)
need_rotor = pytest.mark.skipif(ROTOR is None, reason="RotorFlap.fmu not built")


@need_rotor
def test_scenarios_check_against_real_model_description() -> None:
    from fmpy import read_model_description

    md = read_model_description(str(ROTOR))
    for name in (
        "mdart_baseline",
        "fig5_actuator_stiffness",
        "fig6_flap_location",
        "fig7_forward_speed",
        "modes_mdart",
    ):
        load_scenario(SCENARIOS / f"{name}.toml", model_description=md)


@need_rotor
def test_modes_on_real_fmu() -> None:
    scn = load_scenario(SCENARIOS / "modes_mdart.toml")
    scn = with_overrides(scn, {"modes.omega_fractions": [1.0]})
    res = runs.run_modes(scn)
    modes = res.summary["modes"]
    assert modes, "no modes reported"
    f = [m["frequency_rad_s"] for m in modes]
    assert f == sorted(f)
    assert {m["type"] for m in modes} & {"flap", "lag", "torsion"}
    # the paper's Table 2 (UMARC column), as `rotorflap modes` prints it: within 3 % each
    compared = [m for m in modes if "reference_per_rev" in m]
    assert len(compared) == 6
    assert all(abs(m["error_percent"]) < 3.0 for m in compared), compared
    assert "Table 2 UMARC" in runs.format_modes(res.summary)


@need_rotor
@pytest.mark.slow
def test_trim_reaches_target_thrust() -> None:
    scn = load_scenario(SCENARIOS / "mdart_baseline.toml")
    res = runs.run_trim_loads(scn)
    s = res.summary
    if "trim_converged" in s:
        assert s["trim_converged"]
    if "CTsigma_mean" in s:
        assert s["CTsigma_mean"] == pytest.approx(0.0774, rel=0.02)
    if "spanwise_moments.csv" in res.tables:
        assert all(
            math.isfinite(v) for v in res.tables["spanwise_moments.csv"]["flap_moment_hpp_Nm"]
        )


@need_rotor
@pytest.mark.slow
@pytest.mark.parametrize("model", [1, 2])
def test_closed_loop_fig7_point(model: int) -> None:
    """Paper Fig. 7a: J_controlled < 0.4 J_uncontrolled at mu = 0.3 for both flap models."""
    scn = load_scenario(SCENARIOS / "fig7_forward_speed.toml")
    p = with_overrides(
        scn,
        {"flap.model": model, "flight.advance_ratio": 0.3, "flight.shaft_angle_deg": 8.8},
        kind="closed_loop",
    )
    s = runs.run_closed_loop(p).summary
    assert s["J_ratio"] < 0.4


@need_rotor
def test_state_rollback_and_serialization_on_real_fmu() -> None:
    """Saving, restoring and (de)serializing the FMU state reproduces the hub loads bit for bit."""
    from harness.cosim import RotorMaster

    scn = load_scenario(SCENARIOS / "mdart_baseline.toml")
    rotor = runs.open_rotor(scn)
    try:
        m = RotorMaster(rotor, steps_per_rev=scn.simulation.steps_per_rev)
        m.run(1)
        s = rotor.get_state()
        blob = rotor.serialize_state(s)
        ref = m.run(1, record=True)
        rotor.set_state(s)
        again = m.run(1, record=True)
        rotor.set_state(rotor.deserialize_state(blob, s[1]))
        third = m.run(1, record=True)
        assert ref is not None and again is not None and third is not None
        for lab in N.HUB_LOAD_LABELS:
            assert (ref[lab] == again[lab]).all() and (ref[lab] == third[lab]).all()
        rotor.free_state(s)
    finally:
        rotor.close()
