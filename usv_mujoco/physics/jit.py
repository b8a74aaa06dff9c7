"""Compilation of the force laws: one definition, compiled by numba or run as plain Python.

Every force law, rotation and the step composition is written once as a
scalar Python function decorated with :func:`compiled`. With numba (a
dependency) the decorator compiles it (``nopython``, cached on disk); the
plain function stays reachable as ``.py_func``. With numba missing, or
``USV_MUJOCO_NO_NUMBA=1`` set before the first import, the same functions
run uncompiled: the semantics are the same, only the speed differs.

Cache: numba keys a cached function on its own source file only, so a
kernel compiled against an edited law in another file would be reused
stale. The cache therefore lives in a folder named after a hash of every
package source file that holds compiled code (and the numba version), in a
per-user cache folder (``$USV_MUJOCO_CACHE_DIR``, else
``$XDG_CACHE_HOME/usv-mujoco``, else ``~/.cache/usv-mujoco``), never in
site-packages. An edited law gets a fresh folder and a fresh compile.
"""

from __future__ import annotations

import contextlib
import hashlib
import os
import sys
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

#: the package root (usv_mujoco/), whose sources are hashed
PACKAGE_DIR = Path(__file__).resolve().parents[1]
#: what marks a source file holding compiled code, for the hash of the compiled sources
_MARKS = (b"@compiled", b"@intrinsic", b"@control_law", b"numba.njit")

try:
    import numba
except ImportError:  # pragma: no cover - exercised only without numba
    numba = None  # type: ignore[assignment]

#: True when the decorated functions are compiled by numba.
ENABLED = numba is not None and os.environ.get("USV_MUJOCO_NO_NUMBA", "") == ""


@contextlib.contextmanager
def _no_blas_probe():
    """SciPy's linear algebra reads as absent inside, unless it is loaded already.

    numba's set-up (its first compile or cache load) probes for a BLAS by importing ``scipy.linalg``, 0.3 s of
    every command's start, for the compiled form of two NumPy functions (``np.convolve``, ``np.correlate``,
    which then take numba's own loop); the laws use no BLAS. After, SciPy imports as usual, and numba's linear
    algebra (``np.dot``, ``np.linalg`` in a user's compiled code) imports it when such a function is compiled.
    """
    blocked = "scipy.linalg" not in sys.modules
    if blocked:
        sys.modules["scipy.linalg"] = None  # type: ignore[assignment]  # importing it raises ImportError
    try:
        yield
    finally:
        if blocked and sys.modules.get("scipy.linalg", 0) is None:
            del sys.modules["scipy.linalg"]


if ENABLED:
    with _no_blas_probe():  # numba's target set up now: what its first use would do, less the probe
        from numba.core.registry import cpu_target

        cpu_target.target_context.refresh()


def _source_dirs() -> list[Path]:
    """The package's source folders: ``usv_mujoco`` and, where a source checkout maps them elsewhere (the
    ``controllers`` folder beside it), its subpackages' own folders."""
    import importlib.util

    dirs = [PACKAGE_DIR]
    for name in ("usv_mujoco.controllers",):
        try:
            spec = importlib.util.find_spec(name)
        except ImportError:  # pragma: no cover - a broken install
            continue
        for location in (spec.submodule_search_locations or []) if spec is not None else []:
            path = Path(location).resolve()
            if not path.is_relative_to(PACKAGE_DIR):
                dirs.append(path)
    return dirs


def _source_hash() -> str:
    """Hash of every package source file with compiled functions, plus the numba version."""
    h = hashlib.sha256(str(getattr(numba, "__version__", "")).encode())
    for root in _source_dirs():
        for path in sorted(root.rglob("*.py")):
            text = path.read_bytes()
            if any(mark in text for mark in _MARKS):
                h.update(f"{root.name}/{path.relative_to(root).as_posix()}".encode())
                h.update(text)
    return h.hexdigest()[:16]


def cache_root() -> Path:
    """The per-user folder holding the compiled-code caches."""
    env = os.environ.get("USV_MUJOCO_CACHE_DIR")
    if env:
        return Path(env)
    xdg = os.environ.get("XDG_CACHE_HOME")
    return (Path(xdg) if xdg else Path.home() / ".cache") / "usv-mujoco"


