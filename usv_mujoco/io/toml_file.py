"""Reading the TOML files people write (scenarios, tasks, sweeps): every way it can fail is one line."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

from usv_mujoco.errors import UsvError
from usv_mujoco.io.limits import MAX_TEXT_BYTES, read_limited

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

__all__ = ["read_toml"]


def read_toml(path: Path, what: str) -> dict[str, Any]:
    """The tables of a TOML file; one UsvError line naming ``what`` and the file when it cannot be read."""
    try:
        return tomllib.loads(read_limited(path, MAX_TEXT_BYTES, what).decode("utf-8"))
    except FileNotFoundError:
        raise UsvError(f"{what} not found: {path}") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise UsvError(f"cannot read {what} {path}: {exc}") from None
    except tomllib.TOMLDecodeError as exc:
        raise UsvError(f"{what} {path} is not valid TOML: {exc}") from None
    except RecursionError:  # arrays or tables nested thousands deep: the parser recurses per level
        raise UsvError(f"{what} {path} nests arrays or tables too deeply to read") from None
