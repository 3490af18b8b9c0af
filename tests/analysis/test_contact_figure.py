"""The contact figure: a chattering contact as one episode, its quasi-static part, the peak and the steady force."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
import pytest

from pliant.analysis import figures as fg
from pliant.analysis.contact import contact_forces
from pliant.sim.log import RunLog

DT = 0.001


@pytest.fixture
def chatter_log() -> RunLog:
    """1.2 s of a 10 N contact that bounces off every other 10 ms, after a 60 N impact."""
    t = np.arange(0.0, 3.0, DT)
    f = np.where((t >= 1.0) & (t < 2.2) & (((t - 1.0) % 0.02) < 0.01), 10.0, 0.0)
    f[(t >= 1.0) & (t < 1.005)] = 60.0
    log = RunLog.allocate(len(t), {"contact_force": (1,)})
    log.length = len(t)
    log.channels["t"][:] = t
    log.channels["contact_force"][:, 0] = f
    log.meta.update(scenario="chatter", tau0=1.0, contact_bodies=["wrist"], contact_regions=["hand"])
    yield log
    plt.close("all")


def test_the_figure_shows_one_episode_its_peak_and_its_steady_force(chatter_log):
    c = contact_forces(chatter_log)[0]
    assert c.peak == pytest.approx(60.0) and c.steady == pytest.approx(10.0)
    assert c.episodes is not None and len(c.episodes) == 1
    ax = fg.fig_contact_force(chatter_log).axes[0]
    labels = [h.get_label() for h in ax.get_legend().legend_handles]
    assert "contact episode" in labels and "quasi-static" in labels
    assert "peak 60 N" in labels and "steady 10 N" in labels
    assert len(ax.patches) == 2  # one episode and its quasi-static part, not 60 bounces
