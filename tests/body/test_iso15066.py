"""ISO/TS 15066 Annex A data (docs/safety.md §1) and the transient energy model."""

from __future__ import annotations

import math

import pytest

from pliant.body import iso15066 as iso
from pliant.body.iso15066 import BodyRegion
from pliant.errors import ConfigError, PliantError

# docs/safety.md §1.1: Table A.2 (quasi-static, transient force [N]) and Table A.3 (K [N/mm], m_H [kg]).
SPEC = {
    "skull_forehead": (130, None, 150, 4.4),
    "face": (65, None, 75, 4.4),
    "neck": (150, 300, 50, 1.2),
    "back_shoulders": (210, 420, 35, 40),
    "chest": (140, 280, 25, 40),
    "abdomen": (110, 220, 10, 40),
    "pelvis": (180, 360, 25, 40),
    "upper_arm": (150, 300, 30, 3),
    "lower_arm": (160, 320, 40, 2),
    "hand": (140, 280, 75, 0.6),
    "thigh": (220, 440, 50, 75),
    "lower_leg": (130, 260, 60, 75),
}


@pytest.mark.parametrize("name", sorted(SPEC))
def test_every_region_matches_the_spec_table(name):
    f_qs, f_tr, k_n_per_mm, m_h = SPEC[name]
    assert iso.limits(name) == (f_qs, f_tr)
    assert iso.stiffness(name) == pytest.approx(k_n_per_mm * 1000.0, rel=1e-12)
    assert iso.effective_mass(name) == pytest.approx(m_h, rel=1e-12)


def test_table_has_exactly_the_twelve_regions_and_transient_is_twice_quasi_static():
    tab = iso.table()
    assert set(tab) == set(BodyRegion) and len(tab) == 12
    for d in tab.values():
        if d.transient_force is not None:
            assert d.transient_force == 2.0 * d.quasi_static_force
            for qs, tr in d.pressures.values():
                assert tr == pytest.approx(2.0 * qs)


def test_hand_and_no_transient_for_skull_and_face():
    assert iso.limits(BodyRegion.HAND) == (140.0, 280.0)
    assert iso.limits("skull_forehead")[1] is None
    assert iso.limits("face")[1] is None
    assert iso.max_relative_speed("face") == 0.0
    assert iso.max_relative_speed("skull") == 0.0


def test_pressures_in_pascal_spot_check():
    d = iso.region_data("hand")
    assert d.pressures["forefinger_pad_D"][0] == pytest.approx(300e4)
    assert d.pressures["back_of_hand_ND"] == (pytest.approx(190e4), pytest.approx(380e4))
    assert iso.region_data("skull_forehead").pressures["temple"] == (pytest.approx(110e4), None)
    assert d.min_quasi_static_pressure == pytest.approx(190e4)


def test_energy_model_against_hand_calculation():
    # Chest, iiwa 14 (M = 25.6 kg), no payload: m_R = 12.8, mu = 1/(1/40 + 1/12.8) = 9.6970 kg,
    # k = 25 000 N/m, F = 280 N -> v = 280 / sqrt(9.6970 * 25000) = 0.56865 m/s (docs/safety.md §1.2: 0.57).
    mu = 1.0 / (1.0 / 40.0 + 1.0 / 12.8)
    assert iso.reduced_mass("chest", 25.6) == pytest.approx(mu, rel=1e-12)
    assert iso.max_relative_speed("chest", 25.6) == pytest.approx(280.0 / math.sqrt(mu * 25000.0), rel=1e-12)
    assert iso.max_relative_speed("chest", 25.6) == pytest.approx(0.5687, abs=5e-4)
    # docs/safety.md §1.2 table (two decimals): transient and quasi-static speeds.
    spec = {
        "abdomen": (0.71, 0.35),
        "upper_arm": (1.11, 0.56),
        "lower_arm": (1.22, 0.61),
        "hand": (1.35, 0.68),
        "thigh": (0.60, 0.30),
        "lower_leg": (0.32, 0.16),
    }
    for region, (v_tr, v_qs) in spec.items():
        assert iso.max_relative_speed(region) == pytest.approx(v_tr, abs=0.006), region
        assert iso.max_relative_speed(region, contact="quasi_static") == pytest.approx(v_qs, abs=0.006), region
    assert iso.max_relative_speed("face", contact="quasi_static") == pytest.approx(0.13, abs=0.006)
    # A 1 kg payload lowers the speeds by about 3 % (docs/safety.md §1.2).
    drop = 1.0 - iso.max_relative_speed("chest", 25.6, 1.0) / iso.max_relative_speed("chest", 25.6)
    assert 0.01 < drop < 0.05


def test_pressure_governs_for_a_small_contact_area():
    # Hand, 1 cm^2: p_min,transient = 380 N/cm^2 -> 380 N > 280 N: the force still governs.
    v_force = iso.max_relative_speed("hand")
    assert iso.max_relative_speed("hand", contact_area=1e-4) == pytest.approx(v_force)
    # 0.5 cm^2 -> 190 N < 280 N: the pressure governs.
    mu, k = iso.reduced_mass("hand", 25.6), 75000.0
    assert iso.max_relative_speed("hand", contact_area=0.5e-4) == pytest.approx(190.0 / math.sqrt(mu * k))


@pytest.mark.parametrize(
    "call",
    [
        lambda: iso.limits("elbowish"),
        lambda: iso.effective_mass("tail"),
        lambda: BodyRegion.parse(3),
        lambda: iso.max_relative_speed("chest", robot_moving_mass=0.0),
        lambda: iso.max_relative_speed("chest", payload=-1.0),
        lambda: iso.max_relative_speed("chest", contact="glancing"),
        lambda: iso.max_relative_speed("chest", contact_area=-1.0),
    ],
)
def test_bad_input_raises_config_error(call):
    with pytest.raises(ConfigError) as exc:
        call()
    assert isinstance(exc.value, PliantError) and "expected" in str(exc.value)


def test_aliases():
    assert BodyRegion.parse("Hands") is BodyRegion.HAND
    assert BodyRegion.parse("back & shoulders") is BodyRegion.BACK_SHOULDERS
    assert BodyRegion.parse("forearm") is BodyRegion.LOWER_ARM
