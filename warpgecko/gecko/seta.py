"""The seta model (paper section 2.2, eqs. 1-2, tables 1-2; soft variant of section 6).

Units: lengths nm (reports in um where the name says ``_um``), E in GPa (= nN/nm^2).

Construction (``shared/NOTES.md``, "Seta geometry"):

* Levels i = 0..4 branch at heights H_0 (the top point) and H_i = eta^(4-i) H_sp, i = 1..4
  (table 1; H_4 = H_sp). The tips are "level 5" at Z = 0.
* Side view (X-Z), eq. (1): two hyperbolas X^2/C1^2 - Z^2/C2^2 = 1 with C1 = 0.5 D0 and 1.5 D0,
  C2 = C1 tan(alpha_se), i.e. X(Z) = sqrt(C1^2 + Z^2 / tan^2 alpha_se).
  Front view (Y-Z), eq. (2): Z/C4 = C3/|Y| - 1, i.e. |Y|(Z) = C3 / (1 + Z/C4), C3 = 0.5 D0, C4 = 0.4 D0.
* At level i >= 1 the X-interval between the two side-view hyperbolas and the Y-interval
  [-|Y|, |Y|] are each cut into 2^(i-1) equal parts; the branching points are the midpoints, a
  2^(i-1) x 2^(i-1) grid (index (a, b): a along X, b along Y). The 256 tips are the 16 x 16 grid at
  Z = 0. The top point is the midpoint of the side-view interval at Z = H_0, with Y = 0.
* Point (a, b) of a grid has the parent (a // 2, b // 2) on the grid one level up. Branch level i
  joins the level-i points to the level-(i+1) points: 1 + 4 + 16 + 64 + 256 = 341 straight branches.
* Branch radius of level i (table 1): R_i = gamma^(4-i) R_sp for i = 1..4 and R_0 = R_sh for the
  shaft. Table 1 states R_0 = gamma^4 R_sp = R_sh; the defaults satisfy it (40 x 50 nm = 2000 nm, to
  rounding), and so does the soft variant; for other parameters the shaft takes R_sh and the report
  gives ``R_sh_over_gamma4_R_sp`` so a mismatch is visible.

Numbers of the default construction (asserted in tests/test_seta_geometry.py): greatest side-view
(X-Z) extent from the top point to the farthest tip L_se = 93.26 um (paper: 93.26 um); full 3D
distance 93.47 um; shaft segment L_sh = 75.77 um -- the paper says 64.84 um, a discrepancy NOTES.md
records as unresolved; the construction is not tuned to it.
"""
from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ..model import Model
from ..network import RodNetwork
from ..sections import Material, Section
from ..validation import in_range, positive, positive_int

N_LEVELS = 5  #: branch levels 0..4
N_TIPS = 256  #: 16 x 16
N_BRANCHES = sum(4**i for i in range(N_LEVELS))  #: 341


