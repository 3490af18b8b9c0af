"""TickRecorder writes what writing every channel of every row by name writes, bit for bit, also while a frozen
source (the loop's "no push", a fixed goal) is held over many rows and when it changes."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from pliant.sim.log import CHANNELS, RunLog
from pliant.sim.loop import record_tick
from pliant.sim.tick_record import TICK_CHANNELS, TickRecorder, frozen

N = 12


def _frozen(values: list[float]) -> np.ndarray:
    a = np.array(values)
    a.flags.writeable = False
    return a


def _tick(i: int, goal: np.ndarray, avoidance: bool = True) -> tuple[SimpleNamespace, SimpleNamespace]:
    """A control output and a state with every logged field distinct per tick ``i``."""
    rng = np.random.default_rng(i)

    def v(n: int) -> np.ndarray:
        return rng.standard_normal(n)

    ref = SimpleNamespace(y=v(3), dy=v(3), Q_d=v(4), time_scale=1.0 + i, x=0.5 / (i + 1))
    sig = SimpleNamespace(m=0.1 * i, d_min=0.2 * i, capsule_min_distance=v(6), dq_obs=v(7), v_obs=v(6), dropped=i % 2)
    out = SimpleNamespace(
        t=1e-3 * i, tau_cmd=v(7), tau_gravity=v(7), tau_task=v(7), tau_null=v(7), p=v(3), Q=v(4), e_p=v(3),
        e_o=v(3), flags=i, dmp_index=i // 5, goal=goal, reference=ref, avoidance=sig if avoidance else None,
    )  # fmt: skip
    return out, SimpleNamespace(q=v(7), dq=v(7))


def _by_name(log: RunLog, i: int, out: SimpleNamespace, state: SimpleNamespace, push: np.ndarray) -> None:
    """Every channel of row ``i`` written by name (the loop's record_tick before TickRecorder)."""
    c, ref = log.channels, out.reference
    for name in ("t", "tau_cmd", "tau_gravity", "tau_task", "tau_null", "p", "Q", "e_p", "e_o", "flags", "goal"):
        c[name][i] = getattr(out, name)
    c["dmp_index"][i], c["q"][i], c["dq"][i], c["push_force"][i] = out.dmp_index, state.q, state.dq, push
    c["y"][i], c["dy"][i], c["Q_d"][i], c["time_scale"][i], c["phase"][i] = (
        ref.y, ref.dy, ref.Q_d, ref.time_scale, ref.x
    )  # fmt: skip
    sig = out.avoidance
    if sig is not None:
        for name in ("m", "d_min", "capsule_min_distance", "dq_obs", "v_obs", "dropped"):
            c[name][i] = getattr(sig, name)
    log.length = i + 1


def _sources() -> list[tuple[np.ndarray, np.ndarray]]:
    """(goal, push) per tick: frozen arrays held over rows, replaced, writable ones, and a frozen one again."""
    g1, g2, p1 = _frozen([0.1, 0.2, 0.3]), _frozen([0.4, 0.5, 0.6]), _frozen([0.0, 0.0, 0.0])
    out = []
    for i in range(N):
        goal = g1 if i < 4 or i >= 9 else (g2 if i < 7 else np.array([1.0, 2.0, float(i)]))
        push = p1 if i < 3 or i >= 10 else np.array([float(i), 0.0, -1.0])
        out.append((goal, push))
    return out


def _alloc() -> RunLog:
    return RunLog.allocate(N + 3, {"capsule_min_distance": (6,)})


def _same(a: RunLog, b: RunLog) -> None:
    assert a.length == b.length
    for name in CHANNELS:
        assert np.array_equal(a.channels[name], b.channels[name], equal_nan=True), name


def test_tick_recorder_writes_every_row_as_by_name_writes():
    ref, new = _alloc(), _alloc()
    recorder = TickRecorder(new)
    for i, (goal, push) in enumerate(_sources()):
        out, state = _tick(i, goal, avoidance=i != 5)
        _by_name(ref, i, out, state, push)
        recorder.record(i, out, state, push)  # type: ignore[arg-type]
        if i == 5:
            recorder.flush()  # mid-run (the held sources stay held for the rows after)
    recorder.flush()
    _same(ref, new)
    assert np.isnan(new.channels["goal"][N:]).all()  # rows past the length stay as allocated


def test_record_tick_alone_writes_one_row():
    ref, new = _alloc(), _alloc()
    for i, (goal, push) in enumerate(_sources()):
        out, state = _tick(i, goal)
        _by_name(ref, i, out, state, push)
        record_tick(new, i, out, state, push)  # type: ignore[arg-type]
    _same(ref, new)


def test_only_read_only_arrays_that_own_their_data_are_frozen():
    a = _frozen([1.0, 2.0])
    view = a.view()
    assert frozen(a) and not frozen(view) and not frozen(np.zeros(2))
    assert set(TICK_CHANNELS) | {"goal", "push_force"} == set(CHANNELS)


def _buffered() -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """A buffer and read-only views of it for the 13 vectors a span covers (a fused controller's output)."""
    buf = np.zeros(80)
    ro = buf.view()
    ro.flags.writeable = False
    sizes = {"tau_cmd": 7, "tau_task": 7, "tau_null": 7, "p": 3, "Q": 4, "e_p": 3, "e_o": 3, "y": 3, "dy": 3}
    sizes |= {"Q_d": 4, "capsule_min_distance": 6, "dq_obs": 7, "v_obs": 6}
    views, at = {}, 1  # from an offset into the buffer, as the fused tick's output views are
    for name, n in sizes.items():
        views[name] = ro[at : at + n]
        at += n + 1  # a gap: the span covers it and leaves it out
    return buf, views


def test_a_span_of_one_buffer_writes_what_by_name_writes(monkeypatch):
    """Sources that are views of one buffer written in place each tick, across blocks of 5 rows; some ticks
    replace a source, have no signal or keep replacing one (a new plan after REPLAN_AFTER ticks)."""
    from pliant.sim import span_rows, tick_record

    monkeypatch.setattr(span_rows, "CHUNK", 5)
    rng = np.random.default_rng(0)
    buf, v = _buffered()
    n = 40
    ref, new = RunLog.allocate(n, {"capsule_min_distance": (6,)}), RunLog.allocate(n, {"capsule_min_distance": (6,)})
    recorder = TickRecorder(new)
    plans = []
    plan = span_rows.SpanRows.plan
    monkeypatch.setattr(span_rows.SpanRows, "plan", lambda *a: plans.append(1) or plan(*a))
    for i in range(n):
        buf[:] = rng.standard_normal(buf.size)
        out, state = _tick(i, _frozen([0.1, 0.2, 0.3]), avoidance=i != 12)
        for name in ("tau_cmd", "tau_task", "tau_null", "p", "Q", "e_p", "e_o"):
            setattr(out, name, v[name])
        for name in ("y", "dy", "Q_d"):
            setattr(out.reference, name, v[name])
        if out.avoidance is not None:
            for name in ("capsule_min_distance", "dq_obs", "v_obs"):
                setattr(out.avoidance, name, v[name])
        if i in (7, 8) or 20 <= i < 20 + tick_record.REPLAN_AFTER + 3:
            out.tau_cmd = rng.standard_normal(7)  # a tick's own array (a shaped torque): written on its own
        _by_name(ref, i, out, state, np.zeros(3))
        recorder.record(i, out, state, np.zeros(3))  # type: ignore[arg-type]
    recorder.flush()
    _same(ref, new)
    assert len(plans) == 2  # the first tick's, and one after REPLAN_AFTER ticks of a replaced tau_cmd
    assert recorder._span is not None and recorder._span.members == (*range(1, 13),)  # tau_cmd: its own array


def test_a_plan_takes_the_largest_group_of_contiguous_float_views():
    from pliant.sim.span_rows import SpanRows

    a, b = np.zeros(20), np.zeros(20)
    channels = [np.zeros((4, 3)), np.zeros((4, 3)), np.zeros((4, 3)), np.zeros((4, 2)), np.zeros((4, 3))]
    sources = (a[2:5], b[0:3], a[10:13], a[15:17], a[0:6:2])  # the last is strided: no column span
    span = SpanRows.plan(sources, channels)
    assert span is not None and span.members == (0, 2, 3) and span.others == (1, 4)
    assert SpanRows.plan((a[0:3], b[0:3]), channels[:2]) is None  # no group of two
    assert SpanRows.plan((a[0:3], a[3:6].astype(np.float32)), channels[:2]) is None  # float32: not a float64 view
    assert SpanRows.plan((a[0:3], a[3:5]), channels[:2]) is None  # a width that is not its channel's


def test_a_list_source_is_not_frozen_and_a_copy_source_is():
    assert not frozen([0.0, 0.0, 5.0]) and not frozen((0.0, 0.0, 5.0))
    a = np.zeros(3)
    a.flags.writeable = False
    assert frozen(a) and not frozen(a[:2])  # a view does not own its data


def test_a_plan_that_never_matches_is_retried_ever_less_often(monkeypatch):
    """A staged controller hands out new arrays every tick: a span planned from them never matches again, and the
    next plans come after 8, 16, 32, ... ticks instead of every 8 (each plan allocates a block)."""
    from pliant.sim import tick_record

    plans = []
    real_plan = tick_record.SpanRows.plan

    def counting(*args, **kwargs):
        plans.append(1)
        return real_plan(*args, **kwargs)

    monkeypatch.setattr(tick_record.SpanRows, "plan", staticmethod(counting))
    n = 500
    log = RunLog.allocate(n, {"capsule_min_distance": (6,)})
    recorder = TickRecorder(log)
    goal = _frozen([0.1, 0.2, 0.3])
    for i in range(n):
        buf = np.random.default_rng(i).standard_normal(64)  # one new buffer per tick: views of it, never again
        out, state = _tick(i, goal)
        out.tau_cmd, out.tau_task = buf[0:7], buf[7:14]
        recorder.record(i, out, state, np.zeros(3))
    recorder.flush()
    assert len(plans) <= 7  # 1 + after 8, 16, 32, 64, 128, 256 ticks (62 at a fixed 8)
