"""The discrete rod energy and its forces: gradients, objectivity, stress-free reference."""
import numpy as np
import pytest

from helpers import branched_scene, random_rotations
from warpgecko import so3
from warpgecko.cantilever import cantilever
from warpgecko.solvers.tangent import stiffness


def perturbed(scene, rng, dx=15.0, dth=0.3):
    m = scene.model
    st = m.state()
    st.x.assign(m.host["node_X0"] + rng.normal(scale=dx, size=(m.n_nodes, 3)))
    st.q.assign(so3.quat_mul(random_rotations(rng, m.n_frames, dth), m.host["frame_q0"]))
    return st


def dof_perturb(st, x0, q0, dof, eps, n_nodes):
    x, q = x0.copy(), q0.copy()
    if dof < 3 * n_nodes:
        x.reshape(-1)[dof] += eps
    else:
        k, c = divmod(dof - 3 * n_nodes, 3)
        r = np.zeros(3)
        r[c] = eps
        q[k] = so3.quat_mul(so3.quat_from_rotvec(r), q0[k])
    st.x.assign(x)
    st.q.assign(q)


def forces_vector(scene, st, ctl):
    f, tau = scene.evaluate_forces(st, ctl)
    return np.concatenate([f.numpy().ravel(), tau.numpy().ravel()])


@pytest.mark.parametrize("case", ["cantilever", "branched"])
def test_forces_are_minus_energy_gradient(case, rng):
    """f = -dW/dx and tau = -dW/dtheta (spatial spins) by central differences, at random states
    with large rotations -- for a branched tree this includes every junction."""
    scene = cantilever(8, length=400.0).scene if case == "cantilever" else branched_scene(load=(0, 0, 0))[0]
    m, ctl = scene.model, scene.model.control()
    st = perturbed(scene, rng)
    x0, q0 = st.positions(), st.rotations()
    g = forces_vector(scene, st, ctl)
    fd = np.zeros_like(g)
    for dof in range(m.n_dofs):
        eps = 1e-4 if dof < 3 * m.n_nodes else 1e-6
        e = []
        for s in (+1, -1):
            dof_perturb(st, x0, q0, dof, s * eps, m.n_nodes)
            e.append(scene.energy(st, ctl).sum())
        fd[dof] = -(e[0] - e[1]) / (2 * eps)
    scale = np.abs(g).max()
    assert scale > 1.0  # the state is strained: a real test
    assert np.abs(fd - g).max() <= 1e-6 * scale


@pytest.mark.parametrize("case", ["cantilever", "branched"])
def test_tangent_is_exact_jacobian(case, rng):
    """The autodiff tangent K equals -d(forces)/d(dofs) by central differences."""
    scene = cantilever(6, length=300.0).scene if case == "cantilever" else branched_scene(load=(0, 0, 0), levels=1, fan=4, n_per_branch=2)[0]
    m, ctl = scene.model, scene.model.control()
    st = perturbed(scene, rng)
    K = stiffness(scene, st).toarray()
    x0, q0 = st.positions(), st.rotations()
    fd = np.zeros_like(K)
    for dof in range(m.n_dofs):
        eps = 1e-5 if dof < 3 * m.n_nodes else 1e-7
        g = []
        for s in (+1, -1):
            dof_perturb(st, x0, q0, dof, s * eps, m.n_nodes)
            g.append(forces_vector(scene, st, ctl))
        fd[:, dof] = -(g[0] - g[1]) / (2 * eps)
    assert np.abs(K - fd).max() <= 1e-5 * np.abs(K).max()


def test_rigid_motions_give_no_elastic_forces(rng):
    """A finite rigid rotation plus translation of the rest shape leaves the forces zero, and of a
    strained state rotates the forces and keeps the energy."""
    scene = branched_scene(load=(0, 0, 0))[0]
    m, ctl = scene.model, scene.model.control()
    R_q = so3.quat_from_rotvec(np.array([0.9, -2.1, 1.3]))
    R = so3.matrix_from_quat(R_q)
    t = np.array([120.0, -45.0, 300.0])
    st = m.state()
    st.x.assign(m.host["node_X0"] @ R.T + t)
    st.q.assign(so3.quat_mul(np.broadcast_to(R_q, (m.n_frames, 4)), m.host["frame_q0"]))
    f, tau = scene.evaluate_forces(st, ctl)
    EA = m.host["edge_Cs"][:, 2].max()
    assert np.abs(f.numpy()).max() < 1e-12 * EA
    assert np.abs(tau.numpy()).max() < 1e-12 * EA * 400.0
    assert abs(scene.energy(st, ctl).sum()) < 1e-14 * EA * 400.0

    st = perturbed(scene, rng)
    g0 = forces_vector(scene, st, ctl).reshape(-1, 3)
    e0 = scene.energy(st, ctl).sum()
    st.x.assign(st.positions() @ R.T + t)
    st.q.assign(so3.quat_mul(np.broadcast_to(R_q, (m.n_frames, 4)), st.rotations()))
    g1 = forces_vector(scene, st, ctl).reshape(-1, 3)
    assert np.allclose(g1, g0 @ R.T, atol=1e-9 * np.abs(g0).max())
    assert np.isclose(scene.energy(st, ctl).sum(), e0, rtol=1e-10)


def test_branched_rest_shape_is_stress_free():
    scene, leaves, junctions = branched_scene(load=(0, 0, 0))
    m, ctl = scene.model, scene.model.control()
    assert len(junctions) == 5 and len(leaves) == 16
    st = m.state()
    f, tau = scene.evaluate_forces(st, ctl)
    EA = m.host["edge_Cs"][:, 2].max()  # nN: forces of a 1e-16 strain are 1e-16 EA
    assert np.abs(f.numpy()).max() < 1e-14 * EA
    assert np.abs(tau.numpy()).max() < 1e-14 * EA * 400.0
    assert abs(scene.energy(st, ctl).sum()) < 1e-20 * EA * 400.0


def test_spin_between_inverts_the_spatial_perturbation(rng):
    """so3.spin_between(a, b) is the spin dtheta with a = exp(dtheta) b (the convention of every
    perturbation, predictor and continuation step), for rotations up to just below pi and for
    nearly equal ones."""
    b = so3.quat_from_rotvec(rng.normal(size=(50, 3)))
    phi = rng.normal(size=(50, 3))
    phi *= (np.linspace(1e-10, 3.1, 50) / np.linalg.norm(phi, axis=1))[:, None]
    a = so3.quat_mul(so3.quat_from_rotvec(phi), b)
    assert np.allclose(so3.spin_between(a, b), phi, rtol=1e-9, atol=1e-15)
