"""Figures a reader understands without the code (matplotlib, Agg backend): the spatula pull-off
(Fig. 7) and the seta pull-off (Figs. 8-11), each with the paper's values marked."""
from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.collections import LineCollection  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402
from matplotlib.ticker import MaxNLocator  # noqa: E402
from mpl_toolkits.mplot3d.art3d import Line3DCollection  # noqa: E402
import numpy as np  # noqa: E402

#: the spatula's branches: (label, line style keywords). Branches retrace one another (the pull A-C
#: retraces the push B-A between A and B and the branch after the jump-to-contact between D and B;
#: the push back E-D retraces the branch after the jump-off near E): those three are wide pale bands
#: (they do not overlap one another) under the two thin lines, so that none hides another.
_BAND = {"lw": 8.0, "alpha": 0.35, "solid_capstyle": "butt", "zorder": 1}
BRANCH_STYLE = {
    "B-A": ("push B → A", {"color": "tab:blue", **_BAND}),
    "D-B": ("after jump-to-contact, D → B", {"color": "tab:purple", **_BAND}),
    "C-E": ("after jump-off, C → E", {"color": "tab:orange", **_BAND}),
    "A-C": ("pull A → C", {"color": "tab:red", "lw": 1.5, "zorder": 3}),
    "E-D": ("push back E → D", {"color": "tab:green", "lw": 1.5, "ls": (0, (5, 2)), "zorder": 3}),
}
STATE_COLORS = {"A": "tab:blue", "B": "k", "C": "tab:red", "D": "tab:green", "E": "tab:orange"}


def spatula_figure(result, spatula, path, title: str = "", paper: dict | None = None) -> None:
    """P(u) with each branch in its own style, the jumps (grey arrows), the states A-E and the
    paper's P_max and jump-off, beside the deformed spatula drawn to scale at A-E."""
    from ..gecko import paper as paper_values

    ref = paper_values.SPATULA if paper is None else paper
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(14, 5.6), gridspec_kw={"width_ratios": [1.15, 1]})
    rows = result.rows
    for branch, (label, style) in BRANCH_STYLE.items():
        pts = [(result.u(r), r.P) for r in rows if r.branch == branch]
        if pts:
            u, P = np.array(pts).T
            ax.plot(u, P, label=label, **style)
    for i, r in enumerate(rows):
        if r.branch.startswith("jump") and i + 1 < len(rows) and r.branch != "jump-to-contact (approach)":
            nxt = rows[i + 1]
            ax.annotate("", (result.u(nxt), nxt.P), (result.u(r), r.P),
                        arrowprops={"arrowstyle": "-|>", "color": "0.35", "lw": 1.0, "ls": "--"})
    ax.plot([], [], "--", color="0.35", lw=1.0, label="jump (dynamic, not a path of equilibria)")
    for k, idx in sorted(result.labels.items()):
        r = rows[idx]
        ax.plot(result.u(r), r.P, "o", color=STATE_COLORS[k], ms=7, zorder=5, mec="w")
        ax.annotate(k, (result.u(r), r.P), textcoords="offset points", xytext=(7, 5), fontsize=12, weight="bold",
                    color=STATE_COLORS[k])
    if "P_max_nN" in ref:
        ax.axhline(ref["P_max_nN"], color="k", lw=0.9, ls=":")
        ax.annotate(f"paper: P_max = {ref['P_max_nN']} nN", (0.01, ref["P_max_nN"]), xycoords=("axes fraction", "data"),
                    textcoords="offset points", xytext=(0, 4), fontsize=8)
    if "u_jump_off_nm" in ref:
        ax.axvline(ref["u_jump_off_nm"], color="k", lw=0.9, ls=":")
        ax.annotate(f"paper: jump-off at\nabout {ref['u_jump_off_nm']:.0f} nm", (ref["u_jump_off_nm"], 0.98),
                    xycoords=("data", "axes fraction"), textcoords="offset points", xytext=(-4, 0), ha="right",
                    va="top", fontsize=8)
    lo, hi = ax.get_ylim()
    ax.set_ylim(lo, hi + 0.15 * (hi - lo))  # headroom for the paper's labels above the curve
    ax.axhline(0.0, color="0.7", lw=0.8)
    ax.set_xlabel("clamp displacement u from state B (nm)")
    ax.set_ylabel("pull-off force P (nN; > 0 pulls the pad off)")
    ax.legend(loc="lower right", fontsize=8, frameon=True, framealpha=0.9)
    ax.grid(alpha=0.3)
    ax.set_title("load-displacement (states A-E as in the paper's Fig. 7)", fontsize=10)

    for k, idx in sorted(result.labels.items()):
        x = rows[idx].state.positions()[: len(spatula.S)]
        P = f"{rows[idx].P:.2f}".replace("-0.00", "0.00")
        bx.plot(x[:, 0], x[:, 2], "-", color=STATE_COLORS[k], lw=1.5,
                label=f"{k}: u = {result.u(rows[idx]):.0f} nm, P = {P} nN")
        bx.plot(x[-1, 0], x[-1, 2], "s", color=STATE_COLORS[k], ms=4)
    xl = bx.get_xlim()
    bx.fill_between([xl[0] - 50, xl[1] + 50], -40, 0, color="0.85", zorder=0)
    bx.set_xlim(xl[0] - 20, xl[1] + 20)
    bx.set_aspect("equal")
    bx.set_xlabel("x (nm)")
    bx.set_ylabel("z, height above the substrate (nm)")
    bx.set_title("deformed spatula at A-E, to scale (square: the clamped end; grey: substrate)", fontsize=10)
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


