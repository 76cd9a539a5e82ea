"""The fused tangent (one stiffness launch per stencil, ``solvers.tangent``) against the assembly
it replaced: one adjoint launch of the stencils' ``local`` kernel per local force row, scattered
into a COO matrix on the host."""
import functools

import numpy as np
import pytest
import scipy.sparse as sp
import warp as wp

from helpers import branched_scene, random_rotations
from test_tip_law import DATA
from warpgecko import so3
from warpgecko.cantilever import cantilever, cantilever_network
from warpgecko.effects.clamp import Clamp
from warpgecko.effects.elasticity import Elasticity
from warpgecko.gecko.seta import SetaParams
from warpgecko.gecko.seta_pulloff import build_seta_scene
from warpgecko.gecko.spatula import SpatulaParams, build_spatula
from warpgecko.gecko.tip_law import TipLaw
from warpgecko.model import Model
from warpgecko.scene import Scene
from warpgecko.sections import Material
from warpgecko.solvers.tangent import gershgorin_masses, stiffness, tangent_pattern


def rowwise_rows(scene, state, exact=False, only=None):
    """The former per-row Jacobians: for each stencil (or just ``only``) and local force row
    (block, comp), the adjoint of ``local`` seeded with e_comp on that block's force gives
    d(force)/d(perturbation of block b) of every term. Yields (stencil, block, comp, [rows of
    each block b (n, 3)])."""
    m = scene.model
    t = m.types
    for e in scene.effects:
        if not e.static:
            continue
        for st in e.stencils():
            if not st.n or (only is not None and st is not only):
                continue
            nb = len(st.frame_blocks)
            inputs, outputs = st._local_args(state, None)
            ad = [wp.zeros(st.n, dtype=t.vec3) for _ in range(3)]
            ag = [wp.zeros(st.n, dtype=t.vec3) for _ in range(3)]
            aW = wp.zeros(st.n, dtype=m.dtype)
            keep = range(nb) if st.columns is None or exact else st.columns
            for block in range(nb):
                for comp in range(3):
                    for a in ag + ad:
                        a.zero_()
                    seed = [0.0, 0.0, 0.0]
                    seed[comp] = 1.0
                    ag[block].fill_(t.vec3(*seed))
                    wp.launch(st.k.local, dim=st.n, inputs=inputs, outputs=outputs,
                              adj_inputs=[m.topology._cls(), st.params._cls(), st.live(state)._cls(), None, None, None, *ad],
                              adj_outputs=[aW, *ag], adjoint=True)
                    yield st, block, comp, [ad[b].numpy()[: st.n] if b in keep else np.zeros((st.n, 3))
                                            for b in range(nb)]


def rowwise_stiffness(scene, state, exact=False, only=None) -> np.ndarray:
    """The former assembly, K = -J scattered by global DOF (dense, for comparison)."""
    m = scene.model
    K = np.zeros((m.n_dofs, m.n_dofs))
    for st, block, comp, J in rowwise_rows(scene, state, exact, only):
        dofs = st._workspace()["dof_host"]
        base = [3 * (m.n_nodes * st.frame_blocks[b] + dofs[:, b]) for b in range(len(J))]
        for b, Jb in enumerate(J):
            np.add.at(K, (np.repeat(base[block] + comp, 3), (base[b][:, None] + np.arange(3)).ravel()), -Jb.ravel())
    return K


def rowwise_gershgorin(scene, state):
    """The masses' row sums from the former rows: per term and row, sum_b |J_rb|_1 / s_b (s = 1
    for nodes, the frame length l for frames), times l on a frame row, added per DOF (the
    max over the 3 components / 4 is the mass for safety 1, dt 1)."""
    m = scene.model
    ell = m.host["frame_length"]
    node_rows, frame_rows = np.zeros((m.n_nodes, 3)), np.zeros((m.n_frames, 3))
    for st, block, comp, J in rowwise_rows(scene, state):
        dofs = st._workspace()["dof_host"]
        fb = st.frame_blocks
        r = sum(np.abs(Jb).sum(axis=1) / (ell[dofs[:, b]] if fb[b] else 1.0) for b, Jb in enumerate(J))
        if fb[block]:
            np.add.at(frame_rows[:, comp], dofs[:, block], r * ell[dofs[:, block]])
        else:
            np.add.at(node_rows[:, comp], dofs[:, block], r)
    return node_rows.max(axis=1) / 4.0, frame_rows.max(axis=1) / 4.0


def strained(scene, rng, dx, dth):
    m = scene.model
    st = scene.state()
    st.x.assign(m.host["node_X0"] + rng.normal(scale=dx, size=(m.n_nodes, 3)))
    st.q.assign(so3.quat_mul(random_rotations(rng, m.n_frames, dth), m.host["frame_q0"]))
    return st


