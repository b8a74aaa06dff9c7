"""Expand a xacro file to URDF text with the pip ``xacro`` package.

``$(find pkg)`` is answered by a :class:`~usv_mujoco.packages.PackageResolver`
instead of ROS's ament index. xacro keeps module-level state, so expansion is
serialised by a lock.
"""

from __future__ import annotations

import threading
import xml.parsers.expat
from collections.abc import Mapping
from pathlib import Path

from usv_mujoco.errors import DescriptionError
from usv_mujoco.packages import PackageResolver

_LOCK = threading.Lock()


def parse_xacro_args(items: list[str] | tuple[str, ...]) -> dict[str, str]:
    """Parse ``K=V`` strings given with ``--arg``."""
    out: dict[str, str] = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not key:
            raise DescriptionError(f"--arg expects K=V, got {item!r}")
        out[key] = value
    return out


def expand_xacro(path: Path, resolver: PackageResolver, args: Mapping[str, str] | None = None) -> str:
    """Expand ``path`` and return the URDF XML text.

    Raises:
        DescriptionError: with one line naming the problem (missing file,
            malformed XML, unknown package, xacro error).
    """
    import xacro
    import xacro.substitution_args as subst

    if not path.is_file():
        raise DescriptionError(f"description file not found: {path}")

    def find(pkg: str) -> str:
        return str(resolver.find(pkg))

    with _LOCK:
        saved_find = subst._eval_find
        saved_dict_find = subst._eval_dict.get("find")
        subst._eval_find = find
        subst._eval_dict["find"] = find
        try:
            doc = xacro.process_file(str(path), mappings=dict(args or {}))
            return doc.toprettyxml(indent="  ")
        except DescriptionError:
            raise
        except xml.parsers.expat.ExpatError as exc:
            raise DescriptionError(f"malformed XML in {_current_file(xacro, path)}: {exc}") from None
        except xacro.XacroException as exc:
            cause = exc.exc if getattr(exc, "exc", None) is not None else None
            if isinstance(cause, DescriptionError):
                raise cause from None
            msg = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
            raise DescriptionError(f"xacro failed on {_current_file(xacro, path)}: {msg}") from None
        except OSError as exc:
            raise DescriptionError(f"xacro could not read a file: {exc}") from None
        except Exception as exc:  # xacro raises bare exceptions for bad expressions
            cause = exc.__cause__ or exc.__context__
            if isinstance(cause, DescriptionError):
                raise cause from None
            raise DescriptionError(f"xacro failed on {path}: {type(exc).__name__}: {exc}") from None
        finally:
            subst._eval_find = saved_find
            if saved_dict_find is not None:
                subst._eval_dict["find"] = saved_dict_find
            xacro.init_stacks(None)


def _current_file(xacro_module: object, default: Path) -> str:
    stack = getattr(xacro_module, "filestack", None)
    if stack:
        top = stack[-1]
        if top:
            return str(top)
    return str(default)
