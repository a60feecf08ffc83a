"""Running a grid: resume, local worker processes or a Dask cluster, failure isolation.

Resume. A run is done when its recording exists, ``tactile.status`` says
``complete = "true"`` with at least one protocol segment, the recording reads back to its
end, and no ``NAME.failed.json`` is beside it. Everything else (missing, a temporary file
left by a killed run, status ``interrupted`` or ``error: ...``, a grasp that failed, a file
corrupted later) is redone; its stale files are removed first. A done recording whose
``tactile.run`` metadata differs from what the grid would write now (another
``--protocol``, another code default; the tool version and the path the object file was
given by are not compared) is a grid error: the folder belongs to another experiment.

Failures. An exception in a run (or a run with nothing to manipulate) does not stop the
sweep: :func:`execute` writes ``NAME.failed.json`` (run, object, seed, parameters, error,
traceback, the run's full metadata). A worker process that dies takes the pool with it:
the unfinished runs go to a new pool once more, then count as failed.

Execution. Locally, a ``ProcessPoolExecutor`` with the ``forkserver`` start method (clean
processes forked from a server that has imported the simulator once; ``spawn`` where
there is no forkserver) runs :func:`run_one` on the pickled RunConfig, writing straight
into the output folder. Every worker ignores SIGINT (Ctrl-C is the parent's), registers
its process id with the parent, and exits when the parent process is gone (a watchdog
thread, and on Linux the parent-death signal), so a killed sweep leaves no workers
behind. Ctrl-C in the parent asks the running runs to stop after their iteration (their
recordings are finished, marked interrupted, and redone on resume), cancels the others,
and ends any worker still running after a grace period. With a Dask scheduler address,
one task per run executes :func:`run_remote` on a worker, which simulates into a
temporary folder and returns the recording's bytes; the parent writes them, so the workers
need the package but no shared file system. ``distributed`` is imported only there. As
with any ``multiprocessing`` user, a script that calls :func:`execute` locally needs the
``if __name__ == "__main__":`` guard.
"""

from __future__ import annotations

import contextlib
import ctypes
import fcntl
import json
import multiprocessing
import os
import pathlib
import signal
import tempfile
import threading
import time
import traceback
import uuid
from collections.abc import Callable, Iterator
from concurrent.futures import ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass

from ..errors import GridError, SweepError
from ..files import part_glob, write_atomic
from ..recording import META_RUN, RecordingError, decode, read_metadata, read_recording
from ..run.metadata import encode_run
from ..run.runner import simulate
from .cluster import connect
from .grid import FAILED, OK, Run

_GRACE_S = 10.0


@dataclass(frozen=True)
class Outcome:
    """What became of one run: ``status`` OK or FAILED, the run's reason or the error."""

    name: str
    status: str
    reason: str
    iterations: int = 0
    wall_s: float = 0.0
    traceback: str = ""
    complete: bool = True  # the run went through its whole protocol


# ---------------------------------------------------------------------------------- resume


#: ``tactile.run`` keys that may differ between a done recording and the grid: the version,
#: and how the object file was named (its outline, ``object_vertices_mm``, is compared)
_NOT_COMPARED = ("tool_version", "object_source")


def _expected_metadata(run: Run) -> dict[str, str]:
    return {k: v for k, v in encode_run(run.config).items() if k not in _NOT_COMPARED}


def is_done(run: Run, out_dir) -> bool:
    """Whether ``run`` has a finished, readable recording in ``out_dir`` (module docstring).

    Raises GridError when that recording was made with other settings.
    """
    path = run.path(out_dir)
    if not path.is_file() or run.failed_path(out_dir).exists():
        return False
    try:
        meta = read_metadata(path)
        status = decode(meta, path).status
    except (RecordingError, OSError):
        return False
    if status is None or not status.complete or status.segments == 0:
        return False
    recorded = meta.get(META_RUN, {})
    for key, value in _expected_metadata(run).items():
        if recorded.get(key) != value:
            raise GridError(f"{path} was made with {key} = {recorded.get(key)!r}, this grid has {value!r}: "
                            "use another output folder (or delete the file)", key=key)
    try:
        rec = read_recording(path, topics="measurements")
    except (RecordingError, OSError):
        return False
    return rec.complete


def plan(runs: list[Run], out_dir) -> tuple[list[Run], list[Run]]:
    """(done, to do) of ``runs`` given the output folder; reads the files, writes nothing."""
    done, todo = [], []
    for run in runs:
        (done if is_done(run, out_dir) else todo).append(run)
    return done, todo


def clear(run: Run, out_dir) -> None:
    """Remove what an earlier attempt of ``run`` left (recording, temporary files, failure note)."""
    path = run.path(out_dir)
    for p in (path, run.failed_path(out_dir), *path.parent.glob(part_glob(path))):
        p.unlink(missing_ok=True)


