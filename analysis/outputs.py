"""Output files that are complete or absent: atomic writes, reproducible figures, ``--out``.

Every file a command writes goes to a temporary name in the same folder and is renamed
into place (``os.replace`` is atomic on one file system), so an interrupted run never
leaves a half-written table. Figures are saved without timestamps or random ids, so the
same figure gives the same bytes on every run.
"""

from __future__ import annotations

import os
import tempfile
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING, BinaryIO, Iterator

if TYPE_CHECKING:  # matplotlib is imported only by the commands that draw
    from matplotlib.figure import Figure

#: figure metadata with every field that varies between runs removed
_SVG_METADATA = {"Date": None, "Creator": None}
_PNG_METADATA = {"Software": None}


def check_out_dir(path: Path | str, option: str = "--out") -> Path:
    """Check before any work that ``path`` is, or can become, a writable directory.

    Raises
    ------
    ValueError
        One line naming ``option`` and the path: it is a file, sits under a file, or
        cannot be written.
    """
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise ValueError(f"{option}: {str(path)!r} is a file, not a directory")
    probe = path
    while not probe.exists():
        probe = probe.parent
    if not probe.is_dir():
        raise ValueError(f"{option}: {str(path)!r} lies under {str(probe)!r}, which is a file")
    if not os.access(probe, os.W_OK | os.X_OK):
        raise ValueError(f"{option}: {str(probe)!r} is not writable")
    return path


def check_out_file(path: Path | str, option: str = "--json") -> Path:
    """Check before any work that a file can be written at ``path``.

    The file itself may exist (it is replaced) but must not be a directory; its
    folder must be, or be able to become, a writable directory.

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


def _stage(path: Path, data: str | bytes) -> Path:
    """Write ``data`` to a new temporary file next to ``path`` and return its name."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".part")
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
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".part")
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
    import io

    import matplotlib

    path = Path(path)
    fmt = kwargs.pop("format", None) or path.suffix.lstrip(".").lower()
    meta = dict(_SVG_METADATA if fmt == "svg" else _PNG_METADATA if fmt == "png" else {})
    meta.update(kwargs.pop("metadata", {}) or {})
    buf = io.BytesIO()
    with matplotlib.rc_context({"svg.hashsalt": "indindo"}):
        fig.savefig(buf, format=fmt, metadata=meta or None, **kwargs)
    return atomic_write(path, buf.getvalue())
