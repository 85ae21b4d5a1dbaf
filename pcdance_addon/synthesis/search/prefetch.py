# SPDX-License-Identifier: GPL-3.0-or-later
"""A memory prefetch hint for numba kernels (LLVM's llvm.prefetch, which numba does not expose).

The search reads each candidate's source record at a random place in an array far larger than any
cache; asking for it a few microseconds ahead overlaps those reads instead of waiting on each in
turn. A hint only: it never changes a result, and a CPU without prefetch ignores it.
"""

from llvmlite import ir
from numba import types
from numba.core import cgutils
from numba.extending import intrinsic


@intrinsic
def prefetch(typingctx, array, index):
    """Hint that ``array.flat[index]`` (of a C-contiguous array) will be read soon."""
    if not isinstance(array, types.Array) or not isinstance(index, types.Integer):
        return None

    def codegen(context, builder, signature, args):
        array_value, flat_index = args
        data = context.make_array(signature.args[0])(context, builder, array_value).data
        byte_pointer = ir.IntType(8).as_pointer()
        i32 = ir.IntType(32)
        hint_type = ir.FunctionType(ir.VoidType(), [byte_pointer, i32, i32, i32])
        hint = cgutils.get_or_insert_function(builder.module, hint_type, "llvm.prefetch")
        address = builder.bitcast(builder.gep(data, [flat_index]), byte_pointer)
        # read (0), keep in every cache level (3), data (1)
        builder.call(hint, [address, ir.Constant(i32, 0), ir.Constant(i32, 3), ir.Constant(i32, 1)])
        return context.get_dummy_value()

    return types.void(array, index), codegen
