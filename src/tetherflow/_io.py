"""Writing files so that nothing half-written is ever left behind: the one home of atomic writes, output-path
checks and CSV tables.

Every output (netCDF, CSV, TOML, PNG/PDF/SVG, sweep batches, zarr folders) is written to a temporary name beside
its target and renamed into place; on any failure the temporary is removed. Temporaries are named
``.<target>.<pid>.<random>.tmp``: one left by a process that was killed (SIGKILL cannot be caught) is removed by
the next write to the same folder once its process is gone (:func:`clean_stale`). A write first checks that the disk
has room, and is done with plain file I/O, so a full disk or a file-size limit is a clean ``OSError``.
"""

from __future__ import annotations

import errno
import io
import os
import re
import shutil
import tempfile
import uuid
from pathlib import Path

import numpy as np

from .validation import ParameterError

#: Free space kept in reserve by every write, bytes.
RESERVE_BYTES = 1 << 20

_TMP = re.compile(r"^\.(?P<target>.+)\.(?P<pid>\d+)\.[0-9a-f]{8}\.tmp$")


def _parent(path: Path) -> Path:
    return path.parent if str(path.parent) else Path(".")


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # someone else's process
        return True
    return True


def clean_stale(folder) -> list[Path]:
    """Remove this package's temporaries in ``folder`` whose writing process no longer runs; returns them."""
    gone = []
    try:
        entries = list(Path(folder).iterdir())
    except OSError:
        return gone
    for p in entries:
        m = _TMP.match(p.name)
        if m and int(m["pid"]) != os.getpid() and not _alive(int(m["pid"])):
            try:
                shutil.rmtree(p) if p.is_dir() else p.unlink()
                gone.append(p)
            except OSError:
                pass
    return gone


def _tmp_name(path: Path) -> Path:
    return _parent(path) / f".{path.name}.{os.getpid()}.{uuid.uuid4().hex[:8]}.tmp"


def check_room(folder, n_bytes: int) -> None:
    """Raise OSError(ENOSPC) if ``folder``'s disk has not room for ``n_bytes`` (plus a reserve)."""
    try:
        free = shutil.disk_usage(folder).free
    except OSError:
        return
    if free < n_bytes + RESERVE_BYTES:
        raise OSError(errno.ENOSPC, f"no space left on the device: {n_bytes} bytes needed, {free} free")


def atomic_write(path, writer, *, size_hint: int = 0) -> Path:
    """Call ``writer(tmp_path)`` on a temporary file beside ``path`` and rename it into place; on any failure the
    temporary file is removed, so no partial output is ever left behind."""
    path = Path(path)
    parent = _parent(path)
    clean_stale(parent)
    if size_hint:
        check_room(parent, size_hint)
    tmp = _tmp_name(path)
    mask = os.umask(0)
    os.umask(mask)
    try:
        writer(str(tmp))
        if tmp.is_file():
            os.chmod(tmp, 0o666 & ~mask)
        os.replace(tmp, path)
    except BaseException:
        if tmp.is_dir():
            shutil.rmtree(tmp, ignore_errors=True)
        elif tmp.exists():
            tmp.unlink()
        raise
    return path


def atomic_write_all(targets) -> list[Path]:
    """Write several files all or none: ``targets`` is a list of (path, writer); every writer writes its
    temporary first, and only then are they all renamed into place."""
    done = []
    mask = os.umask(0)
    os.umask(mask)
    try:
        for path, writer in targets:
            path = Path(path)
            clean_stale(_parent(path))
            tmp = _tmp_name(path)
            done.append((path, tmp))
            writer(str(tmp))
            os.chmod(tmp, 0o666 & ~mask)
        for path, tmp in done:
            os.replace(tmp, path)
    finally:
        for _, tmp in done:
            if tmp.exists():
                tmp.unlink()
    return [p for p, _ in done]


def save_figure(fig, targets: list[tuple[Path, str]], metadata: dict | None = None) -> list[Path]:
    """Save a figure to every (path, format) target, all or none (no partial file on failure).

    ``metadata`` (PNG text chunks; for PDF and SVG it goes to Creator/Subject or Creator/Description) records the
    version and parameters."""

    def writer(fmt):
        meta = None
        if metadata:
            if fmt == "png":
                meta = dict(metadata)
            elif fmt == "pdf":
                meta = {"Creator": metadata.get("Software", ""), "Subject": metadata.get("Description", "")}
            else:
                meta = {"Creator": metadata.get("Software", ""), "Description": metadata.get("Description", "")}
        return lambda tmp: fig.savefig(tmp, format=fmt, metadata=meta)

    return atomic_write_all([(Path(p), writer(fmt)) for p, fmt in targets])


