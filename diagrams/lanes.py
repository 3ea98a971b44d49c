"""Lane views: the kernels of one lane run on a block of lanes laid out for the vector units.

The fast engine steps ``LANE_BLOCK`` lanes of a law together (MODEL.md S10). All that the
lanes of a block read and write in a step sits in one flat array, in regions: a lane
region holds component ``i`` of lane ``l`` at ``offset + i * LANE_BLOCK + l``, so one
component of the block's lanes is one contiguous run of memory (structure of arrays); a
uniform region holds what every lane reads alike (the reference, the gains, ``F``) once.

A kernel is written for one lane on plain arrays: ``x[i]``, ``x[a:b]``, ``M[i, j]``,
``M[i]``, ``x.shape``. A lane view answers these for one lane of a block: element ``i`` is
``data[offset + i * stride]`` (``stride`` is ``LANE_BLOCK`` in a lane region, 1 in a
uniform one), element ``(i, j)`` of a matrix view ``data[offset + (i * cols + j) *
stride]``. The engine calls the very same kernels with lane views inside a loop over the
block's lanes; once LLVM has inlined them, every address is ``base + constant + l`` and its
loop vectoriser runs the loop body on several lanes per instruction. Each lane computes
exactly the operations, in exactly the order, of the scalar kernel (no fast-math): the
results are bit for bit the same.
"""

from __future__ import annotations

import operator

from numba import types
from numba.core import cgutils
from numba.extending import intrinsic, models, overload, overload_attribute, register_model

__all__ = ["vector_doubles", "LANE_BLOCK", "LaneViewType", "lane_vector", "lane_matrix",
           "uniform_vector", "uniform_matrix"]



def vector_doubles() -> int:
    """Doubles per vector register of this CPU as LLVM compiles for it: 8 with AVX-512,
    else 4 (AVX2; narrower vectors run a block in several instructions)."""
    import llvmlite.binding as llvm

    return 8 if llvm.get_host_cpu_features().get("avx512f", False) else 4


#: lanes per block: one vector of doubles (8 with AVX-512, 4 with AVX2). A block's lane
#: regions (about 22 KiB at 8 lanes) then stay in a core's L1 data cache through the step;
#: wider blocks step slower per lane: 32 lanes (89 KiB) spill to L2 and step 1.6-2x slower
#: on an AVX-512 CPU, 8 lanes on an AVX2 CPU step 12-18 % slower than 4
LANE_BLOCK = vector_doubles()


class LaneViewType(types.Type):
    """numba type of a lane view: its element type and dimensions (1 or 2)."""

    def __init__(self, dtype: types.Type, ndim: int):
        self.dtype, self.ndim = dtype, int(ndim)
        super().__init__(name=f"LaneView({dtype}, {self.ndim}d)")


@register_model(LaneViewType)
class _LaneViewModel(models.StructModel):
    def __init__(self, dmm, fe_type):
        super().__init__(dmm, fe_type, [("data", types.CPointer(fe_type.dtype)),
                                        ("offset", types.intp), ("rows", types.intp),
                                        ("cols", types.intp), ("stride", types.intp)])


@intrinsic
def _make(typingctx, data, offset, rows, cols, stride, ndim):
    """A view of ``data`` (a C array, or a view's pointer) from element ``offset``."""
    if not isinstance(ndim, types.IntegerLiteral):
        return None
    sig = LaneViewType(data.dtype, ndim.literal_value)(data, offset, rows, cols, stride, ndim)

    def codegen(context, builder, signature, args):
        view = cgutils.create_struct_proxy(signature.return_type)(context, builder)
        if isinstance(signature.args[0], types.Array):
            view.data = context.make_array(signature.args[0])(context, builder, args[0]).data
        else:
            view.data = args[0]
        view.offset, view.rows, view.cols, view.stride = args[1:5]
        return view._getvalue()

    return sig, codegen


def _field(name: str):
    @intrinsic
    def get(typingctx, view):
        def codegen(context, builder, signature, args):
            proxy = cgutils.create_struct_proxy(signature.args[0])(context, builder, args[0])
            return getattr(proxy, name)

        kind = types.CPointer(view.dtype) if name == "data" else types.intp
        return kind(view), codegen

    return get


_data, _offset, _rows, _cols, _stride = (_field(n)
                                         for n in ("data", "offset", "rows", "cols", "stride"))