@dataclass(frozen=True)
class SetaParams:
    """Seta parameters (table 2). Lengths in nm, E in GPa, angles in degrees.

    H0: height of the top point (nm); D0: base width (nm), sets the hyperbolas of eqs. (1)-(2);
    alpha_se_deg: seta inclination, C2 = C1 tan(alpha_se) in eq. (1); R_sh, R_sp: shaft and spatula
    radius (nm); eta: height ratio of consecutive levels, H_i = eta^(4-i) H_sp (table 1, must be
    > 1 so the levels descend); gamma: radius ratio of consecutive levels, R_i = gamma^(4-i) R_sp;
    H_sp: height of the adhering spatula (nm; the paper's 670 -- written "670 um" there, a typo --
    callers pass what their spatula run gave); E, nu: beta-keratin; n_per_branch: rod edges per
    branch (the paper uses 5: 341 x 5 = 1705 elements).
    """

    H0: float = 49140.0
    D0: float = 13500.0
    alpha_se_deg: float = 30.0
    R_sh: float = 2000.0
    R_sp: float = 50.0
    eta: float = 2.417
    gamma: float = 40.0**0.25
    H_sp: float = 670.0
    E: float = 2.0
    nu: float = 0.2
    n_per_branch: int = 5

    def __post_init__(self):
        positive("H0 (seta height, nm)", self.H0)
        positive("D0 (seta base width, nm)", self.D0)
        in_range("alpha_se_deg (seta inclination, degrees)", self.alpha_se_deg, 0.0, 90.0)
        positive("R_sh (shaft radius, nm)", self.R_sh)
        positive("R_sp (spatula radius, nm)", self.R_sp)
        in_range("eta (level height ratio)", self.eta, 1.0, np.inf)
        positive("gamma (level radius ratio)", self.gamma)
        positive("H_sp (spatula height, nm)", self.H_sp)
        positive("E (Young's modulus, GPa)", self.E)
        in_range("nu (Poisson's ratio)", self.nu, -1.0, 0.5)
        object.__setattr__(self, "n_per_branch", positive_int("n_per_branch (edges per branch)", self.n_per_branch))
        H1 = self.eta**3 * self.H_sp
        if not self.H0 > H1:
            raise ValueError(f"H0 (seta height, nm) must be > H_1 = eta^3 H_sp = {H1:.6g} nm so the shaft "
                             f"descends; got {self.H0!r}")

    def soft(self, factor: float = 1.5) -> "SetaParams":
        """The soft seta of section 6: D0, H0 and every level height (through H_sp) x ``factor``,
        the radii R_sh, R_sp and E / ``factor``. The lateral stiffness ~ E R^4 / L^3 drops by
        factor^8 (25.6 for 1.5)."""
        f = float(positive("factor (soft seta scale)", factor))
        return replace(self, H0=self.H0 * f, D0=self.D0 * f, H_sp=self.H_sp * f,
                       R_sh=self.R_sh / f, R_sp=self.R_sp / f, E=self.E / f)

    # ------------------------------------------------------------------ table 1
    def heights(self) -> np.ndarray:
        """H_0..H_4 (nm): H_0 = H0, H_i = eta^(4-i) H_sp (table 1)."""
        return np.array([self.H0] + [self.eta ** (4 - i) * self.H_sp for i in range(1, N_LEVELS)])

    def radii(self) -> np.ndarray:
        """R_0..R_4 (nm): R_0 = R_sh, R_i = gamma^(4-i) R_sp for i >= 1 (table 1)."""
        return np.array([self.R_sh] + [self.gamma ** (4 - i) * self.R_sp for i in range(1, N_LEVELS)])


# ---------------------------------------------------------------------- geometry (numpy)
def side_interval(p: SetaParams, Z) -> tuple[np.ndarray, np.ndarray]:
    """X (nm) of the inner and outer side-view hyperbolas of eq. (1) at height Z (nm):
    X = C1 sqrt(1 + Z^2/C2^2), C1 = 0.5 D0 and 1.5 D0, C2 = C1 tan(alpha_se)."""
    t = np.tan(np.radians(p.alpha_se_deg))
    Z = np.asarray(Z, dtype=float)
    return tuple(C1 * np.sqrt(1.0 + (Z / (C1 * t)) ** 2) for C1 in (0.5 * p.D0, 1.5 * p.D0))


def front_halfwidth(p: SetaParams, Z) -> np.ndarray:
    """|Y| (nm) of the front-view hyperbolas of eq. (2) at height Z (nm): C3 / (1 + Z/C4),
    C3 = 0.5 D0, C4 = 0.4 D0."""
    return 0.5 * p.D0 / (1.0 + np.asarray(Z, dtype=float) / (0.4 * p.D0))