# ------------------------------------------------------------------------------- execution


_STOP = None  # in a worker: the parent's "stop now" event


def run_one(run: Run, path: str) -> Outcome:
    """Simulate ``run`` into ``path`` (in a worker); exceptions become a FAILED outcome."""
    t0 = time.perf_counter()
    stop = _STOP.is_set if _STOP is not None else None
    try:
        summary = simulate(run.config, path, stop_requested=stop, force=True)
    except KeyboardInterrupt:
        return Outcome(run.name, FAILED, "interrupted (the sweep was stopped)", 0, time.perf_counter() - t0,
                       complete=False)
    except Exception as exc:  # noqa: BLE001 - isolation: every error of a run is that run's failure
        text = " ".join(f"{type(exc).__name__}: {exc}".split())
        return Outcome(run.name, FAILED, text, 0, time.perf_counter() - t0, traceback.format_exc())
    wall = time.perf_counter() - t0
    if not summary.segments:
        return Outcome(run.name, FAILED, f"{summary.reason}; nothing to manipulate", 0, wall)
    return Outcome(run.name, OK, summary.reason, summary.iterations, wall, complete=summary.complete)


def run_remote(run: Run) -> tuple[Outcome, bytes | None]:
    """A Dask task: :func:`run_one` into a temporary folder; the outcome and the file's bytes."""
    with tempfile.TemporaryDirectory(prefix="tactile-sweep-") as tmp:
        path = pathlib.Path(tmp) / f"{run.name}.mcap"
        outcome = run_one(run, str(path))
        data = path.read_bytes() if path.is_file() else None
    return outcome, data


def _failure(run: Run, exc: BaseException, text: str = "") -> Outcome:
    """A FAILED outcome for an exception raised outside :func:`run_one` (the worker's, if any)."""
    text = text or f"{type(exc).__name__}: {exc}"
    return Outcome(run.name, FAILED, " ".join(text.split()), traceback="".join(traceback.format_exception(exc)))


def _watch_parent(parent_pid: int) -> None:
    while True:
        time.sleep(0.5)
        try:
            os.kill(parent_pid, 0)
        except ProcessLookupError:
            os._exit(1)
        except PermissionError:
            pass


def _worker_init(stop_event, pids, parent_pid: int) -> None:
    """Worker initializer: Ctrl-C is the parent's; register; die with the parent."""
    global _STOP
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    _STOP = stop_event
    pids.put(os.getpid())
    try:  # Linux: SIGKILL when the process that forked us (the forkserver) dies
        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass
    threading.Thread(target=_watch_parent, args=(parent_pid,), daemon=True, name="parent-watchdog").start()


class _Pool:
    """A process pool whose workers register their pids, so that they can be ended."""

    def __init__(self, workers: int):
        if "forkserver" in multiprocessing.get_all_start_methods():
            ctx = multiprocessing.get_context("forkserver")
            ctx.set_forkserver_preload(["tactile_cli.run.runner", "tactile_cli.recording"])
        else:
            ctx = multiprocessing.get_context("spawn")
        self.stop = ctx.Event()
        self._pids = ctx.Queue()
        self.executor = ProcessPoolExecutor(max_workers=workers, mp_context=ctx, initializer=_worker_init,
                                            initargs=(self.stop, self._pids, os.getpid()))

    def pids(self) -> list[int]:
        out = []
        while True:
            try:
                out.append(self._pids.get_nowait())
            except Exception:  # noqa: BLE001 - queue.Empty (or a closed queue)
                return out

    def stop_now(self, grace_s: float = _GRACE_S) -> None:
        """Ask running runs to stop, cancel the rest, end workers still alive after ``grace_s``."""
        self.stop.set()
        pids = self.pids()
        self.executor.shutdown(wait=False, cancel_futures=True)
        deadline = time.monotonic() + grace_s
        for pid in pids:
            while time.monotonic() < deadline and _alive(pid):
                time.sleep(0.05)
            if _alive(pid):
                try:
                    os.kill(pid, signal.SIGKILL)
                except ProcessLookupError:
                    pass


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    try:  # a zombie child of ours is not alive
        done, _ = os.waitpid(pid, os.WNOHANG)
        return done == 0
    except ChildProcessError:
        return True