def _seta_lines(ax, seta, ss, state, x, scale, zoom=None, lw=0.7):
    """Draw the seta's branches (attached blue, released red), in 3D if ``ax`` is 3D; ``zoom``:
    only the branch parts inside the box ((lo, hi) per axis)."""
    rel = released_branches(seta, ss.tips.attached(state))
    three_d = getattr(ax, "name", "") == "3d"
    lines = {False: [], True: []}  # one collection per colour: a few artists, not one per branch
    for line, off in zip(branch_polylines(seta, x * scale), rel):
        if zoom is not None:
            inside = np.all((line >= zoom[0]) & (line <= zoom[1]), axis=1)
            if inside.sum() < 2:
                continue
            line = line[inside]
        lines[bool(off)].append(line if three_d else line[:, [0, 2]])
    for off, color in ((False, "tab:blue"), (True, "tab:red")):
        if not lines[off]:
            continue
        if three_d:
            ax.add_collection3d(Line3DCollection(lines[off], colors=color, linewidths=lw))
        else:
            ax.add_collection(LineCollection(lines[off], colors=color, linewidths=lw))
    if not three_d:
        ax.autoscale_view()


def seta_figure(result, ss, picks: dict, path, title: str = "", paper: dict | None = None) -> None:
    """P(u) and the attached tips, with the paper's P_max marked; the tip array in 3D at the picked
    rows (attached branches blue, released red, tips as points); and the whole seta in a side view
    to scale (equal aspect) at those rows, as in Figs. 8-11. Lengths in µm, forces in µN."""
    um = 1e-3
    fig = plt.figure(figsize=(15, 9.5))
    grid = fig.add_gridspec(2, 3, height_ratios=[1.0, 0.9], width_ratios=[1.15, 1, 1])
    ax = fig.add_subplot(grid[0, 0])
    pull = result.pull_rows()
    u = np.array([r.u for r in pull]) * um
    P = np.array([r.P for r in pull]) * um
    ax.plot(u, P, "-", color="tab:blue", lw=1.4, label="P at equilibrium (the curve)")
    casc = [r for r in result.rows if r.branch == "cascade"]
    if casc:
        ax.plot([r.u * um for r in casc], [r.P * um for r in casc], ".", color="tab:red", ms=3,
                label="cascade states (before more tips let go)")
    for k, idx in picks.items():
        r = result.rows[idx]
        ax.plot(r.u * um, r.P * um, "o", color="k", ms=6, zorder=5)
        ax.annotate(k, (r.u * um, r.P * um), textcoords="offset points", xytext=(5, 5), weight="bold")
    if paper and "P_max_uN" in paper:
        ax.plot(paper["u_at_P_max_um"], paper["P_max_uN"], "*", color="k", ms=13, mfc="gold", zorder=6,
                label=f"paper: P_max = {paper['P_max_uN']} µN at u = {paper['u_at_P_max_um']:g} µm")
    ax.set_xlabel("clamp displacement u (µm)")
    ax.set_ylabel("pull-off force P (µN)")
    ax.grid(alpha=0.3)
    ax2 = ax.twinx()
    ax2.plot(u, [r.n_attached for r in pull], "-", color="tab:green", lw=1.0, alpha=0.8)
    ax2.set_ylabel("attached tips (green)", color="tab:green")
    ax2.set_ylim(0, 270)
    ax.legend(fontsize=8, loc="lower right", bbox_to_anchor=(0.92, 0.02), framealpha=0.9)
    ax.set_title("seta load-displacement", fontsize=10)

    legend = [Line2D([], [], color="tab:blue", lw=1.5, label="attached (a tip below still adheres)"),
              Line2D([], [], color="tab:red", lw=1.5, label="released (every tip below let go)"),
              Line2D([], [], color="tab:green", marker="o", ls="", ms=4, label="tip attached"),
              Line2D([], [], color="tab:red", marker="o", ls="", ms=4, label="tip released")]
    tips0 = ss.seta.tip_nodes[0]
    # one box for every pick: the tip array and the branches up to a few spatula heights above it
    t_all = np.vstack([result.rows[idx].state.positions()[tips0] for idx in picks.values()]) * um
    pad = 0.1 * np.ptp(t_all[:, :2], axis=0).max()
    lo = np.array([t_all[:, 0].min() - pad, t_all[:, 1].min() - pad, min(t_all[:, 2].min(), 0.0) - 0.1])
    hi = np.array([t_all[:, 0].max() + pad, t_all[:, 1].max() + pad, t_all[:, 2].max() + 4.0 * ss.seta.params.H_sp * um])
    for j, (k, idx) in enumerate(picks.items()):
        r = result.rows[idx]
        x = r.state.positions()
        t = x[tips0] * um
        att = ss.tips.attached(r.state)
        b3 = fig.add_subplot(grid[0, 1 + j], projection="3d")
        _seta_lines(b3, ss.seta, ss, r.state, x, um, zoom=(lo, hi))
        b3.scatter(t[:, 0], t[:, 1], t[:, 2], s=5, c=np.where(att, "tab:green", "tab:red"), depthshade=False)
        b3.set_xlim(lo[0], hi[0])
        b3.set_ylim(lo[1], hi[1])
        b3.set_zlim(lo[2], hi[2])
        b3.set_box_aspect((1.0, (hi[1] - lo[1]) / (hi[0] - lo[0]), 0.6), zoom=0.85)
        for axis in (b3.xaxis, b3.yaxis, b3.zaxis):
            axis.set_major_locator(MaxNLocator(4))
        b3.tick_params(labelsize=7, pad=1)
        b3.set_xlabel("x (µm)", labelpad=2)
        b3.set_ylabel("y (µm)", labelpad=2)
        b3.set_zlabel("z (µm)", labelpad=2)
        b3.view_init(elev=22, azim=-60)
        b3.set_title(f"{k}: u = {r.u * um:.2f} µm, {r.n_attached} of {len(tips0)} tips attached\n"
                     "the tip array and the branches above it (height stretched)", fontsize=9)
        if j == 0:
            b3.legend(handles=legend, fontsize=7, loc="upper left", bbox_to_anchor=(0.0, 1.0), framealpha=0.9)
    side = fig.add_subplot(grid[1, :])
    for j, (k, idx) in enumerate(picks.items()):
        r = result.rows[idx]
        x = r.state.positions()
        off = np.array([j * (np.ptp(x[:, 0]) * um + 10.0), 0.0, 0.0])
        _seta_lines(side, ss.seta, ss, r.state, x + off / um, um, lw=0.6)
        side.annotate(f"{k}: u = {r.u * um:.2f} µm", (x[:, 0].min() * um + off[0], x[:, 2].max() * um),
                      textcoords="offset points", xytext=(0, -4), va="top", weight="bold", fontsize=9)
    side.axhline(0.0, color="0.6", lw=2.0)
    side.set_aspect("equal")
    side.set_xlabel("x (µm; the second seta shifted right for the view)")
    side.set_ylabel("z (µm)")
    side.set_title("the whole seta, side view to scale (equal aspect); substrate at z = 0", fontsize=10)
    side.legend(handles=legend[:2], fontsize=8, loc="upper right", framealpha=0.9)
    if title:
        fig.suptitle(title)
    fig.tight_layout(rect=(0.0, 0.0, 1.0, 0.97))
    fig.savefig(path, dpi=120)
    plt.close(fig)


