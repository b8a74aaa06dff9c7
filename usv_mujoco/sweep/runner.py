"""Run a sweep on Dask: every run of a :class:`~usv_mujoco.sweep.spec.SweepSpec`, its row committed at once.

    from usv_mujoco.sweep.runner import run_sweep
    from usv_mujoco.sweep.spec import SweepSpec
    result = run_sweep(SweepSpec.load("examples/sweeps/pid_gains.toml"), out="pid", workers=2)
    result.rows          # one dict per run: id, the varied fields, the metrics, status, error, wall_time

Where: a ``distributed.LocalCluster`` on this machine (one single-threaded
worker process per core, or ``workers``), or the Dask cluster at
``scheduler`` (``tcp://HOST:8786``). Each run is one Dask task
(:func:`run_one`), retried up to :data:`RETRIES` times when its worker
dies; a run that raises or diverges is a row with status ``error`` and the
message, and the sweep goes on. Rows go to ``sweep.sqlite`` as they finish
(:mod:`usv_mujoco.sweep.store`); ``resume`` skips the runs already there. A
stop request (the ``stop`` flag, set by SIGINT/SIGTERM in the command line)
ends the sweep after the rows in hand are written: nothing finished is lost.

Metrics are dotted paths into the run summary (``final.u``,
``speed_tracking.1.settling_time``, ``thrusters.left.mean_thrust`` ...) and
the speed-tracking figures computed here: ``speed.itae`` [m s⁻¹ · s²],
``speed.rms_error`` [m/s], ``speed.max_settling_time`` [s] (empty when a step
never settles), ``speed.max_overshoot`` [% of the step].
"""

from __future__ import annotations

import itertools
import logging
import math
import os
import secrets
import shutil
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from usv_mujoco.errors import UsvError
from usv_mujoco.io.status_line import StatusLine
from usv_mujoco.sweep.spec import SPEED_METRICS, SweepRun, SweepSpec
from usv_mujoco.sweep.store import ResultStore, recorded_rows

__all__ = ["RETRIES", "SweepResult", "run_metrics", "run_one", "run_sweep"]

#: times a run is resubmitted when its worker dies before it finishes (the LocalCluster's scheduler
#: "allowed-failures"; a cluster of your own has its own setting, 3 by default) or when it raises
RETRIES = 3


@dataclass
class SweepResult:
    """A finished (or interrupted) sweep: ``rows`` in index order, how many ran now, where it is."""

    rows: list[dict[str, Any]]
    ran: int
    total: int
    interrupted: bool
    out: Path | None
    wall_time: float
    #: seconds to start (or reach) the cluster, and from the first submission to the last row
    startup_time: float = 0.0
    execute_time: float = 0.0
    exported: list[Path] = field(default_factory=list)

    @property
    def complete(self) -> bool:
        return len(self.rows) == self.total


# ------------------------------------------------------------------ one run
def run_one(run: SweepRun, metrics: Sequence[str]) -> dict[str, Any]:
    """Run one scenario of a sweep and return its row (never raises for a bad run: status ``error``)."""
    import warnings

    from usv_mujoco.errors import UsvWarning
    from usv_mujoco.runs.prepare import run as run_scenario

    start = time.perf_counter()
    row: dict[str, Any] = {"id": run.id, "idx": run.index, "seed": run.seed, "replicate": run.replicate,
                           **run.values, "worker": _worker_name()}  # fmt: skip
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UsvWarning)
            result = run_scenario(run.scenario)
        row.update(run_metrics(result, metrics))
        row["status"], row["error"] = ("error", result.error) if result.error else ("ok", None)
    except UsvError as exc:
        row.update({m: math.nan for m in metrics})
        row["status"], row["error"] = "error", str(exc)
    except Exception as exc:  # a bug: the row says which and the sweep goes on
        row.update({m: math.nan for m in metrics})
        row["status"], row["error"] = "error", f"internal error: {type(exc).__name__}: {exc}"
    row["wall_time"] = time.perf_counter() - start
    return row


def _warm_worker() -> float:
    """Import the simulator and load its compiled laws in this worker process; seconds it took."""
    from usv_mujoco.physics import kernel

    return kernel.ensure_compiled()


def _worker_name() -> str:
    try:
        from distributed import get_worker

        return str(get_worker().name)
    except (ImportError, ValueError):
        return "local"


