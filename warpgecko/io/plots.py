"""Figures a person wants to look at (matplotlib, Agg backend): the spatula pull-off (Fig. 7)."""
from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.ticker import MaxNLocator  # noqa: E402
import numpy as np  # noqa: E402

BRANCH_STYLE = {
    "B-A": ("tab:blue", "push B to A"),
    "A-C": ("tab:blue", "pull A to C"),
    "C-E": ("tab:orange", "after jump-off"),
    "E-D": ("tab:green", "push back E to D"),
    "D-B": ("tab:purple", "after jump-to-contact"),
}


def spatula_figure(result, spatula, path, title: str = "") -> None:
    """P(u) with the branches, the jumps (dashed) and the states A-E, beside the deformed
    spatula drawn to scale at A-E."""
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(13, 5.2), gridspec_kw={"width_ratios": [1.1, 1]})
    rows = result.rows
    for branch, (color, label) in BRANCH_STYLE.items():
        pts = [(result.u(r), r.P) for r in rows if r.branch == branch]
        if pts:
            u, P = np.array(pts).T
            order = np.argsort(u)
            ax.plot(u[order], P[order], "-", color=color, lw=1.6, label=label)
    for i, r in enumerate(rows):
        if r.branch.startswith("jump") and i + 1 < len(rows):
            nxt = rows[i + 1]
            ax.plot([result.u(r), result.u(nxt)], [r.P, nxt.P], "--", color="0.4", lw=1.0)
    colors = {"A": "tab:red", "B": "k", "C": "tab:orange", "D": "tab:green", "E": "tab:purple"}
    for k, idx in sorted(result.labels.items()):
        r = rows[idx]
        ax.plot(result.u(r), r.P, "o", color=colors[k], ms=7, zorder=5)
        ax.annotate(k, (result.u(r), r.P), textcoords="offset points", xytext=(6, 6), fontsize=12, weight="bold")
    ax.axhline(0.0, color="0.7", lw=0.8)
    ax.set_xlabel("clamp displacement u (nm)")
    ax.set_ylabel("pull-off force P (nN)")
    ax.legend(loc="lower right", fontsize=8, frameon=False)
    ax.grid(alpha=0.3)
    ax.set_title("load-displacement")

    for k, idx in sorted(result.labels.items()):
        x = rows[idx].state.positions()[: len(spatula.S)]
        bx.plot(x[:, 0], x[:, 2], "-", color=colors[k], lw=1.5, label=f"{k}: u = {result.u(rows[idx]):.0f} nm")
        bx.plot(x[-1, 0], x[-1, 2], "s", color=colors[k], ms=4)
    xl = bx.get_xlim()
    bx.fill_between([xl[0] - 50, xl[1] + 50], -40, 0, color="0.85", zorder=0)
    bx.set_xlim(xl[0] - 20, xl[1] + 20)
    bx.set_aspect("equal")
    bx.set_xlabel("x (nm)")
    bx.set_ylabel("z (nm)")
    bx.set_title("deformed spatula at A-E (to scale; substrate grey)")
    bx.legend(fontsize=8, frameon=False, loc="upper left")
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)


def released_branches(seta, tip_attached) -> np.ndarray:
    """Per branch of one copy: True if every tip below it has released."""
    n_b = len(seta.branch_level)
    below_attached = np.zeros(n_b, dtype=bool)
    for b in np.flatnonzero(seta.branch_tip >= 0):
        if tip_attached[seta.branch_tip[b]]:
            k = b
            while k >= 0 and not below_attached[k]:
                below_attached[k] = True
                k = seta.branch_parent[k]
    return ~below_attached


def branch_polylines(seta, x) -> list[np.ndarray]:
    """Node positions (nm) of each branch of copy 0, top to bottom."""
    ei, ej = seta.model.host["edge_i"], seta.model.host["edge_j"]
    return [np.vstack([x[ei[edges[0]]], x[ej[edges]]]) for edges in seta.branch_edges]


def seta_figure(result, ss, picks: dict, path, title: str = "") -> None:
    """P(u) and the number of attached tips, beside the 3D seta at the picked rows (released
    branches red), as in Figs. 8-11."""
    fig = plt.figure(figsize=(14, 5.4))
    ax = fig.add_subplot(1, 3, 1)
    pull = result.pull_rows()
    u = np.array([r.u for r in pull]) * 1e-3
    P = np.array([r.P for r in pull]) * 1e-3
    ax.plot(u, P, "-", color="tab:blue", lw=1.4)
    for k, idx in picks.items():
        r = result.rows[idx]
        ax.plot(r.u * 1e-3, r.P * 1e-3, "o", color="tab:red" if k != "A" else "k")
        ax.annotate(k, (r.u * 1e-3, r.P * 1e-3), textcoords="offset points", xytext=(5, 5), weight="bold")
    ax.set_xlabel("u (um)")
    ax.set_ylabel("P (uN)")
    ax.grid(alpha=0.3)
    ax2 = ax.twinx()
    ax2.plot(u, [r.n_attached for r in pull], "-", color="tab:green", lw=1.0, alpha=0.7)
    ax2.set_ylabel("attached tips", color="tab:green")
    ax.set_title("seta load-displacement")
    for j, (k, idx) in enumerate(picks.items()):
        r = result.rows[idx]
        b3 = fig.add_subplot(1, 3, 2 + j, projection="3d")
        x = r.state.positions() * 1e-3
        rel = released_branches(ss.seta, ss.tips.attached(r.state))
        for line, off in zip(branch_polylines(ss.seta, x), rel):
            b3.plot(line[:, 0], line[:, 1], line[:, 2], color="tab:red" if off else "tab:blue", lw=0.7)
        b3.set_xlabel("x (um)")
        b3.set_ylabel("y (um)")
        b3.set_zlabel("z (um)")
        b3.set_title(f"{k}: u = {r.u * 1e-3:.2f} um, {r.n_attached} tips attached")
        b3.view_init(elev=12, azim=-70)
        b3.set_box_aspect(tuple(np.ptp(x, axis=0) + 1e-9))
        b3.yaxis.set_major_locator(MaxNLocator(3))  # the seta is thin in y: few ticks, legible
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
