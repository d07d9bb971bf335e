"""Output paths of the commands, checked before any work (see :mod:`langboot._io`).

Each command that writes calls one of these first, so a path that would lose someone's
file, overwrite an input, or cannot be written fails at once with a one-line error,
never after minutes of work.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterable, Iterator
from functools import partial
from pathlib import Path

from langboot._io import (
    BIF_FILE,
    MODEL_FILE,
    STAGED_CSV,
    OutputPlan,
    check_output,
    has_tag,
    in_place,
    starts_with,
)

Inputs = Iterable[str | Path | None]

#: How an earlier output file of each kind is recognized (it may then be replaced).
RECOGNIZERS = {
    "model": partial(starts_with, pattern=MODEL_FILE),
    "bif": partial(starts_with, pattern=BIF_FILE),
    "staged-csv": partial(starts_with, pattern=STAGED_CSV),
    # langboot sweep: its CSV header, or its JSON records (first key "dataset")
    "sweep": partial(starts_with, pattern=r'dataset,(?:structure_)?score,word_prior,|\s*\[\s*\{\s*"dataset"'),
}


def _wav(path: Path) -> bool:
    from langboot.speech.audio import is_langboot_wav

    return is_langboot_wav(path)


RECOGNIZERS["wav"] = _wav
#: Files identified by the tag langboot gives them when it writes them (see :func:`has_tag`).
for _kind in ("image", "video", "figure"):
    RECOGNIZERS[_kind] = partial(has_tag, tag=_kind)


def output_file(path: Path, kind: str, *, inputs: Inputs = (), force: bool = False,
                option: str = "--output") -> OutputPlan:
    """Check an output file; with ``force`` a foreign file is moved aside at once.

    ``-`` and ``/dev/stdout`` write the data to standard output; the command's messages
    then go to stderr (:func:`langboot.cli._common.take_stdout`).
    """
    plan = check_output(path, kind="file", inputs=inputs, force=force, recognize=RECOGNIZERS[kind], option=option)
    plan.move_aside()
    if plan.stdout:
        from langboot.cli._common import take_stdout

        take_stdout()
    return plan


def output_suffix(path: Path | None, suffixes: tuple[str, ...], option: str) -> None:
    """Refuse an output file whose name does not end in one of ``suffixes`` (standard
    output is accepted when the first suffix is the default format)."""
    from langboot._io import is_stdout

    if path is None or (is_stdout(path) and suffixes[0] in _STDOUT_SUFFIXES):
        return
    if path.suffix.lower() not in suffixes:
        raise ValueError(f"{option} {str(path)!r}: the file name must end in {' or '.join(suffixes)} (the format "
                         "is taken from it)")


#: Formats written to standard output when the file has no suffix (``-``).
_STDOUT_SUFFIXES = (".png",)


def output_folder(path: Path, kind: str, *, inputs: Inputs = (), force: bool = False,
                  option: str = "--output") -> OutputPlan:
    """Check an output folder that a library function replaces atomically (a report)."""
    return check_output(path, kind="dir", inputs=inputs, force=force, marker_kind=kind, option=option)


@contextlib.contextmanager
def folder_in_place(path: Path, kind: str, *, inputs: Inputs = (), force: bool = False,
                    option: str = "--output") -> Iterator[Path]:
    """An output folder filled in place (the demo, a simulated corpus, a speech build).

    Checked first; marked as langboot's and unfinished before the first write (whatever
    it held: an earlier complete output too), so a run killed half-way is never taken
    for a finished one and can be re-run into the same folder; marked with its full list
    of entries at the end, so a file added later by someone else is never replaced.
    Writes inside it follow no symbolic link (:func:`langboot._io.in_place`).
    """
    plan = check_output(path, kind="dir", inputs=inputs, force=force, marker_kind=kind, option=option)
    with in_place(plan, kind) as folder:
        yield folder


def printed_output(path: Path | None, *, inputs: Inputs = (), option: str = "--output") -> OutputPlan | None:
    """Check the file of the shared "also write what is printed" option (``-o``).

    The file may be new or an earlier printed output of langboot (tagged when written,
    see :func:`langboot._io.has_tag`); it may not be an input, a file someone else
    wrote, a device or anything under ``/dev`` or ``/proc``. ``-`` and ``/dev/stdout``
    mean standard output: the output is printed only.
    """
    if path is None:
        return None
    return check_output(path, kind="file", inputs=inputs, recognize=is_printed_output, option=option,
                        force_option=None)


def is_printed_output(path: Path) -> bool:
    """True for a file langboot wrote with the "also write what is printed" option."""
    return has_tag(path, PRINTED_TAG)


#: The tag of the files written by the "also write what is printed" option.
PRINTED_TAG = "printed"


def check_cache(path: Path | None, *, inputs: Inputs = (), option: str = "--cache") -> None:
    """Check a cache folder: not an input nor inside one (it is written), not a device.

    A cache holds only entries langboot wrote and reads back; it is never replaced as a
    whole, so an existing folder is accepted.
    """
    if path is None:
        return
    import os

    from langboot._io import refuse_special
    from langboot.errors import OutputPathError

    refuse_special(path, option=option)
    real = Path(os.path.realpath(path))
    for inp in inputs:
        if inp is None:
            continue
        ip = Path(os.path.realpath(inp))
        if real == ip or ip in real.parents or (real in ip.parents):
            raise OutputPathError(f"{option} {os.fspath(path)!r} is, lies inside or holds the input "
                                  f"{os.fspath(inp)!r}: the cache is written, give a folder elsewhere")
