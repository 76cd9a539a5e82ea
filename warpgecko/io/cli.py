"""Argument types of the scenario scripts: each rejects a bad value with a message that names the
flag and its allowed range, before anything is computed or written."""
from __future__ import annotations

import argparse

import numpy as np


def positive(kind, name: str, zero_ok: bool = False):
    """An argparse type: a finite ``kind`` (int or float) > 0 (>= 0 if ``zero_ok``)."""
    bound = ">= 0" if zero_ok else "> 0"

    def parse(text):
        try:
            v = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name} must be a {kind.__name__} {bound}; got {text!r}") from None
        if not (np.isfinite(v) and (v >= 0 if zero_ok else v > 0)):
            raise argparse.ArgumentTypeError(f"{name} must be a {kind.__name__} {bound}; got {text!r}")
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


def device(text: str) -> str:
    """An argparse type: 'auto', 'cpu', 'cuda' or 'cuda:N' (checked against the machine later)."""
    ok = text in ("auto", "cpu", "cuda") or (text.startswith("cuda:") and text[5:].isdigit())
    if not ok:
        raise argparse.ArgumentTypeError(f"--device must be auto, cpu, cuda or cuda:N; got {text!r}")
    return text
