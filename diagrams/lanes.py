"""Lane views: a block of lanes laid out for the vector units (MODEL.md S10).

The fast engine steps the plant of ``LANE_BLOCK`` lanes together. Their plant state,
inputs and scratch sit in flat block arrays, component-major: component ``i`` of lane
``l`` at ``i * LANE_BLOCK + l``, so one component of the block's lanes is one contiguous
run of memory (structure of arrays).

A kernel is written for one lane on plain arrays: ``x[i]``, ``x[a:b]``, ``M[i, j]``,
``work[r]``. A lane view answers these for one lane of a block, with the block as a
compile-time stride: ``view[i]`` is ``data[offset + i * LANE_BLOCK]``. The engine calls the
very same kernel (``blocks.plant.plant_step``) with lane views inside a loop over the
block's lanes; numba inlines the kernel into that loop, every address becomes
``base + (const + l)``, and LLVM's loop vectoriser runs the loop body on several lanes per
instruction. Each lane computes exactly the operations, in exactly the order, of the
scalar kernel (no fast-math): the results are bit for bit the same.

LLVM vectorises the loop behind run-time overlap checks between the block's arrays, made
once per loop entry; its default budget for them is too small for the plant's RK4 step, so
importing this module raises it (``VECTORISER_OPTIONS``). The options only let LLVM
vectorise more loops; they change no result.
"""

from __future__ import annotations

import operator

import llvmlite.binding as llvm
from numba import types
from numba.core import cgutils
from numba.extending import intrinsic, models, overload, register_model

#: lanes per block: 16 or more, or LLVM will not pay for run-time checks on the lane loop
LANE_BLOCK = 16

#: LLVM options set on import: the budget of run-time overlap checks of the vectoriser
VECTORISER_OPTIONS = ("-runtime-memory-check-threshold=100000",
                      "-memory-check-merge-threshold=100000")
for _option in VECTORISER_OPTIONS:
    llvm.set_option("indindo", _option)


class LaneViewType(types.Type):
    """numba type of a lane view: its element type and, for a 2-D view, its row length."""

    def __init__(self, dtype: types.Type, cols: int):
        self.dtype, self.cols = dtype, int(cols)
        super().__init__(name=f"LaneView({dtype}, cols={self.cols}, block={LANE_BLOCK})")


@register_model(LaneViewType)
class _LaneViewModel(models.StructModel):
    def __init__(self, dmm, fe_type):
        super().__init__(dmm, fe_type, [("data", types.CPointer(fe_type.dtype)),
                                        ("offset", types.intp)])


@intrinsic
def _make(typingctx, data, offset, cols):
    """A view from element ``offset`` of ``data`` (a C array, or a view's pointer)."""
    if not isinstance(cols, types.IntegerLiteral):
        return None
    sig = LaneViewType(data.dtype, cols.literal_value)(data, offset, cols)

    def codegen(context, builder, signature, args):
        view = cgutils.create_struct_proxy(signature.return_type)(context, builder)
        if isinstance(signature.args[0], types.Array):
            view.data = context.make_array(signature.args[0])(context, builder, args[0]).data
        else:
            view.data = args[0]
        view.offset = args[1]
        return view._getvalue()

    return sig, codegen


@intrinsic
def _data(typingctx, view):
    def codegen(context, builder, signature, args):
        return cgutils.create_struct_proxy(signature.args[0])(context, builder, args[0]).data

    return types.CPointer(view.dtype)(view), codegen


@intrinsic
def _offset(typingctx, view):
    def codegen(context, builder, signature, args):
        return cgutils.create_struct_proxy(signature.args[0])(context, builder, args[0]).offset

    return types.intp(view), codegen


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


def lane_view(block, lane, cols=0):
    """View of lane ``lane`` of the flat block array ``block`` (compiled code only).

    ``cols`` : a literal int, 0 for a vector, else the row length of a 2-D view
    (``view[i, j]``, ``view[i]``).
    """
    raise NotImplementedError("lane_view is for compiled code")


@overload(lane_view)
def _lane_view(block, lane, cols=0):
    if isinstance(block, types.Array) and block.layout == "C" and block.ndim == 1:
        return lambda block, lane, cols=0: _make(block, lane, cols)
    return None


@overload(operator.getitem)
def _getitem(view, index):
    if not isinstance(view, LaneViewType):
        return None
    B, C = LANE_BLOCK, view.cols
    if C == 0 and isinstance(index, types.Integer):
        return lambda view, index: _load(_data(view), _offset(view) + index * B)
    if C == 0 and isinstance(index, types.SliceType):
        return lambda view, index: _make(_data(view), _offset(view) + index.start * B, 0)
    if C > 0 and isinstance(index, types.Integer):
        return lambda view, index: _make(_data(view), _offset(view) + index * C * B, 0)
    if C > 0 and isinstance(index, types.BaseTuple) and len(index) == 2:
        return lambda view, index: _load(_data(view),
                                         _offset(view) + (index[0] * C + index[1]) * B)
    return None


@overload(operator.setitem)
def _setitem(view, index, value):
    if not isinstance(view, LaneViewType):
        return None
    B, C = LANE_BLOCK, view.cols
    if C == 0 and isinstance(index, types.Integer):
        return lambda view, index, value: _store(_data(view), _offset(view) + index * B, value)
    if C > 0 and isinstance(index, types.BaseTuple) and len(index) == 2:
        def matrix_store(view, index, value):
            _store(_data(view), _offset(view) + (index[0] * C + index[1]) * B, value)
        return matrix_store
    return None
