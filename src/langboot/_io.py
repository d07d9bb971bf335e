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
- Devices, FIFOs, sockets and anything under ``/dev``, ``/proc`` or ``/sys`` are never
  written, renamed or replaced (:func:`refuse_special`), ``--force`` or not. ``-`` and
  ``/dev/stdout`` (:func:`is_stdout`) mean standard output: :func:`atomic_write` prints.
- A folder filled in place (:func:`in_place`) is marked unfinished before its first
  write and complete after its last; while it is filled, every write under it walks
  its path one component at a time with ``O_NOFOLLOW``: a symbolic link planted inside
  it is never followed.
- A write that fails (a full disk, a file size limit) names the file.

Reading JSON: :func:`read_input_json` and :func:`read_input_jsonl` add a nesting-depth
limit (``max_json_depth``) to :func:`read_input_text`: deep nesting is an error naming the
file, never a ``RecursionError``.
"""

from __future__ import annotations

import contextlib
import contextvars
import ctypes
import ctypes.util
import errno
import json
import os
import secrets
import shutil
import stat
import sys
import tempfile
import threading
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Any

from langboot.errors import DataFormatError, LimitExceededError, OutputPathError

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


def json_depth(obj: object) -> int:
    """Nesting depth of parsed JSON (iterative: no recursion on deep input)."""
    depth = 0
    stack: list[tuple[object, int]] = [(obj, 1)]
    while stack:
        o, k = stack.pop()
        if isinstance(o, dict):
            depth = max(depth, k)
            stack.extend((v, k + 1) for v in o.values())
        elif isinstance(o, list):
            depth = max(depth, k)
            stack.extend((v, k + 1) for v in o)
    return depth


def parse_json(text: str, path: str | Path, *, line: int | None = None,
               error: type[Exception] = DataFormatError) -> Any:
    """``json.loads`` with the ``max_json_depth`` limit; errors name the file (and line).

    Raises ``error`` for text that is not JSON (or has a number of thousands of digits)
    and :class:`~langboot.errors.LimitExceededError` for nesting deeper than the limit.
    """
    from langboot import limits

    where = f"{path}" + (f": line {line}" if line is not None else "")

    def fail(message: str) -> Exception:
        if issubclass(error, DataFormatError):
            return error(message, path=path, line=line)
        return error(f"{where}: {message}")

    try:
        value = json.loads(text)
    except RecursionError:
        raise LimitExceededError(
            "JSON nesting depth", limit="max_json_depth", value="hundreds of levels",
            maximum=limits.get("max_json_depth"), path=path,
        ) from None
    except json.JSONDecodeError as exc:
        raise fail(f"not valid JSON ({exc})") from None
    except ValueError as exc:  # e.g. an integer of thousands of digits
        raise fail(f"not valid JSON ({str(exc)[:200]})") from None
    limits.check("max_json_depth", json_depth(value), "JSON nesting depth", path=path)
    return value


def read_input_json(path: str | Path, *, what: str = "JSON file", error: type[Exception] = DataFormatError) -> Any:
    """A JSON file read through :func:`read_input_text` and :func:`parse_json`."""
    return parse_json(read_input_text(path, what=what, error=error), path, error=error)


def read_input_jsonl(path: str | Path, *, what: str = "JSON lines file",
                     error: type[Exception] = DataFormatError) -> list[tuple[int, Any]]:
    """The records of a JSON-lines file as ``(line number, value)``; blank lines skipped."""
    text = read_input_text(path, what=what, error=error)
    return [(n, parse_json(line, path, line=n, error=error))
            for n, line in enumerate(text.splitlines(), start=1) if line.strip()]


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


def remove_stale(path: str | Path, *, dir_fd: int | None = None) -> list[Path]:
    """Remove the temporary siblings of ``path`` left by langboot runs that were killed.

    Only hidden ``.NAME.langboot-tmp-PID-*`` entries of processes that no longer exist
    are removed. With ``dir_fd`` (the open folder of ``path``), the folder is not looked
    up by name again. Returns what was removed.
    """
    path = Path(path)
    prefix = _tmp_prefix(path)
    removed: list[Path] = []
    try:
        with os.scandir(path.parent if dir_fd is None else dir_fd) as it:
            entries = list(it)
    except OSError:
        return removed
    for e in entries:
        if not e.name.startswith(prefix):
            continue
        pid_text = e.name[len(prefix) :].split("-", 1)[0]
        if not pid_text.isdigit() or int(pid_text) == os.getpid() or _pid_alive(int(pid_text)):
            continue
        p = path.parent / e.name
        if e.is_dir(follow_symlinks=False):
            if dir_fd is None:
                shutil.rmtree(p, ignore_errors=True)
            else:
                shutil.rmtree(e.name, ignore_errors=True, dir_fd=dir_fd)
        else:
            with contextlib.suppress(FileNotFoundError):
                os.unlink(p if dir_fd is None else e.name, dir_fd=dir_fd)
        removed.append(p)
    return removed


# -- what is never written -----------------------------------------------------------
#: The names of standard output: writing there prints instead.
STDOUT_NAMES = frozenset({"-", "/dev/stdout", "/dev/fd/1", "/proc/self/fd/1"})
#: Folders of devices and of the kernel's files: never written, renamed or replaced.
SPECIAL_ROOTS = (Path("/dev"), Path("/proc"), Path("/sys"))


def is_stdout(path: str | Path | None) -> bool:
    """True for ``-`` and the names of standard output (``/dev/stdout``, ``/dev/fd/1``)."""
    return path is not None and os.fspath(path) in STDOUT_NAMES


def _node_kind(mode: int) -> str:
    if stat.S_ISFIFO(mode):
        return "a FIFO"
    if stat.S_ISSOCK(mode):
        return "a socket"
    if stat.S_ISCHR(mode) or stat.S_ISBLK(mode):
        return "a device"
    return "not a regular file"


def refuse_special(path: str | Path, *, option: str = "--output") -> None:
    """Refuse a path under ``/dev``, ``/proc`` or ``/sys``, or a device, FIFO or socket.

    Checked on the path as given and on what it resolves to (a symbolic link to
    ``/dev/null`` is refused too). Nothing can override it: such a file is never
    written, renamed aside or replaced.

    Raises
    ------
    OutputPathError
    """
    text = os.fspath(path)
    for q in (Path(os.path.abspath(text)), Path(os.path.realpath(text))):
        for root in SPECIAL_ROOTS:
            if _is_within(q, root):
                shown = "" if os.fspath(q) == os.path.abspath(text) else f" (it leads to {q})"
                raise OutputPathError(
                    f"{option} {text!r} lies in {root}{shown}: langboot never writes, renames or replaces "
                    f"devices or the kernel's files; give a regular file, or - to print"
                )
    for follow in (False, True):
        try:
            st = os.stat(text, follow_symlinks=follow)
        except (FileNotFoundError, NotADirectoryError):
            return
        except OSError:
            continue
        if not (stat.S_ISREG(st.st_mode) or stat.S_ISDIR(st.st_mode) or stat.S_ISLNK(st.st_mode)):
            raise OutputPathError(
                f"{option} {text!r} is {_node_kind(st.st_mode)}: langboot never writes, renames or replaces "
                "one (--force or not); give a regular file, or - to print"
            )


# -- folders filled in place ----------------------------------------------------------
#: The folders being filled in place now: (as given, absolute; resolved).
_IN_PLACE: contextvars.ContextVar[tuple[tuple[Path, Path], ...]] = contextvars.ContextVar(
    "langboot_in_place", default=())


def _confining_root(path: Path) -> tuple[Path, Path] | None:
    """The innermost folder being filled in place that holds ``path`` (absolute)."""
    best = None
    for lexical, real in _IN_PLACE.get():
        if _is_within(path, lexical) and path != lexical and (best is None or len(lexical.parts) > len(best[0].parts)):
            best = (lexical, real)
    return best


def _open_dir_nofollow(root: Path, rel_parts: tuple[str, ...], shown: Path) -> int:
    """Open ``root/rel_parts`` one component at a time without following links (creating
    missing folders); the caller closes the returned descriptor."""
    flags = os.O_RDONLY | os.O_DIRECTORY | getattr(os, "O_CLOEXEC", 0)
    fd = os.open(root, flags)
    try:
        for i, part in enumerate(rel_parts):
            try:
                nxt = os.open(part, flags | os.O_NOFOLLOW, dir_fd=fd)
            except FileNotFoundError:
                with contextlib.suppress(FileExistsError):
                    os.mkdir(part, dir_mode(), dir_fd=fd)
                nxt = os.open(part, flags | os.O_NOFOLLOW, dir_fd=fd)
            except OSError as exc:
                if exc.errno in (errno.ELOOP, errno.ENOTDIR):
                    where = Path(root, *rel_parts[: i + 1])
                    raise OutputPathError(
                        f"{shown}: {where} is a symbolic link or not a folder, inside the output folder {root}; "
                        "langboot never follows a link inside its output (remove it, or choose a new folder)"
                    ) from None
                raise
            os.close(fd)
            fd = nxt
    except BaseException:
        os.close(fd)
        raise
    return fd


def _open_parent(path: Path) -> int:
    """An open descriptor of the folder ``path`` is written in (created if missing).

    Inside a folder being filled in place the walk from that folder follows no link;
    elsewhere the folder is the one the user named (links included).
    """
    ap = Path(os.path.abspath(path))
    root = _confining_root(ap)
    if root is not None:
        lexical, real = root
        return _open_dir_nofollow(real, ap.parent.relative_to(lexical).parts, ap)
    ap.parent.mkdir(parents=True, exist_ok=True)
    return os.open(ap.parent, os.O_RDONLY | os.O_DIRECTORY | getattr(os, "O_CLOEXEC", 0))


@contextlib.contextmanager
def confined(folder: str | Path) -> Iterator[Path]:
    """While the block runs, writes under ``folder`` follow no symbolic link inside it."""
    lexical = Path(os.path.abspath(folder))
    token = _IN_PLACE.set((*_IN_PLACE.get(), (lexical, Path(os.path.realpath(lexical)))))
    try:
        yield lexical
    finally:
        _IN_PLACE.reset(token)


def _write_marker(folder: Path, kind: str, entries: list[str] | None, extra: dict | None = None) -> None:
    from langboot import __version__

    d = {"format": "langboot-output", "kind": kind, "langboot_version": __version__,
         "complete": entries is not None, "entries": entries or [], **(extra or {})}
    write_text_atomic(folder / MARKER, json.dumps(d, indent=1) + "\n")


def _entries_nofollow(folder: Path) -> list[str]:
    """Every entry under ``folder`` (links listed, never followed)."""
    out: list[str] = []
    for dirpath, dirnames, filenames in os.walk(folder, followlinks=False):
        rel = Path(dirpath).relative_to(folder)
        out.extend((rel / n).as_posix() for n in dirnames + filenames)
    return sorted(x for x in out if Path(x).name != MARKER)


@contextlib.contextmanager
def in_place(plan: OutputPlan, kind: str) -> Iterator[Path]:
    """Fill a checked output folder in place (a demo, a simulated corpus, a speech build).

    The folder is marked unfinished (its marker says ``"complete": false``) before the
    block's first write, whatever it held, and marked complete with the list of its
    entries after the last: a run killed half-way is never taken for a finished one, and
    may be re-run into the same folder. While the block runs, writes under the folder
    follow no symbolic link (:func:`confined`). If the block fails, the folder stays
    marked unfinished.
    """
    if plan.kind != "dir" or plan.existing == "stdout":
        raise OutputPathError(f"{plan.path}: a folder filled in place must be a folder")
    plan.move_aside()
    folder = plan.path
    folder.mkdir(parents=True, exist_ok=True)
    if os.path.islink(folder):
        raise OutputPathError(f"{folder} is a symbolic link: not filled in place")
    with confined(folder):
        _write_marker(folder, kind, None)
        yield folder
        _write_marker(folder, kind, _entries_nofollow(folder))
    os.chmod(folder / MARKER, file_mode(), follow_symlinks=False)


# -- output checks -------------------------------------------------------------------
def _is_within(child: Path, parent: Path) -> bool:
    return child == parent or parent in child.parents


def read_marker(folder: str | Path) -> dict | None:
    """The marker of a folder langboot wrote as a whole, or None."""
    p = Path(folder) / MARKER
    try:
        st = os.lstat(p)
        if not stat.S_ISREG(st.st_mode) or st.st_size > 2**24:
            return None  # a link, a FIFO, a device: no marker of langboot's
        d = read_input_json(p, what="marker")
    except (OSError, ValueError):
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


def _links_inside(folder: Path) -> list[str]:
    """The symbolic links anywhere under ``folder`` (never followed)."""
    out = []
    for dirpath, dirnames, filenames in os.walk(folder, followlinks=False):
        for name in dirnames + filenames:
            if os.path.islink(os.path.join(dirpath, name)):
                out.append(Path(dirpath, name).relative_to(folder).as_posix())
    return sorted(out)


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
    existing : {"none", "empty", "earlier", "foreign", "stdout"}
        Nothing there; an empty folder; an earlier langboot output (replaced); something
        else (moved aside to :attr:`aside`, only with ``force``); standard output (``-``
        or ``/dev/stdout``: printed, no file is written).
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
            refuse_special(self.path)  # never a device, whatever was checked before
            os.rename(self.path, self.aside)

    @property
    def stdout(self) -> bool:
        """True when the output is standard output (printed, no file)."""
        return self.existing == "stdout"


def check_output(
    path: str | Path,
    *,
    kind: str = "file",
    inputs: Iterable[str | Path | None] = (),
    force: bool = False,
    marker_kind: str | None = None,
    recognize: Callable[[Path], bool] | None = None,
    option: str = "--output",
    force_option: str | None = "--force",
) -> OutputPlan:
    """Check an output path before doing the work that fills it.

    Standard output (``-``, ``/dev/stdout``) is accepted for files (nothing is checked:
    the output is printed); devices, FIFOs, sockets and anything under ``/dev``,
    ``/proc`` or ``/sys`` are refused (:func:`refuse_special`), ``force`` or not.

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
    force_option : str or None
        The option that moves a foreign file aside, for messages (None: the command has
        none).

    Raises
    ------
    OutputPathError
    """
    if kind not in ("file", "dir"):
        raise ValueError(f"the parameter kind of check_output must be 'file' or 'dir'; got {kind!r}")
    text = os.fspath(path)
    if not text.strip():
        raise OutputPathError(f"{option} is empty: give a {'file' if kind == 'file' else 'folder'} name")
    if is_stdout(text):
        if kind == "dir":
            raise OutputPathError(f"{option} {text!r} is standard output; give a folder name")
        return OutputPlan(Path(text), kind, "stdout")
    refuse_special(text, option=option)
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
        # An unnamed file (O_TMPFILE on Linux): a signal in the middle leaves nothing behind.
        with tempfile.TemporaryFile(dir=parent):
            pass
    except OSError as exc:
        raise OutputPathError(f"{option} {text!r}: the folder {parent} is not writable ({exc.strerror})") from None
    remove_stale(p)

    def foreign(why: str) -> OutputPlan:
        if force:
            return OutputPlan(p, kind, "foreign", _aside_name(p))
        alternative = ("" if force_option is None
                       else f", or pass {force_option} to move it aside to {_aside_name(p).name}")
        raise OutputPathError(
            f"{option} {text!r} {why}; langboot never overwrites what it did not write: choose a new "
            f"{'file' if kind == 'file' else 'folder'}{alternative}"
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
    links = _links_inside(p)
    if links:
        shown = ", ".join(links[:3]) + (", ..." if len(links) > 3 else "")
        return foreign(f"holds {len(links)} symbolic link(s) langboot never writes ({shown}); writing through "
                       "one would change files outside it")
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


#: Errors of a write that name no file (a full disk, a file size or quota limit).
_WRITE_ERRNOS = frozenset({errno.ENOSPC, errno.EDQUOT, errno.EFBIG, errno.EIO, errno.EROFS})


def _named(exc: OSError, path: Path) -> OSError:
    """``exc`` naming ``path`` (a write error that names no file gets the output's name)."""
    if exc.filename is not None:
        return exc
    named = OSError(exc.errno, f"{exc.strerror} (writing {path})", os.fspath(path))
    return named


@contextlib.contextmanager
def _stdout_stream(mode: str) -> Iterator[IO]:
    if "b" in mode:
        stream: IO = getattr(sys.stdout, "buffer", None) or sys.stdout
    else:
        stream = sys.stdout
    yield stream
    stream.flush()


@contextlib.contextmanager
def atomic_write(path: str | Path, mode: str = "w", encoding: str | None = "utf-8",
                 *, tag: str | None = None) -> Iterator[IO]:
    """Open a temporary file beside ``path``; on success it replaces ``path`` atomically.

    On any exception (``KeyboardInterrupt`` and SIGTERM included) the temporary file is
    removed and ``path`` is left untouched, so a half-written output never replaces a
    good one. The file gets mode ``0666`` minus the umask.

    ``-`` and ``/dev/stdout`` print instead (:func:`is_stdout`). A device, FIFO, socket
    or anything under ``/dev``, ``/proc`` or ``/sys`` is refused (:func:`refuse_special`).
    Inside a folder being filled in place (:func:`in_place`), no symbolic link inside it
    is followed. A write error that names no file (a full disk) is raised naming it.
    ``tag`` is stored in the file's ``user.langboot`` extended attribute, where the file
    system keeps them (see :func:`has_tag`).
    """
    if is_stdout(path):
        with _stdout_stream(mode) as stream:
            yield stream
        return
    path = Path(path)
    refuse_special(path, option="output")
    try:
        dir_fd = _open_parent(path)
    except OSError as exc:
        raise _named(exc, path) from None
    tmp = f"{_tmp_prefix(path)}{os.getpid()}-{secrets.token_hex(4)}.tmp"
    created = False
    try:
        remove_stale(path, dir_fd=dir_fd)
        flags = os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_NOFOLLOW | getattr(os, "O_CLOEXEC", 0)
        fd = os.open(tmp, flags, 0o600, dir_fd=dir_fd)
        created = True
        os.fchmod(fd, file_mode())
        if tag is not None:
            with contextlib.suppress(OSError):
                os.setxattr(fd, _TAG_XATTR, tag.encode())
        kwargs: dict = {} if "b" in mode else {"encoding": encoding, "newline": ""}
        with os.fdopen(fd, mode, **kwargs) as fh:
            try:
                yield fh
                fh.flush()
                os.fsync(fh.fileno())
            except OSError as exc:
                if exc.errno in _WRITE_ERRNOS:
                    raise _named(exc, path) from None
                raise
        try:
            os.replace(tmp, path.name, src_dir_fd=dir_fd, dst_dir_fd=dir_fd)
        except OSError as exc:
            raise _named(exc, path) from None
        created = False
    except OSError as exc:
        if exc.errno in _WRITE_ERRNOS:
            raise _named(exc, path) from None
        raise
    finally:
        if created:
            with contextlib.suppress(OSError):
                os.unlink(tmp, dir_fd=dir_fd)
        os.close(dir_fd)


_TAG_XATTR = "user.langboot"


def has_tag(path: str | Path, tag: str) -> bool:
    """True if ``path`` is a regular file langboot wrote with ``atomic_write(tag=tag)``
    (False where the file system keeps no extended attributes)."""
    try:
        if not stat.S_ISREG(os.stat(path, follow_symlinks=False).st_mode):
            return False
        return os.getxattr(path, _TAG_XATTR, follow_symlinks=False) == tag.encode()
    except OSError:
        return False


def write_text_atomic(path: str | Path, text: str, *, tag: str | None = None) -> None:
    """Write ``text`` to ``path`` atomically (see :func:`atomic_write`)."""
    with atomic_write(path, tag=tag) as fh:
        fh.write(text)


def write_bytes_atomic(path: str | Path, data: bytes, *, tag: str | None = None) -> None:
    """Write ``data`` to ``path`` atomically (see :func:`atomic_write`)."""
    with atomic_write(path, "wb", tag=tag) as fh:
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
