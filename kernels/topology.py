"""Connectivity of a rod network, shared by every stencil kernel (integer arrays, no units)."""

import warp as wp


@wp.struct
class Topology:
    edge_i: wp.array(dtype=wp.int32)  # first node of each edge
    edge_j: wp.array(dtype=wp.int32)  # second node of each edge
    edge_frame: wp.array(dtype=wp.int32)  # frame carried by each edge
    hinge_a: wp.array(dtype=wp.int32)  # first frame of each hinge
    hinge_b: wp.array(dtype=wp.int32)  # second frame of each hinge
    node_copy: wp.array(dtype=wp.int32)  # the copy of each node, edge and hinge (``Model``)
    edge_copy: wp.array(dtype=wp.int32)
    hinge_copy: wp.array(dtype=wp.int32)