def spatula_path_figure(path, result, out, title: str = "") -> None:
    """P(u) of the continuation's path (stable pieces solid, unstable dashed, folds C and D marked)
    over the protocol's recorded curve (grey), beside the energy barriers of the two jumps."""
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(14, 5.6), gridspec_kw={"width_ratios": [1.3, 1]})
    proto = np.array([(result.u(r), r.P) for r in result.rows[result.labels["B"]:]])  # from B on, in order
    ax.plot(proto[:, 0], proto[:, 1], "-", color="0.75", lw=4.0, zorder=1, label="protocol (steps and jumps)")
    c = path.columns
    seg = c["segment"]
    for k in np.unique(seg):
        on = seg == k
        stable = bool(c["stable"][on][0])
        ax.plot(c["u_nm"][on], c["P_nN"][on], "-" if stable else "--", lw=1.6, zorder=3,
                color="tab:blue" if stable else "tab:red")
    ax.plot([], [], "-", color="tab:blue", label="continuation: stable")
    ax.plot([], [], "--", color="tab:red", label="continuation: unstable")
    for name, f, color in (("C", path.fold_C, "tab:red"), ("D", path.fold_D, "tab:green")):
        ax.plot(f["u_nm"], f["P_nN"], "o", color=color, ms=8, mec="w", zorder=5)
        ax.annotate(f"{name}: u = {f['u_nm']:.3f} nm", (f["u_nm"], f["P_nN"]), textcoords="offset points",
                    xytext=(8, 6), fontsize=10, weight="bold", color=color)
    ax.axhline(0.0, color="0.7", lw=0.8)
    ax.set_xlabel("clamp displacement u from state B (nm)")
    ax.set_ylabel("P (nN; > 0 pulls the pad off)")
    ax.set_title(f"S-shaped equilibrium path; hysteresis {path.hysteresis_aJ():.1f} aJ per cycle", fontsize=10)
    ax.legend(loc="upper left", fontsize=8)
    ax.grid(alpha=0.3)
    b = path.barriers()
    bx.plot(b["u_nm"], b["jump_off_aJ"], color="tab:red", label="jump-off (pull branch to unstable)")
    bx.plot(b["u_nm"], b["jump_to_contact_aJ"], color="tab:green", label="jump-to-contact (released to unstable)")
    bx.set_xlabel("clamp displacement u (nm)")
    bx.set_ylabel("energy barrier: clamp work along the path (aJ)")
    bx.set_title("barriers between u_D and u_C", fontsize=10)
    bx.legend(fontsize=8)
    bx.grid(alpha=0.3)
    if title:
        fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(out, dpi=130)
    plt.close(fig)