def run_metrics(result, names: Sequence[str]) -> dict[str, float]:
    """The metrics ``names`` of a finished run (:class:`usv_mujoco.runs.prepare.Result`); NaN where undefined."""
    out: dict[str, float] = {}
    speed = _speed_figures(result) if any(n in SPEED_METRICS for n in names) else {}
    for name in names:
        if name in SPEED_METRICS:
            out[name] = speed.get(name, math.nan)
        else:
            out[name] = _number(_lookup(result.summary, name))
    return out


def _speed_figures(result) -> dict[str, float]:
    from usv_mujoco.analysis.metrics import MetricsError, itae, rms_error_after

    if "speed_setpoint" not in result.columns:
        return {}
    t, u, sp = result["t"], result["u"], result["speed_setpoint"]
    keep = np.isfinite(sp)
    figures: dict[str, float] = {}
    try:
        figures["speed.itae"] = itae(t, u, sp)
        figures["speed.rms_error"] = rms_error_after(t[keep], u[keep], sp[keep], float(t[keep][0]))
    except (MetricsError, IndexError):
        pass
    steps = result.summary.get("speed_tracking") or []
    settle = [s.get("settling_time") if s.get("settled") else None for s in steps]
    if steps:
        figures["speed.max_settling_time"] = math.nan if None in settle else float(max(settle))  # type: ignore[type-var, arg-type]
        figures["speed.max_overshoot"] = float(max(s.get("overshoot_percent") or 0.0 for s in steps))
    return figures


def _lookup(tree: Any, path: str) -> Any:
    node = tree
    for part in path.split("."):
        if isinstance(node, dict):
            if part not in node:
                return None
            node = node[part]
        elif isinstance(node, list) and part.isdigit() and int(part) < len(node):
            node = node[int(part)]
        else:
            return None
    return node


def _number(v: Any) -> float:
    if isinstance(v, bool):
        return float(v)
    if isinstance(v, (int, float)):
        return float(v)
    return math.nan


# ------------------------------------------------------------------ the sweep
def run_sweep(
    spec: SweepSpec,
    out: str | Path | None = None,
    scheduler: str | None = None,
    workers: int | None = None,
    resume: bool = False,
    progress: bool = False,
    should_stop: Callable[[], bool] = lambda: False,
) -> SweepResult:
    """Run every run of ``spec`` not yet in ``out/sweep.sqlite`` (module docstring) and return the table.

    Args:
        out: output folder (sweep.sqlite, results.csv, plots); None: a temporary database, nothing kept.
        scheduler: address of a running Dask scheduler; None: a LocalCluster of ``workers`` processes.
        workers: worker processes of the LocalCluster (default: one per core).
        resume: continue the sweep in ``out`` (the same spec), skipping its finished runs.
        progress: a progress line on stderr.
        should_stop: polled while waiting; True ends the sweep (finished rows are kept).
    """
    import tempfile

    total = check_runs(spec, progress)  # every run's scenario built (and so checked) before anything starts
    tmp = None
    created = False
    if out is None:
        tmp = tempfile.TemporaryDirectory(prefix="usv-sweep-")
        folder = Path(tmp.name)
    else:
        folder = Path(out)
        created = not folder.exists()
        folder.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()
    interrupted, recorded = False, False
    try:
        store = ResultStore(folder / "sweep.sqlite", spec.name, spec.fingerprint(), spec.fields, spec.metrics,
                            resume)  # fmt: skip
        try:
            done = store.done()
            todo = (r for r in spec.iter_runs() if r.id not in done)  # expanded again as they are submitted
            ran, startup, execute = 0, 0.0, 0.0
            if len(done) < total:
                ran, interrupted, startup, execute = _execute(spec, todo, store, scheduler, workers, progress,
                                                              should_stop, total, len(done))  # fmt: skip
            rows = store.rows()
            recorded = True
        finally:
            store.close()
    except UsvError:
        if created and not recorded and not recorded_rows(folder / "sweep.sqlite"):  # e.g. no scheduler: no trace
            shutil.rmtree(folder, ignore_errors=True)
        raise
    finally:
        if tmp is not None:
            tmp.cleanup()
    return SweepResult(rows, ran, total, interrupted, None if out is None else folder,
                       time.perf_counter() - start, startup, execute)  # fmt: skip


