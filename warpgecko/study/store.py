"""A study's folder, written as it goes so that an interrupted study resumes where it stopped.

    OUT/study.json              the spec (``spec.StudySpec``), written before the first chunk runs
    OUT/chunks/chunk_0003.json  the results of chunk 3, written (atomically) when it has finished
    OUT/study.csv, ...          the table, summary and figures, written once every chunk is there

A rerun with the same spec skips the chunks whose file is there and complete; a folder holding
another study, or anything but a study, is refused before any work (``open_study``). Each file is
written to a temporary name beside it and renamed into place (``outputs.write_json``), so a kill
never leaves half a file.
"""
from __future__ import annotations

import json
from pathlib import Path

from ..io.outputs import MANIFEST, write_json
from .spec import StudySpec

SPEC_FILE = "study.json"
CHUNKS = "chunks"


def chunk_path(out, k: int) -> Path:
    return Path(out) / CHUNKS / f"chunk_{k:04d}.json"


def _differences(a: dict, b: dict) -> list[str]:
    return sorted(k for k in set(a) | set(b) if a.get(k) != b.get(k))


def open_study(out, spec: StudySpec, flag: str = "--out") -> bool:
    """Make ``out`` the folder of ``spec``: create it (or take an empty one) and write the spec, or
    find the same spec there (a resumed study). Returns True when resuming. ValueError naming
    ``flag`` for a file, a folder of another study (naming what differs) or a non-empty folder
    that holds no study."""
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise ValueError(f"{flag} {out} is a file; name a folder for the study")
    mine = json.loads(json.dumps(spec.to_dict()))
    if (out / SPEC_FILE).is_file():
        try:
            theirs = json.loads((out / SPEC_FILE).read_text())
        except (OSError, ValueError) as err:
            raise ValueError(f"{flag} {out}: its {SPEC_FILE} cannot be read ({err}); name another folder") from None
        if theirs != mine:
            raise ValueError(f"{flag} {out} holds another study (its {SPEC_FILE} differs in "
                             f"{', '.join(_differences(theirs, mine))}); rerun that study's command to resume it, "
                             "or name another folder")
        return True
    if out.is_dir() and any(out.iterdir()):
        raise ValueError(f"{flag} {out} is a non-empty folder that holds no study ({SPEC_FILE}); name a new or empty "
                         "folder")
    try:
        out.mkdir(parents=True, exist_ok=True)
        write_json(out / SPEC_FILE, mine)
    except OSError as err:
        raise ValueError(f"{flag} {out}: cannot write the study there ({err})") from None
    return False


def write_chunk(out, k: int, data: dict) -> None:
    path = chunk_path(out, k)
    path.parent.mkdir(parents=True, exist_ok=True)
    write_json(path, data)


def read_chunk(out, spec: StudySpec, k: int) -> dict | None:
    """Chunk ``k``'s results if its file is there and holds one result per variant of the chunk,
    else None (to be computed)."""
    path = chunk_path(out, k)
    try:
        data = json.loads(path.read_text())
    except (OSError, ValueError):
        return None
    if data.get("variants") != list(spec.chunk(k)) or len(data.get("results", ())) != len(spec.chunk(k)):
        return None
    return data


def finished(out, spec: StudySpec) -> dict[int, dict]:
    """The finished chunks of the study in ``out``: chunk index -> its data."""
    done = {k: read_chunk(out, spec, k) for k in range(spec.n_chunks)}
    return {k: d for k, d in done.items() if d is not None}


def mark_done(out, files: list[str]) -> None:
    """Write the results-folder manifest once the study is complete."""
    from datetime import datetime, timezone

    write_json(Path(out) / MANIFEST, {"written_by": "scenarios/spatula_study.py", "files": sorted(files),
                                         "date": datetime.now(timezone.utc).isoformat(timespec="seconds")})
