"""Explicit dynamic-relaxation kernels: kinetic damping, viscous damping, FIRE 2.0.

Pseudo-dynamics  M a = f(x) with fictitious 3x3 masses per node and frame (``kernels.masses``:
block Jacobi or Underwood's scalar Gershgorin masses), bounded so that dt * omega_max <=
2/sqrt(safety) and the central-difference step is stable at dt = 1. The steps use M^-1 g, the
reductions the mass-weighted norms v.M v and g.M^-1 g.

One thread per node (threads < n_nodes) and per frame (the rest). Per-copy reductions
(kinetic energy, residual, Rayleigh quotients, power) go to ring slots ``[4, n_copies]``:
iteration ``slot`` writes slot, reads the two completed slots before it and clears the next, so an
iteration needs no host synchronization. Decisions that need a completed reduction (a
kinetic-energy peak, the damping coefficient) lag by one iteration. What is the same for all DOFs of
a copy is decided once per copy and iteration, before the step (``copy_start``, one thread per
copy): whether the copy moves, stops or stays (``copy_status``) and the viscous step's damping
factors; the stepping kernels read them.

Each method's step of one DOF is one function (``kinetic_dof``, ``viscous_dof``, ``fire_dof``:
FIRE's measures, its move is ``fire_update``), launched over ``ids``, the DOFs of the copies the
solver runs (ascending: a held copy's DOFs are not visited), in one of two ways (``stepping``):

* tiled (``kinetic_step``, ``viscous_step``, ``fire_reduce``; ``wp.launch_tiled``, ``block_dim``
  threads per block: a GPU): thread block * block_dim + lane steps DOF
  ``ids[block * block_dim + lane]``, and the per-copy contributions are reduced inside each block
  first (``reduce_to_slots``): per block one atomic per quantity goes to the first and one to the
  last copy the block spans, and only copies lying wholly inside one block (smaller than a block)
  take per-DOF atomics. Per-DOF atomics onto one per-copy address serialize on a GPU (a float64
  ``atomic_max`` is a compare-and-swap loop, ``atomic_add`` native but same-address); the block
  reduction removes that contention without a launch of its own. Every thread of a block reaches
  the reduction (no early return).
* serial (``*_serial``, one thread: the CPU, where Warp runs a launch's threads one after another
  anyway): the thread steps the DOFs in turn and keeps the running copy's maxima and sums in
  registers, loaded from and stored back to its slots where the copy changes: every copy's values
  are those of the per-DOF accumulation in DOF order, bit for bit, without a kernel call and four
  slot updates per DOF (docs/benchmarks.md).

Convergence measures (``dof_measures``, the one definition the in-loop check, the host check on
the returned state and Newton share, through ``residual_measures``): per free node or frame i with
generalized force g_i (nN, aJ),

    force measure         r_i = |g_i| / F_s                  (nodes),  |g_i| / (F_s L_s)  (frames)
    displacement measure  e_i = |g_i| s_i / (k_i L_s),       k_i = m_i / c

with k_i the DOF's Gershgorin stiffness (the largest absolute row sum of its three rows of the
tangent, rotations measured as l theta: nN/nm for nodes, aJ/nm^2 x l^2 for frames; ``Dofs.stiff``,
taken with the masses), and s_i = 1 for nodes, the frame's
length l (nm) for frames: e_i is the displacement (nm, or rotation x l) that would balance g_i
against the DOF's own stiffness, relative to L_s. Per copy the largest of each goes into the slots
and is compared with (tol_force, tol_disp). A non-finite force propagates into the copy's sums,
which are checked once per iteration per copy (the maxima, fmax-like, pass a NaN over).
Forces f, tau are consumed: after use each is reset to the state-independent part f_const.
"""

import functools
from types import SimpleNamespace

import warp as wp

from .precision import module_name, types
from .rotations import rotations


