"""Output paths of the commands, checked before any work (see :mod:`langboot._io`).

Each command that writes calls one of these first, so a path that would lose someone's
file, overwrite an input, or cannot be written fails at once with a one-line error,
never after minutes of work.
"""

from __future__ import annotations

import contextlib
import json
from collections.abc import Iterable, Iterator
from functools import partial
from pathlib import Path

from langboot._io import (
    BIF_FILE,
    MARKER,
    MODEL_FILE,
    STAGED_CSV,
    OutputPlan,
    check_output,
    file_mode,
    starts_with,
    write_text_atomic,
)

Inputs = Iterable[str | Path | None]

#: How an earlier output file of each kind is recognized (it may then be replaced).
RECOGNIZERS = {
    "model": partial(starts_with, pattern=MODEL_FILE),
    "bif": partial(starts_with, pattern=BIF_FILE),
    "staged-csv": partial(starts_with, pattern=STAGED_CSV),
    # langboot sweep: its CSV header, or its JSON records (first key "dataset")
    "sweep": partial(starts_with, pattern=r'dataset,score,word_prior,|\s*\[\s*\{\s*"dataset"'),
}


def _wav(path: Path) -> bool:
    from langboot.speech.audio import is_langboot_wav

    return is_langboot_wav(path)


RECOGNIZERS["wav"] = _wav


def output_file(path: Path, kind: str, *, inputs: Inputs = (), force: bool = False,
                option: str = "--output") -> OutputPlan:
    """Check an output file; with ``force`` a foreign file is moved aside at once."""
    plan = check_output(path, kind="file", inputs=inputs, force=force, recognize=RECOGNIZERS[kind], option=option)
    plan.move_aside()
    return plan


def output_folder(path: Path, kind: str, *, inputs: Inputs = (), force: bool = False,
                  option: str = "--output") -> OutputPlan:
    """Check an output folder that a library function replaces atomically (a report)."""
    return check_output(path, kind="dir", inputs=inputs, force=force, marker_kind=kind, option=option)


@contextlib.contextmanager
def folder_in_place(path: Path, kind: str, *, inputs: Inputs = (), force: bool = False,
                    option: str = "--output") -> Iterator[Path]:
    """An output folder filled in place (the demo, a simulated corpus, a speech build).

    Checked first; marked as langboot's (unfinished) before the work, so a run killed
    half-way can be re-run into the same folder, and marked with its full list of entries
    at the end, so a file added later by someone else is never replaced.
    """
    import langboot

    plan = check_output(path, kind="dir", inputs=inputs, force=force, marker_kind=kind, option=option)
    plan.move_aside()
    folder = plan.path
    folder.mkdir(parents=True, exist_ok=True)

    def mark(entries: list[str] | None) -> None:
        d = {"format": "langboot-output", "kind": kind, "langboot_version": langboot.__version__,
             "complete": entries is not None, "entries": entries or []}
        write_text_atomic(folder / MARKER, json.dumps(d, indent=1) + "\n")

    if plan.existing in ("none", "empty"):
        mark(None)
    yield folder
    entries = sorted(p.relative_to(folder).as_posix() for p in folder.rglob("*") if p.name != MARKER)
    mark(entries)
    (folder / MARKER).chmod(file_mode())