def check_runs(spec: SweepSpec, progress: bool) -> int:
    """Build every run's scenario once (a bad combination of values is refused before the cluster starts),
    one at a time, with a progress line on stderr for a large sweep; the number of runs."""
    line = StatusLine(progress and spec.size > CHECK_QUIETLY, after=CHECK_PROGRESS_AFTER_S, every=2.0)
    count = 0
    try:
        for count, _ in enumerate(spec.iter_runs(), start=1):
            if count % 1000 == 0 and line.due():
                line.show(f"usv-mujoco: sweep: checking the runs' scenarios: {count}/{spec.size}")
    finally:
        line.close()
    return count


#: sweeps up to this many runs are checked without a progress line; a larger one shows it after this long [s]
CHECK_QUIETLY, CHECK_PROGRESS_AFTER_S = 10_000, 1.0

#: runs submitted to the cluster at most at once (more are submitted as these finish): a sweep of a million
#: runs never holds a million futures
MAX_IN_FLIGHT = 512

#: how long a sweep keeps trying to reach a ``--scheduler`` before it gives up [s]
SCHEDULER_TIMEOUT_S = 20.0


#: the largest first message a Dask scheduler sends (its handshake is under 100 bytes) [bytes]
MAX_HANDSHAKE_BYTES = 2**20


def _probe_scheduler(address: str) -> None:
    """Refuse a ``tcp://`` peer that is not a Dask scheduler before Dask's client talks to it: a scheduler
    opens with its handshake, a message whose first 8 bytes are its length; Dask's client allocates whatever
    length a peer sends (5 EiB from a peer that speaks another protocol), so the length is read here first.
    A peer that sends nothing is left to Dask's own timeout ("cannot reach"); a TLS address is not probed."""
    import socket
    import struct

    if not address.startswith("tcp://"):
        return
    host, _, port = address[len("tcp://") :].rpartition(":")
    try:
        with socket.create_connection((host.strip("[]"), int(port)), timeout=SCHEDULER_TIMEOUT_S) as probe:
            probe.settimeout(min(5.0, SCHEDULER_TIMEOUT_S))
            head = b""
            while len(head) < 8:
                chunk = probe.recv(8 - len(head))
                if not chunk:
                    break
                head += chunk
    except (OSError, ValueError):
        return  # unreachable or silent: Dask's client says so in its own words
    if len(head) == 8 and 0 < struct.unpack("<Q", head)[0] <= MAX_HANDSHAKE_BYTES:
        return
    raise UsvError(f"{address} is not a Dask scheduler (its first message is not a Dask handshake)")


class StartAborted(Exception):
    """A stop signal came while the cluster started and cut the start short."""


def _client(scheduler: str | None, workers: int | None, stopping=None):
    try:
        from distributed import Client, LocalCluster
    except ImportError:
        raise UsvError('sweeps run on Dask: pip install "usv-mujoco[sweep]"') from None
    if workers is not None and (not isinstance(workers, int) or workers < 1):
        raise UsvError(f"--workers must be an integer >= 1, got {workers!r}")
    if scheduler is not None:
        _probe_scheduler(scheduler)
        try:
            return Client(scheduler, timeout=f"{SCHEDULER_TIMEOUT_S}s"), None
        except (OSError, TimeoutError) as exc:
            raise UsvError(
                f"cannot reach the Dask scheduler at {scheduler} (tried for {SCHEDULER_TIMEOUT_S:g} s): {exc}"
            ) from None
    # A Ctrl-C in the terminal reaches the whole process group: the workers ignore SIGINT and SIGTERM (their
    # preload, usv_mujoco.sweep.worker_signals, the first thing a worker imports), so this process alone
    # decides how the sweep stops. This process keeps its handlers while the cluster starts: a signal then
    # is deferred, not dropped (ignoring it here threw it away: the sweep ran to the end and exited 0); the
    # sweep acts on it as soon as the cluster is up, or, if it stopped a worker that was still starting, the
    # start is given up as an interruption.
    import dask

    # Dask's own log lines are not the user's business (a worker's heartbeat racing the scheduler's
    # shutdown logs an ERROR with a traceback): every run's failure is reported in its row instead.
    config = {"distributed.scheduler.allowed-failures": RETRIES,  # a run whose worker dies
              "distributed.worker.preload": ["usv_mujoco.sweep.worker_signals"]}  # fmt: skip
    try:
        with dask.config.set(config):  # the HTTP server on a free port: no "port 8787 in use" for two sweeps
            cluster = LocalCluster(n_workers=workers or os.cpu_count() or 1, threads_per_worker=1, processes=True,
                                   dashboard_address=":0", silence_logs=logging.CRITICAL)  # fmt: skip
        client = Client(cluster)
    except Exception as exc:
        if stopping is not None and stopping():
            raise StartAborted from None
        raise UsvError(f"cannot start the Dask cluster: {exc}") from None
    return client, cluster


