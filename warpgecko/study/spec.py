"""What a study computes: its variants of ``SpatulaParams``, its settings and its chunks.

A grid study takes, for each varied parameter, ``start:stop:count`` (``count`` values evenly spaced
from ``start`` to ``stop``, both included) or a comma list, and runs every combination (the last
parameter varies fastest). A random study draws ``n`` variants; each chosen parameter is lognormal
with the mean of its base value m (the paper's, or ``--param``'s) and coefficient of variation c:

    x = m exp(s z - s^2 / 2),   s^2 = ln(1 + c^2),   z ~ N(0, 1),

so E[x] = m and std(x) / E[x] = c; the z of variant i are row i of one ``standard_normal((n, k))``
of ``numpy.random.default_rng(seed)``, the columns in the order the parameters were given. Units are
those of ``SpatulaParams`` (nm, GPa, aJ, degrees). Every variant is checked by ``SpatulaParams``
itself before anything runs, so that a value out of range stops the study at once, naming it.
"""
from __future__ import annotations

import itertools
from dataclasses import asdict, dataclass, fields

import numpy as np

from ..gecko.presets import spatula_settings
from ..gecko.spatula import SpatulaParams

#: short names accepted for SpatulaParams fields
ALIASES = {"alpha_sp": "alpha_sp_deg"}
#: the fields a study may vary (the physical ones: not the mesh, quadrature or law variant)
#: the function that runs one chunk: 'module:function' with the signature of run_batch
DEFAULT_BATCH_FN = "warpgecko.gecko.spatula_batch:run_batch"
VARIABLE = ("L_sp", "L_p", "alpha_sp_deg", "h", "w_p", "w_s1", "w_s2", "r_p", "E", "nu", "A_H", "r0", "initial_gap")


def load_batch_fn(path: str):
    """The function ``path`` ('module:function') names; ValueError if it cannot be imported."""
    import importlib

    module, sep, name = str(path).partition(":")
    try:
        fn = getattr(importlib.import_module(module), name) if sep else None
    except (ImportError, AttributeError) as err:
        raise ValueError(f"--batch-fn {path!r} cannot be loaded ({err})") from None
    if not callable(fn):
        raise ValueError(f"--batch-fn must be MODULE:FUNCTION naming a function like {DEFAULT_BATCH_FN}; got {path!r}")
    return fn


def param_name(name: str, flag: str) -> str:
    """The SpatulaParams field ``name`` stands for; ValueError naming ``flag`` and the choices."""
    field = ALIASES.get(name, name)
    if field not in VARIABLE:
        raise ValueError(f"{flag}: {name!r} is not a parameter a study can vary; choose from "
                         f"{', '.join(VARIABLE)} (alpha_sp stands for alpha_sp_deg)")
    return field


def parse_values(text: str, flag: str) -> list[float]:
    """``start:stop:count`` or ``v1,v2,...`` as a list of floats; ValueError naming ``flag``."""
    try:
        if ":" in text:
            start, stop, count = text.split(":")
            n = int(count)
            if n < 1 or (n == 1 and float(start) != float(stop)):
                raise ValueError
            values = np.linspace(float(start), float(stop), n).tolist()
        else:
            values = [float(t) for t in text.split(",") if t.strip()]
    except ValueError:
        raise ValueError(f"{flag}: values must be start:stop:count (count >= 2, or 1 with start = stop) or a "
                         f"comma list of numbers; got {text!r}") from None
    if not values or not np.all(np.isfinite(values)):
        raise ValueError(f"{flag}: values must be finite numbers; got {text!r}")
    if len(set(values)) != len(values):
        raise ValueError(f"{flag}: values repeat; got {text!r}")
    return values


def grid_variants(vary: list[tuple[str, list[float]]]) -> list[dict]:
    """Every combination of the ``(name, values)`` pairs, the last varying fastest."""
    names = [n for n, _ in vary]
    return [dict(zip(names, combo)) for combo in itertools.product(*(v for _, v in vary))]


def random_variants(n: int, seed: int, cv: list[tuple[str, float]], base: dict) -> list[dict]:
    """``n`` lognormal draws (module docstring) of the parameters ``cv`` = [(name, c)] around ``base``."""
    z = np.random.default_rng(seed).standard_normal((n, len(cv)))
    out = [{} for _ in range(n)]
    for j, (name, c) in enumerate(cv):
        s2 = np.log1p(c * c)
        x = base[name] * np.exp(np.sqrt(s2) * z[:, j] - 0.5 * s2)
        for i in range(n):
            out[i][name] = float(x[i])
    return out


