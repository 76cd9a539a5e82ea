"""The stability of an equilibrium by the inertia of its tangent (``solvers.stability``): a
clamped-free column under a dead compressive end load stays straight, stable below Euler's
buckling load P_cr = pi^2 EI / (4 L^2) and a saddle above it, with two directions of descent
(the circular section buckles in either plane) per buckling mode passed; the tree elimination's
count of the same, and the implicit flow that leaves such a saddle."""
import numpy as np
import pytest

from warpgecko import Newton
from warpgecko.cantilever import cantilever
from warpgecko.sections import Section
from warpgecko.solvers.pseudo_time import PseudoTime
from warpgecko.solvers.stability import negative_eigenvalues
from warpgecko.solvers.tangent import free_dofs, stiffness


@pytest.mark.parametrize("load, expected", [(0.5, 0), (2.0, 2), (12.0, 4)])  # x P_cr; mode 2 at 9 P_cr
def test_a_straight_column_past_its_buckling_load_is_a_saddle(load, expected):
    c = cantilever(n_elements=20)
    P_cr = np.pi ** 2 * c.EI / (4 * c.length ** 2)
    c = cantilever(n_elements=20, tip_force=(-load * P_cr, 0.0, 0.0))
    sc, ctl = c.scene, c.scene.control()
    eq = Newton(sc).solve(sc.state(), ctl).require()
    assert np.abs(eq.state.positions()[:, 1:]).max() < 1e-9  # straight: the symmetric equilibrium
    count = negative_eigenvalues(sc, eq.state, ctl)
    free, _ = free_dofs(sc)
    K = stiffness(sc, eq.state, True, ctl).toarray()[np.ix_(free, free)]
    dense = int((np.linalg.eigvalsh(0.5 * (K + K.T)) < 0).sum())
    assert count.tolist() == [expected] and dense == expected


@pytest.fixture(scope="module")
def strip_column():
    """A clamped-free strip (60 x 120 nm) at twice its weak-axis buckling load (its strong axis
    buckles at four times): straight, it is a saddle with one direction of descent."""
    sec = Section.rectangle(60.0, 120.0)
    P_cr = np.pi ** 2 * cantilever(n_elements=20, section=sec).EI / (4 * 1000.0 ** 2)
    c = cantilever(n_elements=20, section=sec, tip_force=(-2.0 * P_cr, 0.0, 0.0))
    newton = Newton(c.scene)
    return c, newton, newton.solve(c.scene.state(), c.scene.control()).require().state


def test_the_tree_elimination_counts_the_same_negative_eigenvalues(strip_column):
    """``TreeSolver.inertia``: the pivot blocks' counts summed (Haynsworth), equal to SuperLU's."""
    c, newton, straight = strip_column
    ctl = c.scene.control()
    newton.factor(stiffness(c.scene, straight, True, ctl))(np.zeros(len(newton.free)))
    assert newton.linear.tree.inertia.tolist() == negative_eigenvalues(c.scene, straight, ctl).tolist() == [1]


def test_the_implicit_flow_leaves_a_saddle(strip_column):
    """From the straight strip with a 1e-3 nm imperfection, the implicit pseudo-time flow ends on
    the buckled, stable strip: its steps stay where D/dt + K is positive definite, where Newton's
    step would lead back onto the saddle."""
    c, newton, straight = strip_column
    ctl = c.scene.control()
    start = straight.copy()
    x = start.positions()
    x[1:, 1:] += np.linspace(0.0, 1e-3, len(x) - 1)[:, None] * np.array([0.5, 1.0])
    start.x.assign(x)
    flow = PseudoTime(newton, newton.tolerances, max_steps=400).solve(start, ctl)
    assert flow.converged
    assert negative_eigenvalues(c.scene, flow.state, ctl).tolist() == [0]
    assert abs(flow.state.positions()[-1, 2]) > 100.0  # buckled the weak way (nm)