def _execute(spec, todo, store, scheduler, workers, progress, should_stop, total, already):
    """Run ``todo`` on the cluster; (runs recorded, interrupted, startup [s], execution [s])."""
    from distributed import as_completed

    t0 = time.perf_counter()
    try:
        client, cluster = _client(scheduler, workers, should_stop)
    except StartAborted:
        return 0, True, time.perf_counter() - t0, 0.0
    try:
        client.run(_warm_worker)  # each worker loads the compiled laws once, before the runs are timed
    except Exception:  # noqa: BLE001 - a worker that cannot warm up still runs (and reports) its tasks
        pass
    t1 = time.perf_counter()
    token = f"{spec.fingerprint()}-{secrets.token_hex(4)}"
    bar = SweepProgress(total, already, enabled=progress)
    ran, interrupted = 0, False
    by_key: dict[str, SweepRun] = {}
    pending = as_completed(loop=client.loop)

    def submit(count: int) -> None:  # the next ``count`` runs of ``todo`` (fewer at its end)
        batch = list(itertools.islice(todo, count))
        if batch:
            futures = client.map(run_one, batch, metrics=list(spec.metrics), retries=RETRIES, pure=False,
                                 key=[f"usv-sweep-{token}-{r.id}" for r in batch])  # fmt: skip
            by_key.update((f.key, r) for f, r in zip(futures, batch))
            pending.update(futures)

    try:
        submit(MAX_IN_FLIGHT)
        while not pending.is_empty():
            if should_stop():
                interrupted = True
                break
            batch = pending.next_batch(block=False)
            if not batch:
                time.sleep(0.02)
                continue
            for f in batch:
                row = _row_of(f, by_key.pop(f.key), spec.metrics)
                store.record(row)
                ran += 1
                bar.update(row)
            submit(len(batch))
        if interrupted:
            client.cancel(list(pending.futures))
        t2 = time.perf_counter()
    finally:
        bar.close()
        client.close()
        if cluster is not None:
            cluster.close()
    return ran, interrupted, t1 - t0, t2 - t1


def _row_of(future, run: SweepRun, metrics: Sequence[str]) -> dict[str, Any]:
    """The row of a completed future: its result, or a ``failed`` row naming why it has none.

    A run's own errors are caught inside :func:`run_one` (its row says ``error``), so an exception here
    is the cluster's: the worker died more often than :data:`RETRIES` (``KilledWorker``) or the run was
    cancelled. A result that was finished but lost with its worker (killed after computing it, before
    this process fetched it) is recomputed by the scheduler: ``result()`` waits for it.
    """
    try:
        return future.result()
    except Exception as exc:  # noqa: BLE001 - KilledWorker, CancelledError, a lost connection ...
        reason = f"{type(exc).__name__}: {exc}"
    row = {"id": run.id, "idx": run.index, "seed": run.seed, "replicate": run.replicate, **run.values,
           **{m: math.nan for m in metrics}}  # fmt: skip
    row["status"], row["error"] = "failed", f"{reason} (retried up to {RETRIES} times)"
    return row


class SweepProgress(StatusLine):
    """One line on stderr: runs done of the total, errors, rate, time left (in place on a terminal,
    otherwise a line every 2 s and one when the last run is in)."""

    def __init__(self, total: int, already: int, enabled: bool) -> None:
        super().__init__(enabled, after=0.0, every=2.0)
        self.total, self.done, self.errors = total, already, 0
        self.first = already

    def update(self, row: dict[str, Any]) -> None:
        """One more run is done (``row``: its table row; ``status`` other than ok counts as an error)."""
        self.done += 1
        self.errors += row.get("status") != "ok"
        if not self.due(final=self.done >= self.total):
            return
        rate = (self.done - self.first) / max(self.elapsed(), 1e-9)
        left = (self.total - self.done) / rate if rate > 0 else math.inf
        self.show(f"usv-mujoco: sweep: {self.done}/{self.total} runs ({self.errors} not ok), "
                  f"{rate:.2f} runs/s, {left:.0f} s left")  # fmt: skip