def adhered_spatula(adhesion, rng):
    """The coarse test spatula with its pad laid down 0.3-0.6 nm above the substrate (within the
    Lennard-Jones range, both tangent variants non-trivial), frames slightly rotated."""
    sp_ = build_spatula(SpatulaParams(n_pad=30, n_shaft=5, adhesion=adhesion))
    sc, m = sp_.scene, sp_.scene.model
    st = sc.state()
    x = m.host["node_X0"].copy()
    pad = np.arange(31)
    x[pad, 2] = 0.5 * 10.0 + 0.3 + 0.3 * rng.random(pad.size)  # h = 10 nm: mid-plane half a thickness up
    x[pad[-1] + 1:, 2] += x[pad[-1], 2] - m.host["node_X0"][pad[-1], 2]
    st.x.assign(x)
    # pad frames turned so that d1 (the pad normal) points along +z, plus a small random tilt
    q = m.host["frame_q0"].copy()
    d1 = so3.matrix_from_quat(q)[:, :, 0]
    for k in pad[:-1]:
        axis = np.cross(d1[k], (0.0, 0.0, 1.0))
        s = np.linalg.norm(axis)
        ang = np.arctan2(s, d1[k] @ (0.0, 0.0, 1.0))
        q[k] = so3.quat_mul(so3.quat_from_rotvec(axis / s * ang + rng.normal(scale=0.02, size=3)), q[k])
    st.q.assign(q)
    return sc, st


def build_case(name):
    """(scene, strained or adhered state) of a named test case."""
    rng = np.random.default_rng(7)
    if name == "cantilever":
        sc = cantilever(12, length=300.0, tip_force=(0.0, 0.0, -1.0)).scene
        return sc, strained(sc, rng, 5.0, 0.3)
    if name == "tree":
        sc = branched_scene(levels=2, fan=3, n_per_branch=2)[0]
        return sc, strained(sc, rng, 15.0, 0.3)
    if name.startswith("spatula-"):
        return adhered_spatula(name.split("-")[1], rng)
    ss = build_seta_scene(SetaParams(n_per_branch=2), TipLaw.load(DATA))
    return ss.scene, strained(ss.scene, rng, 30.0, 0.02)


NAMES = ["cantilever", "tree", "spatula-paper", "spatula-consistent", "seta"]


@functools.cache
def case(name):
    return build_case(name)


@pytest.mark.parametrize("exact", [False, True])
@pytest.mark.parametrize("name", NAMES)
def test_fused_tangent_equals_the_rowwise_assembly(name, exact):
    """Each stencil's blocks alone (at its own scale: the adhesion's and the tip law's are orders
    of magnitude below the rod's), then the whole K, to round-off."""
    scene, state = case(name)
    pat = tangent_pattern(scene)
    total = np.zeros((scene.model.n_dofs,) * 2)
    for st, slot in zip(pat.scene_stencils, pat.slots):
        out = wp.zeros_like(pat.zero)
        st.launch_stiffness(state, slot, pat.zero, out, exact)
        K = pat.matrix(out).toarray()
        ref = rowwise_stiffness(scene, state, exact, only=st)
        assert np.abs(ref).max() > 0
        assert np.abs(K - ref).max() <= 1e-13 * np.abs(ref).max()
        total += ref
    K = stiffness(scene, state, exact)
    assert isinstance(K, sp.bsr_matrix) and K.blocksize == (3, 3) and K.nnz == 9 * pat.n_blocks
    assert np.abs(K.toarray() - total).max() <= 1e-13 * np.abs(total).max()


@pytest.mark.parametrize("adhesion", ["paper", "consistent"])
def test_adhesion_tangent_variants(adhesion):
    """The paper's approximate tangent drops the pad's frame columns of the adhesion blocks (the
    derivative at fixed inclination); ``exact`` keeps them. For the consistent variant both agree."""
    sc, st = adhered_spatula(adhesion, np.random.default_rng(3))
    approx, exact = stiffness(sc, st, False).toarray(), stiffness(sc, st, True).toarray()
    diff = np.abs(approx - exact).max() / np.abs(exact).max()
    if adhesion == "consistent":
        assert diff == 0.0
    else:
        assert diff > 1e-8  # the inclination terms are there and the approximate tangent omits them
        N = sc.model.n_nodes
        assert np.abs(approx - exact)[:, :3 * N].max() == 0.0  # the position columns agree


def test_stiffness_matrices_are_independent():
    """Each call returns its own matrix (a later assembly does not overwrite an earlier one)."""
    rng = np.random.default_rng(1)
    c = cantilever(6, length=300.0).scene
    s1, s2 = strained(c, rng, 5.0, 0.2), strained(c, rng, 5.0, 0.2)
    K1 = stiffness(c, s1)
    A1 = K1.toarray().copy()
    K2 = stiffness(c, s2)
    assert np.array_equal(K1.toarray(), A1) and not np.array_equal(K2.toarray(), A1)


