"""Expand a xacro file to URDF text with the pip ``xacro`` package.

``$(find pkg)`` is answered by a :class:`~usv_mujoco.description.packages.PackageResolver`
instead of ROS's ament index. xacro keeps module-level state, so expansion is
serialised by a lock. What xacro prints on stderr while expanding (its
warnings) is captured and re-emitted as ``usv-mujoco: warning: xacro: ...``
lines once the expansion succeeds; on failure only the one error line remains.
"""

from __future__ import annotations

import contextlib
import io
import sys
import threading
import xml.parsers.expat
from collections.abc import Mapping
from pathlib import Path

from usv_mujoco.description.packages import PackageResolver
from usv_mujoco.errors import DescriptionError

_LOCK = threading.Lock()


def parse_xacro_args(items: list[str] | tuple[str, ...]) -> dict[str, str]:
    """Parse ``K=V`` strings given with ``--arg`` (the ROS spelling ``K:=V`` works too)."""
    out: dict[str, str] = {}
    for item in items:
        key, sep, value = item.partition("=")
        key = key.strip()
        if key.endswith(":"):
            key = key[:-1].rstrip()
        if not sep or not key:
            raise DescriptionError(f"--arg expects K=V, got {item!r}")
        out[key] = value
    return out


class _ArgsSeen(dict):
    """The ``--arg`` mappings, noting every name xacro looks up: a ``<xacro:arg>`` declaration asks whether
    the name is given, ``$(arg name)`` reads it. A given name never looked up is not the description's."""

    def __init__(self, mappings: Mapping[str, str]) -> None:
        super().__init__(mappings)
        self.looked_up: set[str] = set()

    def __contains__(self, name: object) -> bool:
        self.looked_up.add(str(name))
        return super().__contains__(name)

    def __getitem__(self, name: str) -> str:
        self.looked_up.add(name)
        return super().__getitem__(name)

    def get(self, name: str, default=None):  # type: ignore[override]
        self.looked_up.add(name)
        return super().get(name, default)


def _one_line(text: str) -> str:
    return "; ".join(part.strip() for part in str(text).splitlines() if part.strip())


def expand_xacro(path: Path, resolver: PackageResolver, args: Mapping[str, str] | None = None) -> str:
    """Expand ``path`` and return the URDF XML text.

    Raises:
        DescriptionError: with one line naming the problem (missing file,
            malformed XML, unknown package, xacro error, an argument in
            ``args`` that the description neither declares nor uses).
    """
    import xacro
    import xacro.substitution_args as subst

    if not path.is_file():
        raise DescriptionError(f"description file not found: {path}")

    def find(pkg: str) -> str:
        return str(resolver.find(pkg))

    captured = io.StringIO()
    mappings = _ArgsSeen(args or {})
    with _LOCK:
        saved_find = subst._eval_find
        saved_dict_find = subst._eval_dict.get("find")
        subst._eval_find = find
        subst._eval_dict["find"] = find
        try:
            with contextlib.redirect_stderr(captured):
                doc = xacro.process_file(str(path), mappings=mappings)
            text = doc.toprettyxml(indent="  ")
        except DescriptionError:
            raise
        except xml.parsers.expat.ExpatError as exc:
            raise DescriptionError(f"malformed XML in {_current_file(xacro, path)}: {exc}") from None
        except xacro.XacroException as exc:
            cause = exc.exc if getattr(exc, "exc", None) is not None else None
            if isinstance(cause, DescriptionError):
                raise cause from None
            msg = _one_line(str(exc)) or type(exc).__name__
            raise DescriptionError(f"xacro failed on {_current_file(xacro, path)}: {msg}") from None
        except OSError as exc:
            raise DescriptionError(f"xacro could not read a file: {exc}") from None
        except Exception as exc:  # xacro raises bare exceptions for bad expressions
            cause = exc.__cause__ or exc.__context__
            if isinstance(cause, DescriptionError):
                raise cause from None
            where = _current_file(xacro, path)
            msg = f"{type(exc).__name__}: {_one_line(str(exc))}"
            raise DescriptionError(f"xacro failed on {where}: {msg}") from None
        finally:
            subst._eval_find = saved_find
            if saved_dict_find is not None:
                subst._eval_dict["find"] = saved_dict_find
            xacro.init_stacks(None)
    unknown = sorted(set(mappings) - mappings.looked_up)
    if unknown:
        declared = sorted(mappings.looked_up)
        raise DescriptionError(
            f"xacro argument {', '.join(repr(n) for n in unknown)} is not an argument of {path} "
            f"(it declares: {', '.join(declared) if declared else 'none'})"
        )
    for warning in _warnings(captured.getvalue()):
        sys.stderr.write(f"usv-mujoco: warning: xacro: {warning}\n")
    return text


#: xacro's lines that continue the previous message (where it happened).
_CONTINUATIONS = (
    "when processing file:",
    "in file:",
    "included from:",
    "when instantiating macro:",
    "instantiated from:",
)


def _warnings(text: str) -> list[str]:
    """xacro's stderr output as one line per warning (location lines folded in)."""
    out: list[str] = []
    for raw in text.splitlines():
        line = raw.strip()
        if not line:
            continue
        if out and line.startswith(_CONTINUATIONS):
            out[-1] += f"; {line}"
            continue
        if line.lower().startswith("warning:"):
            line = line[len("warning:") :].strip()
        out.append(line)
    return out


def _current_file(xacro_module: object, default: Path) -> str:
    """Where xacro was when it failed: the innermost macro's file or the file stack's top."""
    where = str(default)
    stack = getattr(xacro_module, "filestack", None)
    if stack and stack[-1]:
        where = str(stack[-1])
    macros = getattr(xacro_module, "macrostack", None)
    if macros:
        top = macros[-1]
        try:
            name = top.body.getAttribute("name")
            macro_file = top.history[-1][-1]
        except (AttributeError, IndexError):
            return where
        return f"{where} (in macro {name!r} from {macro_file})" if macro_file else f"{where} (in macro {name!r})"
    return where
