"""Numbers typed by a person (command-line values, lists in flags): plain ASCII decimal notation only.

Python's ``float`` also takes ``0_5`` (as 5.0: underscores are digit separators in source code) and digits
of any script (``'٣'`` is 3.0); typed at a command line those are typos or a surprise, never what was
meant, so they are refused. Accepted: an optional sign, digits with at most one decimal point, an optional
exponent (``1.5``, ``-.5``, ``2e-3``), and the words ``inf`` / ``nan`` (which each caller refuses with its own
range message). Surrounding spaces are ignored.
"""

from __future__ import annotations

import re

__all__ = ["decimal_float", "decimal_int", "parse_decimal", "parse_decimal_int"]

_DECIMAL = re.compile(r"[+-]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][+-]?[0-9]+)?|[+-]?(?:inf|infinity|nan)",
                      re.ASCII | re.IGNORECASE)  # fmt: skip


def parse_decimal(text: str) -> float:
    """``text`` as a float, if it is plain ASCII decimal notation (see the module docstring).

    Raises:
        ValueError: for anything else (underscores, other scripts' digits, hex, empty).
    """
    stripped = text.strip()
    if not _DECIMAL.fullmatch(stripped):
        raise ValueError(f"{text!r} is not a decimal number")
    return float(stripped)


_INTEGER = re.compile(r"[+-]?[0-9]+", re.ASCII)


def parse_decimal_int(text: str) -> int:
    """``text`` as an int, if it is an optional sign and ASCII digits (no ``1_000``, no other scripts' digits).

    Raises:
        ValueError: for anything else.
    """
    stripped = text.strip()
    if not _INTEGER.fullmatch(stripped):
        raise ValueError(f"{text!r} is not a whole number")
    return int(stripped)


def decimal_float(text: str) -> float:
    """argparse ``type=``: :func:`parse_decimal` (its errors read "invalid float value: '0_5'")."""
    return parse_decimal(text)


decimal_float.__name__ = "float"  # argparse names the type in its message


def decimal_int(text: str) -> int:
    """argparse ``type=``: :func:`parse_decimal_int` (its errors read "invalid int value: '1_0'")."""
    return parse_decimal_int(text)


decimal_int.__name__ = "int"
