"""Timeline recordings of load-displacement runs to Rerun ``.rrd`` files (optional).

A :class:`Recorder` writes one ``.rrd`` file through its own ``rerun.RecordingStream`` (never the
global one, never a viewer), so several recordings can be open at once. Every recorded row is one
tick of two sequence timelines: ``load_step`` (the row's index) and the clamp displacement u in
integer units (``u_pm`` for the spatula, picometres; ``u_nm`` for the seta), so that a time-series
view on the u timeline plots the load-displacement curve against u. Geometry is logged in nm,
tractions in GPa, forces in nN (spatula) or uN (seta) as the entity names say. The scenario
recordings carry a saved blueprint (``spatula_blueprint``, ``seta_blueprint``: the 3D view beside
the curve, and the seta's attached-tips count), shown when the file is opened:
``rerun path/to/file.rrd``; on a machine without a display ``rerun --serve-web path/to/file.rrd``
serves the viewer to a browser, and ``rerun rrd stats path/to/file.rrd`` summarises the file.

Rerun is an optional dependency: importing this module does not import ``rerun``; it is imported only
when a :class:`Recorder` is created or :func:`read_recording` is called, and a clear ``RuntimeError``
is raised if it is missing. Written against rerun-sdk 0.41 (``rerun.RecordingStream``,
``RecordingStream.save(default_blueprint=)``/``set_time``/``log``, ``rerun.blueprint``,
``rerun.chunk.RrdReader`` for reading back).
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

TIMELINE = "load_step"
#: the u timelines: (name, its unit in nm)
U_SPATULA = ("u_pm", 1e-3)
U_SETA = ("u_nm", 1.0)
RERUN_REQUIREMENT = "rerun-sdk==0.41.*"

#: colours (RGB, uint8) used by the scenario helpers
GREY = (150, 150, 150)
NEUTRAL_BLUE = (70, 110, 200)
RED = (215, 40, 40)
GREEN = (40, 180, 70)

# diverging colormap (Moreland's "cool to warm"): negative -> blue, 0 -> light grey, positive -> red
_DIVERGING = np.array([[59, 76, 192], [221, 221, 221], [180, 4, 38]], dtype=np.float64)


def _import_rerun():
    """Import and return the ``rerun`` module, or raise a RuntimeError with the install hint."""
    try:
        import rerun as rr
    except ImportError as exc:  # also covers sys.modules['rerun'] = None
        raise RuntimeError(
            "warpgecko recordings need the Rerun SDK, which is not installed. Recording is optional; "
            f"to enable it run `pip install {RERUN_REQUIREMENT}` (it is listed in warpgecko's dependencies, "
            "so `pip install -e .` also pulls it in)."
        ) from exc
    return rr


def diverging_colors(values, cmap_range=None) -> np.ndarray:
    """Map scalars to RGB (uint8, shape (n, 3)) with a blue-grey-red diverging colormap.

    ``cmap_range = (lo, hi)``; if ``lo < 0 < hi`` the neutral grey sits at 0 and each side is scaled
    separately (so -|lo| is full blue, hi is full red); otherwise the range is mapped linearly with
    grey at its midpoint. ``None`` uses the symmetric range ``(-max|v|, max|v|)``. Values outside the
    range are clipped. Non-finite values are drawn grey.
    """
    v = np.asarray(values, dtype=np.float64).reshape(-1)
    if cmap_range is None:
        finite = v[np.isfinite(v)]
        m = float(np.max(np.abs(finite))) if finite.size else 0.0
        lo, hi = (-m, m) if m > 0 else (-1.0, 1.0)
    else:
        lo, hi = (float(cmap_range[0]), float(cmap_range[1]))
        if not hi > lo:
            raise ValueError(f"cmap_range must satisfy lo < hi, got {cmap_range!r}")
    if lo < 0.0 < hi:
        t = np.where(v < 0.0, v / -lo, v / hi)
    else:
        t = 2.0 * (v - lo) / (hi - lo) - 1.0
    t = np.clip(np.nan_to_num(t, nan=0.0, posinf=1.0, neginf=-1.0), -1.0, 1.0)
    neg = t < 0.0
    a = np.abs(t)[:, None]
    end = np.where(neg[:, None], _DIVERGING[0], _DIVERGING[2])
    rgb = (1.0 - a) * _DIVERGING[1] + a * end
    return np.rint(rgb).astype(np.uint8)


def _rgb(colors, n: int) -> np.ndarray:
    """Colours as uint8 (n, 3): one RGB triple broadcast to n, or n triples (0..255 ints or 0..1 floats)."""
    c = np.asarray(colors)
    if c.dtype.kind == "f":
        c = np.rint(np.clip(c, 0.0, 1.0) * 255.0) if c.size and c.max() <= 1.0 else np.clip(c, 0, 255)
    c = c.astype(np.uint8)
    if c.ndim == 1:
        if c.shape[0] not in (3, 4):
            raise ValueError(f"a colour must be RGB or RGBA, got shape {c.shape}")
        c = np.broadcast_to(c[:3], (n, 3))
    elif c.ndim == 2 and c.shape[0] == n and c.shape[1] in (3, 4):
        c = c[:, :3]
    else:
        raise ValueError(f"expected one colour or {n} colours, got shape {c.shape}")
    return np.ascontiguousarray(c)


def _points3(points, what: str) -> np.ndarray:
    p = np.asarray(points, dtype=np.float32)
    if p.ndim != 2 or p.shape[1] != 3:
        raise ValueError(f"{what} must have shape (n, 3), got {p.shape}")
    return p


class Recorder:
    """One ``.rrd`` timeline recording (geometry in nm, forces in nN, tractions in GPa).

    Call :meth:`step` to move to load step ``k`` (the ``load_step`` sequence timeline), then log the
    state of that step; :meth:`substrate` is logged once as static data. Use as a context manager or
    call :meth:`close` so the file gets its footer and is readable at once.

    Parameters
    ----------
    path : the ``.rrd`` file to write (parent directories are created; an existing file is overwritten).
    application_id : Rerun application id shown in the viewer.
    u_timeline : (name, unit in nm) of the displacement timeline that :meth:`step` sets when given u.
    blueprint : a function ``rerun.blueprint -> Blueprint`` (e.g. :func:`seta_blueprint`), saved in
        the file as its default layout; None: the viewer's heuristics.
    """

    def __init__(self, path, application_id: str = "warpgecko", u_timeline=U_SPATULA, blueprint=None):
        rr = _import_rerun()
        import uuid

        import rerun.blueprint as rrb

        self._rr = rr
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.u_timeline, self.u_unit = u_timeline[0], float(u_timeline[1])
        # an explicit stream (not the global one); a fresh recording id so recordings never merge
        self._rec = rr.RecordingStream(application_id=application_id, recording_id=uuid.uuid4())
        self._rec.save(str(self.path), default_blueprint=None if blueprint is None else blueprint(rrb))
        self._closed = False
        self.k = None
        # z is "up" (the substrate is the plane z = 0; setae are pulled along +z)
        self._rec.log("/", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)

    # -- context manager -------------------------------------------------------------------------
    def __enter__(self) -> "Recorder":
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        self.close()

    @property
    def stream(self):
        """The underlying ``rerun.RecordingStream`` (for logging anything not covered here)."""
        return self._rec

    def _check_open(self):
        if self._closed:
            raise RuntimeError(f"recording {self.path} is closed")

    # -- timeline --------------------------------------------------------------------------------
    def step(self, k: int, u_nm: float | None = None) -> None:
        """Set the ``load_step`` sequence timeline to ``k`` and, given ``u_nm``, the u timeline to
        u in its unit (rounded to an integer); later logs belong to that load step."""
        self._check_open()
        self.k = int(k)
        self._rec.set_time(TIMELINE, sequence=self.k)
        if u_nm is not None:
            self._rec.set_time(self.u_timeline, sequence=int(round(float(u_nm) / self.u_unit)))

    # -- static scene ----------------------------------------------------------------------------
    def substrate(self, x_range, y_range, z: float = 0.0, thickness: float | None = None,
                  color=GREY, name: str = "substrate") -> None:
        """Log the flat substrate as a static grey solid box whose top face is the plane ``z`` (nm).

        ``x_range``, ``y_range``: (min, max) extent in nm. ``thickness`` (nm) defaults to 1 % of the
        larger lateral extent; the box lies below ``z``.
        """
        self._check_open()
        rr = self._rr
        x0, x1 = (float(x_range[0]), float(x_range[1]))
        y0, y1 = (float(y_range[0]), float(y_range[1]))
        if not (x1 > x0 and y1 > y0):
            raise ValueError("substrate ranges must be (min, max) with min < max")
        t = 0.01 * max(x1 - x0, y1 - y0) if thickness is None else float(thickness)
        self._rec.log(
            name,
            rr.Boxes3D(
                centers=[[0.5 * (x0 + x1), 0.5 * (y0 + y1), float(z) - 0.5 * t]],
                half_sizes=[[0.5 * (x1 - x0), 0.5 * (y1 - y0), 0.5 * t]],
                colors=_rgb(color, 1),
                fill_mode=rr.components.FillMode.Solid,
            ),
            static=True,
        )

    # -- per-step data ---------------------------------------------------------------------------
    def scalar(self, name: str, value) -> None:
        """Log one scalar at the current load step (e.g. ``'curve/P_uN/equilibrium'``)."""
        self._check_open()
        self._rec.log(name, self._rr.Scalars(float(value)))

    def series(self, name: str, label: str, color, points: bool = False) -> None:
        """Name and colour the scalar series ``name`` (static): a line, or markers if ``points``."""
        self._check_open()
        rr = self._rr
        style = rr.SeriesPoints(names=label, colors=_rgb(color, 1)) if points else \
            rr.SeriesLines(names=label, colors=_rgb(color, 1))
        self._rec.log(name, style, static=True)

    def polyline(self, name: str, points, values=None, cmap_range=None, color=NEUTRAL_BLUE,
                 radius: float | None = None) -> None:
        """Log a centreline ``points`` (n, 3) in nm as line strips at the current load step.

        Without ``values``: one strip in ``color``. With ``values`` (n-1 per-segment scalars, e.g. the
        local traction in GPa): each segment is its own strip coloured by :func:`diverging_colors`
        over ``cmap_range`` (blue = attractive / negative, red = repulsive / positive).
        ``radius``: line radius in nm (``None``: the viewer's default).
        """
        self._check_open()
        p = _points3(points, "points")
        radii = None if radius is None else [float(radius)]
        if values is None:
            strips = [p]
            colors = _rgb(color, 1)
        else:
            v = np.asarray(values, dtype=np.float64).reshape(-1)
            if v.shape[0] != p.shape[0] - 1:
                raise ValueError(f"values must have n-1 = {p.shape[0] - 1} entries, got {v.shape[0]}")
            strips = np.ascontiguousarray(np.stack([p[:-1], p[1:]], axis=1))  # (n-1, 2, 3)
            colors = diverging_colors(v, cmap_range)
        self._rec.log(name, self._rr.LineStrips3D(strips, colors=colors, radii=radii))

    def strips(self, name: str, strips, colors, radius: float | None = None) -> None:
        """Log many line strips (e.g. seta branches) at the current load step.

        ``strips``: list of (m_i, 3) arrays in nm (may be empty: this clears the entity at this step).
        ``colors``: one RGB colour or one per strip. ``radius``: line radius in nm.
        """
        self._check_open()
        s = [_points3(x, "each strip") for x in strips]
        radii = None if radius is None else [float(radius)]
        self._rec.log(name, self._rr.LineStrips3D(s, colors=_rgb(colors, len(s)), radii=radii))

    def points(self, name: str, points, colors, radius: float | None = None) -> None:
        """Log points (n, 3) in nm (e.g. spatula tips) with one RGB colour or one per point; radius in nm."""
        self._check_open()
        p = _points3(np.reshape(points, (-1, 3)), "points")
        radii = None if radius is None else [float(radius)]
        self._rec.log(name, self._rr.Points3D(p, colors=_rgb(colors, p.shape[0]), radii=radii))

    # -- end -------------------------------------------------------------------------------------
    def close(self) -> None:
        """Flush everything and finalize the file (writes the footer); idempotent."""
        if self._closed:
            return
        self._rec.flush()
        self._rec.disconnect()  # for a file sink this finalizes the .rrd
        self._closed = True


# -- scenario helpers ----------------------------------------------------------------------------

#: the spatula's branches: entity name (under ``curve/``), legend label, colour (as in the figure)
SPATULA_BRANCHES = {
    "approach": ("approach", (150, 150, 150)),
    "B-A": ("push B to A", (31, 119, 180)),
    "A-C": ("pull A to C", (214, 39, 40)),
    "C-E": ("after jump-off", (255, 127, 14)),
    "E-D": ("push back E to D", (44, 160, 44)),
    "D-B": ("after jump-to-contact", (148, 103, 189)),
    "jump-off": ("jump-off C", (90, 90, 90)),
    "jump-to-contact": ("jump-to-contact D", (90, 90, 90)),
}


def spatula_blueprint(rrb):
    """The spatula's layout: the centreline (3D) beside P against u, on the ``u_pm`` timeline."""
    return rrb.Blueprint(
        rrb.Horizontal(rrb.Spatial3DView(origin="/", contents=["+ /spatula/**", "+ /substrate"], name="spatula"),
                       rrb.TimeSeriesView(origin="/curve", name="P (nN) against u (pm): one series per branch"),
                       column_shares=[1, 1]),
        rrb.TimePanel(timeline=U_SPATULA[0]), collapse_panels=False)


def seta_blueprint(rrb):
    """The seta's layout: the seta (3D), P against u and the attached tips, side by side, on the
    ``u_nm`` timeline."""
    return rrb.Blueprint(
        rrb.Horizontal(rrb.Spatial3DView(origin="/", contents=["+ /seta/**", "+ /substrate"], name="seta"),
                       rrb.TimeSeriesView(origin="/curve", name="P (uN) against u (nm)"),
                       rrb.TimeSeriesView(origin="/tips", name="attached tips against u (nm)"),
                       column_shares=[2, 2, 1]),
        rrb.TimePanel(timeline=U_SETA[0]), collapse_panels=False)


def log_spatula_step(rec: Recorder, k: int, u_nm: float, P_nN: float, branch: str, centreline, segment_traction,
                     traction_range=None, radius: float | None = None) -> None:
    """Log one row of a spatula pull-off.

    ``u_nm``: clamp displacement (nm); ``P_nN``: clamp force (nN); ``branch``: the row's branch
    (``SPATULA_BRANCHES``; P goes to ``curve/<branch>``, one series per branch); ``centreline``
    (n, 3) nm; ``segment_traction`` (n-1,) GPa, negative = attractive (blue), positive = repulsive
    (red), coloured over ``traction_range`` (GPa, ``(lo, hi)``; keep it fixed over the run so
    colours are comparable). Entities: ``spatula/centreline``, ``curve/<branch>``.
    """
    rec.step(k, u_nm)
    rec.scalar(f"curve/{branch}", P_nN)
    rec.polyline("spatula/centreline", centreline, values=segment_traction, cmap_range=traction_range,
                 radius=radius)


def log_seta_step(rec: Recorder, k: int, u_nm: float, P_nN: float, n_attached: int, equilibrium: bool,
                  branch_strips, branch_released, tips, tip_attached, radius: float | None = None,
                  tip_radius: float | None = None) -> None:
    """Log one row of a seta pull-off.

    ``P_nN`` goes to ``curve/P_uN/equilibrium`` or, for a cascade state (``equilibrium`` False:
    the equilibrium before more tips switched), to ``curve/P_uN/cascade``, in uN; ``n_attached``
    to ``tips/attached``. ``branch_strips``: list of (m_i, 3) arrays (nm), one per branch;
    ``branch_released``: bool per branch. Attached branches go to ``seta/attached`` (neutral blue),
    released ones to ``seta/released`` (red); both are logged every step (possibly empty) so the
    view never shows a stale set. ``tips`` (n_tips, 3) nm with bool ``tip_attached`` go to
    ``seta/tips`` (green attached, red released).
    """
    released = np.asarray(branch_released, dtype=bool).reshape(-1)
    if released.shape[0] != len(branch_strips):
        raise ValueError(f"branch_released has {released.shape[0]} entries for {len(branch_strips)} branches")
    tips = np.reshape(np.asarray(tips, dtype=np.float32), (-1, 3))
    attached = np.asarray(tip_attached, dtype=bool).reshape(-1)
    if attached.shape[0] != tips.shape[0]:
        raise ValueError(f"tip_attached has {attached.shape[0]} entries for {tips.shape[0]} tips")

    rec.step(k, u_nm)
    rec.scalar(f"curve/P_uN/{'equilibrium' if equilibrium else 'cascade'}", P_nN * 1e-3)
    rec.scalar("tips/attached", n_attached)
    rec.strips("seta/attached", [b for b, r in zip(branch_strips, released) if not r], NEUTRAL_BLUE, radius)
    rec.strips("seta/released", [b for b, r in zip(branch_strips, released) if r], RED, radius)
    colors = np.where(attached[:, None], np.array(GREEN, np.uint8), np.array(RED, np.uint8))
    rec.points("seta/tips", tips, colors, tip_radius)


def record_spatula(path, result, spatula) -> None:
    """The replay of a spatula pull-off (``spatula_pulloff.PulloffResult``): one row per recorded
    equilibrium or jump, the centreline coloured by the pad's traction, P per branch against u."""
    from ..effects.adhesion import ATTRACTION
    from ..gecko.spatula_pulloff import STABLE

    n = len(spatula.S)
    with Recorder(path, application_id="warpgecko-spatula", u_timeline=U_SPATULA, blueprint=spatula_blueprint) as rec:
        for branch, (label, color) in SPATULA_BRANCHES.items():
            rec.series(f"curve/{branch}", label, color, points=branch not in STABLE)
        xs = np.array([r.state.positions()[:n, 0] for r in result.rows])
        rec.substrate((xs.min() - 100, xs.max() + 100), (-150.0, 150.0))
        tractions = []
        ctl = spatula.scene.control()
        for r in result.rows:
            ctl.set_activation(ATTRACTION, r.attraction)  # the law the row was solved with
            _, T = spatula.adhesion.pad_state(r.state.to(spatula.model.device), ctl)
            seg = np.zeros(n - 1)
            seg[: T.shape[0]] = T.mean(axis=1)
            tractions.append(seg)
        T_lim = max(float(np.abs(t).max()) for t in tractions)
        for k, (r, seg) in enumerate(zip(result.rows, tractions)):
            branch = {"B": "B-A", "jump-to-contact (approach)": "approach"}.get(r.branch, r.branch)
            log_spatula_step(rec, k, result.u(r), r.P, branch, r.state.positions()[:n], seg, (-T_lim, T_lim))


def record_seta(path, result, ss) -> None:
    """The replay of a seta pull-off (``seta_pulloff.SetaResult``): per row the seta's branches
    (attached blue, released red) and tips, P (uN) against u, and the attached tips."""
    from .plots import branch_polylines, released_branches

    tips0 = ss.seta.tip_nodes[0]
    with Recorder(path, application_id="warpgecko-seta", u_timeline=U_SETA, blueprint=seta_blueprint) as rec:
        rec.series("curve/P_uN/equilibrium", "P at equilibrium (uN)", NEUTRAL_BLUE)
        rec.series("curve/P_uN/cascade", "P before more tips let go (cascade state, uN)", RED, points=True)
        rec.series("tips/attached", "attached tips", GREEN)
        x0 = result.rows[0].state.positions()
        rec.substrate((x0[:, 0].min() - 5e3, x0[:, 0].max() + 5e3), (x0[:, 1].min() - 5e3, x0[:, 1].max() + 5e3))
        for k, r in enumerate(result.rows):
            x = r.state.positions()
            att = ss.tips.attached(r.state)
            log_seta_step(rec, k, r.u, r.P, r.n_attached, r.branch == "pull", branch_polylines(ss.seta, x),
                          released_branches(ss.seta, att), x[tips0], att)


# -- reading back --------------------------------------------------------------------------------

def read_recording(path) -> dict:
    """Read an ``.rrd`` back with the installed Rerun's reader (``rerun.chunk.RrdReader``).

    Returns a dict with
      ``'entities'``: sorted entity paths without the leading ``/`` (root and reserved ``__`` paths
      left out), ``'static_entities'``: the subset logged as static (data or series styles),
      ``'steps'``: sorted distinct ``load_step`` values over all entities, ``'n_steps'``: their
      number, ``'steps_per_entity'``: entity -> number of distinct ``load_step`` values (only
      entities on that timeline), ``'timelines'``: the sorted timeline names (``log_time`` left
      out), ``'application_id'``, and ``'blueprint'``: None, or the saved layout as
      ``{'views': [(kind, name, origin), ...], 'timeline': the time panel's timeline}``
      (kind: Rerun's view class, e.g. '3D', 'TimeSeries').
    """
    _import_rerun()
    from rerun.chunk import RrdReader

    reader = RrdReader(str(path))
    recordings = reader.recordings()
    if not recordings:
        raise ValueError(f"{path} holds no recording")
    entities, static, timelines = set(), set(), set()
    steps: dict[str, set[int]] = {}
    for chunk in reader.stream(store=recordings[0]):
        ent = chunk.entity_path.lstrip("/")
        if not ent or ent.startswith("__"):
            continue
        entities.add(ent)
        timelines.update(t for t in chunk.timeline_names if t != "log_time")
        if chunk.is_static:
            static.add(ent)
            continue
        if TIMELINE in chunk.timeline_names:
            col = chunk.to_record_batch().column(TIMELINE)
            steps.setdefault(ent, set()).update(int(x) for x in col.to_pylist() if x is not None)
    all_steps = sorted(set().union(*steps.values())) if steps else []
    return {
        "entities": sorted(entities),
        "static_entities": sorted(static),
        "steps": all_steps,
        "n_steps": len(all_steps),
        "steps_per_entity": {e: len(s) for e, s in sorted(steps.items())},
        "timelines": sorted(timelines),
        "application_id": recordings[0].application_id,
        "blueprint": _read_blueprint(reader),
    }


def _read_blueprint(reader) -> dict | None:
    stores = reader.blueprints()
    if not stores:
        return None
    views: dict[str, dict] = {}
    timeline = None
    for chunk in reader.stream(store=stores[0]):
        batch = chunk.to_record_batch()
        for col in batch.schema.names:
            if col.startswith("ViewBlueprint:"):
                views.setdefault(chunk.entity_path, {})[col.split(":")[1]] = batch.column(col).to_pylist()[-1][0]
            elif col == "TimePanelBlueprint:timeline":
                timeline = batch.column(col).to_pylist()[-1][0]
    return {"views": sorted((v.get("class_identifier"), v.get("display_name"), v.get("space_origin"))
                            for v in views.values()), "timeline": timeline}


def read_series(path, entity: str, timeline: str) -> tuple[np.ndarray, np.ndarray]:
    """The scalar series ``entity`` of an ``.rrd`` against ``timeline``: (times, values), sorted by time."""
    _import_rerun()
    from rerun.chunk import RrdReader

    reader = RrdReader(str(path))
    t, v = [], []
    for chunk in reader.stream(store=reader.recordings()[0]):
        if chunk.entity_path.lstrip("/") != entity or chunk.is_static or timeline not in chunk.timeline_names:
            continue
        batch = chunk.to_record_batch()
        t += batch.column(timeline).to_pylist()
        v += [x[0] for x in batch.column("Scalars:scalars").to_pylist()]
    order = np.argsort(t, kind="stable")
    return np.asarray(t, dtype=np.int64)[order], np.asarray(v, dtype=np.float64)[order]