@pytest.mark.parametrize("name", NAMES)
def test_gershgorin_masses_equal_the_rowwise_sums(name):
    """The relaxation's masses from every term's own blocks (one launch per stencil) equal those of
    the former per-row Jacobians (safety 1, dt 1: m = max_c rowsum_c / 4)."""
    scene, state = case(name)
    m = scene.model
    nm, fm = wp.zeros(m.n_nodes, dtype=m.dtype), wp.zeros(m.n_frames, dtype=m.dtype)
    gershgorin_masses(scene, state, nm, fm, safety=1.0)
    ref_n, ref_f = rowwise_gershgorin(scene, state)
    assert np.abs(nm.numpy() - ref_n).max() <= 1e-14 * ref_n.max()
    assert np.abs(fm.numpy() - ref_f).max() <= 1e-14 * ref_f.max()


def _cantilevers(moduli):
    """One model of cantilevers (8 elements, circular d = 100 nm) of Young's moduli ``moduli`` (GPa),
    one copy each, bent a little so that every stencil is loaded."""
    nets = [cantilever_network(8, material=Material(E, 0.2)) for E in moduli]
    model = Model(nets)
    scene = Scene(model, [Elasticity(model)], [Clamp(model, nodes=[0], frames=[nets[0].n_frames - 1])],
                  force_scale=1.0, length_scale=1000.0)
    state = model.state()
    x = state.x.numpy()
    x[:, 2] += 1e-4 * x[:, 0] ** 2
    state.x.assign(x)
    return scene, state


def test_a_copys_masses_do_not_depend_on_the_other_copies():
    """The masses' floor (1e-12 of the largest) is taken per copy: a soft cantilever (E 1e14 times
    smaller than its neighbour's) gets in the batch the masses it gets alone, and so it does under a
    control that runs only itself."""
    E = (2.0, 2e-14)
    scene, state = _cantilevers(E)
    m = scene.model
    nm, fm = wp.zeros(m.n_nodes, dtype=m.dtype), wp.zeros(m.n_frames, dtype=m.dtype)
    gershgorin_masses(scene, state, nm, fm, safety=1.0)
    soft = m.host["node_copy"] == 1, m.host["frame_copy"] == 1
    one, one_state = _cantilevers(E[1:])
    n1, f1 = wp.zeros(one.model.n_nodes, dtype=m.dtype), wp.zeros(one.model.n_frames, dtype=m.dtype)
    gershgorin_masses(one, one_state, n1, f1, safety=1.0)
    assert f1.numpy().max() < 1e-12 * fm.numpy()[~soft[1]].max()  # the old floor would bind
    np.testing.assert_array_equal(nm.numpy()[soft[0]], n1.numpy())
    np.testing.assert_array_equal(fm.numpy()[soft[1]], f1.numpy())
    ctl = scene.control().for_copies(np.array([False, True]))
    nm.zero_()
    fm.zero_()
    gershgorin_masses(scene, state, nm, fm, safety=1.0, control=ctl)
    np.testing.assert_array_equal(nm.numpy()[soft[0]], n1.numpy())
    np.testing.assert_array_equal(fm.numpy()[soft[1]], f1.numpy())


@pytest.mark.parametrize("opposite", [(1, 0), (0, 3), (0,)])
def test_bad_opposite_blocks_are_named(opposite):
    from warpgecko.kernels.rod import rod
    from warpgecko.kernels.stencils import stencil_kernels

    R = rod(wp.float64)
    with pytest.raises(ValueError, match="opposite must be two local blocks"):
        stencil_kernels("edge", R.stretch_shear, R.RodParams, wp.float64, opposite)


@pytest.mark.parametrize("rows", [(), ((3, 0),), ((0, 3),)])
def test_bad_force_rows_are_named(rows):
    from warpgecko.kernels.rod import rod
    from warpgecko.kernels.stencils import stencil_kernels

    R = rod(wp.float64)
    with pytest.raises(ValueError, match="force_rows must be"):
        stencil_kernels("edge", R.stretch_shear, R.RodParams, wp.float64, None, rows)


def test_declared_force_rows_are_the_only_nonzero_ones():
    """The adhesion and the tip law declare the force components their laws can make nonzero
    (``force_rows``); the per-row reference (every row) finds the others exactly zero, so the tangent
    loses nothing by skipping them (the fused tangent's equality with it: above)."""
    for name in ("spatula-paper", "spatula-consistent", "seta"):
        scene, state = case(name)
        for e in scene.effects:
            for st in e.stencils():
                declared = st.force_rows
                if declared is None:
                    continue
                seen = 0
                for _, block, comp, J in rowwise_rows(scene, state, True, only=st):
                    if any(np.abs(Jb).max() > 0 for Jb in J):
                        assert (block, comp) in declared, (name, block, comp)
                        seen += 1
                assert seen == len(declared), name  # and every declared row occurs at this state
