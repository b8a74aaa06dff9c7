"""The one output writer: every file a command or the viewer writes goes through :func:`atomic_write`.

A file is written to a new temporary file in the destination folder (a
random name, created with ``O_CREAT | O_EXCL | O_NOFOLLOW``, so nothing
planted there is followed or reused), flushed and fsynced, then renamed over
the target. The rename replaces whatever has the target's name, a planted
symlink included, instead of writing through it; a reader sees the old file
or the new one, never half of one. The mode is 0666 less the umask (0644
under the usual umask 022), like any file a program creates.
"""

from __future__ import annotations

import contextlib
import errno
import json
import os
import secrets
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import IO, Any

__all__ = [
    "AtomicFile",
    "atomic_write",
    "figure_png",
    "save_figure",
    "write_bytes",
    "write_files",
    "write_json",
    "write_text",
]

#: threads that write and fsync the files of one :func:`write_files` set
WRITE_THREADS = 8

_FLAGS = os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_NOFOLLOW", 0) | getattr(os, "O_CLOEXEC", 0)


class AtomicFile:
    """A file written in pieces that appears under its name only when :meth:`commit` is called.

    Until then the bytes live in the temporary file (see the module
    docstring); each :meth:`write` is flushed to the operating system, so a
    reader (or a crash) sees every complete piece. :meth:`discard` removes
    it. Used as a context manager it commits on success and discards on any
    exception.

    Raises:
        OSError: with the file name, when the folder cannot be written.
    """

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        for _ in range(100):
            tmp = self.path.with_name(f".{self.path.name}.{secrets.token_hex(6)}.tmp")
            try:
                fd = os.open(tmp, _FLAGS, 0o666)
                break
            except FileExistsError:
                continue
            except OSError as exc:
                raise OSError(exc.errno, exc.strerror, str(self.path)) from None
        else:  # pragma: no cover - 100 random names all taken
            raise FileExistsError(f"cannot create a temporary file beside {self.path}")
        self.temporary = tmp
        self.file: IO[bytes] | None = os.fdopen(fd, "wb")

    def write(self, data: bytes) -> None:
        """Append ``data`` and hand it to the operating system (flush)."""
        assert self.file is not None, "write after commit or discard"
        try:
            self.file.write(data)
            self.file.flush()
        except OSError as exc:
            raise named_error(exc, self.path) from None

    def sync(self) -> None:
        """Flush, fsync and close the temporary file: its bytes are on disk, not yet under the target's name
        (:meth:`commit` renames it). Idempotent."""
        if self.file is None:
            return
        try:
            self.file.flush()
            os.fsync(self.file.fileno())
            self.file.close()
            self.file = None
        except OSError as exc:
            self.discard()
            raise named_error(exc, self.path) from None

    def commit(self) -> Path:
        """fsync (:meth:`sync`) and rename over the target; the file is complete under its name."""
        assert self.file is not None or os.path.lexists(self.temporary), "commit after commit or discard"
        self.sync()
        try:
            os.replace(self.temporary, self.path)
        except OSError as exc:
            self.discard()
            raise named_error(exc, self.path) from None
        return self.path

    def discard(self) -> None:
        """Close and remove the temporary file (nothing appears under the target's name)."""
        if self.file is not None:
            try:
                self.file.close()
            except OSError:
                pass
            self.file = None
        try:
            os.unlink(self.temporary)
        except OSError:
            pass

    def __enter__(self) -> AtomicFile:
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        if exc_type is None:
            self.commit()
        else:
            self.discard()


def named_error(exc: OSError, path: Path) -> OSError:
    """``exc`` carrying the file name (an error of a write or fsync call has none)."""
    return exc if exc.filename else OSError(exc.errno, exc.strerror, str(path))


def atomic_write(path: str | Path, write: Callable[[IO[bytes]], Any]) -> Path:
    """Create ``path`` with the bytes ``write(binary_file)`` writes (see the module docstring).

    Raises:
        OSError: with the file name, when the folder cannot be written (the temporary file is removed).
    """
    target = AtomicFile(path)
    try:
        assert target.file is not None
        write(target.file)
    except BaseException as exc:
        target.discard()
        if isinstance(exc, OSError):
            raise named_error(exc, target.path) from None
        raise
    return target.commit()