#: a cache folder of other sources unused for this long is removed when a new one is made [s]
STALE_CACHE_AGE = 30 * 24 * 3600.0


def _prune_stale(root: Path, keep: Path) -> None:
    """Remove ``numba-*`` folders of other sources not touched for STALE_CACHE_AGE (best effort)."""
    import shutil
    import time

    now = time.time()
    for old in root.glob("numba-*"):
        try:
            if old != keep and now - old.stat().st_mtime > STALE_CACHE_AGE:
                shutil.rmtree(old, ignore_errors=True)
        except OSError:
            continue


def _writable_cache_dir() -> Path:
    """``cache_root()/numba-<hash>``, created; a temporary folder if that cannot be written."""
    name = f"numba-{_source_hash()}"
    user = os.getuid() if hasattr(os, "getuid") else 0
    for root in (cache_root(), Path(tempfile.gettempdir()) / f"usv-mujoco-{user}"):
        path = root / name
        try:
            fresh = not path.exists()
            path.mkdir(parents=True, exist_ok=True)
            probe = path / f".probe-{os.getpid()}"
            probe.write_bytes(b"")
            probe.unlink()
            if fresh:
                _prune_stale(root, path)
            return path
        except OSError:
            continue
    raise OSError("no writable folder for the compiled-code cache")  # pragma: no cover


CACHE_DIR: Path | None = None
if ENABLED:
    try:
        CACHE_DIR = _writable_cache_dir()
        numba.config.CACHE_DIR = str(CACHE_DIR)  # type: ignore[attr-defined]  # numba.config sets it at import
    except OSError:  # pragma: no cover - compile every time rather than fail
        CACHE_DIR = None


#: numba options of every compiled unit, loop and C callback: no reference counting (numba's runtime, NRT). The
#: laws allocate nothing; with the runtime on, every array view of a record (``buf.view(DTYPE)[0]``, a law's
#: array fields) took an atomic increment and a decrement call per step, ~35 % of the force model's cost, and
#: threads stepping fleet groups that share a law record contended for its count. An allocation in such a
#: function fails to compile rather than run unsafely.
NO_REFCOUNT: dict[str, Any] = {"_nrt": False}


def compiled(fn):
    """Compile ``fn`` with numba (cached, see module docstring), or return it unchanged.

    Either way ``fn.py_func`` is the plain Python function.
    """
    if ENABLED:
        # inline="always": numba inlines the law into its caller at its own IR level, so the composed
        # step is one function (measured ~40 % faster than LLVM's own, partial, inlining)
        return numba.njit(cache=CACHE_DIR is not None, inline="always")(fn)
    fn.py_func = fn
    return fn


def compiled_unit(fn):
    """Like :func:`compiled`, but a unit of its own: callers call it instead of inlining it.

    For a large composition that several compiled loops and Python entry points share (the force
    kernel, the autopilot's period): numba compiles it once and links it where it is called, instead of
    inlining (and optimising) a copy into each caller, which multiplied the first compile's time.
    """
    if ENABLED:
        return numba.njit(cache=CACHE_DIR is not None, **NO_REFCOUNT)(fn)
    fn.py_func = fn
    return fn


def buffer(array: np.ndarray) -> np.ndarray:
    """A (1,) structured parameter array as the compiled entry points take it.

    Compiled: its bytes as a 1-D ``uint8`` array (numba types that in a few
    hundred nanoseconds; a structured array or record costs microseconds at each
    call from Python); an entry point reinterprets it with
    ``buf.view(DTYPE)[0]``. Uncompiled: the ``np.recarray`` itself, whose
    ``.view(DTYPE)[0]`` gives a record with attribute access.
    """
    plain = array.view(np.ndarray)
    return plain.view(np.uint8) if ENABLED else array.view(np.recarray)


def record(dtype: np.dtype) -> np.recarray:
    """A zeroed (1,) structured array of ``dtype`` with attribute access (``rec[0].field``)."""
    return np.zeros(1, dtype).view(np.recarray)
