"""Output files that are complete or absent: atomic writes, tables, manifests, ``--out``.

Every file a command writes goes to a temporary name in the same folder and is renamed
into place (``os.replace`` is atomic on one file system), so an interrupted run never
leaves a half-written table. Figures are saved without timestamps or random ids, so the
same figure gives the same bytes on every run.

Tables are CSV with a header line, every value cell a plain number (``format_cell``);
a folder of tables gets its ``manifest.json`` last (``write_tables_with_manifest``), so a
manifest that says ``complete`` always describes whole tables. JSON holds no NaN
(``json_safe``); ``package_versions`` and ``git_commit`` say what a result was computed
with.
"""

from __future__ import annotations

import csv
import dataclasses
import io
import json
import math
import numbers
import os
import platform
import subprocess
import tempfile
from contextlib import contextmanager
from datetime import datetime, timezone
from pathlib import Path
from typing import TYPE_CHECKING, Any, BinaryIO, Iterator, Mapping, Sequence

import numpy as np

if TYPE_CHECKING:  # matplotlib is imported only by the commands that draw
    from matplotlib.figure import Figure

__all__ = ["MANIFEST_NAME", "atomic_file", "atomic_savefig", "atomic_write",
           "atomic_write_many", "check_out_dir", "check_out_file", "csv_text", "current_umask",
           "format_cell", "git_commit", "git_tree_clean", "json_safe", "machine_kind",
           "package_versions", "utc_now", "write_csv", "write_json", "write_markdown",
           "write_tables_with_manifest"]

#: the manifest of a folder of tables
MANIFEST_NAME = "manifest.json"

#: figure metadata with every field that varies between runs removed
_SVG_METADATA = {"Date": None, "Creator": None}
_PNG_METADATA = {"Software": None}


def check_out_dir(path: Path | str, option: str = "--out") -> Path:
    """Prove before any work that ``path`` is a writable directory: create it (and its
    parents) and a probe file in it, removed at once.

    Asking the system whether a folder may be written (``os.access``) is not enough: it
    says yes for root in ``/proc`` or on a read-only mount, and the run would then fail
    at its end, after all the work. The folder is left in place (empty when it was new).

    Raises
    ------
    ValueError
        One line naming ``option`` and the path: it is a file, sits under a file, cannot
        be created or cannot be written.
    """
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise ValueError(f"{option}: {str(path)!r} is a file, not a directory")
    probe = path
    while not probe.exists() and probe != probe.parent:
        probe = probe.parent
    if probe.exists() and not probe.is_dir():
        raise ValueError(f"{option}: {str(path)!r} lies under {str(probe)!r}, which is a file")
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ValueError(f"{option}: cannot create the folder {str(path)!r} "
                         f"({exc.strerror or type(exc).__name__})") from None
    try:
        fd, name = tempfile.mkstemp(dir=path, prefix=".indindo-probe-")
    except OSError as exc:
        raise ValueError(f"{option}: {str(path)!r} is not writable "
                         f"({exc.strerror or type(exc).__name__})") from None
    os.close(fd)
    Path(name).unlink(missing_ok=True)
    return path


def check_out_file(path: Path | str, option: str = "--json") -> Path:
    """Prove before any work that a file can be written at ``path`` (``check_out_dir``
    on its folder).

    The file itself may exist (it is replaced) but must not be a directory.

    Raises
    ------
    ValueError
        One line naming ``option`` and the path.
    """
    path = Path(path)
    if path.is_dir():
        raise ValueError(f"{option}: {str(path)!r} is a directory, not a file")
    folder = path.parent
    if folder.exists() and not folder.is_dir():
        raise ValueError(f"{option}: {str(path)!r} lies under {str(folder)!r}, which is a file")
    check_out_dir(folder, option)
    return path


