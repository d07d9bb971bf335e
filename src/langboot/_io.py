"""I/O helpers shared by every reader and writer.

Reading: :func:`read_input_bytes` refuses anything but a regular file (a FIFO would
hang, a symlink to ``/dev/zero`` would exhaust memory) and files over the
``max_file_bytes`` limit, and strips a UTF-8 byte-order mark in :func:`read_input_text`.

Writing: nothing a user did not get from langboot is ever deleted or overwritten.

- :func:`check_output` validates an output path *before* the work: not empty, not ``.``
  or ``..``, not an input nor inside one (nor holding one), its folder writable (probed
  by creating a file), and either fresh, or an earlier langboot output of the same kind
  (a folder whose marker file lists everything in it; a file a ``recognize`` callback
  accepts). Anything else is refused with :class:`~langboot.errors.OutputPathError`;
  ``force=True`` moves it aside to ``NAME.orig`` (``NAME.orig-2``, ...) instead of
  refusing: it is kept, never deleted.
- :func:`atomic_write` writes a file beside the target and renames it over the target
  (a single rename).
- :func:`atomic_directory` builds a folder in a hidden sibling and swaps it with the
  old one in one ``renameat2(RENAME_EXCHANGE)`` call: a kill at any moment leaves
  either the old or the new folder at the path, never neither. Leftovers of a killed
  run (hidden ``.NAME.langboot-tmp-PID-*`` siblings of a dead process) are removed by
  the next run that writes the same path.
- Outputs get the usual permissions (``0666``/``0777`` minus the umask), not ``0600``.
"""

from __future__ import annotations

import contextlib
import ctypes
import ctypes.util
import errno
import json
import os
import shutil
import stat
import tempfile
import threading
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import IO

from langboot.errors import DataFormatError, OutputPathError

#: Name of the marker file inside every folder langboot writes as a whole.
MARKER = ".langboot-output.json"
_TMP_TAG = ".langboot-tmp-"
_umask_lock = threading.Lock()


# -- reading -------------------------------------------------------------------------
def read_input_bytes(path: str | Path, *, what: str = "file", error: type[Exception] = DataFormatError) -> bytes:
    """The bytes of a regular file, refusing FIFOs, devices, folders and huge files.

    Raises ``error`` (a :class:`DataFormatError` by default) naming the file.
    """
    from langboot import limits

    path = Path(path)

    def fail(message: str) -> Exception:
        if issubclass(error, DataFormatError):
            return error(message, path=path)
        return error(f"{path}: {message}")

    try:
        st = os.stat(path)
    except FileNotFoundError:
        raise fail(f"{what} not found") from None
    except NotADirectoryError:
        raise fail(f"{what} not found (a parent is not a folder)") from None
    except OSError as exc:
        raise fail(f"cannot read the {what} ({exc.strerror})") from None
    article = "an" if what[:1] in "aeiou" else "a"
    if stat.S_ISDIR(st.st_mode):
        raise fail(f"expected {article} {what}, found a directory")
    if not stat.S_ISREG(st.st_mode):
        kind = "a FIFO" if stat.S_ISFIFO(st.st_mode) else "a device or socket"
        raise fail(f"expected {article} {what} (a regular file), found {kind}: not read")
    limits.check("max_file_bytes", st.st_size, f"size of the {what} in bytes", path=path)
    maximum = int(limits.get("max_file_bytes"))
    try:
        with open(path, "rb") as fh:
            data = fh.read(maximum + 1)
    except OSError as exc:
        raise fail(f"cannot read the {what} ({exc.strerror})") from None
    limits.check("max_file_bytes", len(data), f"size of the {what} in bytes", path=path)
    return data


def decode_utf8(raw: bytes, path: str | Path, *, error: type[Exception] = DataFormatError) -> str:
    """UTF-8 text without a byte-order mark; a decoding error names the line."""
    if raw.startswith(b"\xef\xbb\xbf"):
        raw = raw[3:]
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = raw[: exc.start].count(b"\n") + 1
        if issubclass(error, DataFormatError):
            raise error("not UTF-8 text", path=path, line=line) from None
        raise error(f"{path}: line {line}: not UTF-8 text") from None


def read_input_text(path: str | Path, *, what: str = "file", error: type[Exception] = DataFormatError) -> str:
    """:func:`read_input_bytes` decoded as UTF-8 (a leading BOM is dropped)."""
    return decode_utf8(read_input_bytes(path, what=what, error=error), path, error=error)


# -- permissions ---------------------------------------------------------------------
def _umask() -> int:
    with _umask_lock:
        mask = os.umask(0o022)
        os.umask(mask)
    return mask


def file_mode() -> int:
    """Mode of a new output file: ``0666`` minus the umask (what ``open`` would give)."""
    return 0o666 & ~_umask()


