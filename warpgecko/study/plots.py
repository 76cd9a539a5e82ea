"""A study's figures (matplotlib, Agg): P_max, release displacement and H_sp against each varied
parameter (the paper's two studies, sec. 2.3 and 5), and for a random study the distribution of
P_max with what it implies for the seta's upper bound and tip law."""
from __future__ import annotations

import itertools

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..gecko import paper  # noqa: E402
from ..gecko.tip_law import TipLaw  # noqa: E402
from .tables import N_TIPS, seta_bound  # noqa: E402

QUANTITIES = (("P_max_nN", "P_max (nN)"), ("u_release_nm", "release displacement (nm)"), ("H_sp_nm", "H_sp (nm)"))
#: at most this many lines (combinations of the other parameters) per panel; beyond, points only
MAX_LINES = 8


def _settings(spec) -> str:
    return f"{spec.accuracy} preset" + "".join(f", {k} {v}" for k, v in spec.overrides.items())


def parameter_figure(spec, rows, p: str, path) -> None:
    """P_max, release displacement and H_sp against parameter ``p``: one line per combination of
    the other varied parameters (grid, up to ``MAX_LINES``), else points; failed variants as red
    crosses on the axis; the paper's spatula value as a dotted line."""
    ok = [r for r in rows if r["status"] == "ok"]
    bad = [r for r in rows if r["status"] != "ok"]
    others = [q for q in spec.varied if q != p]
    groups = sorted({tuple(r[q] for q in others) for r in ok})
    lines = spec.kind == "grid" and len(groups) <= MAX_LINES
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.4))
    for ax, (key, label) in zip(axes, QUANTITIES):
        if lines:
            for g, color in zip(groups, itertools.cycle(plt.rcParams["axes.prop_cycle"].by_key()["color"])):
                pts = sorted((r[p], r[key]) for r in ok if tuple(r[q] for q in others) == g)
                x, y = np.array(pts).T
                name = ", ".join(f"{q}={v:.4g}" for q, v in zip(others, g))
                ax.plot(x, y, "o-", ms=4, color=color, label=name or None)
        else:
            ax.plot([r[p] for r in ok], [r[key] for r in ok], "o", ms=3, alpha=0.6)
        ref = paper.SPATULA.get(key)
        if ref:
            ax.axhline(ref, color="k", ls=":", lw=1, label=f"paper {ref} (its spatula, table 2)")
        if bad:
            lo, hi = ax.get_ylim()
            ax.plot([r[p] for r in bad], [lo] * len(bad), "x", color="tab:red", ms=8, clip_on=False,
                    label=f"failed ({len(bad)})")
            ax.set_ylim(lo, hi)
        ax.set_xlabel(p)
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    handles, labels = axes[0].get_legend_handles_labels()
    if labels:
        axes[0].legend(fontsize=7)
    fig.suptitle(f"spatula {spec.kind} study: {len(ok)} of {len(rows)} variants ok, against {p} "
                 f"({_settings(spec)})")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def distribution_figure(spec, rows, laws: list[dict], path) -> None:
    """Random study: histogram and CDF of P_max (top axes: N_TIPS x P_max in uN), the upper bound of
    a seta whose tips each carry their own spatula (bootstrap of N_TIPS draws), and the attached
    branch A-B-C of the fitted tip laws."""
    P = np.array([r["P_max_nN"] for r in rows if r["status"] == "ok"])
    bound = seta_bound(P, seed=spec.random["seed"])
    fig, ((a, b), (c, d)) = plt.subplots(2, 2, figsize=(13, 9))
    to_uN = (lambda x: x * N_TIPS * 1e-3, lambda y: y / (N_TIPS * 1e-3))
    a.hist(P, bins=max(5, min(40, len(P) // 3)), color="tab:blue", alpha=0.8)
    a.set_xlabel("spatula P_max (nN)")
    a.set_ylabel("variants")
    x = np.sort(P)  # the empirical CDF from 0, its steps marked where there are few variants
    b.plot(np.concatenate([x[:1], x]), np.arange(len(P) + 1) / max(len(P), 1), drawstyle="steps-post",
           marker="o" if len(P) < 50 else None, ms=3)
    b.set_ylim(0.0, 1.02)
    b.set_xlabel("spatula P_max (nN)")
    b.set_ylabel("CDF")
    for ax in (a, b):
        ax.axvline(paper.SPATULA["P_max_nN"], color="k", ls=":", lw=1, label=f"paper {paper.SPATULA['P_max_nN']} nN")
        ax.secondary_xaxis("top", functions=to_uN).set_xlabel(f"{N_TIPS} x P_max (µN): the seta's upper bound")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    draws = bound["own_spatulae_draws_uN"]
    c.hist(draws, bins=40, color="tab:green", alpha=0.8)
    c.axvline(N_TIPS * P.mean() * 1e-3, color="tab:blue", lw=1.5, label=f"{N_TIPS} x mean P_max")
    c.axvline(paper.STIFF_SETA["upper_bound_uN"], color="k", ls=":", lw=1,
              label=f"paper {paper.STIFF_SETA['upper_bound_uN']} µN")
    c.set_xlabel(f"upper bound of a seta of {N_TIPS} tips, each its own spatula (µN)")
    c.set_ylabel("bootstrap resamples")
    c.legend(fontsize=8)
    c.grid(alpha=0.3)
    for entry in laws[:40]:
        law = TipLaw.from_dict(entry["tip_law"])
        u = np.linspace(law.u_A, law.u_C, 200)
        d.plot(u, law.attached(u)[0], lw=0.8, alpha=0.6)
    d.set_xlabel("u (nm)")
    d.set_ylabel("P (nN), attached branch A-B-C of the tip law")
    d.set_title(f"fitted tip laws ({min(len(laws), 40)} of {len(laws)})", fontsize=9)
    d.grid(alpha=0.3)
    cv = ", ".join(f"{k} {v:g}" for k, v in spec.random["cv"].items()) + f"; {_settings(spec)}"
    fig.suptitle(f"random spatula study: {len(P)} of {len(rows)} variants ok (coefficients of variation: {cv}); "
                 f"P_max {P.mean():.3g} ± {P.std(ddof=1) if len(P) > 1 else 0:.2g} nN")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def study_figures(spec, rows, laws, folder) -> list[str]:
    """All figures of a study into ``folder``; returns their file names."""
    names = []
    if not any(r["status"] == "ok" for r in rows):
        return names
    for p in spec.varied:
        names.append(f"study_vs_{p}.png")
        parameter_figure(spec, rows, p, folder / names[-1])
    if spec.kind == "random":
        names.append("study_distribution.png")
        distribution_figure(spec, rows, laws, folder / names[-1])
    return names
