"""Preloaded by every sweep worker (Dask's ``distributed.worker.preload``) before it takes a run: the worker
ignores SIGINT and SIGTERM, so a Ctrl-C in the terminal, which reaches the whole process group, stops the
sweep through its main process alone (it cancels the runs and closes the cluster); a run is never cut
short inside a worker and recorded as failed."""

from __future__ import annotations

import signal
import threading

if threading.current_thread() is threading.main_thread():
    for _sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(_sig, signal.SIG_IGN)


def dask_setup(worker) -> None:  # noqa: ARG001 - Dask's preload hook; the work is done at import
    """Dask calls this with the worker once it exists; the signals were set when the module was imported."""