def current_umask() -> int:
    """The process's file-mode creation mask (read without changing it where the system
    says it, ``/proc/self/status``; else set and restored at once)."""
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("Umask:"):
                return int(line.split()[1], 8)
    except (OSError, ValueError, IndexError):
        pass
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def _new_part(path: Path) -> tuple[int, str]:
    """A new temporary file next to ``path`` with the mode an ordinary ``open`` gives
    (``0o666`` less the umask): ``mkstemp`` makes it ``0o600``, which would keep every
    output from the other users whatever their umask allows."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".part")
    try:
        os.fchmod(fd, 0o666 & ~current_umask())
    except BaseException:
        os.close(fd)
        Path(tmp).unlink(missing_ok=True)
        raise
    return fd, tmp


def _stage(path: Path, data: str | bytes) -> Path:
    """Write ``data`` to a new temporary file next to ``path`` and return its name."""
    fd, tmp = _new_part(path)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data.encode() if isinstance(data, str) else data)
            fh.flush()
            os.fsync(fh.fileno())
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return Path(tmp)


def atomic_write_many(files: dict[Path, str | bytes]) -> list[Path]:
    """Write several files: all to temporary names first, then each renamed into place.

    Nothing is renamed unless every file was written completely, so an interruption
    while writing leaves the old files untouched and no temporary file behind.
    """
    staged: list[tuple[Path, Path]] = []
    try:
        for path, data in files.items():
            staged.append((_stage(Path(path), data), Path(path)))
        for tmp, path in staged:
            os.replace(tmp, path)
    except BaseException:
        for tmp, _path in staged:
            tmp.unlink(missing_ok=True)
        raise
    return [path for _tmp, path in staged]


def atomic_write(path: Path | str, data: str | bytes) -> Path:
    """Write ``data`` to ``path`` through a temporary file renamed into place."""
    path = Path(path)
    tmp = _stage(path, data)
    try:
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return path


@contextmanager
def atomic_file(path: Path | str) -> Iterator[BinaryIO]:
    """A binary file handle whose content appears at ``path`` only when the block ends.

    For writers that stream to a file (``np.savez_compressed``) without holding the whole
    content in memory; an exception in the block leaves ``path`` as it was.
    """
    path = Path(path)
    fd, tmp = _new_part(path)
    try:
        with os.fdopen(fd, "wb") as fh:
            yield fh
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def atomic_savefig(fig: Figure, path: Path | str, **kwargs) -> Path:
    """``fig.savefig`` to a temporary name, renamed into place, with reproducible bytes.

    SVG: no date, fixed id salt; PNG: no software tag (matplotlib writes no time there).
    """
    import matplotlib

    path = Path(path)
    fmt = kwargs.pop("format", None) or path.suffix.lstrip(".").lower()
    meta = dict(_SVG_METADATA if fmt == "svg" else _PNG_METADATA if fmt == "png" else {})
    meta.update(kwargs.pop("metadata", {}) or {})
    buf = io.BytesIO()
    with matplotlib.rc_context({"svg.hashsalt": "indindo"}):
        fig.savefig(buf, format=fmt, metadata=meta or None, **kwargs)
    return atomic_write(path, buf.getvalue())


# ------------------------------------------------------------------ tables
def format_cell(value) -> str:
    """One CSV cell: a plain number for every numeric value, text as it is.

    Floats (``np.float64`` included) at full precision (``repr(float)``), ``nan`` for a
    missing value, booleans as 1 / 0, so every value cell parses with ``float()``.
    """
    if value is None:
        return "nan"
    if isinstance(value, (bool, np.bool_)):
        return "1" if value else "0"
    if isinstance(value, numbers.Integral):
        return str(int(value))
    if isinstance(value, numbers.Real):
        return repr(float(value))
    return str(value)


def csv_text(rows: Sequence[dict], columns: Sequence[str]) -> str:
    """The rows as CSV text with a header line."""
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(columns)
    for row in rows:
        writer.writerow([format_cell(row[c]) for c in columns])
    return buf.getvalue()


def write_csv(path: Path | str, rows: Sequence[dict], columns: Sequence[str]) -> Path:
    """Write rows with the given columns (floats at full precision), atomically."""
    return atomic_write(Path(path), csv_text(rows, columns))


def write_tables_with_manifest(folder: Path | str,
                               tables: Mapping[str, tuple[Sequence[dict], Sequence[str]]], *,
                               manifest: dict | None = None) -> list[Path]:
    """CSV tables ``{file name: (rows, columns)}`` in ``folder``, then ``manifest.json``.

    An existing manifest is removed first, every table is written to a temporary name and
    they are renamed into place together, and the manifest (when given, strict JSON) comes
    last: a folder whose manifest says ``complete`` holds the tables it describes, never a
    shortened one. Returns the tables' paths, in the order given.
    """
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    (folder / MANIFEST_NAME).unlink(missing_ok=True)
    paths = atomic_write_many({folder / name: csv_text(rows, columns)
                               for name, (rows, columns) in tables.items()})
    if manifest is not None:
        atomic_write(folder / MANIFEST_NAME,
                     json.dumps(manifest, indent=2, allow_nan=False) + "\n")
    return paths


# ------------------------------------------------------------------ JSON and provenance
def json_safe(value) -> Any:
    """``value`` in JSON types: dataclasses as dicts, tuples as lists, NaN / inf as None."""
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: json_safe(getattr(value, f.name)) for f in dataclasses.fields(value)}
    if isinstance(value, dict):
        return {str(k): json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple, np.ndarray)):
        return [json_safe(v) for v in value]
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, numbers.Integral):
        return int(value)
    if isinstance(value, numbers.Real):
        return float(value) if math.isfinite(value) else None
    if value is None or isinstance(value, str):
        return value
    return str(value)


def write_markdown(out_dir: Path | str, name: str, text: str) -> Path:
    """Write ``out_dir/<name>.md`` atomically (creating the folder) and return its path."""
    return atomic_write(Path(out_dir) / f"{name}.md", text)


def write_json(path: Path | str | None, data: dict) -> None:
    """Write ``data`` as indented JSON to ``path`` atomically (nothing when path is None)."""
    if path is not None:
        atomic_write(Path(path), json.dumps(data, indent=2))


def package_versions() -> dict[str, str | None]:
    """Versions of the package and of what it runs on (None when not installed)."""
    from importlib.metadata import PackageNotFoundError, version

    out: dict[str, str | None] = {}
    for name in ("indindo", "control", "numpy", "scipy", "numba"):
        try:
            out[name] = version(name)
        except PackageNotFoundError:
            out[name] = None
    out["python"] = platform.python_version()
    return out


def machine_kind() -> dict[str, str]:
    """What the numbers' last bits depend on: the CPU kind the compiled code was made for
    (LLVM's name for the host CPU, as numba compiles for it), its widest vector extension,
    and the BLAS NumPy runs on.

    Runs on machines of the same CPU kind give the same bits; another kind (AVX2 against
    AVX-512, say) may change the last bits of a value, as fused multiply-adds and vector
    widths differ.
    """
    out = {"machine": platform.machine() or "unknown", "cpu_kind": "unknown",
           "vector_extension": "unknown", "blas": "unknown"}
    try:
        import llvmlite.binding as llvm

        out["cpu_kind"] = str(llvm.get_host_cpu_name())
        features = llvm.get_host_cpu_features()
        out["vector_extension"] = next(
            (name for key, name in (("avx512f", "AVX-512"), ("avx2", "AVX2"),
                                    ("avx", "AVX"), ("sse2", "SSE2"), ("neon", "NEON"))
             if features.get(key)), "none of AVX-512, AVX2, AVX, SSE2, NEON")
    except Exception:  # no llvmlite (numba absent): the kinds stay unknown
        pass
    try:
        blas = np.show_config(mode="dicts")["Build Dependencies"]["blas"]
        out["blas"] = " ".join(str(blas[k]) for k in ("name", "version") if blas.get(k))
    except Exception:  # an old NumPy without the dict form
        pass
    return out


def _git(*args: str) -> subprocess.CompletedProcess | None:
    try:
        return subprocess.run(["git", *args], cwd=Path(__file__).resolve().parent,
                              capture_output=True, text=True, timeout=10)
    except (OSError, subprocess.SubprocessError):
        return None


def git_commit(*, short: bool = False) -> str | None:
    """The commit of the source tree the package runs from (abbreviated when ``short``),
    or None outside git."""
    done = _git("rev-parse", *(("--short",) if short else ()), "HEAD")
    commit = done.stdout.strip() if done is not None else ""
    return commit if done is not None and done.returncode == 0 and commit else None


def git_tree_clean() -> bool | None:
    """Whether the tracked files match ``git_commit()`` (None outside git)."""
    done = _git("status", "--porcelain", "--untracked-files=no")
    if done is None or done.returncode != 0:
        return None
    return done.stdout.strip() == ""


def utc_now() -> str:
    """The time now, ISO 8601 in UTC to the second (a manifest's ``started``, ``finished``)."""
    return datetime.now(timezone.utc).isoformat(timespec="seconds")
