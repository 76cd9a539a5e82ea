#!/usr/bin/env python
"""Cantilever demo of the rod engine: a 1000-nm rod (d = 100 nm, E = 2 GPa) clamped at one end,
under a large dead tip load (P L^2/EI = 5), solved by dynamic relaxation and by Newton.

Prints the tip position from both and writes DIR/cantilever.png (the deformed rod) and
DIR/cantilever.json.

    python scenarios/cantilever_demo.py --out out/cantilever
"""
from __future__ import annotations

import sys

import numpy as np

from warpgecko.io import cli


def parser():
    ap = cli.parser(__doc__)
    cli.add_common(ap, record=False, progress=False)
    ap.add_argument("--elements", type=cli.positive(int, "--elements"), default=50, help="rod elements")
    ap.add_argument("--load", type=cli.positive(float, "--load"), default=5.0,
                    help="the dead tip load as P L^2 / EI (dimensionless; 5 deflects the tip by about 0.7 L)")
    return ap


def main(argv=None) -> int:
    ap = parser()
    args = ap.parse_args(argv)
    cli.check_out(ap, args.out)
    cli.start_warp(args.verbose)
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from warpgecko import Newton, Relaxation
    from warpgecko.cantilever import cantilever
    from warpgecko.device import resolve_device
    from warpgecko.io.outputs import environment, staged_output, write_json
    from warpgecko.protocol import follow

    try:
        device = resolve_device(args.device)
    except ValueError as err:
        ap.error(f"--device: {err}")
    L = 1000.0
    EI = 2.0 * np.pi * 100.0**4 / 64.0
    P = args.load * EI / L**2
    c = cantilever(args.elements, length=L, tip_force=(0.0, 0.0, -P), device=device)
    relax = Relaxation(c.scene, tol=1e-9).solve(c.scene.state(), c.scene.control()).require()
    newton_scene = cantilever(args.elements, length=L, tip_force=(0.0, 0.0, -P), device="cpu").scene
    steps = follow(Newton(newton_scene), newton_scene.state(), newton_scene.control(),
                   np.linspace(0.2, 1.0, 5))
    x_r, x_n = relax.state.positions(), steps[-1].state.positions()
    tip_r, tip_n = x_r[c.tip_nodes[0]], x_n[c.tip_nodes[0]]
    out = {"tip_force_nN": P, "tip_relaxation_nm": tip_r, "tip_newton_nm": tip_n,
           "max_position_difference_rel": float(np.abs(x_r - x_n).max() / L), "relaxation_iterations": relax.iterations,
           "relaxation_wall_s": relax.wall_s, "newton_iterations": sum(s.result.iterations for s in steps),
           "newton_wall_s": sum(s.result.wall_s for s in steps), "environment": environment(device)}
    with staged_output(args.out, "scenarios/cantilever_demo.py") as tmp:
        fig, ax = plt.subplots(figsize=(6, 5))
        ax.plot([0, L], [0, 0], ":", color="0.6", label="unloaded")
        ax.plot(x_r[:, 0], x_r[:, 2], "-", lw=2, label=f"relaxation ({relax.iterations} iterations)")
        ax.plot(x_n[:, 0], x_n[:, 2], "--", color="k", label="Newton")
        ax.annotate("P", tip_r[[0, 2]], xytext=(tip_r[0], tip_r[2] - 120), arrowprops={"arrowstyle": "<-"})
        ax.set_aspect("equal")
        ax.set_xlabel("x (nm)")
        ax.set_ylabel("z (nm)")
        ax.set_title(f"cantilever, P L^2/EI = {args.load:g} ({args.elements} elements)")
        ax.legend(frameon=False)
        fig.tight_layout()
        fig.savefig(tmp / "cantilever.png", dpi=130)
        plt.close(fig)
        write_json(tmp / "cantilever.json", out)
    print(f"tip (relaxation, {device}): ({tip_r[0]:.3f}, {tip_r[2]:.3f}) nm in {relax.iterations} iterations")
    print(f"tip (Newton, cpu):         ({tip_n[0]:.3f}, {tip_n[2]:.3f}) nm")
    print(f"largest position difference: {out['max_position_difference_rel']:.1e} L  -> {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(cli.run(main))