def dir_mode() -> int:
    """Mode of a new output folder: ``0777`` minus the umask."""
    return 0o777 & ~_umask()


# -- leftovers of killed runs --------------------------------------------------------
def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _tmp_prefix(path: Path) -> str:
    return f".{path.name}{_TMP_TAG}"


def remove_stale(path: str | Path) -> list[Path]:
    """Remove the temporary siblings of ``path`` left by langboot runs that were killed.

    Only hidden ``.NAME.langboot-tmp-PID-*`` entries of processes that no longer exist
    are removed. Returns what was removed.
    """
    path = Path(path)
    prefix = _tmp_prefix(path)
    removed: list[Path] = []
    try:
        entries = list(os.scandir(path.parent))
    except OSError:
        return removed
    for e in entries:
        if not e.name.startswith(prefix):
            continue
        pid_text = e.name[len(prefix) :].split("-", 1)[0]
        if not pid_text.isdigit() or int(pid_text) == os.getpid() or _pid_alive(int(pid_text)):
            continue
        p = Path(e.path)
        if e.is_dir(follow_symlinks=False):
            shutil.rmtree(p, ignore_errors=True)
        else:
            with contextlib.suppress(FileNotFoundError):
                p.unlink()
        removed.append(p)
    return removed


# -- output checks -------------------------------------------------------------------
def _is_within(child: Path, parent: Path) -> bool:
    return child == parent or parent in child.parents


def read_marker(folder: str | Path) -> dict | None:
    """The marker of a folder langboot wrote as a whole, or None."""
    p = Path(folder) / MARKER
    try:
        if not p.is_file() or p.stat().st_size > 2**24:
            return None
        d = json.loads(p.read_text(encoding="utf-8"))
    except (OSError, ValueError, RecursionError):
        return None
    if not isinstance(d, dict) or d.get("format") != "langboot-output" or not isinstance(d.get("entries"), list):
        return None
    return d


def _foreign_entries(folder: Path, marker: dict) -> list[str]:
    """Entries of ``folder`` that its marker does not list (files the user added)."""
    listed = {str(e) for e in marker["entries"]} | {MARKER}
    foreign = []
    for dirpath, dirnames, filenames in os.walk(folder):
        rel = Path(dirpath).relative_to(folder)
        for name in dirnames + filenames:
            r = (rel / name).as_posix()
            if r not in listed and name != MARKER:  # nested outputs carry their own marker
                foreign.append(r)
        dirnames[:] = [d for d in dirnames if (rel / d).as_posix() in listed]
    return sorted(foreign)


def _aside_name(path: Path) -> Path:
    candidate = path.with_name(path.name + ".orig")
    n = 2
    while os.path.lexists(candidate):
        candidate = path.with_name(f"{path.name}.orig-{n}")
        n += 1
    return candidate


@dataclass(frozen=True)
class OutputPlan:
    """A checked output path: what is there now, and what writing it will do.

    Attributes
    ----------
    path : Path
        The output, absolute.
    existing : {"none", "empty", "earlier", "foreign"}
        Nothing there; an empty folder; an earlier langboot output (replaced); something
        else (moved aside to :attr:`aside`, only with ``force``).
    aside : Path or None
        Where a foreign file or folder is moved before the output is written.
    """

    path: Path
    kind: str
    existing: str
    aside: Path | None = None

    def move_aside(self) -> None:
        """Move a foreign file or folder out of the way (kept, never deleted)."""
        if self.aside is not None and os.path.lexists(self.path):
            os.rename(self.path, self.aside)