def write_files(root: Path, contents: Mapping[Path, bytes]) -> list[Path]:
    """Write several files inside the folder ``root`` as one set: all or none appears.

    Each file is written to its temporary file (see the module docstring) and fsynced, several at once on
    :data:`WRITE_THREADS` threads (a lidar's 750 scans: each fsync waits for the disk, and waits that overlap
    cost the time of fewer); only when every one is on disk are they renamed into place, in order. A failure (a
    full disk, a file-size limit) discards every temporary file and removes the folders this call created
    (when empty), so no partial set is left; the error names the file. ``root`` is the user's (it may be a
    link they made); a folder inside it on the way to a file (``assets/``) that is a symbolic link is refused,
    never written through.

    Raises:
        OSError: with the file name.
    """
    created: list[Path] = []
    staged: list[AtomicFile] = []  # every temporary file made, whichever thread made it

    def stage(item: tuple[Path, bytes]) -> AtomicFile:
        target = AtomicFile(item[0])
        staged.append(target)
        target.write(item[1])
        target.sync()
        return target

    try:
        for path in contents:
            _make_folder(Path(root), Path(path).parent, created)
        items = list(contents.items())
        if len(items) > 1:
            from concurrent.futures import ThreadPoolExecutor

            pool = ThreadPoolExecutor(min(WRITE_THREADS, len(items)), thread_name_prefix="write")
            try:
                pending = list(pool.map(stage, items))  # in order; the first failure in order is raised
            finally:  # on a failure or Ctrl-C the files not begun are not begun; those begun end, then go
                pool.shutdown(wait=True, cancel_futures=True)
        else:
            pending = [stage(item) for item in items]
        return [target.commit() for target in pending]
    except BaseException:
        for target in staged:
            target.discard()
        for folder in reversed(created):
            with contextlib.suppress(OSError):
                folder.rmdir()
        raise


def make_folder(root: Path, folder: Path) -> Path:
    """Create ``folder`` inside the output folder ``root`` (and ``root``), by the rule of :func:`write_files`:
    a symbolic link on the way below ``root`` (a planted ``compare`` maneuver folder, ``rosbag/``) is refused
    with OSError naming it, never written through. Returns ``folder``."""
    _make_folder(Path(root), Path(folder), [])
    return Path(folder)


def _make_folder(root: Path, folder: Path, created: list[Path]) -> None:
    """Create ``folder`` (``root`` or inside it) and what is missing on the way, appending each folder made
    to ``created``; a symbolic link below ``root`` (to a folder or dangling) is refused."""
    if folder != root and root not in folder.parents:
        raise OSError(errno.EINVAL, f"outside the output folder {root}: refused", str(folder))
    missing = [part for part in (root, *root.parents) if not part.is_dir()]
    for part in reversed(missing):  # the user's folder and its parents, as they named them
        _mkdir(part, created)
    part = root
    for name in folder.relative_to(root).parts:
        part = part / name
        if part.is_symlink():
            raise OSError(errno.ELOOP, f"a symbolic link (to {os.readlink(part)}) where a folder is written: refused",
                          str(part))  # fmt: skip
        if not part.is_dir():
            _mkdir(part, created)


def _mkdir(folder: Path, created: list[Path]) -> None:
    try:
        folder.mkdir()
    except OSError as exc:
        raise named_error(exc, folder) from None
    created.append(folder)


def write_bytes(path: str | Path, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically."""
    return atomic_write(path, lambda fh: fh.write(data))


def write_text(path: str | Path, text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically."""
    return write_bytes(path, text.encode("utf-8"))


def write_json(path: str | Path, data: Any) -> Path:
    """Write ``data`` as indented JSON to ``path`` atomically (non-finite floats must be cleaned first)."""
    return write_text(path, json.dumps(data, indent=2, allow_nan=False) + "\n")


#: zlib level of the PNG plots: files about a quarter larger than at PIL's default 6, written in half the time
PNG_COMPRESS_LEVEL = 1


_MISSING_GLYPHS: set[str] = set()  # characters of plot text the font lacks, said once per process


def _write_png(fig, fh: IO[bytes], dpi: int) -> None:
    """The PNG of ``fig``; characters the font has no glyph for (a CJK run name, an emoji) are said in one
    warning line naming them, once per process, instead of matplotlib's warning per glyph with its source."""
    import multiprocessing
    import re
    import warnings

    from usv_mujoco.errors import UsvWarning

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        fig.savefig(fh, format="png", dpi=dpi, pil_kwargs={"compress_level": PNG_COMPRESS_LEVEL})
    glyphs = []
    for w in caught:
        match = re.match(r"Glyph (\d+) .*missing from", str(w.message))
        if match is None:
            warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)  # any other: as it was
        elif chr(int(match.group(1))) not in _MISSING_GLYPHS:
            glyphs.append(chr(int(match.group(1))))
            _MISSING_GLYPHS.add(glyphs[-1])
    if glyphs and multiprocessing.parent_process() is None:  # the plot helper's figures: said by the command's
        shown = ", ".join(dict.fromkeys(glyphs))
        warnings.warn(f"the plots' font has no glyph for {shown}: drawn as empty boxes", UsvWarning, stacklevel=2)


def save_figure(fig, path: str | Path, dpi: int = 90) -> Path:
    """Save a matplotlib figure as PNG to ``path`` atomically and close it."""
    import matplotlib.pyplot as plt

    try:
        return atomic_write(path, lambda fh: _write_png(fig, fh, dpi))
    finally:
        plt.close(fig)


def figure_png(fig, dpi: int = 90) -> bytes:
    """A matplotlib figure as PNG bytes (closed after), for a file of a set (:func:`write_files`)."""
    import io

    import matplotlib.pyplot as plt

    buffer = io.BytesIO()
    try:
        _write_png(fig, buffer, dpi)
    finally:
        plt.close(fig)
    return buffer.getvalue()
