"""Writing files so that nothing half-written is ever left behind: the one home of atomic writes, output-path
checks, CSV tables and the netCDF writer of every result file (:class:`NetcdfResult`: provenance attributes, the
data checksum, h5netcdf directly).

Every output (netCDF, CSV, TOML, PNG/PDF/SVG, sweep batches, zarr folders) is written to a temporary name beside
its target and renamed into place; on any failure the temporary is removed. Temporaries are named
``.<target>.<pid>.<random>.tmp``: one left by a process that was killed (SIGKILL cannot be caught) is removed by
the next write to the same folder once its process is gone (:func:`clean_stale`); no message ever shows a temporary
name (an error names the target). A write first checks that the disk has room (for every file of a
:func:`together` block at once: a result and its CSV), and is done with plain file I/O, so a full disk or a
file-size limit is a clean ``OSError``.
"""

from __future__ import annotations

import contextlib
import contextvars
import errno
import io
import json
import os
import re
import shutil
import tempfile
import uuid
from pathlib import Path

import numpy as np

from .validation import ParameterError

#: Free space kept in reserve by every write, bytes: at most this much ...
RESERVE_BYTES = 1 << 20
#: ... and at most this fraction of the file system's size (a small file system, such as a 400 KiB tmpfs kept for
#: outputs, can be filled to 95 %).
RESERVE_FRACTION = 0.05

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


def _reserve(usage) -> int:
    """Bytes a write leaves free on a file system (:data:`RESERVE_BYTES`, or :data:`RESERVE_FRACTION` of it)."""
    return int(min(RESERVE_BYTES, RESERVE_FRACTION * usage.total))


def check_room(folder, n_bytes: int, files=None) -> None:
    """Raise OSError(ENOSPC) if ``folder``'s disk has not room for ``n_bytes`` plus the reserve (:func:`_reserve`).

    ``files`` (a list of (name, bytes)) names what is written, in the message: every file written together counts,
    so the message says what all of them need, what must stay free and what is free."""
    try:
        usage = shutil.disk_usage(folder)
    except OSError:
        return
    reserve = _reserve(usage)
    if usage.free >= n_bytes + reserve:
        return
    files = list(files or [])
    if len(files) > 1:
        what = (f" for {' and '.join(repr(str(n)) for n, _ in files)}: together they need {n_bytes} bytes ("
                + ", ".join(f"{n} {b}" for n, b in files) + ")")
    elif files:
        what = f" for {str(files[0][0])!r}: it needs {n_bytes} bytes"
    else:
        what = f": {n_bytes} bytes needed"
    raise OSError(errno.ENOSPC, f"no space left on the device{what} and {reserve} must stay free, but only "
                                f"{usage.free} are free")


def _renamed(e: OSError, tmp: Path, path: Path) -> OSError:
    """An OSError about a temporary file, told about its target instead (a message never shows a temporary name)."""
    for attr in ("filename", "filename2"):
        if getattr(e, attr, None) is not None and str(getattr(e, attr)) == str(tmp):
            setattr(e, attr, str(path))
    return e


def atomic_write(path, writer, *, size_hint: int = 0) -> Path:
    """Call ``writer(tmp_path)`` on a temporary file beside ``path`` and rename it into place; on any failure the
    temporary file is removed, so no partial output is ever left behind (and an error names ``path``, never the
    temporary)."""
    path = Path(path)
    parent = _parent(path)
    clean_stale(parent)
    if size_hint:
        check_room(parent, size_hint, [(path.name, size_hint)])
    tmp = _tmp_name(path)
    mask = os.umask(0)
    os.umask(mask)
    try:
        writer(str(tmp))
        if tmp.is_file():
            os.chmod(tmp, 0o666 & ~mask)
        os.replace(tmp, path)
    except BaseException as e:
        if tmp.is_dir():
            shutil.rmtree(tmp, ignore_errors=True)
        elif tmp.exists():
            tmp.unlink()
        if isinstance(e, OSError):
            _renamed(e, tmp, path)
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
    except OSError as e:
        for path, tmp in done:
            _renamed(e, tmp, path)
        raise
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


def _blob_writer(blob: bytes):
    def writer(tmp):
        with open(tmp, "wb") as fh:
            fh.write(blob)
            fh.flush()
            os.fsync(fh.fileno())

    return writer


#: The files of an open :func:`together` block (None outside one).
_TOGETHER: contextvars.ContextVar = contextvars.ContextVar("tetherflow_write_together", default=None)