def branching_points(p: SetaParams) -> list[np.ndarray]:
    """Points (nm) of levels 0..5: level 0 the top point, shape (1, 1, 3); level i = 1..4 the
    2^(i-1) x 2^(i-1) grid at Z = H_i; level 5 the 16 x 16 tips at Z = 0. Entry [a, b] of a grid:
    a-th midpoint along X, b-th along Y."""
    H = np.append(p.heights(), 0.0)
    x_in, x_out = side_interval(p, H[0])
    out = [np.array([[[0.5 * (x_in + x_out), 0.0, H[0]]]])]
    for i in range(1, N_LEVELS + 1):
        n, Z = 2 ** (i - 1), H[i]
        x_in, x_out = side_interval(p, Z)
        y = front_halfwidth(p, Z)
        mid = (np.arange(n) + 0.5) / n
        X, Y = np.meshgrid(x_in + mid * (x_out - x_in), -y + mid * 2.0 * y, indexing="ij")
        out.append(np.stack([X, Y, np.full_like(X, Z)], axis=-1))
    return out


@dataclass(frozen=True)
class BranchTable:
    """The 341 branches, level by level, row-major over the (a, b) grid index of their lower end.
    level, parent (-1 for the shaft), tip (0..255 = 16 a + b for level 4, else -1), start/end (nm)."""

    level: np.ndarray
    parent: np.ndarray
    tip: np.ndarray
    start: np.ndarray
    end: np.ndarray


