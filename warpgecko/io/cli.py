"""The scenario scripts' command line: argument types, the checks made before any work, Warp's
start-up output, and the exit codes.

Every check here names the flag and its allowed range and runs before anything is computed or
written, so a mistake costs seconds, not a run: the argument types at parsing, then ``check_out``,
``check_record`` and ``read_spatula`` (none of them imports Warp). ``run`` turns the outcomes into
exit codes: 0 done, 1 a solver failure (nothing written), 2 a bad argument, 130 Ctrl-C and 143
SIGTERM (one line "interrupted; unfinished results not written", no traceback; the benchmarks,
``accuracy_vs_time.py`` and ``convergence_study.py`` write as they go and keep what they finished).
"""
from __future__ import annotations

import argparse
import importlib.util
import json
import os
import signal
import sys
import tempfile
from pathlib import Path

import numpy as np

from .outputs import check_out_dir, raise_outside_finalizers

INTERRUPTED = "interrupted; unfinished results not written"


class HelpFormatter(argparse.RawDescriptionHelpFormatter):
    """The scripts' help: the description as written, and every option's default after its text
    (options whose default is None say in their text what they default to)."""

    def _get_help_string(self, action):
        text = action.help or ""
        if "default:" in text.lower() or "%(default)" in text or action.default is None or action.default is False or action.default == [] \
                or action.default is argparse.SUPPRESS or action.required:
            return text
        if action.option_strings and action.nargs != 0:
            return f"{text} (default: %(default)s)"
        return text


def parser(doc: str) -> argparse.ArgumentParser:
    """A scenario's parser: the first paragraph of its docstring as description, the rest as epilog."""
    head, _, rest = doc.strip().partition("\n\n")
    return argparse.ArgumentParser(description=head, epilog=rest or None, formatter_class=HelpFormatter)


def add_common(ap: argparse.ArgumentParser, record: bool = True, progress: bool = True, device_flag: bool = True) -> None:
    """--out and --verbose as every scenario has them; --device, --record and --quiet where it
    chooses a device, records or shows progress."""
    ap.add_argument("--out", required=True, metavar="DIR",
                    help="results folder (required): created if missing; a folder of an earlier warpgecko run is "
                         "replaced whole, any other non-empty folder is refused")
    if device_flag:
        ap.add_argument("--device", type=device, default="auto",
                        help="Warp device: cpu, cuda, cuda:N, or auto (cuda:0 when a GPU is available, else cpu)")
    if record:
        ap.add_argument("--record", metavar="FILE.rrd",
                        help="also write a Rerun replay to FILE.rrd (needs rerun-sdk); default: none")
    if progress:
        ap.add_argument("--quiet", action="store_true", help="no progress bar")
    ap.add_argument("--verbose", action="store_true",
                    help="show Warp's start-up banner, module loads and warnings (hidden by default)")


def add_implicit_steps(ap: argparse.ArgumentParser, preset: int) -> None:
    """``--implicit-steps``: the route's budget of the implicit pseudo-time relaxation
    (``solvers.pseudo_time``); ``preset``: the scenario's preset value, shown as its default."""
    ap.add_argument("--implicit-steps", type=positive(int, "--implicit-steps", zero_ok=True),
                    help="--solver newton: steps of the implicit pseudo-time relaxation tried before the explicit "
                         "relaxation of a solve Newton alone cannot take (0: none; default: the preset's, "
                         f"{preset}; docs/benchmarks.md compares)")


def _article(kind) -> str:
    return "an" if kind.__name__[0] in "aeiou" else "a"


def positive(kind, name: str, zero_ok: bool = False):
    """An argparse type: a finite ``kind`` (int or float) > 0 (>= 0 if ``zero_ok``)."""
    bound = ">= 0" if zero_ok else "> 0"
    what = f"{name} must be {_article(kind)} {kind.__name__} {bound}"

    def parse(text):
        try:
            v = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{what}; got {text!r}") from None
        if not (np.isfinite(v) and (v >= 0 if zero_ok else v > 0)):
            raise argparse.ArgumentTypeError(f"{what}; got {text!r}")
        return v
    return parse


def positive_list(kind, name: str):
    """An argparse type: a comma-separated, non-empty list of finite ``kind`` values > 0."""
    one = positive(kind, name)

    def parse(text):
        items = [t for t in text.split(",") if t.strip()]
        if not items:
            raise argparse.ArgumentTypeError(f"{name} must list at least one {kind.__name__} > 0; got {text!r}")
        return [one(t) for t in items]
    return parse


def subset(name: str, allowed: tuple[str, ...], empty_ok: bool = False):
    """An argparse type: a comma-separated list of names from ``allowed``."""
    def parse(text):
        items = [t.strip() for t in text.split(",") if t.strip()]
        bad = [t for t in items if t not in allowed]
        if bad or (not items and not empty_ok):
            raise argparse.ArgumentTypeError(f"{name} must be a comma-separated list of {', '.join(allowed)}; "
                                             f"got {text!r}")
        return items
    return parse