def write_bytes(path, blob: bytes) -> Path:
    """Write ``blob`` to ``path`` atomically (room checked first, flushed to disk before the rename); inside a
    :func:`together` block, at the block's end with the other files."""
    batch = _TOGETHER.get()
    if batch is not None:
        batch.append((Path(path), bytes(blob)))
        return Path(path)
    return atomic_write(path, _blob_writer(blob), size_hint=len(blob))


def write_text(path, text: str) -> Path:
    """Write UTF-8 ``text`` to ``path`` atomically."""
    return write_bytes(path, text.encode("utf-8"))


@contextlib.contextmanager
def together():
    """Write the files written inside the block (:func:`write_bytes`, :func:`write_text`, so every result and CSV
    writer) all or none, when the block ends: first the room for all of them is checked (each file system with
    every file that goes on it, one message naming them all), then each is written under its temporary name, then
    all are renamed into place. If the block raises, nothing is written."""
    batch: list = []
    token = _TOGETHER.set(batch)
    try:
        yield batch
    finally:
        _TOGETHER.reset(token)
    write_all(batch)


def write_all(files) -> list[Path]:
    """Write ``files`` (a list of (path, bytes)) all or none, the room for all of them checked first."""
    groups: dict = {}
    for path, blob in files:
        parent = _parent(path)
        try:
            dev = os.stat(parent).st_dev
        except OSError:
            dev = str(parent)
        groups.setdefault(dev, (parent, []))[1].append((path.name, len(blob)))
    for parent, sizes in groups.values():
        check_room(parent, sum(n for _, n in sizes), sizes)
    return atomic_write_all([(path, _blob_writer(blob)) for path, blob in files])


def write_dir(path, writer) -> Path:
    """Build a folder (e.g. a zarr store) with ``writer(tmp_dir)`` and rename it into place, replacing an old one
    only once the new one is complete."""
    path = Path(path)
    parent = _parent(path)
    clean_stale(parent)
    tmp = _tmp_name(path)
    old = None
    try:
        tmp.mkdir()
        writer(str(tmp))
        if path.exists():
            old = _tmp_name(path)
            os.replace(path, old)
        os.replace(tmp, path)
    except BaseException as e:
        shutil.rmtree(tmp, ignore_errors=True)
        if old is not None and not path.exists():
            os.replace(old, path)
        if isinstance(e, OSError):
            _renamed(e, tmp, path)
            if old is not None:
                _renamed(e, old, path)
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
    if path.is_dir() and path.suffix.lower() == ".zarr":
        return check_target(path, option, folder_ok=True)
    return check_target(path, option)


def check_target(path, option: str = "output", *, folder_ok: bool = False) -> Path:
    """The place of an output file, checked before any work starts: ``path`` is not a folder (unless
    ``folder_ok``), its folder exists and is writable (a read-only file system is not), and a file already there
    can be replaced."""
    path = Path(path)
    if path.is_dir() and not folder_ok:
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


# ---------------------------------------------------------------------------------------------------------------
# netCDF: the one writer of every result file (a single-tether trajectory and run, a many-bond run)
# ---------------------------------------------------------------------------------------------------------------


def array_checksum(arrays: dict) -> str:
    """sha256 of name -> array (names, dtypes, shapes and bytes, in name order): the ``data_sha256`` of a result
    file (:func:`data_checksum`). Strings are hashed at the width of their longest (fixed-width, object or numpy's
    variable-width strings alike), so a file hashes the same however a reader returns them."""
    import hashlib

    h = hashlib.sha256()
    for name in sorted(arrays):
        a = np.ascontiguousarray(arrays[name])
        if a.dtype.kind in "UOT":  # strings at their shortest width: as written, or as netCDF / zarr read them back
            a = np.ascontiguousarray(a.astype(object).astype(str))
        h.update(name.encode())
        h.update(str(a.dtype).encode())
        h.update(str(a.shape).encode())
        h.update(a.tobytes())
    return h.hexdigest()


def data_checksum(ds) -> str:
    """sha256 of every data variable and coordinate of a Dataset (:func:`array_checksum`): stored in result files
    and checked when they are read, so a damaged file is refused, not used."""
    return array_checksum({str(name): ds[name].values for name in ds.variables})


def parts_checksum(data_vars: dict, coords: dict) -> str:
    """:func:`data_checksum` of the Dataset these pieces make, computed from the arrays themselves."""
    return array_checksum({name: arr for name, (_, arr, _) in {**data_vars, **coords}.items()})


def sealed(data_vars: dict, coords: dict, attrs: dict) -> tuple[dict, dict, dict]:
    """The pieces of a result file with the checksum of their data set as the attribute ``data_sha256`` (last,
    unless ``attrs`` holds it already: then in its place)."""
    attrs["data_sha256"] = parts_checksum(data_vars, coords)
    return data_vars, coords, attrs


