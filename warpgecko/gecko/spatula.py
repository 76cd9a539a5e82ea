"""The spatula submodel (paper sections 2.3 and 5, table 2).

S runs from the pad tip (S = 0) to the clamped shaft end (S = L_sp). Width (``../shared/NOTES.md``):
the tip corners are rounded by circles of radius r_p,
    w = w_p - 2 (r_p - sqrt(r_p^2 - (r_p - S)^2))        for S < r_p,
linear from w_p at r_p to w_s1 at L_p, linear to w_s2 at L_sp. Sections (eq. 3): a rectangle h x w
on the pad (h along d1, the pad normal), a circle of diameter w on the shaft, and a linear
transition of every section constant over 250 < S < 400 nm (the paper's dashed line in Fig. 5c,
for A and I). Each edge takes the section at its midpoint; the adhesion uses w(S) at its Gauss
points. The undeformed spatula is straight, inclined by alpha_sp to the substrate, with the lowest
corner of its tip ``initial_gap`` above the substrate; the shaft end is clamped (position and the
cross-section at the node).
"""
from __future__ import annotations

from dataclasses import asdict, dataclass, replace

import numpy as np

from ..effects.adhesion import QUADRATURES, VARIANTS, PadAdhesion
from ..effects.clamp import Clamp
from ..effects.elasticity import Elasticity
from .lennard_jones import max_attraction
from ..model import Model
from ..network import RodNetwork
from ..scene import Scene
from ..sections import Material, Section
from ..validation import choice, in_range, positive, positive_int


@dataclass(frozen=True)
class SpatulaParams:
    """Table 2 and 3 of the paper (lengths nm, E GPa, A_H aJ) plus the discretisation."""

    L_sp: float = 1000.0
    L_p: float = 300.0
    alpha_sp_deg: float = 60.0
    h: float = 10.0
    w_p: float = 250.0
    w_s1: float = 90.0
    w_s2: float = 120.0
    r_p: float = 50.0
    transition: tuple = (250.0, 400.0)
    E: float = 2.0
    nu: float = 0.2
    A_H: float = 0.1
    r0: float = 0.4
    n_pad: int = 300
    n_shaft: int = 35
    n_gauss: int = 2
    adhesion: str = "paper"
    quadrature: str = "exact"
    initial_gap: float = 10.0

    def __post_init__(self):
        for name in ("L_sp", "L_p", "h", "w_p", "w_s1", "w_s2", "r_p", "A_H", "r0", "initial_gap"):
            positive(f"{name} (nm)" if name not in ("A_H",) else "A_H (aJ)", getattr(self, name))
        positive("E (GPa)", self.E)
        in_range("nu (Poisson's ratio)", self.nu, -1.0, 0.5)
        in_range("alpha_sp_deg (spatula inclination, degrees)", self.alpha_sp_deg, 0.0, 90.0, hi_open=False)
        in_range("L_p (pad length, nm)", self.L_p, self.r_p, self.L_sp)
        t0, t1 = self.transition
        in_range("transition start (nm)", t0, 0.0, self.L_p, hi_open=False)
        in_range("transition end (nm)", t1, self.L_p, self.L_sp, lo_open=False)
        if not self.r_p <= self.w_p / 2.0:
            raise ValueError(f"r_p (tip corner radius, nm) must lie in (0, w_p/2 = {self.w_p / 2}]; got {self.r_p}")
        positive_int("n_pad (pad elements)", self.n_pad)
        positive_int("n_shaft (shaft elements)", self.n_shaft)
        in_range("n_gauss (quadrature points per pad element)", self.n_gauss, 0, 6)
        choice("adhesion", self.adhesion, VARIANTS)
        choice("quadrature", self.quadrature, QUADRATURES)

    def with_(self, **kw) -> "SpatulaParams":
        return replace(self, **kw)

    def as_dict(self) -> dict:
        return asdict(self)

    # ------------------------------------------------------------------ geometry
    def width(self, S) -> np.ndarray:
        """w(S) in nm (vectorised)."""
        S = np.asarray(S, dtype=float)
        rp, Lp = self.r_p, self.L_p
        corner = self.w_p - 2.0 * (rp - np.sqrt(np.clip(rp**2 - (rp - S) ** 2, 0.0, None)))
        pad = self.w_p + (self.w_s1 - self.w_p) * (S - rp) / (Lp - rp)
        shaft = self.w_s1 + (self.w_s2 - self.w_s1) * (S - Lp) / (self.L_sp - Lp)
        return np.where(S < rp, corner, np.where(S < Lp, pad, shaft))

    def section(self, S: float) -> Section:
        """Section at S: rectangle on the pad, circle on the shaft, linear blend over the transition."""
        t0, t1 = self.transition
        rect = lambda s: Section.rectangle(self.h, float(self.width(s)), self.nu)  # noqa: E731
        circ = lambda s: Section.circle(float(self.width(s)), self.nu)  # noqa: E731
        if S <= t0:
            return rect(S)
        if S >= t1:
            return circ(S)
        return Section.blend(rect(t0), circ(t1), (S - t0) / (t1 - t0))

    def pad_area_um2(self) -> float:
        """Integral of w over the pad, in um^2 (the paper: 'about 0.055')."""
        S = np.linspace(0.0, self.L_p, 200001)
        return float(np.trapezoid(self.width(S), S)) * 1e-6

    def rigid_pulloff_uN(self) -> float:
        """The overestimate of the paper: max |T| of eq. (21) times the pad area, uN."""
        return max_attraction(self.A_H, self.r0)[0] * self.pad_area_um2() * 1e6 * 1e-3

    @property
    def alpha(self) -> float:
        return np.deg2rad(self.alpha_sp_deg)

    def node_S(self) -> np.ndarray:
        pad = np.linspace(0.0, self.L_p, self.n_pad + 1)
        shaft = np.linspace(self.L_p, self.L_sp, self.n_shaft + 1)[1:]
        return np.concatenate([pad, shaft])