@dataclass
class StudySpec:
    """A study: ``kind`` ('grid' or 'random'), the ``varied`` parameter names, the ``variants`` (one
    dict name -> value each), the ``base`` SpatulaParams fields they change, the spatula settings
    (``accuracy`` and the ``overrides`` of its preset) and ``batch``, the variants per chunk (one call
    of ``batch_fn``, 'module:function' with the signature and results of ``spatula_batch.run_batch``,
    which is the default). ``random``: n, seed and the coefficients of variation."""

    kind: str
    varied: list[str]
    variants: list[dict]
    base: dict
    accuracy: str
    overrides: dict
    batch: int
    random: dict | None = None
    batch_fn: str = DEFAULT_BATCH_FN

    def __post_init__(self):
        load_batch_fn(self.batch_fn)
        if self.batch < 1:
            raise ValueError(f"--batch must be an integer >= 1; got {self.batch}")
        settings = spatula_settings(self.accuracy, **self.overrides)  # ValueError naming a bad setting
        self.base = dict(self.base, n_pad=settings["n_pad"], n_shaft=settings["n_shaft"])
        for i, v in enumerate(self.variants):
            try:
                self.params(i)
            except (TypeError, ValueError) as err:
                what = ", ".join(f"{k}={x:.6g}" for k, x in v.items())
                hint = " (a smaller --cv keeps the draws in range)" if self.kind == "random" else ""
                raise ValueError(f"variant {i} ({what}): {err}{hint}") from None

    @property
    def n_chunks(self) -> int:
        return -(-len(self.variants) // self.batch)

    def chunk(self, k: int) -> range:
        """The variant indices of chunk ``k``."""
        return range(k * self.batch, min((k + 1) * self.batch, len(self.variants)))

    def params(self, i: int) -> SpatulaParams:
        return SpatulaParams(**{**self.base, **self.variants[i]})

    def to_dict(self) -> dict:
        return asdict(self)

    @staticmethod
    def from_dict(d: dict) -> "StudySpec":
        base = dict(d["base"])
        if "transition" in base:
            base["transition"] = tuple(base["transition"])
        return StudySpec(d["kind"], list(d["varied"]), [dict(v) for v in d["variants"]], base, d["accuracy"],
                         dict(d["overrides"]), int(d["batch"]), d.get("random"), d.get("batch_fn", DEFAULT_BATCH_FN))


def base_params(assignments: list[tuple[str, object]], flag: str = "--param") -> dict:
    """The SpatulaParams fields set by ``--param NAME=VALUE`` (the rest keep the paper's values);
    ValueError naming ``flag`` for an unknown name or one that sets the mesh (the settings do)."""
    known = {f.name for f in fields(SpatulaParams)}
    out = {}
    for name, value in assignments:
        field = ALIASES.get(name, name)
        if field not in known or field in ("n_pad", "n_shaft"):
            raise ValueError(f"{flag}: unknown spatula parameter {name!r} (the mesh is set by --n-pad/--n-shaft); "
                             f"known: {', '.join(sorted(known - {'n_pad', 'n_shaft'}))}")
        out[field] = value
    return out


def grid_study(vary: list[tuple[str, str]], base: dict, accuracy: str, overrides: dict, batch: int,
               batch_fn: str = DEFAULT_BATCH_FN) -> StudySpec:
    """The grid of ``vary`` = [(name, 'start:stop:count' or 'v1,v2,...')] (``--vary NAME=VALUES``)."""
    pairs = []
    for name, text in vary:
        field = param_name(name, "--vary")
        if field in (n for n, _ in pairs):
            raise ValueError(f"--vary: {name} is given twice")
        pairs.append((field, parse_values(str(text), f"--vary {name}")))
    return StudySpec("grid", [n for n, _ in pairs], grid_variants(pairs), base, accuracy, overrides, batch,
                     batch_fn=batch_fn)


def random_study(n: int, seed: int, cv: list[tuple[str, float]], base: dict, accuracy: str, overrides: dict,
                 batch: int, batch_fn: str = DEFAULT_BATCH_FN) -> StudySpec:
    """``n`` lognormal variants (``--random N --seed S --cv NAME=C,...``) around ``base``."""
    if n < 1:
        raise ValueError(f"--random must be an integer >= 1; got {n}")
    if not cv:
        raise ValueError("--random needs --cv NAME=C,... (the coefficient of variation of each drawn parameter)")
    pairs = []
    for name, c in cv:
        field = param_name(name, "--cv")
        if not (np.isfinite(c) and c > 0):
            raise ValueError(f"--cv {name}: the coefficient of variation must be > 0; got {c}")
        if field in (n_ for n_, _ in pairs):
            raise ValueError(f"--cv: {name} is given twice")
        pairs.append((field, float(c)))
    defaults = SpatulaParams().as_dict()
    centre = {f: float(base.get(f, defaults[f])) for f, _ in pairs}
    variants = random_variants(n, seed, pairs, centre)
    return StudySpec("random", [f for f, _ in pairs], variants, base, accuracy, overrides, batch,
                     {"n": n, "seed": seed, "cv": dict(pairs), "mean": centre}, batch_fn)