def param_attrs(flat: dict, *, containers_as_json: bool = False) -> dict:
    """The ``param.<key>`` attributes of a result file from flat key -> value parameters (every parameter of the
    run, as used): None as ``"none"``, booleans as 0 / 1; lists, tuples and dicts as JSON with
    ``containers_as_json`` (else as they are: netCDF arrays)."""
    from ._util import plain

    out = {}
    for k, v in flat.items():
        if v is None:
            v = "none"
        elif isinstance(v, bool):
            v = int(v)
        elif containers_as_json and isinstance(v, list | tuple | dict):
            v = json.dumps(plain(v))
        out[f"param.{k}"] = v
    return out


def parts_to_xarray(data_vars: dict, coords: dict, attrs: dict):
    """An xarray Dataset of a result's pieces (:meth:`NetcdfResult.netcdf_parts`)."""
    import xarray as xr  # (imported here: ~0.7 s, and a simulation does not need it)

    return xr.Dataset(data_vars, coords=coords, attrs=attrs)


def netcdf_bytes(ds) -> bytes:
    """A Dataset encoded as netCDF4 (h5netcdf) in memory: written to disk with plain file I/O afterwards, so a full
    disk or a file-size limit is a clean OSError, never a crash inside the HDF5 library."""
    import dask  # (imported here: dask, like xarray, takes ~0.5 s to import and most commands never need it)

    with dask.config.set(scheduler="synchronous"):  # an in-memory target must not look for a distributed lock
        return bytes(ds.to_netcdf(engine="h5netcdf"))


def parts_netcdf_bytes(data_vars: dict, coords: dict, attrs: dict) -> bytes:
    """The netCDF4 file xarray writes for ``parts_to_xarray(data_vars, coords, attrs)`` (h5netcdf engine), written
    by h5netcdf directly (xarray and dask take ~1 s to import, h5netcdf ~0.1 s): the same variables in the same
    order, the same dimensions in the same order, dtypes, attributes and dimension scales, a ``_FillValue`` of NaN
    on floating-point variables as xarray's default encoding adds (tests/test_startup.py reads both back with
    xarray and compares them). Variables other than numeric arrays go through xarray (:func:`netcdf_bytes`)."""
    variables = {name: ((dims,) if isinstance(dims, str) else tuple(dims), np.asarray(arr), var_attrs)
                 for name, (dims, arr, var_attrs) in {**data_vars, **coords}.items()}
    if not all(arr.dtype.kind in "fiu" and arr.ndim == len(dims) for dims, arr, _ in variables.values()):
        return netcdf_bytes(parts_to_xarray(data_vars, coords, attrs))
    import h5netcdf

    sizes = {}
    for dims, arr, _ in variables.values():  # (in order of first use, as xarray creates them)
        for dim, n in zip(dims, arr.shape, strict=True):
            sizes.setdefault(dim, n)
    buf = io.BytesIO()
    with h5netcdf.File(buf, "w") as f:
        for k, v in attrs.items():
            f.attrs[k] = v
        f.dimensions = sizes
        for name, (dims, arr, var_attrs) in variables.items():
            fill = {"fillvalue": np.nan} if arr.dtype.kind == "f" else {}
            var = f.create_variable(name, dims, dtype=arr.dtype, **fill)
            if arr.size:
                var[...] = arr
            for k, v in var_attrs.items():
                var.attrs[k] = v
    return buf.getvalue()


def write_netcdf(ds, path) -> Path:
    """Write a Dataset to a netCDF file atomically (no partial output on any failure)."""
    return write_bytes(path, netcdf_bytes(ds))


class NetcdfResult:
    """The base of every result written as one netCDF file: a subclass says what the file holds,
    :meth:`netcdf_parts` (data variables and coordinates, each ``name -> (dimension(s), array, attributes)``, and
    the provenance attributes, :func:`sealed` with the data checksum); the Dataset and the file follow from them,
    the file written by h5netcdf directly (:func:`parts_netcdf_bytes`: the file xarray would write) and
    atomically (no partial file on any failure)."""

    def netcdf_parts(self) -> tuple[dict, dict, dict]:
        raise NotImplementedError

    def to_xarray(self):
        """An ``xarray.Dataset`` of :meth:`netcdf_parts`: units on every variable, provenance attributes."""
        return parts_to_xarray(*self.netcdf_parts())

    def to_netcdf(self, path) -> Path:
        """Write :meth:`netcdf_parts` to netCDF atomically, by h5netcdf directly (no xarray import)."""
        return write_bytes(path, parts_netcdf_bytes(*self.netcdf_parts()))
