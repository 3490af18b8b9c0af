"""One control tick written into a run log's rows, with the log's channel arrays bound once per run.

:func:`pliant.sim.loop.record_tick` looks every channel up by name in the log's dict: 26 lookups and 26
numpy row writes (~0.25 us each), fine for one tick. :class:`TickRecorder` holds the arrays in tuples made once and
writes fewer rows per tick:

* the output's vectors that are views of one buffer (the fused controller's, reused every tick) as one span
  into a block of rows (:class:`~pliant.sim.span_rows.SpanRows`), copied into their channels every block;
* a *frozen* source (read-only, owning its data: the loop's "no push", a fixed goal) that is the same object
  as in the previous tick not at all: its rows are filled in one slice write when it changes.

:meth:`TickRecorder.flush` writes what is still held; the log then holds the same values, bit for bit, as
writing every row of every channel.
"""

from __future__ import annotations

from operator import attrgetter, is_

import numpy as np

from pliant._types import FloatArray
from pliant.control.output import ControlOutput
from pliant.control.state import RobotState
from pliant.sim.log import RunLog
from pliant.sim.span_rows import SpanRows

#: The channels of the output's vectors that a span may cover (:mod:`pliant.sim.span_rows`): of the output, its
#: reference and its avoidance signal, in that order.
_OUT_VECTORS = ("tau_cmd", "tau_task", "tau_null", "p", "Q", "e_p", "e_o")
_REF_VECTORS = ("y", "dy", "Q_d")
_SIG_VECTORS = ("capsule_min_distance", "dq_obs", "v_obs")
#: The other channels one tick writes, in the order of ``TickRecorder._arrays``.
_OTHERS = ("t", "q", "dq", "tau_gravity", "time_scale", "phase", "flags", "dmp_index", "m", "d_min", "dropped")
#: Every channel :class:`TickRecorder` writes.
TICK_CHANNELS = (*_OUT_VECTORS, *_REF_VECTORS, *_SIG_VECTORS, *_OTHERS, "goal", "push_force")

#: Ticks in a row whose sources are not the plan's before the span is planned anew (from the tick's sources).
REPLAN_AFTER = 8

_out_vectors = attrgetter(*_OUT_VECTORS)
_ref_vectors = attrgetter(*_REF_VECTORS)
_sig_vectors = attrgetter(*_SIG_VECTORS)


def frozen(a: object) -> bool:
    """Whether ``a`` is an ndarray that is read-only and owns its data (as :meth:`MuJoCoPlant.push_flange` tells a
    held force); a list or tuple (a user's world may return one) is written each tick."""
    return isinstance(a, np.ndarray) and a.base is None and not a.flags.writeable


class _Held:
    """A channel whose frozen source is written lazily: the rows ``start`` .. the last tick hold ``source``."""

    __slots__ = ("array", "source", "start")

    def __init__(self, array: FloatArray) -> None:
        self.array = array
        self.source: FloatArray | None = None  # the frozen array held, or None (the last row was written)
        self.start = 0  # the first row not yet written that holds ``source``

    def put(self, i: int, value: FloatArray) -> None:
        """Row ``i`` is ``value`` (called only when ``value`` is not the held source)."""
        self.fill(i)
        if frozen(value):  # nothing can write it: hold it
            self.source, self.start = value, i
        else:
            self.array[i] = value

    def fill(self, end: int) -> None:
        """Write the held source into its rows before ``end`` and hold nothing."""
        if self.source is not None:
            self.array[self.start : end] = self.source
            self.source = None


class TickRecorder:
    """Writes control ticks into ``log`` (allocated for the run's ticks, with every name of :data:`TICK_CHANNELS`).
    Call :meth:`flush` after the last tick.

    Args:
        log: The run's log.
        spans: Copy the sources that are views of one buffer as one span (:class:`SpanRows`); False: write each.
    """

    def __init__(self, log: RunLog, spans: bool = True) -> None:
        self._log = log
        c = log.channels
        self._arrays = tuple(c[name] for name in _OTHERS)
        self._vectors = tuple(c[name] for name in (*_OUT_VECTORS, *_REF_VECTORS, *_SIG_VECTORS))
        self._goal, self._push = _Held(c["goal"]), _Held(c["push_force"])
        self._span: SpanRows | None = None
        self._misses = REPLAN_AFTER if spans else -(2**62)  # the first tick plans the span
        # a plan that never matched (a staged controller: new arrays each tick) waits twice as long for the next one
        self._replan_after, self._hits = REPLAN_AFTER, 1  # (no plan yet: nothing to back off from)

    def record(self, i: int, out: ControlOutput, state: RobotState, push: FloatArray) -> None:
        """Write control tick ``i`` (what :func:`pliant.sim.loop.record_tick` writes) and set the length to ``i + 1``.

        Args:
            i: Tick index (ticks in order: 0, 1, ...).
            out: What the controller returned.
            state: The measured state the controller was given (``q``, ``dq`` are logged from it).
            push: The force that pushed the flange during the period [N].
        """
        t, q, dq, tau_g, ts, ph, fl, di, m, d, dr = self._arrays
        ref, sig = out.reference, out.avoidance
        vectors = _out_vectors(out) + _ref_vectors(ref) + (_sig_vectors(sig) if sig is not None else ())
        span = self._span
        if (
            sig is not None
            and span is not None
            and all(map(is_, vectors if span.pick is None else span.pick(vectors), span.sources))
        ):  # the plan's own arrays
            span.put(i)
            self._misses = 0
            self._hits += 1
            for k in span.others:
                self._vectors[k][i] = vectors[k]
        else:
            # without a signal only the output's and the reference's (the signal's channels stay as they are)
            for channel, value in zip(self._vectors, vectors, strict=False):
                channel[i] = value
            self._misses += 1
            if self._misses >= self._replan_after and sig is not None:
                self._replan(vectors)
        t[i] = out.t
        q[i] = state.q
        dq[i] = state.dq
        tau_g[i] = out.tau_gravity
        ts[i] = ref.time_scale
        ph[i] = ref.x
        fl[i] = out.flags
        di[i] = out.dmp_index
        goal, held = out.goal, self._goal
        if goal is not held.source:
            held.put(i, goal)
        held = self._push
        if push is not held.source:
            held.put(i, push)
        if sig is not None:
            m[i] = sig.m
            d[i] = sig.d_min
            dr[i] = sig.dropped
        self._log.length = i + 1

    def _replan(self, vectors: tuple[FloatArray, ...]) -> None:
        """A span for this tick's sources (their values are written already), the old one's rows flushed."""
        if self._span is not None:
            self._span.flush()
        # a plan (or no span at all) that never matched: wait twice as long before the next
        self._replan_after = REPLAN_AFTER if self._hits else min(2 * self._replan_after, 1 << 20)
        self._span = SpanRows.plan(vectors, self._vectors)
        self._misses = self._hits = 0

    def flush(self) -> None:
        """Fill the rows of the held sources and the span's block up to the log's length (after the last tick; more
        ticks may follow)."""
        n = self._log.length
        for held in (self._goal, self._push):
            if held.source is not None:  # still held for the ticks after n
                held.array[held.start : n] = held.source
                held.start = n
        if self._span is not None:
            self._span.flush()
