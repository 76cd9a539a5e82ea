#!/usr/bin/env python
"""Cost of the tangent and its solve against the node count (issue 12, items 1 and 2).

For straight cantilevers of n nodes (L = 1000 nm, d = 100 nm, E = 2 GPa, the bench_relaxation rod)
and for setae with k elements per branch, at the reference state: the wall time of the fused
tangent assembly (``solvers.tangent.stiffness``), of the tree elimination (``TreeSolver.solve``:
factor, substitution and backward-error check) and of scipy's spsolve on the same K_ff (median of
``--repeat`` runs each), and the tree solution's difference from spsolve's. The cost per node of
the tree elimination should not grow with n.

Writes DIR/bench_tree_solver.json and prints a table.

    python scenarios/bench_tree_solver.py --out out/tree --nodes 250,500,1000,2000,4000,8000
"""
from __future__ import annotations

import argparse
import sys
import time

import numpy as np

from warpgecko.io.cli import positive, positive_list


def parser():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", required=True)
    ap.add_argument("--nodes", type=positive_list(int, "--nodes"), default=[250, 500, 1000, 2000, 4000, 8000])
    ap.add_argument("--seta-elements", type=positive_list(int, "--seta-elements"), default=[2, 5],
                    help="elements per seta branch (341 branches)")
    ap.add_argument("--repeat", type=positive(int, "--repeat"), default=7)
    return ap


def median_s(f, repeat):
    f()  # compile, warm
    t = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        f()
        t.append(time.perf_counter() - t0)
    return float(np.median(t))


def measure(name, scene, repeat):
    import scipy.sparse as sp
    import scipy.sparse.linalg as spla
    import warp as wp

    from warpgecko.solvers.linear import LinearSolver
    from warpgecko.solvers.tangent import stiffness

    m = scene.model
    st = scene.state()
    lin = LinearSolver(scene)
    K = stiffness(scene, st, True)
    rhs = np.random.default_rng(0).normal(size=len(lin.free))
    full = np.zeros(m.n_dofs)
    full[lin.free] = rhs
    blocks = wp.array(K.data.reshape(-1, 3), dtype=m.types.vec3, device=m.device)
    A = sp.csr_matrix(K)[lin.free][:, lin.free].tocsc()
    row = {"case": name, "nodes": m.n_nodes, "supernodes": lin.tree.n_supernodes, "chains": lin.tree.n_chains,
           "levels": len(lin.tree.level_sizes), "dofs_free": len(lin.free),
           "assembly_s": median_s(lambda: stiffness(scene, st, True), repeat),
           "tree_s": median_s(lambda: lin.tree.solve(blocks, full), repeat),
           "spsolve_s": median_s(lambda: spla.spsolve(A, rhs), repeat)}
    x_tree, x_lu = lin.tree.solve(blocks, full).x[lin.free], spla.spsolve(A, rhs)
    row["rel_diff_to_spsolve"] = float(np.abs(x_tree - x_lu).max() / np.abs(x_lu).max())
    row["tree_us_per_node"] = row["tree_s"] / m.n_nodes * 1e6
    row["assembly_us_per_node"] = row["assembly_s"] / m.n_nodes * 1e6
    print(f"{name:10s} n={m.n_nodes:6d}: assembly {row['assembly_s'] * 1e3:8.2f} ms, "
          f"tree {row['tree_s'] * 1e3:8.2f} ms ({row['tree_us_per_node']:.2f} us/node), "
          f"spsolve {row['spsolve_s'] * 1e3:8.2f} ms, "
          f"|x_tree - x_lu|/|x_lu| = {row['rel_diff_to_spsolve']:.1e}", flush=True)
    return row


def main(argv=None) -> int:
    args = parser().parse_args(argv)
    import warp as wp

    wp.config.quiet = True
    from warpgecko.cantilever import cantilever
    from warpgecko.gecko.seta import SetaParams
    from warpgecko.gecko.seta_pulloff import build_seta_scene
    from warpgecko.gecko.tip_law import TipLaw
    from warpgecko.io.outputs import environment, staged_output, write_json
    from pathlib import Path

    rows = [measure("cantilever", cantilever(n - 1, length=1000.0).scene, args.repeat) for n in args.nodes]
    law = TipLaw.load(Path(__file__).resolve().parents[1] / "tests" / "data" / "spatula_pulloff_paper.json")
    rows += [measure("seta", build_seta_scene(SetaParams(n_per_branch=k), law).scene, args.repeat)
             for k in args.seta_elements]
    with staged_output(args.out) as tmp:
        write_json(tmp / "bench_tree_solver.json", {"rows": rows, "environment": environment("cpu")})
    return 0


if __name__ == "__main__":
    sys.exit(main())
