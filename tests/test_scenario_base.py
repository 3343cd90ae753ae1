"""``[scenario] base``: a scenario file that takes another's tables and overrides some.

Independent answer: the explicit merge (every key of the base, the derived file's keys on top,
nested tables merged key by key, lists replaced whole) written out by hand."""

from __future__ import annotations

from pathlib import Path

import pytest

from harness.scenario import ScenarioError, load_scenario, rotor_parameters

REPO = Path(__file__).resolve().parents[1]


def test_fig7_free_wake_is_fig7_with_the_free_wake() -> None:
    base = load_scenario(REPO / "scenarios" / "fig7_forward_speed.toml")
    fw = load_scenario(REPO / "scenarios" / "fig7_free_wake.toml")
    assert fw.name == "fig7_free_wake" and base.name == "fig7_forward_speed"
    assert rotor_parameters(fw)["inflow.model"][0] == 5
    assert "inflow.model" not in rotor_parameters(base)
    a, b = base.model_dump(), fw.model_dump()
    for d in (a, b):
        d.pop("scenario")
        d.pop("inflow")
    # the free wake gives the tip relief: no tip-loss cut, and its lifting line converges from
    # 24 stations (docs/WAKE.md)
    assert b["rotor"] == {**a["rotor"], "aero.tipLoss": 1.0, "aero.stations": 24}
    a.pop("rotor")
    b.pop("rotor")
    # T identified with 2 deg steps: the low-speed wake's revolution-to-revolution scatter
    # (docs/CONTROLLER.md); the rest of [controller] is the base's
    assert b["controller"] == {**a["controller"], "perturbation_deg": 2.0}
    a.pop("controller")
    b.pop("controller")
    assert a == b  # everything else is the base's


def test_base_merges_tables_and_replaces_lists(tmp_path: Path) -> None:
    (tmp_path / "a.toml").write_text(
        '[scenario]\nname = "a"\nkind = "trim_loads"\n'
        '[flight]\nadvance_ratio = 0.2\nshaft_angle_deg = 4.9\n'
        '[loads]\ngauges = [0.2, 0.5, 0.8]\n')
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "b.toml").write_text(
        '[scenario]\nbase = "../a.toml"\nname = "b"\n'
        '[flight]\nadvance_ratio = 0.3\n[loads]\ngauges = [0.6]\n')
    s = load_scenario(tmp_path / "sub" / "b.toml")
    assert s.name == "b" and s.kind == "trim_loads"
    assert s.flight.advance_ratio == 0.3 and s.flight.shaft_angle_deg == 4.9
    assert s.loads.gauges == [0.6]


@pytest.mark.parametrize("text, match", [
    ('[scenario]\nbase = "missing.toml"\nname = "x"\n', "cannot read"),
    ('[scenario]\nbase = "self.toml"\nname = "x"\nkind = "trim_loads"\n', "cycle"),
    ('[scenario]\nbase = 3\nname = "x"\n', "a file name"),
])
def test_bad_base_is_a_clear_error(tmp_path: Path, text: str, match: str) -> None:
    f = tmp_path / "self.toml"
    f.write_text(text)
    with pytest.raises(ScenarioError, match=match):
        load_scenario(f)
