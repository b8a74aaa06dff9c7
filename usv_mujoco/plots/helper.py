"""Draw part of a run's figures on a second core.

A helper process is forked before the run starts (while the run goes, it
imports matplotlib and loads its fonts: a third of a second that the run's
own core no longer pays); once the run is over it is handed the log and the
figures are shared out (:meth:`PlotHelper.share`): the helper forks a copy of
itself (warm too, the log in hand: nothing to load or send again) and the two
each take the next figure nobody has taken, on both cores, while the main
process waits. Each figure is written through the one output writer (atomic),
so the files are those the main process would write alone. While the run goes
the helper is idle: it formats the run's log there, chunk by chunk
(:meth:`PlotHelper.call`, used by :class:`usv_mujoco.runs.log.LogWriter`).

Used only where it helps and is safe: Linux (``fork``), at least two CPUs,
and not turned off (``USV_MUJOCO_PLOT_HELPER=0``, e.g. on a machine whose
cores are all taken). The main process stays in charge:

- **signals**: the helper ignores SIGINT/SIGTERM; the main process's
  :class:`~usv_mujoco.cli.signals.StopFlag` decides, and a second signal (its
  ``repeated``) tells the helper to skip the figures it has not started;
- **failures**: if the helper dies, fails in any way or is stuck on one job
  for :data:`STUCK` seconds, the main process draws the figures it did not
  finish itself (an error writing them, e.g. a full disk, is reported by that
  drawing);
- **exit**: :meth:`PlotHelper.close` ends the helper (a context manager does it
  on every path).
"""

from __future__ import annotations

import contextlib
import importlib
import os
import signal
import sys
import time
from collections.abc import Callable
from typing import Any

__all__ = ["PlotHelper", "load_matplotlib"]

_SIGNALS = {signal.SIGINT, signal.SIGTERM}
#: seconds the main process waits between looks at its stop flag while the helper draws
POLL = 0.02
#: seconds after which a helper still busy with one job counts as failed (stuck): it is ended, and the main
#: process runs what it had left
STUCK = 120.0
#: most jobs of one :meth:`PlotHelper.share` the helper can take part in (more are drawn by the main process)
MAX_SHARED = 64
#: processes that draw the jobs of one :meth:`PlotHelper.share`: the helper and the copies it forks (one per
#: core of a two-core machine; the main process only waits)
DRAWERS = 2