def check_output(
    path: str | Path,
    *,
    kind: str = "file",
    inputs: Iterable[str | Path | None] = (),
    force: bool = False,
    marker_kind: str | None = None,
    recognize: Callable[[Path], bool] | None = None,
    option: str = "--output",
) -> OutputPlan:
    """Check an output path before doing the work that fills it.

    Parameters
    ----------
    path : path-like
        The file or folder to write.
    kind : {"file", "dir"}
    inputs : paths
        Files and folders the command reads; the output may be none of them, lie inside
        none of them and (a folder) contain none of them.
    force : bool
        Move a file or folder that langboot did not write aside (to ``NAME.orig``)
        instead of refusing.
    marker_kind : str, optional
        For folders: the kind in the marker of an earlier output that may be replaced
        (default: any).
    recognize : callable, optional
        For files: ``recognize(path)`` is true for an earlier langboot output that may
        be replaced (e.g. a model file). Without it, an existing file is never replaced.
    option : str
        The command-line option, for messages.

    Raises
    ------
    OutputPathError
    """
    if kind not in ("file", "dir"):
        raise ValueError(f"the parameter kind of check_output must be 'file' or 'dir'; got {kind!r}")
    text = os.fspath(path)
    if not text.strip():
        raise OutputPathError(f"{option} is empty: give a {'file' if kind == 'file' else 'folder'} name")
    p = Path(os.path.abspath(text))
    real = Path(os.path.realpath(text))
    cwd = Path(os.path.realpath(os.getcwd()))
    if Path(text).name in ("", ".", "..") or _is_within(cwd, real):
        raise OutputPathError(
            f"{option} {text!r} is the current folder or one of its parents; "
            f"give a new {'file' if kind == 'file' else 'folder'} name, e.g. {option} out/"
        )
    for inp in inputs:
        if inp is None:
            continue
        ip = Path(os.path.realpath(os.fspath(inp)))
        if _is_within(real, ip):
            what = "is" if real == ip else "lies inside"
            raise OutputPathError(f"{option} {text!r} {what} the input {os.fspath(inp)!r}: it would overwrite it")
        if kind == "dir" and _is_within(ip, real):
            raise OutputPathError(f"{option} {text!r} holds the input {os.fspath(inp)!r}: replacing it would delete it")
    # The folder it goes in: create it, then probe that we can write there.
    parent = p.parent
    try:
        parent.mkdir(parents=True, exist_ok=True)
    except (FileExistsError, NotADirectoryError):
        bad = next((q for q in [parent, *parent.parents] if q.exists() and not q.is_dir()), parent)
        raise OutputPathError(f"{option} {text!r}: {bad} is a file, not a folder") from None
    except OSError as exc:
        raise OutputPathError(f"{option} {text!r}: cannot create the folder {parent} ({exc.strerror})") from None
    if not parent.is_dir():
        raise OutputPathError(f"{option} {text!r}: {parent} is not a folder")
    try:
        fd, probe = tempfile.mkstemp(prefix=f"{_tmp_prefix(p)}{os.getpid()}-probe-", dir=parent)
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise OutputPathError(f"{option} {text!r}: the folder {parent} is not writable ({exc.strerror})") from None
    remove_stale(p)

    def foreign(why: str) -> OutputPlan:
        if force:
            return OutputPlan(p, kind, "foreign", _aside_name(p))
        raise OutputPathError(
            f"{option} {text!r} {why}; langboot never overwrites what it did not write: choose a new "
            f"{'file' if kind == 'file' else 'folder'}, or pass --force to move it aside to {_aside_name(p).name}"
        )

    if not os.path.lexists(p):
        return OutputPlan(p, kind, "none")
    if kind == "file":
        if p.is_dir():
            raise OutputPathError(f"{option} {text!r} is a folder; give a file name, e.g. {os.path.join(text, 'x')}")
        if not p.is_file():
            return foreign("exists and is not a regular file")
        if recognize is not None:
            try:
                ok = recognize(p)
            except (OSError, ValueError):
                ok = False
            if ok:
                return OutputPlan(p, kind, "earlier")
        return foreign("is an existing file that langboot did not write")
    # kind == "dir"
    if not p.is_dir():
        return foreign("is an existing file, not a folder")
    if p.is_symlink():
        return foreign("is a symbolic link")
    try:
        entries = os.listdir(p)
    except OSError as exc:
        raise OutputPathError(f"{option} {text!r}: cannot list the folder ({exc.strerror})") from None
    if not entries:
        return OutputPlan(p, kind, "empty")
    marker = read_marker(p)
    if marker is None:
        first = sorted(entries)[0]
        return foreign(f"is a folder holding {len(entries)} entries that langboot did not write (e.g. {first})")
    if marker_kind is not None and marker.get("kind") != marker_kind:
        return foreign(f"holds a langboot {marker.get('kind')!r} output, not a {marker_kind!r} one")
    # A folder langboot fills in place is marked unfinished before the work: whatever it
    # holds then came from the run that was interrupted.
    extra = [] if marker.get("complete") is False else _foreign_entries(p, marker)
    if extra:
        shown = ", ".join(extra[:3]) + (", ..." if len(extra) > 3 else "")
        return foreign(f"holds an earlier langboot output plus {len(extra)} entries langboot did not write ({shown})")
    return OutputPlan(p, kind, "earlier")


def starts_with(path: str | Path, pattern: str) -> bool:
    """True if the first 4 KB of a regular file match the regular expression ``pattern``
    (bytes, at the start): how an earlier langboot output file is recognized."""
    import re

    p = Path(path)
    try:
        if not p.is_file():
            return False
        with open(p, "rb") as fh:
            head = fh.read(4096)
    except OSError:
        return False
    if head.startswith(b"\xef\xbb\xbf"):
        head = head[3:]
    return re.match(pattern.encode(), head) is not None


#: Patterns of the start of langboot's output files (for ``check_output(recognize=...)``).
MODEL_FILE = r'\s*\{\s*"format"\s*:\s*"langboot-model"'
BIF_FILE = r"network langboot\b"
STAGED_CSV = r"dataset,topology,size,repetition,"