def run_local(runs: list[Run], out_dir, workers: int, fn: Callable = run_one) -> Iterator[Outcome]:
    """Outcomes of ``runs`` as they finish, ``workers`` processes each calling ``fn(run, path)``."""
    pending, broken_once = list(runs), set()
    while pending:
        retry = []
        pool = _Pool(max(1, min(workers, len(pending))))
        try:
            futures = {pool.executor.submit(fn, run, str(run.path(out_dir))): run for run in pending}
            for fut in as_completed(futures):
                run = futures[fut]
                try:
                    outcome = fut.result()
                except BrokenProcessPool as exc:
                    if run.name not in broken_once:
                        broken_once.add(run.name)
                        retry.append(run)
                        continue
                    outcome = _failure(run, exc, f"worker process died twice ({exc or 'BrokenProcessPool'})")
                except Exception as exc:  # noqa: BLE001 - e.g. a result that does not pickle
                    outcome = _failure(run, exc)
                yield outcome
        except BaseException:  # KeyboardInterrupt, or the consumer stopped early
            pool.stop_now()
            raise
        pool.executor.shutdown(wait=True)
        for run in retry:  # what the broken pool's workers left of them (their temporary files)
            clear(run, out_dir)
        pending = retry


def run_dask(runs: list[Run], out_dir, address: str, fn: Callable = run_remote) -> Iterator[Outcome]:
    """Outcomes of ``runs`` as they finish on the Dask cluster at ``address`` (one task per run)."""
    client = connect(address)
    from distributed import as_completed as dask_completed  # dask only with --scheduler

    tag = uuid.uuid4().hex[:8]
    with client:
        futures = {client.submit(fn, run, key=f"tactile-sweep-{run.name}-{tag}", pure=False): run for run in runs}
        try:
            for fut in dask_completed(futures, loop=client.loop):
                run = futures[fut]
                try:
                    outcome, data = fut.result()
                except Exception as exc:  # noqa: BLE001 - a killed worker, a lost task
                    outcome, data = _failure(run, exc), None
                if data is not None:
                    write_atomic(run.path(out_dir), data, force=True)
                fut.release()
                yield outcome
        except BaseException:
            client.cancel(list(futures))
            raise


def write_failure(run: Run, outcome: Outcome, out_dir) -> pathlib.Path | None:
    """``NAME.failed.json``: what failed, with which parameters (paper units) and metadata.

    Returns None (and writes nothing) when the note cannot be written (a full disk): the
    failure is still reported on stderr and in the exit status.
    """
    note = {"run": run.name, "object": run.object, "seed": run.seed, "parameters": dict(run.parameters),
            "error": outcome.reason, "traceback": outcome.traceback, "metadata": encode_run(run.config)}
    try:
        return write_atomic(run.failed_path(out_dir), json.dumps(note, indent=2, default=str) + "\n", force=True)
    except OSError:
        return None


LOCK_NAME = ".tactile-sweep.lock"


@contextlib.contextmanager
def folder_lock(out_dir):
    """Hold the sweep folder for this process: a second sweep into it fails at once.

    An advisory ``flock`` on ``out_dir/.tactile-sweep.lock`` (released by the OS when the
    process dies, however it dies); the file holds the owner's process id for the message.
    """
    path = pathlib.Path(out_dir) / LOCK_NAME
    fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            owner = os.pread(fd, 32, 0).decode(errors="replace").strip() or "?"
            raise SweepError(f"{out_dir} is in use by another sweep (process {owner}): wait for it, or use "
                             "another output folder", field="output") from None
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
        yield path
    finally:
        os.close(fd)


def execute(runs: list[Run], out_dir, workers: int | None = None, scheduler: str | None = None,
            on_outcome: Callable[[Outcome], None] | None = None, fn: Callable | None = None) -> list[Outcome]:
    """Run ``runs`` (clearing their stale files first); a failure note for each failed run.

    Local processes unless ``scheduler`` (a Dask address) is given; ``fn`` replaces
    :func:`run_one` (local) or :func:`run_remote` (Dask), for tests. Holds the folder's
    lock (:func:`folder_lock`) throughout: two sweeps never write into one folder at once.
    """
    with folder_lock(out_dir):
        return _execute(runs, out_dir, workers, scheduler, on_outcome, fn)


def _execute(runs, out_dir, workers, scheduler, on_outcome, fn) -> list[Outcome]:
    for run in runs:
        clear(run, out_dir)
    by_name = {run.name: run for run in runs}
    if scheduler:
        stream = run_dask(runs, out_dir, scheduler, fn or run_remote)
    else:
        stream = run_local(runs, out_dir, workers or os.cpu_count() or 1, fn or run_one)
    outcomes = []
    for outcome in stream:
        if outcome.status != OK:
            write_failure(by_name[outcome.name], outcome, out_dir)
        outcomes.append(outcome)
        if on_outcome is not None:
            on_outcome(outcome)
    return outcomes


__all__ = ["FAILED", "OK", "Outcome", "SweepError", "clear", "execute", "folder_lock", "is_done", "plan", "run_dask",
           "run_local", "run_one", "run_remote", "write_failure"]
