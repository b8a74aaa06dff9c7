"""One line of progress on stderr, throttled, for the long commands (a run, a replay, a sweep).

On a terminal the line is redrawn in place (``\\r``) at most four times a second; elsewhere (a pipe, a log
file, CI) it is a plain line once ``after`` seconds of wall time have passed and then every ``every``
seconds, so that logs stay readable. Nothing goes to stdout (``--json`` output is never mixed with
progress), and a stream that has gone away turns the line off rather than failing the command.
"""

from __future__ import annotations

import sys
import time
from typing import TextIO

__all__ = ["Progress", "StatusLine"]

#: a terminal's line is redrawn at most this often [s]
REDRAW_EVERY = 0.25


class StatusLine:
    """The throttle and the writing of one progress line; a subclass composes the text.

    ``after``: seconds of wall time before the first line; ``every``: seconds between plain lines
    (:data:`REDRAW_EVERY` on a terminal); ``interactive``: the stream is a terminal (default: asked).
    """

    def __init__(
        self,
        enabled: bool = True,
        after: float = 2.0,
        stream: TextIO | None = None,
        interactive: bool | None = None,
        every: float = 30.0,
    ) -> None:
        self.enabled = enabled
        self.after = after
        self.stream = stream if stream is not None else sys.stderr
        if interactive is None:
            isatty = getattr(self.stream, "isatty", None)
            interactive = bool(isatty()) if isatty is not None else False
        self.interactive = interactive
        self.every = REDRAW_EVERY if interactive else every
        self.start = time.perf_counter()
        self.last = self.start
        self.shown = False

    def due(self, final: bool = False) -> bool:
        """Whether a line is to be shown now (``final``: the last one, shown whatever the throttle says);
        when it is, the throttle counts from now."""
        if not self.enabled:
            return False
        now = time.perf_counter()
        if not final and (now - self.start < self.after or (self.shown and now - self.last < self.every)):
            return False
        self.last = now
        self.shown = True
        return True

    def elapsed(self) -> float:
        """Wall time since the line was created [s]."""
        return time.perf_counter() - self.start

    def show(self, text: str) -> None:
        """Write ``text``: in place on a terminal, as a line of its own elsewhere."""
        try:
            self.stream.write(("\r" + text) if self.interactive else text + "\n")
            self.stream.flush()
        except (OSError, ValueError):  # stderr closed or gone: progress is optional
            self.enabled = False

    def close(self) -> None:
        """End a terminal's line (the next output starts on a line of its own)."""
        if self.shown and self.interactive and self.enabled:
            try:
                self.stream.write("\n")
                self.stream.flush()
            except (OSError, ValueError):
                pass


class Progress(StatusLine):
    """Progress of a simulated span of ``total`` s, on stderr for runs longer than ``after`` s of wall time.

    On a terminal: a one-line bar redrawn in place four times a second. Otherwise (a pipe, a log file,
    CI): a plain line ``usv-mujoco: progress: ...`` when ``after`` has passed and then every ``every``
    s (:class:`StatusLine`).
    """

    def __init__(self, total: float, enabled: bool = True, **line) -> None:
        """``total``: the simulated span [s]; ``line``: :class:`StatusLine`'s ``after``, ``stream``,
        ``interactive`` and ``every``."""
        super().__init__(enabled and total > 0, **line)
        self.total = total

    def update(self, t: float) -> None:
        """The simulation has reached ``t`` [s]."""
        if not self.due():
            return
        frac = min(t / self.total, 1.0)
        rtf = t / max(self.elapsed(), 1e-9)
        if self.interactive:
            bar = "#" * int(30 * frac)
            self.show(f"[{bar:<30}] {100 * frac:5.1f}%  t = {t:8.2f} / {self.total:.2f} s  {rtf:7.1f}x real time")
        else:
            self.show(
                f"usv-mujoco: progress: t = {t:.2f} / {self.total:.2f} s ({100 * frac:.1f} %), {rtf:.1f}x real time"
            )