class PlotHelper:
    """One forked process that draws figures (see the module docstring).

    A job is a module-level function and its arguments (sent by pickle): the helper calls
    ``function(*args, **kwargs, should_stop=...)``, jobs in the order they were submitted, and
    ``should_stop()`` turns true when the main process has a second signal (the job should skip what it
    has not started).
    """

    def __init__(self, process, connection, cancel, claims=None) -> None:
        self.process = process
        self.connection = connection
        self.cancel = cancel
        #: the jobs of a :meth:`share`: the next one to take (shared with the helper, under its lock), and
        #: a flag per job the helper has finished
        self.claims = claims
        self.pending: list[tuple[Callable, tuple, dict]] = []

    @classmethod
    def start(cls, preload: tuple[str, ...] = ()) -> PlotHelper | None:
        """A helper warming up, or None where one would not help (not Linux, one CPU), is turned off
        (``USV_MUJOCO_PLOT_HELPER=0``) or cannot start.

        ``preload``: the modules its jobs are pickled from, imported as it warms up: a helper forked before the
        command imports its own machinery loads them on the other core meanwhile, not when the first job
        arrives."""
        if sys.platform != "linux" or (os.cpu_count() or 1) < 2 or os.environ.get("USV_MUJOCO_PLOT_HELPER") == "0":
            return None
        import multiprocessing

        # SIGINT and SIGTERM wait while the process is forked: one arriving half-way through would leave a
        # helper nobody holds (they are delivered as soon as the helper is made; the helper unblocks them
        # once its own handlers are set)
        blocked = signal.pthread_sigmask(signal.SIG_BLOCK, _SIGNALS)
        try:
            context = multiprocessing.get_context("fork")
            ours, theirs = context.Pipe()
            cancel = context.Event()
            claims = _Claims(context.Value("i", 0), context.Array("b", MAX_SHARED, lock=False))
            process = context.Process(target=_serve, args=(theirs, ours, cancel, claims, preload), daemon=True,
                                      name="usv-mujoco plots")  # fmt: skip
            process.start()
            theirs.close()
            helper = cls(process, ours, cancel, claims)
        except OSError:  # no processes left, no memory: the main process draws everything
            return None
        finally:
            signal.pthread_sigmask(signal.SIG_SETMASK, blocked)
        return helper

    def submit(self, function: Callable, *args, **kwargs) -> bool:
        """Queue ``function(*args, **kwargs, should_stop=...)`` in the helper; False if it cannot take it (it
        is gone: the caller draws it itself). Waits while the helper is busy reading an earlier job."""
        try:
            self.connection.send((function, args, kwargs))
        except (OSError, ValueError):
            return False
        self.pending.append((function, args, kwargs))
        return True

    def call(self, function: Callable, *args) -> bool:
        """Send ``function(*args)`` (a module-level function, its arguments pickled) to be computed in the helper;
        its value comes back through :meth:`answer`. One call at a time, each answered before the next and
        before any :meth:`submit` (a run's log chunks, while the run goes: the helper is idle then). False if
        the helper cannot take it (it is gone: the caller computes it itself)."""
        try:
            self.connection.send((function, args, None))
        except (OSError, ValueError):
            return False
        return True

    def answer(self) -> tuple[bool, object]:
        """The value of the last :meth:`call`: ``(True, value)``, or ``(False, None)`` when the helper failed on
        it, died, or was busy with it for :data:`STUCK` seconds (then it is ended); the caller then computes it
        itself. Anything that interrupts the wait (a KeyboardInterrupt) ends the helper too: a reply half read
        would leave the pipe out of step."""
        try:
            status, value = self._reply()
        except (OSError, EOFError, ValueError, TypeError):
            return False, None
        except BaseException:
            self.close()
            raise
        return (True, value) if status == "ok" else (False, None)

    def wait(self, stop_requested: Callable[[], bool]) -> list[tuple[Callable, tuple, dict]]:
        """Wait for every job submitted: those the main process should still run (the jobs of a helper that
        failed or died; none after a stop request, ``stop_requested()`` true, when the helper skips the
        work it has not started)."""
        jobs, self.pending = self.pending, []
        redo: list[tuple[Callable, tuple, dict]] = []
        for k, job in enumerate(jobs):
            try:
                status = self._reply(stop_requested)
            except (OSError, EOFError):  # it died (or hung): this job and the rest are not done
                return [] if stop_requested() else [*redo, *jobs[k:]]
            if status != "ok":
                redo.append(job)
        return [] if stop_requested() else redo

    def _reply(self, stop_requested: Callable[[], bool] = lambda: False) -> Any:
        """The helper's next reply; EOFError when it is dead (its end reads as EOF: poll is true) or has been
        busy for :data:`STUCK` seconds (then it is ended). While waiting, a stop request tells it to skip the
        figures it has not started."""
        since = time.monotonic()
        while not self.connection.poll(POLL):
            if stop_requested():
                self.cancel.set()
            if time.monotonic() - since > STUCK:
                self.close()
                raise EOFError
        return self.connection.recv()

    def finish(self, stop_requested: Callable[[], bool]) -> None:
        """:meth:`wait`, then run here what the helper did not (each job with ``should_stop=stop_requested``)."""
        for function, args, kwargs in self.wait(stop_requested):
            function(*args, **kwargs, should_stop=stop_requested)

    def share(
        self,
        jobs: list[tuple[Callable, tuple, dict]],
        stop_requested: Callable[[], bool],
        ready: Callable[[], object] = lambda: None,
        meanwhile: Callable[[], object] = lambda: None,
    ) -> None:
        """Run ``jobs`` (as :meth:`submit` takes them) in the helper and a copy of it that it forks: each
        takes the next job not taken yet. A job they took and did not finish (one failed, died or hung), or
        all of them when the helper is gone, is run here after (``ready()`` first, e.g. loading matplotlib);
        ``stop_requested()`` true skips the jobs not started, everywhere. Jobs waiting from :meth:`submit`
        are waited for first (:meth:`finish`). ``meanwhile()`` runs here while they draw (the run's other
        files); what it raises is raised once the helpers' part is over."""
        self.finish(stop_requested)
        claims = self.claims
        with claims.next.get_lock():
            claims.next.value = 0
            claims.done[:] = bytes(MAX_SHARED)
        if self.submit(_share, jobs[:MAX_SHARED], drawers=DRAWERS):
            try:
                meanwhile()
            finally:
                self.wait(stop_requested)  # the helper's part is over: finished, failed, dead or stuck
        else:
            meanwhile()
        for k, (function, args, kwargs) in enumerate(jobs):
            if stop_requested():
                return
            if not (k < MAX_SHARED and claims.done[k]):
                ready()
                function(*args, **kwargs, should_stop=stop_requested)

    def close(self) -> None:
        """End the helper (it is idle or drawing; either way it goes)."""
        try:
            self.connection.close()
        except OSError:
            pass
        if self.process.is_alive():
            self.process.terminate()  # SIGTERM: its handler discards a half-written figure
        self.process.join(timeout=2)
        if self.process.is_alive():
            self.process.kill()
            self.process.join(timeout=5)

    def __enter__(self) -> PlotHelper:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


