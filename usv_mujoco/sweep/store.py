"""The results of a sweep in SQLite (``sweep.sqlite`` in its output folder): one row per finished run.

Table ``runs``: ``id`` (``r00000`` …), ``idx``, ``seed``, ``replicate``, then
one column per varied field and one per metric (named as in the spec),
``status`` (``ok``; ``error``: the run raised or diverged, ``error`` holds
its message; ``failed``: its worker died more often than the retries
allow), ``error``, ``wall_time`` [s] and ``worker``. Table ``meta``: the
spec's name and fingerprint (a resumed sweep must be the same sweep).

Each row is committed in its own transaction the moment its run finishes,
so an interrupted sweep keeps every finished run; the journal is in WAL
mode, so the table can be read while the sweep writes.
"""

from __future__ import annotations

import math
import os
import sqlite3
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from usv_mujoco.errors import UsvError

__all__ = ["FIXED_COLUMNS", "ResultStore", "recorded_rows"]

FIXED_COLUMNS = ("id", "idx", "seed", "replicate")
TRAILING_COLUMNS = ("status", "error", "wall_time", "worker")


def _quote(name: str) -> str:
    return '"' + name.replace('"', '""') + '"'


class ResultStore:
    """The ``runs`` table of one sweep (see the module docstring)."""

    def __init__(self, path: Path, name: str, fingerprint: str, fields: Sequence[str], metrics: Sequence[str],
                 resume: bool) -> None:  # fmt: skip
        self.path = Path(path)
        self.fields, self.metrics = tuple(fields), tuple(metrics)
        self.columns = FIXED_COLUMNS + self.fields + self.metrics + TRAILING_COLUMNS
        existed = _checked_before_any_write(self.path, name, fingerprint, resume)
        try:
            self.db = sqlite3.connect(self.path, isolation_level=None, timeout=30)
            self.db.execute("PRAGMA journal_mode=WAL")
            self.db.execute("PRAGMA synchronous=FULL")
            if existed:
                self._check_same(name, fingerprint)
            else:
                self._create(name, fingerprint)
        except sqlite3.DatabaseError as exc:
            raise UsvError(f"cannot use {self.path}: {exc}") from None

    def _create(self, name: str, fingerprint: str) -> None:
        types = {"id": "TEXT PRIMARY KEY", "idx": "INTEGER", "seed": "INTEGER", "replicate": "INTEGER",
                 "status": "TEXT", "error": "TEXT", "wall_time": "REAL", "worker": "TEXT"}  # fmt: skip
        cols = ", ".join(f"{_quote(c)} {types.get(c, 'REAL')}" for c in self.columns)
        with self.db:
            self.db.execute("BEGIN")
            self.db.execute("CREATE TABLE meta (key TEXT PRIMARY KEY, value TEXT)")
            self.db.executemany("INSERT INTO meta VALUES (?, ?)", [("name", name), ("fingerprint", fingerprint)])
            self.db.execute(f"CREATE TABLE runs ({cols})")

    def _check_same(self, name: str, fingerprint: str) -> None:
        _check_meta(self.db, self.path, fingerprint)

    def done(self) -> set[str]:
        """Ids of the runs already recorded."""
        return {row[0] for row in self.db.execute("SELECT id FROM runs")}

    def record(self, row: Mapping[str, Any]) -> None:
        """Insert one run's row in its own transaction (committed when this returns)."""
        values = [_sql_value(row.get(c)) for c in self.columns]
        marks = ", ".join("?" for _ in self.columns)
        try:
            with self.db:
                self.db.execute("BEGIN IMMEDIATE")
                self.db.execute(f"INSERT OR REPLACE INTO runs VALUES ({marks})", values)
        except sqlite3.DatabaseError as exc:
            raise UsvError(f"cannot write {self.path}: {exc}") from None

    def rows(self) -> list[dict[str, Any]]:
        """Every recorded run in index order, as dicts of :attr:`columns`."""
        cur = self.db.execute(f"SELECT {', '.join(_quote(c) for c in self.columns)} FROM runs ORDER BY idx")
        return [dict(zip(self.columns, r)) for r in cur.fetchall()]

    def close(self) -> None:
        self.db.close()


#: the files SQLite keeps beside the database (WAL mode: -wal and -shm; a rollback journal: -journal)
SIDE_FILES = ("-wal", "-shm", "-journal")

_CREATE = os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_NOFOLLOW", 0) | getattr(os, "O_CLOEXEC", 0)


def _checked_before_any_write(path: Path, name: str, fingerprint: str, resume: bool) -> bool:
    """Whether ``path`` held a sweep; every check is made before SQLite may write a byte.

    The writer's rule (:mod:`usv_mujoco.io.output`) for the database too: a symbolic link at its name (dangling
    or not) or at one of SQLite's side files is refused, never followed, so nothing is created or changed outside
    the output folder; an existing file is opened read-only first and must be this sweep (its fingerprint) before
    the read-write connection switches it to WAL; a new one is created here, O_EXCL and O_NOFOLLOW (an empty file
    is an empty database to SQLite).
    """
    for candidate in (path, *(path.with_name(path.name + suffix) for suffix in SIDE_FILES)):
        if candidate.is_symlink():
            raise UsvError(f"{candidate} is a symbolic link (to {os.readlink(candidate)}): refused, a sweep writes "
                           "its database only inside its output folder")  # fmt: skip
    if not path.exists():
        try:
            os.close(os.open(path, _CREATE, 0o666))
        except OSError as exc:
            raise UsvError(f"cannot create {path}: {exc.strerror or exc}") from None
        return False
    if not path.is_file():
        raise UsvError(f"{path} is not a file: a sweep's database must be a file")
    if not resume:
        raise UsvError(f"{path} holds an earlier sweep: pass --resume to continue it, or choose another --out")
    try:
        db = sqlite3.connect(f"{path.resolve().as_uri()}?mode=ro", uri=True)
        try:
            _check_meta(db, path, fingerprint)
        finally:
            db.close()
    except sqlite3.DatabaseError:
        raise UsvError(f"{path} is not a usv-mujoco sweep database") from None
    return True


def _check_meta(db: sqlite3.Connection, path: Path, fingerprint: str) -> None:
    """Refuse a database at ``path`` that is not this sweep (another spec, or not a sweep)."""
    try:
        meta = dict(db.execute("SELECT key, value FROM meta").fetchall())
    except sqlite3.DatabaseError:
        raise UsvError(f"{path} is not a usv-mujoco sweep database") from None
    if meta.get("fingerprint") != fingerprint:
        raise UsvError(
            f"{path} holds another sweep ({meta.get('name')!r}, different runs or metrics): "
            "--resume continues the same spec only; choose another --out"
        )


def recorded_rows(path: Path) -> int:
    """Rows in the ``runs`` table of the sweep database at ``path`` (0 when it is missing or unreadable)."""
    try:
        db = sqlite3.connect(f"file:{path}?mode=ro", uri=True)
        try:
            return int(db.execute("SELECT COUNT(*) FROM runs").fetchone()[0])
        finally:
            db.close()
    except sqlite3.Error:
        return 0


def _sql_value(v: Any) -> Any:
    if isinstance(v, float) and not math.isfinite(v):
        return None  # NULL: a metric that is not defined for this run (a step that never settled ...)
    return v
