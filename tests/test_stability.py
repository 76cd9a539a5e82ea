"""The stability of an equilibrium by the inertia of its tangent (``solvers.stability``): a
clamped-free column under a dead compressive end load stays straight, stable below Euler's
buckling load P_cr = pi^2 EI / (4 L^2) and a saddle above it, with two directions of descent
(the circular section buckles in either plane) per buckling mode passed."""
import numpy as np
import pytest

from warpgecko import Newton
from warpgecko.cantilever import cantilever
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
