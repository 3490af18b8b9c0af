"""The collision campaign (catalogue #19, #20) on a small subset: physical properties of its numbers."""

from __future__ import annotations

import json

import pytest

from pliant.body import iso15066
from pliant.reliability import collision
from pliant.reliability.collision_rig import PROPOSED, STIFF, clamp, impact

pytestmark = pytest.mark.slow

REGIONS, SPEEDS = ("hand", "chest"), (0.25, 0.5)


@pytest.fixture(scope="module")
def results():
    return collision.campaign(REGIONS, SPEEDS)


def test_the_impact_force_rises_with_the_link_speed(results):
    for r in results:
        slow, fast = r.impacts[0.25], r.impacts[0.5]
        assert fast.v_contact > slow.v_contact
        assert fast.peak > slow.peak, (r.region, r.scheme)
        if r.scheme == PROPOSED.name:  # one transient: F ∝ v (Annex A); the stiff robot's catch-up hits add to it
            assert fast.peak / slow.peak == pytest.approx(fast.v_contact / slow.v_contact, rel=0.2)


def test_the_proposed_schemes_impacts_match_annex_a(results):
    """F = v_rel √(μ K) within 20 % (μ from the robot's effective mass at the contact and the region's m_H)."""
    for r in results:
        if r.scheme == PROPOSED.name:
            for trial in r.impacts.values():
                assert trial.peak == pytest.approx(trial.annex_a(), rel=0.2), (r.region, trial.speed)


def test_on_the_same_commanded_line_the_stiff_baseline_hits_harder():
    """At a 1 m/s line the proposed robot lags (the DMP slows when ‖e_p‖ passes c_sig); the stiff one follows."""
    soft, stiff = impact("hand", 1.0, PROPOSED, corrections=0), impact("hand", 1.0, STIFF, corrections=0)
    assert stiff.v_contact > soft.v_contact
    assert stiff.peak >= soft.peak


def test_the_clamp_is_k_e_within_the_quasi_static_limit_and_the_dmp_halts(results):
    """#20: steady ≈ K_d e (the orientation and nullspace terms small), ≤ the quasi-static limit for the proposed
    gains, τ/τ0 ≥ 10 (halted, no force ramp); the stiff baseline presses ≥ 5x harder."""
    by = {(r.region, r.scheme): r for r in results}
    for region in REGIONS:
        p, s = by[(iso15066.BodyRegion.parse(region), "proposed")], by[(iso15066.BodyRegion.parse(region), "stiff")]
        assert p.clamp is not None and p.steady is not None and s.steady is not None
        k_d = float(PROPOSED.params().stiffness[0])
        assert p.steady == pytest.approx(k_d * abs(p.clamp.e_normal), rel=0.15)
        assert p.steady <= iso15066.limits(region)[0]
        assert p.clamp.stopped >= 10.0
        assert s.steady >= 5.0 * p.steady


def test_the_tables_name_every_region_and_the_files_are_written(results, tmp_path):
    md = collision.markdown(results)
    assert "| hand | 280 |" in md and "| chest | proposed |" in md
    paths = collision.write(results, tmp_path)
    assert [p.name for p in paths] == ["collisions.md", "collisions.csv", "collisions.json"]
    rows = json.loads(paths[2].read_text())
    assert len(rows) == len(REGIONS) * 2 * (len(SPEEDS) + 1)
    assert {r["kind"] for r in rows} == {"impact", "clamp"}


def test_catalogue_rows_hold_for_the_hand_and_flag_the_face():
    rows = collision.measure_catalogue(regions=["hand", "face"], speeds=[collision.SCENARIO_SPEED])
    by = {(m.item, m.case): m for m in rows}
    assert set(by) == {(19, "hand"), (20, "hand"), (19, "face"), (20, "face")}
    assert by[(19, "hand")].held and by[(20, "hand")].held, [m.failures() for m in rows]
    assert "FLAGGED" in by[(19, "face")].notes and "peak_N_at_0.25mps" not in by[(19, "face")].limits
    assert "| hand | 280 |" in collision.last_table()


def test_clamp_of_an_unknown_region_is_an_error():
    with pytest.raises(iso15066.ConfigError, match="region"):
        clamp("tail")


def test_each_region_and_speed_counts_once():
    from pliant.body.iso15066 import BodyRegion
    from pliant.reliability.collision import check_inputs

    regions, speeds = check_inputs(["hand", "Hands", "forearm", "lower_arm"], [0.3, 0.3, 0.1])
    assert regions == [BodyRegion.HAND, BodyRegion.LOWER_ARM] and speeds == [0.1, 0.3]