def assignment(name: str):
    """An argparse type: NAME=VALUE, the value read as JSON where it parses (numbers, true/false,
    lists) and as a string otherwise. Checked against the parameters it sets by their own class."""
    def parse(text):
        key, sep, value = text.partition("=")
        if not sep or not key.strip().isidentifier():
            raise argparse.ArgumentTypeError(f"{name} must be NAME=VALUE (e.g. n_pad=150); got {text!r}")
        try:
            v = json.loads(value)
        except ValueError:
            v = value
        return key.strip(), tuple(v) if isinstance(v, list) else v
    return parse


def device(text: str) -> str:
    """An argparse type: 'auto', 'cpu', 'cuda' or 'cuda:N' (checked against the machine later)."""
    ok = text in ("auto", "cpu", "cuda") or (text.startswith("cuda:") and text[5:].isdigit())
    if not ok:
        raise argparse.ArgumentTypeError(f"--device must be auto, cpu, cuda or cuda:N; got {text!r}")
    return text


# ---------------------------------------------------------------------- checks before the work

def check_out(ap: argparse.ArgumentParser, out, flag: str = "--out") -> None:
    """Exit 2 (``ap.error``) unless ``out`` can take the results (``outputs.check_out_dir``)."""
    try:
        check_out_dir(out, flag)
    except ValueError as err:
        ap.error(str(err))


def check_record(ap: argparse.ArgumentParser, record, out) -> None:
    """Exit 2 unless ``record`` (--record) names a .rrd file that can be written and rerun-sdk is
    installed. A file inside --out is written with the results; one elsewhere is replaced."""
    if record is None:
        return
    path = Path(record)
    if path.suffix != ".rrd":
        ap.error(f"--record must name a .rrd file; got {record!r}")
    if path.is_dir():
        ap.error(f"--record {record} is a folder; name a .rrd file")
    try:
        found = importlib.util.find_spec("rerun") is not None
    except (ImportError, ValueError):  # a broken or blocked rerun
        found = False
    if not found:
        from .recording import RERUN_REQUIREMENT

        ap.error(f"--record needs the Rerun SDK, which is not installed: pip install {RERUN_REQUIREMENT} "
                 "(or leave out --record)")
    out = Path(out).resolve()
    if out not in path.resolve().parents:
        parent = next(p for p in path.resolve().parents if p.exists())
        if not (parent.is_dir() and os.access(parent, os.W_OK | os.X_OK)):
            ap.error(f"--record {record}: cannot write into {parent}")


def import_rerun(ap: argparse.ArgumentParser, record) -> None:
    """With --record, import rerun now (about a second), so that a broken install stops the run
    before the work rather than after it."""
    if record is None:
        return
    from .recording import _import_rerun

    try:
        _import_rerun()
    except RuntimeError as err:
        ap.error(f"--record: {err}")


def read_spatula(ap: argparse.ArgumentParser, folder, flag: str = "--spatula") -> dict:
    """The spatula result in ``folder`` (its spatula_pulloff.json), with its fitted tip law parsed;
    exit 2 naming ``flag`` if the file is missing, unreadable or lacks the law or H_sp."""
    from ..gecko.tip_law import TipLaw

    path = Path(folder) / "spatula_pulloff.json"
    if not path.is_file():
        ap.error(f"{flag} {folder} holds no spatula_pulloff.json (run scenarios/spatula_pulloff.py --out {folder})")
    try:
        with open(path) as fh:
            data = json.load(fh)
        law = TipLaw.from_dict(data["tip_law"])
        H_sp = float(data["H_sp_nm"])
    except (OSError, ValueError, KeyError, TypeError) as err:
        what = f"lacks {err}" if isinstance(err, KeyError) else f"is not a spatula result ({type(err).__name__}: {err})"
        ap.error(f"{flag} {folder}: {path.name} {what}; it needs the fitted tip law ('tip_law') and 'H_sp_nm' "
                 "as scenarios/spatula_pulloff.py writes them")
    return {"data": data, "law": law, "H_sp_nm": H_sp, "path": str(path)}


def read_tip_variability(ap: argparse.ArgumentParser, folder, flag: str = "--tip-variability") -> dict:
    """The tip laws of the spatula study in ``folder`` (its tip_laws.json, written by
    scenarios/spatula_study.py); exit 2 naming ``flag`` if it is missing, unreadable or holds no law."""
    from ..gecko.tip_law import TipLaw

    path = Path(folder) / "tip_laws.json"
    if not path.is_file():
        ap.error(f"{flag} {folder} holds no tip_laws.json (a finished study of scenarios/spatula_study.py --out "
                 f"{folder}; an unfinished one resumes with its own command)")
    try:
        entries = json.loads(path.read_text())["laws"]
        for e in entries:
            TipLaw.from_dict(e["tip_law"])
            float(e["H_sp_nm"]), int(e["variant"])
    except (OSError, ValueError, KeyError, TypeError) as err:
        ap.error(f"{flag} {folder}: {path.name} is not a study's tip laws ({type(err).__name__}: {err})")
    if not entries:
        ap.error(f"{flag} {folder}: the study has no spatula that finished ok, so no tip law to draw from")
    return {"entries": entries, "path": str(path)}


