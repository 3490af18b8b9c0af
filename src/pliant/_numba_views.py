"""C-ordered 2-D and 3-D views of a contiguous 1-D float64 array inside numba code, without ``reshape``'s cost.

numba's ``reshape`` calls a runtime helper (``numba_attempt_nocopy_reshape``) for every view, ~21 ns each; the fused
control tick builds ~20 shaped views of its arena per call (docs/decisions.md, "Views without reshape"). These
intrinsics build the array struct directly: the data pointer and owner of ``flat``, the given shape, C strides.

They do not check the size: the caller guarantees ``rows * cols (* depth) <= flat.size`` (the arena's table is built
and checked in Python, :func:`pliant.control._arena.build_arena`). Private module.
"""

from __future__ import annotations

from typing import Any

from numba import types
from numba.core import cgutils
from numba.core.imputils import impl_ret_borrowed
from numba.extending import intrinsic
from numba.np.arrayobj import make_array, populate_array


def _view_codegen(ndim: int) -> Any:
    def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
        flat_type, *dim_types = signature.args
        flat = make_array(flat_type)(context, builder, args[0])
        dims = [context.cast(builder, a, t, types.intp) for a, t in zip(args[1:], dim_types, strict=True)]
        itemsize = flat.itemsize
        strides = [itemsize]
        for d in reversed(dims[1:]):  # C order: the last axis is the fastest
            strides.insert(0, builder.mul(strides[0], d))
        out = make_array(signature.return_type)(context, builder)
        populate_array(
            out,
            data=flat.data,
            shape=cgutils.pack_array(builder, dims),
            strides=cgutils.pack_array(builder, strides),
            itemsize=itemsize,
            meminfo=flat.meminfo,
            parent=flat.parent,
        )
        return impl_ret_borrowed(context, builder, signature.return_type, out._getvalue())

    return codegen


def _check(flat: Any) -> None:
    if not (isinstance(flat, types.Array) and flat.ndim == 1 and flat.layout == "C"):
        raise TypeError(f"expected a C-contiguous 1-D array, got {flat}")


def _view2d(typingctx: Any, flat: Any, rows: Any, cols: Any) -> Any:
    """``view2d(flat, rows, cols)``: ``flat[:rows * cols].reshape((rows, cols))`` (a view, unchecked)."""
    _check(flat)
    return types.Array(flat.dtype, 2, "C", readonly=not flat.mutable)(flat, rows, cols), _view_codegen(2)


def _view3d(typingctx: Any, flat: Any, a: Any, b: Any, c: Any) -> Any:
    """``view3d(flat, a, b, c)``: ``flat[:a * b * c].reshape((a, b, c))`` (a view, unchecked)."""
    _check(flat)
    return types.Array(flat.dtype, 3, "C", readonly=not flat.mutable)(flat, a, b, c), _view_codegen(3)


# typed as Any: what numba code calls is the intrinsic without its typing context
view2d: Any = intrinsic(_view2d)
view3d: Any = intrinsic(_view3d)