def write_bytes(path, blob: bytes) -> Path:
    """Write ``blob`` to ``path`` atomically (room checked first, flushed to disk before the rename)."""

    def writer(tmp):
        with open(tmp, "wb") as fh:
            fh.write(blob)
            fh.flush()
            os.fsync(fh.fileno())

    return atomic_write(path, writer, size_hint=len(blob))


def write_text(path, text: str) -> Path:
    """Write UTF-8 ``text`` to ``path`` atomically."""
    return write_bytes(path, text.encode("utf-8"))


def write_dir(path, writer) -> Path:
    """Build a folder (e.g. a zarr store) with ``writer(tmp_dir)`` and rename it into place, replacing an old one
    only once the new one is complete."""
    path = Path(path)
    parent = _parent(path)
    clean_stale(parent)
    tmp = _tmp_name(path)
    tmp.mkdir()
    old = None
    try:
        writer(str(tmp))
        if path.exists():
            old = _tmp_name(path)
            os.replace(path, old)
        os.replace(tmp, path)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        if old is not None and not path.exists():
            os.replace(old, path)
        raise
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)
    return path


def csv_text(columns: dict, units: dict, comments=()) -> str:
    """A CSV table: ``#`` comment lines, a comment line with each column's unit (aligned with the columns, so a
    spreadsheet shows it above the names; ``pandas.read_csv(path, comment="#")`` skips it), a header of names and
    one row per sample (10 significant digits)."""
    names = list(columns)
    table = np.column_stack([np.asarray(columns[n], dtype=float) for n in names])
    buf = io.StringIO()
    for c in comments:
        buf.write("# " + " ".join(str(c).split()) + "\n")
    buf.write("# units of the columns below:\n")
    buf.write("# " + ",".join(units.get(n, "") or "1" for n in names) + "\n")
    np.savetxt(buf, table, delimiter=",", header=",".join(names), comments="", fmt="%.10g")
    return buf.getvalue()


def csv_units(text: str) -> dict:
    """The column -> unit mapping of a table written by :func:`csv_text` (read back from its text)."""
    lines = text.splitlines()
    i = next(k for k, ln in enumerate(lines) if not ln.startswith("#"))
    return dict(zip(lines[i].split(","), lines[i - 1][2:].split(","), strict=True))


def read_input(path, where: str, what: str) -> bytes:
    """The bytes of an input file; a missing, folder or unreadable path is a one-line ParameterError that starts
    with ``where`` (e.g. ``scenario = 'a.toml'``) and names ``what`` the file should be (``a scenario file``)."""
    p = Path(path)
    try:
        return p.read_bytes()
    except FileNotFoundError:
        raise ParameterError(f"{where}: no such file") from None
    except IsADirectoryError:
        raise ParameterError(f"{where} is a folder, not {what}") from None
    except OSError as e:
        raise ParameterError(" ".join(f"{where} cannot be read: {e.strerror or e}".split())) from None


def check_output(path, suffixes, option: str = "output") -> Path:
    """An output path must have one of ``suffixes``, must not be a folder, and its folder must exist and be
    writable: checked before any work starts."""
    path = Path(path)
    suffixes = (suffixes,) if isinstance(suffixes, str) else tuple(suffixes)
    if path.suffix.lower() not in suffixes:
        raise ParameterError(f"{option} = {str(path)!r} does not end in {' or '.join(suffixes)}")
    if path.is_dir() and path.suffix.lower() != ".zarr":
        raise ParameterError(f"{option} = {str(path)!r} is a folder: give a file name")
    parent = _parent(path)
    if not parent.is_dir():
        raise ParameterError(f"{option} = {str(path)!r}: folder {str(parent)!r} does not exist")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise ParameterError(f"{option} = {str(path)!r}: folder {str(parent)!r} is not writable")
    if path.exists() and not os.access(path, os.W_OK) and path.is_file():
        raise ParameterError(f"{option} = {str(path)!r} exists and is not writable")
    return path


def temp_folder(parent, prefix: str) -> Path:
    """A new private folder under ``parent`` (for work files that must never be mistaken for outputs)."""
    return Path(tempfile.mkdtemp(dir=parent, prefix=prefix))
