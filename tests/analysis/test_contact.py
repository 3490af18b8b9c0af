"""Contact episodes (analysis.contact): a hysteresis threshold and a minimum gap make a chattering contact one
episode, and the steady force is the median over the episode's quasi-static part on the ticks the body is touched."""

from __future__ import annotations

import numpy as np
import pytest

from pliant.analysis.contact import (
    CONTACT_THRESHOLD,
    MIN_GAP,
    RELEASE_THRESHOLD,
    TRANSIENT_WINDOW,
    force_episodes,
    steady_force,
)
from pliant.errors import ConfigError

DT = 0.001
T = np.arange(0.0, 4.0, DT)


def _chatter(start: float = 1.0, length: float = 1.0, level: float = 10.0, period: float = 0.02) -> np.ndarray:
    """A contact of ``level`` [N] for ``length`` [s] that bounces off for half of every ``period`` [s] (as S4's
    wrist did on the v1 contact: hundreds of 1-N episodes)."""
    inside = (start <= T) & (start + length > T)
    touching = ((T - start) % period) < 0.5 * period
    return np.where(inside & touching, level, 0.0)


def test_a_chattering_contact_is_one_episode_with_its_steady_force():
    f = _chatter()
    spans = force_episodes(f, T)
    assert len(spans) == 1
    s, e = spans[0]
    assert T[s] == pytest.approx(1.0) and T[e - 1] == pytest.approx(2.0, abs=0.02)
    # the quasi-static part (after 0.5 s) on the touched ticks: the 10 N level, not the 0 N of the gaps
    assert steady_force(f, T) == pytest.approx(10.0)


def test_hysteresis_keeps_a_force_wavering_around_the_threshold_in_one_episode():
    """Between the off (0.5 N) and on (1 N) thresholds the episode goes on; it ends below 0.5 N."""
    f = np.where((T > 1.0) & (T < 3.0), 1.0 + 0.4 * np.sin(2 * np.pi * 7.0 * T), 0.0)
    assert RELEASE_THRESHOLD < 0.6 < CONTACT_THRESHOLD < 1.4
    spans = force_episodes(f, T, min_gap=0.0)  # hysteresis alone
    assert len(spans) == 1
    assert T[spans[0][1] - 1] == pytest.approx(3.0, abs=0.002)


def test_contacts_farther_apart_than_the_gap_are_separate_episodes():
    f = _chatter(0.5, 0.8) + _chatter(0.5 + 0.8 + MIN_GAP + 0.05, 0.8, level=20.0)
    spans = force_episodes(f, T)
    assert len(spans) == 2
    assert steady_force(f, T) == pytest.approx(20.0)  # the largest episode median


def test_a_short_contact_has_no_steady_force():
    f = np.where((T > 1.0) & (T < 1.0 + 0.8 * TRANSIENT_WINDOW), 50.0, 0.0)
    assert len(force_episodes(f, T)) == 1 and steady_force(f, T) is None


def test_bad_thresholds_are_rejected():
    with pytest.raises(ConfigError, match="f_off"):
        force_episodes(_chatter(), T, f_on=1.0, f_off=2.0)