# -- atomic writing ------------------------------------------------------------------
def _fsync_dir(path: Path) -> None:
    with contextlib.suppress(OSError):
        fd = os.open(path, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)


@contextlib.contextmanager
def atomic_write(path: str | Path, mode: str = "w", encoding: str | None = "utf-8") -> Iterator[IO]:
    """Open a temporary file beside ``path``; on success it replaces ``path`` atomically.

    On any exception (``KeyboardInterrupt`` and SIGTERM included) the temporary file is
    removed and ``path`` is left untouched, so a half-written output never replaces a
    good one. The file gets mode ``0666`` minus the umask.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    remove_stale(path)
    fd, tmp = tempfile.mkstemp(prefix=f"{_tmp_prefix(path)}{os.getpid()}-", suffix=".tmp", dir=path.parent)
    try:
        os.fchmod(fd, file_mode())
        kwargs: dict = {} if "b" in mode else {"encoding": encoding, "newline": ""}
        with os.fdopen(fd, mode, **kwargs) as fh:
            yield fh
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


def write_text_atomic(path: str | Path, text: str) -> None:
    """Write ``text`` to ``path`` atomically."""
    with atomic_write(path) as fh:
        fh.write(text)


def write_bytes_atomic(path: str | Path, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically."""
    with atomic_write(path, "wb") as fh:
        fh.write(data)


_RENAME_EXCHANGE = 2
_AT_FDCWD = -100


def _libc() -> ctypes.CDLL | None:
    name = ctypes.util.find_library("c")
    try:
        return ctypes.CDLL(name, use_errno=True) if name else None
    except OSError:  # pragma: no cover - no C library
        return None


def exchange(a: str | Path, b: str | Path) -> bool:
    """Swap two paths in one atomic ``renameat2(RENAME_EXCHANGE)``; False where unsupported."""
    libc = _libc()
    fn = getattr(libc, "renameat2", None) if libc is not None else None
    if fn is None:
        return False
    fn.argtypes = [ctypes.c_int, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_uint]
    rc = fn(_AT_FDCWD, os.fsencode(a), _AT_FDCWD, os.fsencode(b), _RENAME_EXCHANGE)
    if rc == 0:
        return True
    err = ctypes.get_errno()
    if err in (errno.EINVAL, errno.ENOSYS, errno.EOPNOTSUPP, errno.EXDEV):
        return False
    raise OSError(err, os.strerror(err), os.fspath(b))


def _manifest(folder: Path) -> list[str]:
    out: list[str] = []
    for dirpath, dirnames, filenames in os.walk(folder):
        rel = Path(dirpath).relative_to(folder)
        out.extend((rel / n).as_posix() for n in dirnames + filenames)
    return sorted(x for x in out if x != MARKER)


@contextlib.contextmanager
def atomic_directory(
    path: str | Path,
    *,
    kind: str = "output",
    inputs: Iterable[str | Path | None] = (),
    force: bool = False,
    plan: OutputPlan | None = None,
) -> Iterator[Path]:
    """Build a folder in a hidden sibling and swap it in place on success.

    The path is checked first (:func:`check_output`): it must be fresh, empty, or an
    earlier langboot output of ``kind``; with ``force`` anything else is moved aside.
    Yields the temporary folder to fill. If the block raises (or the process gets
    SIGTERM, see :mod:`langboot._process`), the temporary folder is removed and the old
    one is kept as it was. On success a marker listing the folder's entries is written
    and the two folders are exchanged in one atomic rename; then the old one is removed.
    """
    from langboot import __version__

    if plan is None:
        plan = check_output(path, kind="dir", inputs=inputs, force=force, marker_kind=kind)
    path = plan.path
    tmp = Path(tempfile.mkdtemp(prefix=f"{_tmp_prefix(path)}{os.getpid()}-", suffix=".tmp", dir=path.parent))
    try:
        tmp.chmod(dir_mode())
        yield tmp
        marker = {"format": "langboot-output", "kind": kind, "langboot_version": __version__,
                  "entries": _manifest(tmp)}
        (tmp / MARKER).write_text(json.dumps(marker, indent=1) + "\n", encoding="utf-8")
        (tmp / MARKER).chmod(file_mode())
        _fsync_dir(tmp)
        plan.move_aside()
        if os.path.lexists(path) and exchange(tmp, path):
            # ``tmp`` now holds the old folder.
            _fsync_dir(path.parent)
        elif os.path.lexists(path):
            # No renameat2 here (not Linux, or a file system without it): two renames;
            # a kill between them leaves the old folder under a hidden name beside it.
            old = path.with_name(f"{_tmp_prefix(path)}{os.getpid()}-old")
            os.rename(path, old)
            os.rename(tmp, path)
            tmp = old
        else:
            os.rename(tmp, path)
            return
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    shutil.rmtree(tmp, ignore_errors=True)