class _Claims:
    """The jobs of one :meth:`PlotHelper.share`, in shared memory (made before the fork): ``next``, the
    next job to take, and ``done[k]``, 1 once the helper has finished job ``k``."""

    def __init__(self, next_job, done) -> None:
        self.next = next_job
        self.done = done

    def take(self, n: int) -> int:
        """The index of the next job nobody has taken (``n`` or more: none is left)."""
        with self.next.get_lock():
            k = self.next.value
            self.next.value = k + 1 if k < n else k
        return k


_CLAIMS: list[_Claims] = []  # in the helper: the claims it was forked with


_CHILDREN: list[int] = []  # in the helper: the copies it forked for the jobs of a share


def _share(jobs: list[tuple[Callable, tuple, dict]], should_stop: Callable[[], bool], drawers: int = 1) -> None:
    """The helper's part of :meth:`PlotHelper.share`: it forks ``drawers - 1`` copies of itself (matplotlib
    loaded, the jobs in hand), and each takes the next job nobody has taken, until none is left; the helper
    returns when its copies have ended. A job that fails is left for the main process (its flag stays 0)."""
    for _ in range(drawers - 1):
        try:
            pid = os.fork()
        except OSError:  # no process left: fewer drawers
            break
        if pid == 0:  # the copy: its jobs, then out (never back into the helper's loop), whatever happens
            _CHILDREN.clear()
            try:
                _take(jobs, should_stop)
            finally:
                os._exit(0)
        _CHILDREN.append(pid)
    try:
        _take(jobs, should_stop)
    finally:
        while _CHILDREN:
            with contextlib.suppress(ChildProcessError):
                os.waitpid(_CHILDREN[-1], 0)
            _CHILDREN.pop()


def _take(jobs: list[tuple[Callable, tuple, dict]], should_stop: Callable[[], bool]) -> None:
    """Run the next job nobody has taken (:class:`_Claims`), until none is left or ``should_stop()``."""
    claims = _CLAIMS[0]
    while not should_stop():
        k = claims.take(len(jobs))
        if k >= len(jobs):
            return
        function, args, kwargs = jobs[k]
        try:
            function(*args, **kwargs, should_stop=should_stop)
        except Exception:  # noqa: BLE001 - the main process runs it again and reports what it finds
            continue
        claims.done[k] = 1


def load_matplotlib() -> None:
    """matplotlib (Agg) and pyplot imported here: this process's start on its share of
    :meth:`PlotHelper.share` (the helper, warm already, draws meanwhile). Not in a thread beside the run's
    loop: the loop's thread, coming back from compiled code, then waits for the GIL behind the import (each
    time, up to the switch interval), which lengthens the loop by about as much as the import takes."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot  # noqa: F401


def _warm_up() -> None:
    """Load the fonts and the text engine: the first figure drawn then does not pay for them."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(1, 1))
    FigureCanvasAgg(fig)
    fig.text(0.5, 0.5, "warm-up −0.123")
    fig.canvas.draw()


_SERVING: list[bool] = []  # in the helper: set once it is warm and takes jobs


def _leave(signum, frame) -> None:  # noqa: ARG001
    for pid in _CHILDREN:  # the copies drawing a share end with the helper
        with contextlib.suppress(OSError):
            os.kill(pid, signal.SIGTERM)
    if not _SERVING:  # still warming up: nothing of its own half-written; an exception raised here could land
        os._exit(0)  # inside the import machinery, which only prints it ("Exception ignored in ...")
    raise SystemExit(0)  # unwinds through atomic_write, which removes its temporary file


def _serve(connection, main_end, cancel, claims, preload: tuple[str, ...] = ()) -> None:
    """The helper: warm up (matplotlib, then the ``preload`` modules), then draw the figures of each log it is
    sent until the pipe closes (the main process closed it or died: ``main_end``, its end, inherited by the
    fork, is closed here first)."""
    main_end.close()
    _CLAIMS.append(claims)
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the main process decides (module docstring)
    signal.signal(signal.SIGTERM, _leave)
    signal.pthread_sigmask(signal.SIG_UNBLOCK, _SIGNALS)  # blocked by the fork (PlotHelper.start)
    import matplotlib  # told to end while warming up, it leaves at once (_leave)

    matplotlib.use("Agg")
    import matplotlib.pyplot  # noqa: F401

    _warm_up()
    for name in preload:
        importlib.import_module(name)
    _SERVING.append(True)
    while True:
        try:
            function, args, kwargs = connection.recv()
        except (EOFError, OSError):
            return
        try:
            if kwargs is None:  # a call (PlotHelper.call): its value goes back with the status
                reply: object = ("ok", function(*args))
            else:
                if not cancel.is_set():
                    function(*args, **kwargs, should_stop=cancel.is_set)
                reply = "ok"
        except Exception as exc:  # noqa: BLE001 - reported to the main process, which runs the job itself
            reply = f"{type(exc).__name__}: {exc}" if kwargs is not None else (f"{type(exc).__name__}: {exc}", None)
        try:
            connection.send(reply)
        except (OSError, ValueError):
            return
