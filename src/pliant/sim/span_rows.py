"""Log rows of several channels whose sources are views of one buffer, copied as one span per tick.

A controller that reuses its output records (``Controller(reuse_outputs=True)``, as the closed loop runs it)
hands out the same array objects every tick, most of them views of one output buffer written in place. Writing
each into its log channel is a numpy row write per channel (~0.25 us each); :class:`SpanRows` copies instead the
stretch of the buffer that holds them into a row of a block (one write), and :meth:`SpanRows.flush` copies the
block's columns into the channels. A tick counts only when every source is the same object as when the plan was
made: the span then holds exactly their values, bit for bit.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from operator import itemgetter

import numpy as np

from pliant._types import FloatArray

#: Rows of a block: copied into the channels every CHUNK ticks and by :meth:`SpanRows.flush`.
CHUNK = 1000


def _root(a: np.ndarray) -> np.ndarray:
    """The array that owns ``a``'s memory (the end of its ``base`` chain)."""
    while isinstance(a.base, np.ndarray):
        a = a.base
    return a


def _address(a: np.ndarray) -> int:
    return int(a.__array_interface__["data"][0])


class SpanRows:
    """Rows of ``channels[k]`` for ``k`` in ``members``, copied from one span of their sources' buffer.

    Build it with :meth:`plan`. Attributes: ``members`` (indices of the sources the span covers), ``sources``
    (theirs), ``pick`` (a tick's members of its sources) and ``others`` (the rest: the caller writes them).
    """

    def __init__(
        self,
        sources: tuple[FloatArray, ...],
        channels: Sequence[FloatArray],
        members: tuple[int, ...],
        span: FloatArray,
        columns: tuple[int, ...],
    ) -> None:
        #: The members' sources: a tick counts when its members are these objects (the others may change).
        self.sources = tuple(sources[k] for k in members)
        self.members = members
        self.others = tuple(k for k in range(len(sources)) if k not in members)
        #: The members of a tick's sources (None: all of them).
        self.pick: Callable[[tuple[FloatArray, ...]], tuple[FloatArray, ...]] | None = (
            None if members == tuple(range(len(sources))) else itemgetter(*members)
        )
        self._span = span
        self._decode = tuple((channels[k], c, c + sources[k].size) for k, c in zip(members, columns, strict=True))
        n = len(channels[0]) if channels else 0
        self._length = n
        self._rows = np.empty((min(CHUNK, max(n, 1)), span.shape[0]))
        self._marked = np.zeros(self._rows.shape[0], dtype=bool)  # the block's rows written since the last flush
        self._base = 0  # the log row of the block's first row

    @classmethod
    def plan(cls, sources: tuple[FloatArray, ...], channels: Sequence[FloatArray]) -> SpanRows | None:
        """The span of the largest group (two or more) of ``sources`` that are contiguous float64 vectors in one
        contiguous float64 buffer, each the width of its channel (``channels[k]``: (T, n)); None if there is none."""
        groups: dict[int, list[tuple[int, int]]] = {}
        roots: dict[int, np.ndarray] = {}
        for k, (a, ch) in enumerate(zip(sources, channels, strict=True)):
            if not isinstance(a, np.ndarray) or a.dtype != np.float64 or a.ndim != 1 or not a.flags.c_contiguous:
                continue
            root = _root(a)
            if root.dtype != np.float64 or not root.flags.c_contiguous or ch.shape[1:] != (a.size,):
                continue
            offset, rest = divmod(_address(a) - _address(root), 8)
            if rest or offset < 0 or offset + a.size > root.size:
                continue
            roots[id(root)] = root
            groups.setdefault(id(root), []).append((k, offset))
        best = max(groups.items(), key=lambda g: len(g[1]), default=None)
        if best is None or len(best[1]) < 2:
            return None
        key, group = best
        lo = min(off for _, off in group)
        hi = max(off + sources[k].size for k, off in group)
        span = roots[key].reshape(-1)[lo:hi]
        members = tuple(k for k, _ in group)
        return cls(sources, channels, members, span, tuple(off - lo for _, off in group))

    def put(self, i: int) -> None:
        """Row ``i`` of the members' channels is their sources' values now (the caller checked that the tick's
        members are ``sources``)."""
        j = i - self._base
        if not 0 <= j < self._rows.shape[0]:  # past the block (or before it): start a block at row i
            self.flush()
            self._base, j = i, 0
        self._rows[j] = self._span
        self._marked[j] = True

    def flush(self) -> None:
        """Copy the block's written rows into the channels (after the last tick; more may follow)."""
        rows = np.flatnonzero(self._marked)
        rows = rows[self._base + rows < self._length]
        if rows.size:
            at = self._base + rows
            for channel, a, b in self._decode:
                channel[at] = self._rows[rows, a:b]
        self._marked[:] = False
