"""Bounded reads: every file a person hands the program is read up to a size limit, so a wrong path
(``/dev/zero``, a 4 GB file) is refused in a line instead of filling the memory.

Limits (bytes): :data:`MAX_TEXT_BYTES` for the TOML files people write, :data:`MAX_LOG_BYTES` for the
CSV logs (a 48 h run logged every control period is about 650 MB). A description's meshes have their own
limit, judged from their size before they load (``usv_mujoco.description.meshes.MAX_MESH_BYTES``).
"""

from __future__ import annotations

from pathlib import Path

from usv_mujoco.errors import UsvError

__all__ = ["MAX_LOG_BYTES", "MAX_TEXT_BYTES", "read_limited"]

MAX_TEXT_BYTES = 16 * 2**20
MAX_LOG_BYTES = 2 * 2**30


def _size_text(limit: int) -> str:
    return f"{limit / 2**30:g} GiB" if limit >= 2**30 else f"{limit / 2**20:g} MiB"


def read_limited(path: str | Path, limit: int, what: str) -> bytes:
    """The bytes of ``path``, refused (UsvError naming ``what`` and the file) beyond ``limit`` bytes; a device
    or pipe that never ends is read only up to the limit.

    Raises:
        UsvError: the file is larger than ``limit``.
        OSError: it cannot be read (the callers word their own line).
    """
    with open(path, "rb") as fh:
        data = fh.read(limit + 1)
    if len(data) > limit:
        raise UsvError(f"{what} {path} is larger than {_size_text(limit)}: refused (is it the right file?)")
    return data