def check_u_max(ap: argparse.ArgumentParser, u_max: float, law, where: str) -> None:
    """Exit 2 naming --u-max if the seta cannot release within ``u_max`` (nm) under the tip law
    ``law`` (from ``where``): ``gecko.tip_law.release_bound``."""
    from ..gecko.tip_law import release_bound

    need = release_bound(law)
    if not u_max > need:
        ap.error(f"--u-max {u_max:g} nm is too small for the seta to release: a tip lets go only once pulled past "
                 f"the tip law's jump-off u_C = {need:.1f} nm ({where}), and the seta's own stretch comes on top; "
                 f"give --u-max > {need:.1f} nm (default: 10000, or 60000 with --soft)")


def spatula_params(ap: argparse.ArgumentParser, settings: dict, params: list, flag: str = "--param", **fixed):
    """``SpatulaParams`` with the mesh of ``settings`` (``n_pad``, ``n_shaft``), the fields ``fixed``
    and the NAME=VALUE pairs ``params`` on top; exit 2 naming ``flag`` where a name is unknown or a
    value out of range."""
    from dataclasses import fields

    from ..gecko.spatula import SpatulaParams

    known = {f.name for f in fields(SpatulaParams)}
    extra = dict(params)
    bad = sorted(set(extra) - known)
    if bad:
        ap.error(f"{flag}: unknown spatula parameter(s) {', '.join(bad)}; known: {', '.join(sorted(known))}")
    mesh = sorted(set(extra) & {"n_pad", "n_shaft"})
    if mesh:
        ap.error(f"{flag}: {', '.join(mesh)} belongs to the mesh of the accuracy preset, not to {flag}; set it "
                 "with the mesh flags (spatula_pulloff.py --n-pad/--n-shaft, seta_pulloff.py --spatula-n-pad)")
    try:
        return SpatulaParams(**{"n_pad": settings["n_pad"], "n_shaft": settings["n_shaft"], **fixed, **extra})
    except (TypeError, ValueError) as err:
        ap.error(f"{flag}: {err}")


# ---------------------------------------------------------------------- Warp and exit codes

def start_warp(verbose: bool = False) -> None:
    """Initialise Warp; unless ``verbose``, without its banner, its module-load lines and the CUDA
    driver warning that its native library prints on machines without a GPU (any other line it
    prints while starting is passed on to stderr)."""
    import warp as wp

    if verbose:
        wp.config.log_level = wp.LOG_INFO
        wp.init()
        return
    wp.config.log_level = wp.LOG_WARNING
    sys.stderr.flush()
    saved = os.dup(2)
    with tempfile.TemporaryFile(mode="w+b") as tmp:
        os.dup2(tmp.fileno(), 2)
        try:
            wp.init()
        finally:
            os.dup2(saved, 2)
            os.close(saved)
        tmp.seek(0)
        lines = tmp.read().decode(errors="replace").splitlines()
    rest = [ln for ln in lines if "Could not find or load the NVIDIA CUDA driver" not in ln]
    if rest:
        print("\n".join(rest), file=sys.stderr)


class Terminated(BaseException):
    """Raised in the main thread by SIGTERM while ``run`` is in charge."""


def _terminate(signum, frame):
    raise_outside_finalizers(signum, frame, Terminated())


def _interrupt(signum, frame):
    raise_outside_finalizers(signum, frame, KeyboardInterrupt())


def run(main, argv=None) -> int:
    """Run a scenario's ``main(argv)``; Ctrl-C and SIGTERM end it with one line and rc 130 / 143,
    a solver that did not converge with its message and rc 1 (results are staged, so nothing is
    written in either case). Neither signal is lost where it lands in a finalizer
    (``outputs.raise_outside_finalizers``); a SIGINT that the process ignores stays ignored."""
    previous = signal.signal(signal.SIGTERM, _terminate)
    own_int = signal.getsignal(signal.SIGINT) is signal.default_int_handler
    previous_int = signal.signal(signal.SIGINT, _interrupt) if own_int else None
    try:
        return main(argv)
    except KeyboardInterrupt:
        print(f"\n{INTERRUPTED}", file=sys.stderr)
        return 130
    except Terminated:
        print(f"\n{INTERRUPTED}", file=sys.stderr)
        return 143
    except Exception as err:
        result = sys.modules.get("warpgecko.solvers.result")  # loaded by whatever raised it
        if result is None or not isinstance(err, result.NotConverged):
            raise
        print(f"\nfailed: {err}; nothing written", file=sys.stderr)
        return 1
    finally:
        signal.signal(signal.SIGTERM, previous)
        if own_int:
            signal.signal(signal.SIGINT, previous_int)