@functools.cache
def relaxation(dtype) -> SimpleNamespace:
    t = types(dtype)
    vec3, quat, mat33 = t.vec3, t.quat, t.mat33
    vec2 = wp.types.vector(2, dtype)
    vec4 = wp.types.vector(4, dtype)
    vec8 = wp.types.vector(8, dtype)
    spin = rotations(dtype).spin
    kernel = wp.kernel(enable_backward=False, module=module_name(__name__, dtype))

    @wp.struct
    class Dofs:
        """Per-DOF data of the relaxation, per group (a node below n_nodes, else a frame): 3x3
        masses in nN/nm (nodes) and aJ (frames) per unit dt^2 (``kernels.masses``)."""
        n_nodes: int
        n_copies: int
        node_free: wp.array(dtype=wp.int32)
        node_copy: wp.array(dtype=wp.int32)
        frame_free: wp.array(dtype=wp.int32)
        frame_copy: wp.array(dtype=wp.int32)
        frame_length: wp.array(dtype=dtype)  # s_i of the rotations (nm)
        stiff: wp.array(dtype=dtype)  # per group: k_i, the Gershgorin stiffness of the measures
        mass: wp.array(dtype=mat33)  # per group: M_i
        inv_mass: wp.array(dtype=mat33)  # per group: M_i^-1
        inv_force_scale: dtype
        inv_moment_scale: dtype
        inv_length_scale: dtype

    @wp.struct
    class Slots:
        ke: wp.array2d(dtype=dtype)  # kinetic energy per slot and copy
        res: wp.array2d(dtype=dtype)  # force measure per slot and copy
        disp: wp.array2d(dtype=dtype)  # displacement measure per slot and copy
        aux0: wp.array2d(dtype=dtype)  # method-specific sums (Rayleigh numerator, power P)
        aux1: wp.array2d(dtype=dtype)  # (Rayleigh denominator, |F|^2/m)
        aux2: wp.array2d(dtype=dtype)  # (unused, m|v|^2)
        flag: wp.array2d(dtype=wp.int32)  # kinetic reset happened in this slot
        valid: wp.array2d(dtype=wp.int32)  # the copy's measures were taken in this slot
        frozen: wp.array2d(dtype=wp.int32)  # [slot % 2, copy]: the copy stopped at a converged iterate
        tol: wp.array(dtype=vec2)  # per copy: (force tolerance, displacement tolerance) of the in-loop check
        unconverged: wp.array(dtype=wp.int32)  # copies still moving, per slot
        bad: wp.array(dtype=wp.int32)  # per copy: a non-finite force was met (the copy stops)
        bad_any: wp.array(dtype=wp.int32)
        hold: wp.array(dtype=wp.int32)  # per copy: held by the host (converged, failed, not asked for)
        iters: wp.array(dtype=wp.int32)  # per copy: iterations it moved
        status: wp.array(dtype=wp.int32)  # per copy: this iteration's copy_status (copy_start)
        damp: wp.array(dtype=vec2)  # per copy: this iteration's viscous factors (copy_start)

    @wp.func
    def copy_status(s: Slots, slot: int, b: int):
        """0: copy b moves on; 1: it stopped earlier; 2: the iterate measured in the previous slot
        met both tolerances, so this iteration takes the copy back to it (kinetic, viscous) or keeps
        it there (FIRE) and stops it."""
        if s.frozen[(slot + 1) % 2, b] != 0 or s.hold[b] != 0 or s.bad[b] != 0:
            return 1
        prev = (slot + 3) % 4
        t = s.tol[b]
        if s.valid[prev, b] != 0 and s.res[prev, b] <= t[0] and s.disp[prev, b] <= t[1]:
            return 2
        return 0

    @wp.func
    def viscous_factors(s: Slots, b: int, prev: int, dt: dtype):
        """Underwood's adaptive damping c = 2 omega_R dt from the Rayleigh quotient of the last step.

        Returns the central-difference factors (2 - c)/(2 + c) and 2 dt/(2 + c)."""
        den = s.aux1[prev, b]
        c = dtype(0.0)
        if den > dtype(0.0):
            om2 = s.aux0[prev, b] / den
            if om2 > dtype(0.0):
                c = wp.min(dtype(2.0) * wp.sqrt(om2) * dt, dtype(1.9))
        return vec2((dtype(2.0) - c) / (dtype(2.0) + c), dtype(2.0) * dt / (dtype(2.0) + c))

    @kernel
    def copy_start(d: Dofs, s: Slots, slot: int, dt: dtype, viscous: int):
        """Per copy (one thread each), before iteration ``slot``'s step: clear the next slot, flag
        non-finite sums, decide whether the copy moves (``status``, counting the copies still
        moving) and, for the viscous step (``viscous`` != 0), its damping factors (``damp``)."""
        tid = wp.tid()
        nxt = (slot + 1) % 4
        prev = (slot + 3) % 4
        if tid < d.n_copies:
            s.ke[nxt, tid] = dtype(0.0)
            s.res[nxt, tid] = dtype(0.0)
            s.disp[nxt, tid] = dtype(0.0)
            s.aux0[nxt, tid] = dtype(0.0)
            s.aux1[nxt, tid] = dtype(0.0)
            s.aux2[nxt, tid] = dtype(0.0)
            s.flag[nxt, tid] = 0
            s.valid[nxt, tid] = 0
            sums = s.ke[prev, tid] + s.res[prev, tid] + s.disp[prev, tid] + s.aux0[prev, tid] + s.aux1[prev, tid] \
                + s.aux2[prev, tid]
            if not wp.isfinite(sums):  # a non-finite force reaches the copy's sums: it stops
                s.bad[tid] = 1
                s.bad_any[0] = 1
            status = copy_status(s, slot, tid)
            s.status[tid] = status
            s.frozen[slot % 2, tid] = wp.where(status != 0, 1, 0)
            if status == 0:
                s.valid[slot, tid] = 1
                s.iters[tid] = s.iters[tid] + 1
                wp.atomic_add(s.unconverged, slot, 1)
                if viscous != 0:
                    s.damp[tid] = viscous_factors(s, tid, prev, dt)
        if tid == 0:
            s.unconverged[nxt] = 0

    @wp.func
    def dof_measures(d: Dofs, tid: int, g: vec3):
        """(force measure, displacement measure) of DOF ``tid`` (a node below n_nodes, else a frame)
        under the generalized force g (module docstring)."""
        a = wp.length(g)
        if tid < d.n_nodes:
            return a * d.inv_force_scale, a / d.stiff[tid] * d.inv_length_scale
        return a * d.inv_moment_scale, a * d.frame_length[tid - d.n_nodes] / d.stiff[tid] * d.inv_length_scale

    @wp.func
    def dof_copy(d: Dofs, tid: int):
        """Copy of DOF ``tid`` (a node below n_nodes, else a frame); -1 past the last DOF."""
        if tid < d.n_nodes:
            return d.node_copy[tid]
        k = tid - d.n_nodes
        if k < d.frame_copy.shape[0]:
            return d.frame_copy[k]
        return -1

    @wp.func
    def dof_of(d: Dofs, ids: wp.array(dtype=wp.int32), block: int, lane: int):
        """The DOF of a stepping thread: entry block * block_dim + lane of ``ids`` (the running
        copies' DOFs, ascending), or one past the last DOF for a thread beyond them."""
        k = block * wp.block_dim() + lane
        if k < ids.shape[0]:
            return ids[k]
        return d.n_nodes + d.frame_copy.shape[0]

    @wp.func
    def add_to_slots(s: Slots, slot: int, b: int, r: dtype, e: dtype, sums: vec4):
        """Measures (maxima, >= 0) and sums (ke, aux0, aux1, aux2) into copy b's slot; zeros are
        skipped (a slot starts at +0, so adding or taking the maximum with a zero changes nothing)."""
        if r > dtype(0.0):
            wp.atomic_max(s.res, slot, b, r)
        if e > dtype(0.0):
            wp.atomic_max(s.disp, slot, b, e)
        if sums[0] != dtype(0.0):
            wp.atomic_add(s.ke, slot, b, sums[0])
        if sums[1] != dtype(0.0):
            wp.atomic_add(s.aux0, slot, b, sums[1])
        if sums[2] != dtype(0.0):
            wp.atomic_add(s.aux1, slot, b, sums[2])
        if sums[3] != dtype(0.0):
            wp.atomic_add(s.aux2, slot, b, sums[3])

    @wp.func
    def reduce_to_slots(d: Dofs, s: Slots, ids: wp.array(dtype=wp.int32), slot: int, block: int, lane: int, b: int,
                        r: dtype, e: dtype, sums: vec4):
        """Per-copy reduction of one block's contributions (module docstring); every thread of the
        block calls it. b: the thread's copy, -1 where the DOF contributes nothing (past the last
        DOF, fixed, or its copy stopped); r, e: its measures; sums: its (ke, aux0, aux1, aux2);
        ``ids``: the DOFs the launch steps (the block's are entries block * block_dim on). The
        block's first and last copies are reduced in the block (maxima and sums of their own
        DOFs only, a copy's values never mix with another copy's), one thread adds them; a copy
        strictly between them adds its DOFs one by one."""
        first = block * wp.block_dim()
        lo = dof_copy(d, ids[first])
        hi = dof_copy(d, ids[wp.min(first + wp.block_dim(), ids.shape[0]) - 1])
        in_lo = b >= 0 and b == lo
        in_hi = b >= 0 and b == hi and hi != lo
        zero = dtype(0.0)
        mx = vec4()
        sm = vec8()
        if in_lo:
            mx = vec4(r, e, zero, zero)
            sm = vec8(sums[0], sums[1], sums[2], sums[3], zero, zero, zero, zero)
        if in_hi:
            mx = vec4(zero, zero, r, e)
            sm = vec8(zero, zero, zero, zero, sums[0], sums[1], sums[2], sums[3])
        if b >= 0 and not in_lo and not in_hi:
            add_to_slots(s, slot, b, r, e, sums)
        m = wp.tile_reduce(wp.max, wp.tile(mx, preserve_type=True))[0]
        t = wp.tile_sum(wp.tile(sm, preserve_type=True))[0]
        if lane == 0:
            if lo >= 0:
                add_to_slots(s, slot, lo, m[0], m[1], vec4(t[0], t[1], t[2], t[3]))
            if hi >= 0 and hi != lo:
                add_to_slots(s, slot, hi, m[2], m[3], vec4(t[4], t[5], t[6], t[7]))

    @kernel
    def residual_measures(d: Dofs, f: wp.array(dtype=vec3), tau: wp.array(dtype=vec3),
                          force: wp.array(dtype=dtype), disp: wp.array(dtype=dtype)):
        """Per copy the largest force and displacement measures over the free DOFs (``force``, ``disp``
        zeroed by the caller); a non-finite force gives inf to both, a finite one over a stiffness
        that was not taken (the floored mass of a copy left out of ``gershgorin_masses``) inf to the
        displacement measure only. The host's check of a state."""
        tid = wp.tid()
        g = vec3()
        b = int(0)
        free = int(0)
        if tid < d.n_nodes:
            g = f[tid]
            b = d.node_copy[tid]
            free = d.node_free[tid]
        else:
            g = tau[tid - d.n_nodes]
            b = d.frame_copy[tid - d.n_nodes]
            free = d.frame_free[tid - d.n_nodes]
        if free != 0:
            r, e = dof_measures(d, tid, g)
            if not wp.isfinite(r):
                r = dtype(wp.inf)
                e = dtype(wp.inf)
            elif not wp.isfinite(e):
                e = dtype(wp.inf)
            wp.atomic_max(force, b, r)
            wp.atomic_max(disp, b, e)

    @wp.struct
    class Fields:
        """The arrays a stepping kernel reads and writes: positions x (nm), velocities v, forces f (nN)
        and their state-independent part f_const, the last step's f_prev; rotations q, spins w,
        torques tau (aJ), tau_const, tau_prev."""
        x: wp.array(dtype=vec3)
        v: wp.array(dtype=vec3)
        f: wp.array(dtype=vec3)
        f_const: wp.array(dtype=vec3)
        f_prev: wp.array(dtype=vec3)
        q: wp.array(dtype=quat)
        w: wp.array(dtype=vec3)
        tau: wp.array(dtype=vec3)
        tau_const: wp.array(dtype=vec3)
        tau_prev: wp.array(dtype=vec3)

    @wp.func
    def step_back(s: Slots, b: int, x: vec3, v: vec3, dt: dtype):
        """(copy status, position) of a node of copy b moving at v: the position taken back by the
        last step where the copy stops now (status 2), else x."""
        status = s.status[b]
        if status == 2:
            return status, x - v * dt
        return status, x

    @wp.func
    def kinetic_velocity(s: Slots, slot: int, b: int, v: vec3, g: vec3, inv_m: mat33, dt: dtype):
        """The velocity after the step of a DOF of copy b (inverse mass inv_m, generalized force g, velocity v):
        after a kinetic-energy peak the motion restarts from rest with a half first step,
        v(1/2) = dt/2 M^-1 g (flagged in the slot)."""
        prev = (slot + 3) % 4
        prev2 = (slot + 2) % 4
        vi = v
        h = dt
        if s.ke[prev, b] < s.ke[prev2, b] and s.flag[prev, b] == 0:
            vi = vec3()
            h = dtype(0.5) * dt
            s.flag[slot, b] = 1
        return vi + (inv_m * g) * h

    @wp.func
    def kinetic_dof(d: Dofs, s: Slots, slot: int, dt: dtype, a: Fields, tid: int):
        """Central-difference step of DOF ``tid`` with kinetic damping: after a KE peak the motion
        restarts from rest (half first step, as the central-difference start requires). A copy whose
        previous iterate met the tolerances is taken back to it and stops (``copy_status``).
        Returns (its copy, -1 where it contributes nothing; its measures; (ke, 0, 0, 0))."""
        mine = int(-1)
        r = dtype(0.0)
        e = dtype(0.0)
        ke = dtype(0.0)
        if tid < d.n_nodes:
            i = tid
            g = a.f[i]
            a.f[i] = a.f_const[i]
            if d.node_free[i] != 0:
                b = d.node_copy[i]
                status, xb = step_back(s, b, a.x[i], a.v[i], dt)
                if status != 0:
                    a.x[i] = xb
                    a.v[i] = vec3()
                else:
                    mine = b
                    r, e = dof_measures(d, i, g)
                    vi = kinetic_velocity(s, slot, b, a.v[i], g, d.inv_mass[i], dt)
                    a.x[i] = a.x[i] + vi * dt
                    a.v[i] = vi
                    ke = dtype(0.5) * wp.dot(vi, d.mass[i] * vi)
        elif tid < d.n_nodes + d.frame_copy.shape[0]:
            k = tid - d.n_nodes
            g = a.tau[k]
            a.tau[k] = a.tau_const[k]
            if d.frame_free[k] != 0:
                b = d.frame_copy[k]
                status = s.status[b]
                if status != 0:
                    if status == 2:
                        a.q[k] = spin(a.q[k], a.w[k], -dt)
                    a.w[k] = vec3()
                else:
                    mine = b
                    r, e = dof_measures(d, tid, g)
                    wk = kinetic_velocity(s, slot, b, a.w[k], g, d.inv_mass[tid], dt)
                    a.q[k] = spin(a.q[k], wk, dt)
                    a.w[k] = wk
                    ke = dtype(0.5) * wp.dot(wk, d.mass[tid] * wk)
        return mine, r, e, vec4(ke, dtype(0.0), dtype(0.0), dtype(0.0))

    @wp.func
    def viscous_velocity(d: Dofs, s: Slots, b: int, tid: int, v: vec3, g: vec3, g_prev: vec3, dt: dtype):
        """(velocity after the step, the DOF's terms of the Rayleigh quotient: -v.(g - g_prev)/dt and
        v.M v) of DOF group ``tid`` of copy b with force g (g_prev: the step before) and velocity v."""
        num = -wp.dot(v, g - g_prev) / dt
        den = wp.dot(v, d.mass[tid] * v)
        ac = s.damp[b]
        return v * ac[0] + (d.inv_mass[tid] * g) * ac[1], num, den

    @wp.func
    def viscous_dof(d: Dofs, s: Slots, slot: int, dt: dtype, a: Fields, tid: int):
        """Central-difference step of DOF ``tid`` with viscous damping tuned to the lowest mode
        (Rayleigh quotient omega^2 = -dx.df / (dx.M dx) of the previous step). A copy whose previous
        iterate met the tolerances is taken back to it and stops (``copy_status``). Returns (its
        copy, -1 where it contributes nothing; its measures; (0, Rayleigh numerator, denominator, 0))."""
        mine = int(-1)
        r = dtype(0.0)
        e = dtype(0.0)
        num = dtype(0.0)
        den = dtype(0.0)
        if tid < d.n_nodes:
            i = tid
            g = a.f[i]
            a.f[i] = a.f_const[i]
            if d.node_free[i] != 0:
                b = d.node_copy[i]
                status, xb = step_back(s, b, a.x[i], a.v[i], dt)
                if status != 0:
                    a.x[i] = xb
                    a.v[i] = vec3()
                else:
                    mine = b
                    r, e = dof_measures(d, i, g)
                    vi, num, den = viscous_velocity(d, s, b, i, a.v[i], g, a.f_prev[i], dt)
                    a.f_prev[i] = g
                    a.x[i] = a.x[i] + vi * dt
                    a.v[i] = vi
        elif tid < d.n_nodes + d.frame_copy.shape[0]:
            k = tid - d.n_nodes
            g = a.tau[k]
            a.tau[k] = a.tau_const[k]
            if d.frame_free[k] != 0:
                b = d.frame_copy[k]
                status = s.status[b]
                if status != 0:
                    if status == 2:
                        a.q[k] = spin(a.q[k], a.w[k], -dt)
                    a.w[k] = vec3()
                else:
                    mine = b
                    r, e = dof_measures(d, tid, g)
                    wk, num, den = viscous_velocity(d, s, b, tid, a.w[k], g, a.tau_prev[k], dt)
                    a.tau_prev[k] = g
                    a.q[k] = spin(a.q[k], wk, dt)
                    a.w[k] = wk
        return mine, r, e, vec4(dtype(0.0), num, den, dtype(0.0))

    @wp.func
    def fire_terms(d: Dofs, tid: int, g: vec3, u: vec3):
        """FIRE's measures and sums (0, P = g.u, |g|^2/m, m|u|^2) of DOF group ``tid`` under the
        generalized force g at the velocity u."""
        r, e = dof_measures(d, tid, g)
        return r, e, vec4(dtype(0.0), wp.dot(g, u), wp.dot(g, d.inv_mass[tid] * g), wp.dot(u, d.mass[tid] * u))

    @wp.func
    def fire_dof(d: Dofs, s: Slots, slot: int, dt: dtype, a: Fields, tid: int):
        """FIRE's measures of DOF ``tid`` (it moves in ``fire_update``): (its copy, -1 where it
        contributes nothing; its measures; (0, P = F.v, |F|^2/m, m|v|^2) in mass-weighted norms)."""
        mine = int(-1)
        r = dtype(0.0)
        e = dtype(0.0)
        sums = vec4()
        if tid < d.n_nodes:
            if d.node_free[tid] != 0 and s.status[d.node_copy[tid]] == 0:
                mine = d.node_copy[tid]
                r, e, sums = fire_terms(d, tid, a.f[tid], a.v[tid])
        elif tid < d.n_nodes + d.frame_copy.shape[0]:
            k = tid - d.n_nodes
            if d.frame_free[k] != 0 and s.status[d.frame_copy[k]] == 0:
                mine = d.frame_copy[k]
                r, e, sums = fire_terms(d, tid, a.tau[k], a.w[k])
        return mine, r, e, sums

    @wp.func
    def merged(m: vec2, t: vec4, r: dtype, e: dtype, sums: vec4):
        """A copy's running (maxima, sums) after one more DOF's measures r, e and sums, as
        ``add_to_slots`` leaves its slots (zeros skipped: the same values bit for bit)."""
        m0 = m[0]
        m1 = m[1]
        if r > dtype(0.0):
            m0 = wp.max(m0, r)
        if e > dtype(0.0):
            m1 = wp.max(m1, e)
        t0 = t[0]
        t1 = t[1]
        t2 = t[2]
        t3 = t[3]
        if sums[0] != dtype(0.0):
            t0 = t0 + sums[0]
        if sums[1] != dtype(0.0):
            t1 = t1 + sums[1]
        if sums[2] != dtype(0.0):
            t2 = t2 + sums[2]
        if sums[3] != dtype(0.0):
            t3 = t3 + sums[3]
        return vec2(m0, m1), vec4(t0, t1, t2, t3)

    def stepping(name, dof):
        """The two launches of the per-DOF step ``dof``: ``name`` launched tiled (``block_dim``
        threads per block, the per-copy values reduced in the block: a GPU) and ``name_serial``, one
        thread that steps the DOFs ``ids`` in turn and keeps the running copy's maxima and sums in
        registers, loading them from its slots when the copy changes and storing them back (the
        CPU: every copy's values are those of the per-DOF accumulation, in DOF order, bit for bit)."""

        def tiled(d: Dofs, s: Slots, ids: wp.array(dtype=wp.int32), slot: int, dt: dtype, a: Fields):
            block, lane = wp.tid()
            mine, r, e, sums = dof(d, s, slot, dt, a, dof_of(d, ids, block, lane))
            reduce_to_slots(d, s, ids, slot, block, lane, mine, r, e, sums)

        def serial(d: Dofs, s: Slots, ids: wp.array(dtype=wp.int32), slot: int, dt: dtype, a: Fields):
            cur = int(-1)
            m = vec2()
            t = vec4()
            for k in range(ids.shape[0]):
                mine, r, e, sums = dof(d, s, slot, dt, a, ids[k])
                if mine >= 0:
                    if mine != cur:
                        if cur >= 0:
                            store_slots(s, slot, cur, m, t)
                        cur = mine
                        m, t = slot_values(s, slot, cur)
                    m, t = merged(m, t, r, e, sums)
            if cur >= 0:
                store_slots(s, slot, cur, m, t)

        opts = dict(enable_backward=False, module=module_name(__name__, dtype))
        return wp.kernel(tiled, name=name, **opts), wp.kernel(serial, name=name + "_serial", **opts)

    @wp.func
    def slot_values(s: Slots, slot: int, b: int):
        """Copy b's (maxima, sums) in its slot (``stepping``'s serial kernel)."""
        return (vec2(s.res[slot, b], s.disp[slot, b]),
                vec4(s.ke[slot, b], s.aux0[slot, b], s.aux1[slot, b], s.aux2[slot, b]))

    @wp.func
    def store_slots(s: Slots, slot: int, b: int, m: vec2, t: vec4):
        """Copy b's (maxima, sums) into its slot (``stepping``'s serial kernel)."""
        s.res[slot, b] = m[0]
        s.disp[slot, b] = m[1]
        s.ke[slot, b] = t[0]
        s.aux0[slot, b] = t[1]
        s.aux1[slot, b] = t[2]
        s.aux2[slot, b] = t[3]

    kinetic_step, kinetic_serial = stepping("kinetic_step", kinetic_dof)
    viscous_step, viscous_serial = stepping("viscous_step", viscous_dof)
    fire_reduce, fire_serial = stepping("fire_reduce", fire_dof)

    # ---------------------------------------------------------------- FIRE 2.0 (Guenole et al. 2020)
    @wp.struct
    class Fire:
        dt: wp.array(dtype=dtype)  # per copy
        alpha: wp.array(dtype=dtype)
        n_pos: wp.array(dtype=wp.int32)
        uphill: wp.array(dtype=wp.int32)  # this step restarts: x -= dt_old v/2, v = 0
        dt_old: wp.array(dtype=dtype)
        mix: wp.array(dtype=dtype)  # alpha |v_new| / |F| in mass-weighted norms
        it: wp.array(dtype=wp.int32)  # iterations since the solve began
        dt_max: dtype
        dt_min: dtype
        alpha_start: dtype
        n_delay: int

    @kernel
    def fire_control(s: Slots, fs: Fire, slot: int):
        """FIRE 2.0 step-size and mixing control, one thread per copy."""
        b = wp.tid()
        P = s.aux0[slot, b]
        F2 = s.aux1[slot, b]
        v2 = s.aux2[slot, b]
        dt = fs.dt[b]
        fs.dt_old[b] = dt
        fs.uphill[b] = 0
        if P > dtype(0.0):
            fs.n_pos[b] = fs.n_pos[b] + 1
            if fs.n_pos[b] > fs.n_delay:
                dt = wp.min(dt * dtype(1.1), fs.dt_max)
                fs.alpha[b] = fs.alpha[b] * dtype(0.99)
        else:
            fs.n_pos[b] = 0
            if fs.it[b] >= fs.n_delay:
                dt = wp.max(dt * dtype(0.5), fs.dt_min)
                fs.alpha[b] = fs.alpha_start
            fs.uphill[b] = 1
            P = dtype(0.0)
            v2 = dtype(0.0)
        fs.dt[b] = dt
        fs.it[b] = fs.it[b] + 1
        # mass-weighted |v + dt F/m|^2 after the semi-implicit Euler velocity update
        vn2 = v2 + dtype(2.0) * dt * P + dt * dt * F2
        mix = dtype(0.0)
        if F2 > dtype(0.0):
            mix = fs.alpha[b] * wp.sqrt(wp.max(vn2, dtype(0.0)) / F2)
        fs.mix[b] = mix

    @wp.func
    def fire_moves(s: Slots, slot: int, b: int) -> bool:
        """FIRE measures and moves in separate launches: copy b moves unless it stopped or the
        iterate just measured (this slot) met the tolerances."""
        if s.frozen[slot % 2, b] != 0 or s.valid[slot, b] == 0:
            return False
        t = s.tol[b]
        return not (s.res[slot, b] <= t[0] and s.disp[slot, b] <= t[1])

    @kernel
    def fire_update(d: Dofs, s: Slots, ids: wp.array(dtype=wp.int32), slot: int, fs: Fire, fl: Fields):
        """v += dt F/m; v = (1 - alpha) v + alpha |v| F/|F|; x += dt v (uphill: back up dt_old v/2, v = 0).
        A copy that stopped, or whose iterate measured in this slot met the tolerances, stays."""
        tid = ids[wp.tid()]
        if tid < d.n_nodes:
            g = fl.f[tid]
            fl.f[tid] = fl.f_const[tid]
            if d.node_free[tid] != 0 and fire_moves(s, slot, d.node_copy[tid]):
                b = d.node_copy[tid]
                dt = fs.dt[b]
                vi = fl.v[tid]
                if fs.uphill[b] != 0:
                    fl.x[tid] = fl.x[tid] - vi * (dtype(0.5) * fs.dt_old[b])
                    vi = vec3()
                a = fs.alpha[b]
                mg = d.inv_mass[tid] * g
                vi = (vi + mg * dt) * (dtype(1.0) - a) + mg * fs.mix[b]
                fl.x[tid] = fl.x[tid] + vi * dt
                fl.v[tid] = vi
        else:
            k = tid - d.n_nodes
            g = fl.tau[k]
            fl.tau[k] = fl.tau_const[k]
            if d.frame_free[k] != 0 and fire_moves(s, slot, d.frame_copy[k]):
                b = d.frame_copy[k]
                dt = fs.dt[b]
                wk = fl.w[k]
                if fs.uphill[b] != 0:
                    fl.q[k] = spin(fl.q[k], wk, -dtype(0.5) * fs.dt_old[b])
                    wk = vec3()
                a = fs.alpha[b]
                mg = d.inv_mass[tid] * g
                wk = (wk + mg * dt) * (dtype(1.0) - a) + mg * fs.mix[b]
                fl.q[k] = spin(fl.q[k], wk, dt)
                fl.w[k] = wk

    @kernel
    def control(s: Slots, last_slot: int, n_body: int, max_iter: int,
                it: wp.array(dtype=wp.int32), cond: wp.array(dtype=wp.int32)):
        """Loop condition of the captured relaxation loop (one thread): it ends when no copy moves
        (each stopped at a converged iterate, at a non-finite force, or is held) or after max_iter."""
        n = it[0] + n_body
        it[0] = n
        if s.unconverged[last_slot] == 0 or n >= max_iter:
            cond[0] = 0

    return SimpleNamespace(Dofs=Dofs, Slots=Slots, Fields=Fields, Fire=Fire, vec2=vec2,
                           residual_measures=residual_measures, copy_start=copy_start,
                           step={"kinetic": (kinetic_step, kinetic_serial), "viscous": (viscous_step, viscous_serial),
                                 "fire": (fire_reduce, fire_serial)},
                           fire_control=fire_control,
                           fire_update=fire_update, control=control)