@intrinsic
def _load(typingctx, pointer, index):
    def codegen(context, builder, signature, args):
        return builder.load(builder.gep(args[0], [args[1]]))

    return pointer.dtype(pointer, index), codegen


@intrinsic
def _store(typingctx, pointer, index, value):
    def codegen(context, builder, signature, args):
        item = context.cast(builder, args[2], signature.args[2], signature.args[0].dtype)
        builder.store(item, builder.gep(args[0], [args[1]]))

    return types.void(pointer, index, value), codegen


def lane_vector(block, offset, n):
    """Vector view of ``n`` components of one lane in a lane region (compiled code only):
    element ``i`` is ``block[offset + i * LANE_BLOCK]``; ``offset`` is the region's start
    plus the lane."""
    raise NotImplementedError("lane views are for compiled code")


def lane_matrix(block, offset, rows, cols):
    """(rows, cols) view of one lane in a lane region, row-major (compiled code only)."""
    raise NotImplementedError("lane views are for compiled code")


def uniform_vector(block, offset, n):
    """Vector view of ``n`` numbers every lane reads alike: ``block[offset + i]``."""
    raise NotImplementedError("lane views are for compiled code")


def uniform_matrix(block, offset, rows, cols):
    """(rows, cols) row-major view of numbers every lane reads alike."""
    raise NotImplementedError("lane views are for compiled code")


def _is_block(block):
    return isinstance(block, types.Array) and block.layout == "C" and block.ndim == 1


@overload(lane_vector)
def _lane_vector(block, offset, n):
    if _is_block(block):
        return lambda block, offset, n: _make(block, offset, n, 0, LANE_BLOCK, 1)
    return None


@overload(lane_matrix)
def _lane_matrix(block, offset, rows, cols):
    if _is_block(block):
        return lambda block, offset, rows, cols: _make(block, offset, rows, cols, LANE_BLOCK, 2)
    return None


@overload(uniform_vector)
def _uniform_vector(block, offset, n):
    if _is_block(block):
        return lambda block, offset, n: _make(block, offset, n, 0, 1, 1)
    return None


@overload(uniform_matrix)
def _uniform_matrix(block, offset, rows, cols):
    if _is_block(block):
        return lambda block, offset, rows, cols: _make(block, offset, rows, cols, 1, 2)
    return None


@overload_attribute(LaneViewType, "shape")
def _shape(view):
    if view.ndim == 1:
        return lambda view: (_rows(view),)
    return lambda view: (_rows(view), _cols(view))


@overload(len)
def _len(view):
    if isinstance(view, LaneViewType):
        return lambda view: _rows(view)
    return None


@overload(operator.getitem)
def _getitem(view, index):
    if not isinstance(view, LaneViewType):
        return None
    if view.ndim == 1 and isinstance(index, types.Integer):
        return lambda view, index: _load(_data(view), _offset(view) + index * _stride(view))
    if view.ndim == 1 and isinstance(index, types.SliceType) and not index.has_step:
        def sliced(view, index):
            # x[a:b] of a kernel: a view of the components a .. b-1 (b clipped as numpy does)
            stop = min(index.stop, _rows(view))
            return _make(_data(view), _offset(view) + index.start * _stride(view),
                         stop - index.start, 0, _stride(view), 1)
        return sliced
    if view.ndim == 2 and isinstance(index, types.Integer):
        return lambda view, index: _make(_data(view),
                                         _offset(view) + index * _cols(view) * _stride(view),
                                         _cols(view), 0, _stride(view), 1)
    if (view.ndim == 2 and isinstance(index, types.BaseTuple) and len(index) == 2
            and isinstance(index[0], types.Integer)):
        if isinstance(index[1], types.Integer):
            return lambda view, index: _load(
                _data(view), _offset(view) + (index[0] * _cols(view) + index[1]) * _stride(view))
        if isinstance(index[1], types.SliceType) and not index[1].has_step:
            return lambda view, index: view[index[0]][index[1]]  # M[i, a:b]
    return None


@overload(operator.setitem)
def _setitem(view, index, value):
    if not isinstance(view, LaneViewType):
        return None
    if view.ndim == 1 and isinstance(index, types.Integer):
        def store(view, index, value):
            _store(_data(view), _offset(view) + index * _stride(view), value)
        return store
    if view.ndim == 2 and isinstance(index, types.BaseTuple) and len(index) == 2:
        def matrix_store(view, index, value):
            _store(_data(view),
                   _offset(view) + (index[0] * _cols(view) + index[1]) * _stride(view), value)
        return matrix_store
    return None