def branches(p: SetaParams) -> BranchTable:
    """Branch table of the construction: branch level i runs from a level-i point to a level-(i+1)
    point; a branch ending at grid index (a, b) of level i+1 starts at (a // 2, b // 2)."""
    pts = branching_points(p)
    level, parent, tip, start, end = [], [], [], [], []
    offset = [0]
    for i in range(N_LEVELS):
        offset.append(offset[-1] + 4**i)
    for i in range(N_LEVELS):
        n = pts[i + 1].shape[0]  # lower-end grid size: 1 for the shaft, 2^i for i >= 1
        for a in range(n):
            for b in range(n):
                level.append(i)
                parent.append(-1 if i == 0 else offset[i - 1] + (a // 2) * (n // 2) + b // 2)
                tip.append(a * n + b if i == N_LEVELS - 1 else -1)
                start.append(pts[i][a // 2, b // 2])
                end.append(pts[i + 1][a, b])
    return BranchTable(np.array(level), np.array(parent), np.array(tip), np.array(start), np.array(end))


def geometry_report(p: SetaParams) -> dict:
    """Counts and lengths of the construction.

    L_se_um: greatest side-view (X-Z projection) distance from the top point to a tip (um; paper
    L_se = 93.26 um); L_se_3d_um: greatest 3D distance to a tip (um); L_sh_um: length of the shaft
    segment, top point to the first branching point (um; paper 64.84 um, this construction 75.77 --
    see the module docstring); H_nm, R_nm: H_0..H_4 and R_0..R_4 (nm)."""
    pts = branching_points(p)
    top, tips = pts[0][0, 0], pts[N_LEVELS].reshape(-1, 3)
    d = tips - top
    R = p.radii()
    return {
        "n_branches": N_BRANCHES,
        "n_tips": len(tips),
        "n_elements": N_BRANCHES * p.n_per_branch,
        "L_se_um": float(np.hypot(d[:, 0], d[:, 2]).max()) / 1e3,
        "L_se_3d_um": float(np.linalg.norm(d, axis=1).max()) / 1e3,
        "L_sh_um": float(np.linalg.norm(pts[1][0, 0] - top)) / 1e3,
        "H_nm": p.heights(),
        "R_nm": R,
        "R_sh_over_gamma4_R_sp": float(p.R_sh / (p.gamma**4 * p.R_sp)),
    }


# ---------------------------------------------------------------------- rod network
@dataclass
class Seta:
    """A built seta. Per-copy arrays hold global (batch) indices of ``model``; per-edge and
    per-branch arrays describe one copy, in its own numbering (``model.each_copy`` maps them);
    ``local_top``, ``local_top_frame`` and ``local_tips`` are the copy-local ones for effects."""

    params: SetaParams
    network: RodNetwork
    model: Model
    top_nodes: np.ndarray  # (copies,) the top node, for a Clamp
    top_frames: np.ndarray  # (copies,) the boundary frame at the top node, for a Clamp
    tip_nodes: np.ndarray  # (copies, 256) tip t = 16 a + b of the 16 x 16 grid
    edge_level: np.ndarray  # (n_edges,) branch level 0..4 of each edge
    edge_branch: np.ndarray  # (n_edges,) branch index 0..340
    branch_level: np.ndarray  # (341,)
    branch_parent: np.ndarray  # (341,) -1 for the shaft
    branch_tip: np.ndarray  # (341,) tip index 0..255 of level-4 branches, -1 otherwise
    branch_edges: np.ndarray  # (341, n_per_branch) edges of each branch, top to bottom
    report: dict
    local_top: int = 0  # the top node, copy-local
    local_top_frame: int = 0  # the top's boundary frame, copy-local
    local_tips: np.ndarray | None = None  # (256,) the tips, copy-local


def build_seta(params: SetaParams | None = None, copies: int = 1, dtype="float64", device=None) -> Seta:
    """Rod network and Model of ``copies`` identical setae (see the module docstring).

    Each branch is a straight polyline of ``n_per_branch`` edges with a solid circular section of
    diameter 2 R_i (Material(E, nu)), hinged along the branch and, at each branching point, between
    the parent's last edge and each child's first edge. The shaft's first edge gets a boundary
    frame at the top node: clamp ``top_nodes`` and ``top_frames`` to hold the seta.
    Material frames: d3 along the edge, d1 the part of the global Y axis normal to it (d2 = d3 x d1).
    Every branch descends (Z drops from H_i to H_(i+1) < H_i), so no edge is parallel to Y.
    """
    p = SetaParams() if params is None else params
    if not isinstance(p, SetaParams):
        raise ValueError(f"params must be a SetaParams or None; got {type(p).__name__}")
    copies = positive_int("copies", copies)
    bt = branches(p)
    R = p.radii()
    mat = Material(p.E, p.nu)
    sections = [Section.circle(2.0 * r, p.nu) for r in R]
    d1 = np.array([0.0, 1.0, 0.0])
    n = p.n_per_branch
    s = np.linspace(0.0, 1.0, n + 1)[:, None]

    net = RodNetwork()
    top = net.add_node(bt.start[0])
    branch_edges = np.zeros((N_BRANCHES, n), dtype=np.int64)
    end_node = np.zeros(N_BRANCHES, dtype=np.int64)
    for k in range(N_BRANCHES):
        lv, par = int(bt.level[k]), int(bt.parent[k])
        start_node = top if par < 0 else int(end_node[par])
        pts = bt.start[k] + s * (bt.end[k] - bt.start[k])
        edges = net.add_polyline(pts, sections[lv], mat, d1=d1, start_node=start_node)
        branch_edges[k] = edges
        end_node[k] = net.edge_nodes(edges[-1])[1]
        if par >= 0:
            net.add_hinge(int(branch_edges[par, -1]), edges[0])
    top_frame = net.add_boundary_frame(int(branch_edges[0, 0]))

    edge_branch = np.empty(net.n_edges, dtype=np.int64)
    edge_branch[branch_edges.ravel()] = np.repeat(np.arange(N_BRANCHES), n)
    tips = np.full(N_TIPS, -1, dtype=np.int64)
    is_tip = bt.tip >= 0
    tips[bt.tip[is_tip]] = end_node[is_tip]

    model = Model(net, copies=copies, dtype=dtype, device=device)
    return Seta(
        params=p, network=net, model=model,
        top_nodes=model.each_copy("node", [top]).ravel(),
        top_frames=model.each_copy("frame", [top_frame]).ravel(),
        tip_nodes=model.each_copy("node", tips),
        edge_level=bt.level[edge_branch], edge_branch=edge_branch,
        branch_level=bt.level, branch_parent=bt.parent, branch_tip=bt.tip, branch_edges=branch_edges,
        report=geometry_report(p), local_top=int(top), local_top_frame=int(top_frame), local_tips=tips,
    )
