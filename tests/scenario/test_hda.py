"""Hazard detection and avoidance in closed loop over seeded hazardous terrains (issue 6): with
HDA on the lander touches down safely on every seed; with HDA off (flying to the nominal target)
it lands on a hazard in some. The verdicts are the plant's (true DEM, gear limits)."""

from __future__ import annotations

import pytest

from edl_sim_node.app.hda_campaign import format_campaign, run_campaign

pytestmark = pytest.mark.scenario

SEEDS = list(range(1, 11))


@pytest.fixture(scope="module")
def campaign() -> list:  # type: ignore[type-arg]
    cases = run_campaign(SEEDS)
    print("\n" + format_campaign(cases))
    return cases


def test_every_run_touches_down(campaign: list) -> None:  # type: ignore[type-arg]
    assert len(campaign) == 2 * len(SEEDS)
    for c in campaign:
        assert c.error is None and c.touchdown is not None, (c.seed, c.hda, c.error)


def test_hda_on_lands_safely_on_every_seed(campaign: list) -> None:  # type: ignore[type-arg]
    on = [c for c in campaign if c.hda]
    bad = [(c.seed, c.touchdown["reasons"]) for c in on if not c.safe]
    assert not bad, bad
    for c in on:
        td = c.touchdown
        assert td["velocity_mps"] < 1.0 and td["tilt_deg"] < 15.0
        assert td["distance_to_selected_site_m"] < 1.0
        assert c.hda_summary["sites_selected"] >= 1


def test_hda_off_lands_on_a_hazard_in_some(campaign: list) -> None:  # type: ignore[type-arg]
    off = [c for c in campaign if not c.hda]
    unsafe = [c for c in off if not c.safe]
    assert unsafe, "HDA off landed safely everywhere: the terrain is not hazardous enough"
    for c in off:  # it did fly to the nominal target (no site was ever selected)
        assert c.touchdown["distance_to_target_m"] < 1.0
        assert c.hda_summary["sites_selected"] == 0
    # what failed is the terrain, not the descent
    for c in unsafe:
        assert all(r.startswith(("slope", "rock")) for r in c.touchdown["reasons"])