#: parameters every copy of one batch shares (the mesh and the adhesion law's discretisation)
BATCH_SHARED = ("n_pad", "n_shaft", "n_gauss", "adhesion", "quadrature")


@dataclass
class Spatula:
    """A spatula scene of one or more copies; ``params`` is copy 0's, ``copy_params`` every copy's.
    ``S``: reference arc length of each node of copy 0 (nm; ``copy_S``: every copy's, shape
    (n_copies, n_nodes)); ``clamp_height0``: copy 0's clamp height of the initial (straight, free)
    state (nm; ``clamp_heights0``: every copy's)."""

    params: SpatulaParams
    scene: Scene
    adhesion: PadAdhesion
    clamp: Clamp
    S: np.ndarray
    clamp_nodes: np.ndarray  # per copy
    clamp_height0: float
    copy_params: tuple = ()
    copy_S: np.ndarray | None = None
    clamp_heights0: np.ndarray | None = None

    @property
    def model(self) -> Model:
        return self.scene.model


def spatula_network(p: SpatulaParams) -> tuple[RodNetwork, int]:
    S = p.node_S()
    a = p.alpha
    t = np.array([np.cos(a), 0.0, np.sin(a)])
    d1 = np.array([-np.sin(a), 0.0, np.cos(a)])  # pad normal, pointing away from the substrate
    tip = np.array([0.0, 0.0, 0.5 * p.h * np.cos(a) + p.initial_gap])
    mid = 0.5 * (S[:-1] + S[1:])
    net = RodNetwork()
    edges = net.add_polyline(tip + S[:, None] * t, [p.section(s) for s in mid], Material(p.E, p.nu), d1=d1)
    bf = net.add_boundary_frame(edges[-1])
    return net, bf


def build_spatula(params: SpatulaParams | list[SpatulaParams] | None = None, copies: int = 1, dtype="float64",
                  device=None) -> Spatula:
    """The spatula scene: elasticity, pad adhesion (``params.adhesion``) and the shaft-end clamp.
    ``params``: one ``SpatulaParams`` (repeated ``copies`` times) or a list, one per copy, which
    may differ in everything but ``BATCH_SHARED`` (the mesh and the adhesion's discretisation)."""
    if isinstance(params, (list, tuple)):
        ps = list(params)
        if not ps or not all(isinstance(q, SpatulaParams) for q in ps):
            raise ValueError("params must be a SpatulaParams or a non-empty list of SpatulaParams")
        for name in BATCH_SHARED:
            values = {getattr(q, name) for q in ps}
            if len(values) > 1:
                raise ValueError(f"the copies of one batch must share {name} (got {sorted(map(str, values))}); "
                                 "run copies that differ in it in separate batches")
    else:
        ps = [params or SpatulaParams()] * positive_int("copies", copies)
    built = {}
    for q in ps:
        if q not in built:
            built[q] = spatula_network(q)
    nets = [built[q][0] for q in ps]
    p, (net, bf) = ps[0], built[ps[0]]
    model = Model(nets, dtype=dtype, device=device)
    S_all = np.array([q.node_S() for q in ps])
    edge_S = np.stack([S_all[:, :p.n_pad], S_all[:, 1:p.n_pad + 1]], axis=-1)
    adh = PadAdhesion(model, np.arange(p.n_pad), edge_S, [q.width for q in ps], [q.h for q in ps],
                      [q.A_H for q in ps], [q.r0 for q in ps], p.adhesion, p.quadrature, p.n_gauss)
    clamp = Clamp(model, nodes=[net.n_nodes - 1], frames=[bf])
    scene = Scene(model, [Elasticity(model), adh], [clamp], force_scale=1.0, length_scale=p.L_sp)
    heights = np.array([float(built[q][0].arrays()["node_X0"][-1, 2]) for q in ps])
    return Spatula(p, scene, adh, clamp, S_all[0], clamp.nodes, float(heights[0]), tuple(ps), S_all, heights)
