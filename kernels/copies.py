"""Masked per-copy copies of a batch's arrays, on the device (``State.assign_copies``).

Entry i of ``dst`` takes ``src[i]`` where its copy (``copy_of[i]``) is flagged in ``mask`` (int32,
one per copy) and keeps its own value elsewhere: a plain copy, no arithmetic, so the values are bit
for bit those of the source whatever the device. One generic kernel (Warp's overloads by the
arrays' element type: vectors of node or frame velocities, quaternions), compiled for the types a
scene launches it with.
"""

from typing import Any

import warp as wp


@wp.kernel(enable_backward=False)
def copy_where(src: wp.array(dtype=Any), copy_of: wp.array(dtype=wp.int32), mask: wp.array(dtype=wp.int32),
               dst: wp.array(dtype=Any)):
    i = wp.tid()
    if mask[copy_of[i]] != 0:
        dst[i] = src[i]
