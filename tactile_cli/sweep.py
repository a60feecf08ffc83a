"""Sweeps: grids of runs (objects x parameter values x seeds), in parallel, resumable.

A :class:`Grid` is the Cartesian product of objects, parameter values and seeds.
:func:`expand` validates every cell (an object and one value of each parameter) by building
its :class:`~tactile_cli.runner.RunConfig` once, before anything runs, and names every run;
:func:`plan` splits the runs into done and to do from what the output folder holds;
:func:`execute` runs the rest in local worker processes or on a Dask cluster, one recording
per run; :func:`report_rows` summarises the grid's recordings with :mod:`tactile_cli.report`.

Parameters are in the paper's units: the keys of
:meth:`~tactile_cli.params.ControllerParams.from_paper_units` (``lambda_mm_per_n``,
``dgamma_deg``, ``window``, ``fit_method``, ...) and the run keys of :data:`RUN_KEYS`
(``size``, ``mass_g``, ``corner_radius_mm``, ``protocol``, ``gravity``, ``max_iterations``).

Names. A run's recording is ``OBJECT__KEY=VALUE__...__seed=S.mcap``: the object's name
(built-in name or the JSON file's stem), every parameter the grid sets (swept or not, keys
sorted, so the name does not depend on the order of the TOML file), then the seed. Values
are normalised to their type first (``force_n = 4`` and ``--force-n 4`` both give
``force_n=4``); characters outside ``[A-Za-z0-9.+-]`` become ``_``. Two runs with one name
are a grid error.

Resume. A run is done when its recording exists, ``tactile.status`` says
``complete = "true"`` with at least one protocol segment, and no ``NAME.failed.json`` is
beside it. Everything else (missing, a ``.NAME.mcap.part`` left by a killed run, status
``interrupted`` or ``error: ...``, a grasp that failed) is redone; its stale files are
removed first. A done recording whose ``tactile.run`` metadata differs from what the grid
would write now (another ``--protocol``, another code default; the tool version and the
path the object file was given by are not compared) is a grid error: the folder belongs
to another experiment.

Failures. An exception in a run (or a run with nothing to manipulate) does not stop the
sweep: the parent writes ``NAME.failed.json`` (run, object, seed, parameters, error,
traceback, the run's full metadata); a recording the run left (marked incomplete) stays
for inspection. A worker process that dies takes the pool with it: the unfinished runs go
to a new pool once more, then count as failed. Ctrl-C (KeyboardInterrupt in the parent;
the workers ignore SIGINT) cancels the runs not started and terminates the workers: their
runs leave ``.part`` files, which a resume redoes.

Execution. Locally, a ``ProcessPoolExecutor`` with the ``forkserver`` start method (clean
processes forked from a server that has imported the simulator once; ``spawn`` where
there is no forkserver) runs :func:`run_one` on the pickled RunConfig, writing straight
into the output folder. With a Dask scheduler address, one task per run executes
:func:`run_remote` on a worker, which simulates into a temporary folder and returns the
recording's bytes (about 110 kB for the default protocol); the parent writes them, so the
workers need the package but no shared file system. ``distributed`` is imported only there.
As with any ``multiprocessing`` user, a script that calls :func:`execute` locally needs the
``if __name__ == "__main__":`` guard (the workers import the main module).

Report. The report library aggregates by ``ModeSummary.object``; :func:`report_rows` reads
the grid's done recordings (and only those, not other files in the folder) with
:func:`tactile_cli.report.stream_summaries`, relabels each summary's object with its run's
*cell label* (the object name, plus the parameters that take more than one value in the
grid, e.g. ``ellipse (lambda_mm_per_n=0.5)``), and hands them to
:func:`tactile_cli.report.aggregate`: one Table I column per (object, parameter cell).
It adds ``force_variance_ratio_ci95``, a percentile bootstrap CI of the ratio of mean
force variances with / without curvatures over the cell's runs (paired: both modes of a
resampled run move together).
"""

from __future__ import annotations

import itertools
import json
import math
import os
import pathlib
import re
import time
import traceback
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, replace
from typing import Any

from .params import ControllerParams

#: run options of ``simulate`` that a grid may set, with their type
RUN_KEYS = {"size": str, "mass_g": float, "corner_radius_mm": float, "protocol": str, "gravity": bool,
            "max_iterations": int}
OK, FAILED = "ok", "failed"
_TYPE_TEXT = {bool: "true or false", str: "a string", int: "an integer", float: "a number"}
BOOTSTRAP_RESAMPLES = 4000
MIN_BOOTSTRAP_RUNS = 5
_MAX_NAME = 200


class GridError(ValueError):
    """The grid is invalid (a usage error): one line naming the key, cell or file."""


class SweepError(RuntimeError):
    """The sweep cannot run (no cluster, no readable result): one line."""


# ------------------------------------------------------------------------------- the grid


@dataclass(frozen=True)
class Grid:
    """Objects x parameter values x seeds. ``parameters``: (key, values) sorted by key."""

    objects: tuple[str, ...]
    parameters: tuple[tuple[str, tuple], ...] = ()
    seeds: tuple[int, ...] = (0,)

    @property
    def size(self) -> int:
        return len(self.objects) * math.prod(len(v) for _, v in self.parameters) * len(self.seeds)


@dataclass(frozen=True)
class Run:
    """One run of a grid: its file name (without ``.mcap``), report cell and configuration."""

    name: str
    object: str  # as given: built-in name or JSON path
    cell: str
    parameters: tuple[tuple[str, Any], ...]
    seed: int
    config: Any  # runner.RunConfig (kept untyped so that this module imports without the runner)

    def path(self, out_dir) -> pathlib.Path:
        return pathlib.Path(out_dir) / f"{self.name}.mcap"

    def failed_path(self, out_dir) -> pathlib.Path:
        return pathlib.Path(out_dir) / f"{self.name}.failed.json"


@dataclass(frozen=True)
class Outcome:
    """What became of one run: ``status`` OK or FAILED, the run's reason or the error."""

    name: str
    status: str
    reason: str
    iterations: int = 0
    wall_s: float = 0.0
    traceback: str = ""


def _kind(key: str):
    if key in RUN_KEYS:
        return RUN_KEYS[key]
    field, factor = ControllerParams.PAPER_UNITS[key]
    return str if factor is None else int if field in ("window", "no_improvement_iterations") else float


def _normalise(key: str, value):
    """``value`` as the type of ``key``; GridError naming both when it is not one."""
    if key == "seed":
        raise GridError("parameter 'seed': give seeds with --seeds or 'seeds =' in the grid file")
    if key not in RUN_KEYS and key not in ControllerParams.PAPER_UNITS:
        known = ", ".join([*ControllerParams.PAPER_UNITS, *RUN_KEYS])
        raise GridError(f"unknown parameter {key!r} (known: {known})")
    kind = _kind(key)
    bad = GridError(f"parameter {key}: {value!r} is not {_TYPE_TEXT[kind]}")
    if kind is bool:
        if not isinstance(value, bool):
            raise bad
        return value
    if kind is str:
        if not isinstance(value, str):
            raise bad
        return value
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise bad
    if kind is int:
        if isinstance(value, float) and not value.is_integer():
            raise bad
        return int(value)
    if not math.isfinite(value):
        raise GridError(f"parameter {key}: {value!r} is not a finite number")
    return float(value)


def _values(key: str, value) -> tuple:
    values = tuple(value) if isinstance(value, (list, tuple)) else (value,)
    if not values:
        raise GridError(f"parameter {key}: empty list of values")
    out = tuple(_normalise(key, v) for v in values)
    if len(set(out)) != len(out):
        raise GridError(f"parameter {key}: a value is repeated in {list(values)!r}")
    return out


def _seeds(value) -> tuple[int, ...]:
    if isinstance(value, int) and not isinstance(value, bool):
        if value < 1:
            raise GridError(f"seeds = {value}: must be at least 1 (a count) or a list of seeds")
        return tuple(range(value))
    if isinstance(value, list) and value and all(isinstance(s, int) and not isinstance(s, bool) and s >= 0
                                                 for s in value):
        if len(set(value)) != len(value):
            raise GridError(f"seeds = {value!r}: a seed is repeated")
        return tuple(value)
    raise GridError(f"seeds = {value!r}: expected a count >= 1 or a non-empty list of integers >= 0")


def make_grid(data: dict | None = None, base_dir=None, objects: Iterable[str] = (), seeds: int | None = None,
              values: dict | None = None) -> Grid:
    """The grid of a TOML table ``data`` with the command line's values on top.

    ``data`` may hold ``objects`` (a name or a list), ``seeds`` (a count, or a list) and a
    ``[parameters]`` table (a value or a list of values per key). Object files named in
    ``data`` are relative to ``base_dir`` (the TOML file's folder). Command-line ``objects``
    and ``seeds`` replace the file's; each ``values`` entry that is not None replaces the
    file's values of that key or adds the key.
    """
    data = dict(data or {})
    unknown = set(data) - {"objects", "seeds", "parameters"}
    if unknown:
        raise GridError(f"unknown key {min(unknown)!r} in the grid file (expected objects, seeds and a "
                        "[parameters] table)")
    file_objects = data.get("objects", [])
    if isinstance(file_objects, str):
        file_objects = [file_objects]
    if not isinstance(file_objects, list) or not all(isinstance(o, str) and o for o in file_objects):
        raise GridError(f"objects = {file_objects!r}: expected a list of object names or JSON files")
    base = pathlib.Path(base_dir) if base_dir is not None else None
    file_objects = [_resolve(o, base) for o in file_objects]
    objs = tuple(objects) or tuple(file_objects)
    if not objs:
        raise GridError("no objects: give --object (repeatable) or 'objects = [...]' in the grid file")
    if len(set(objs)) != len(objs):
        raise GridError(f"an object is repeated in {list(objs)!r}")
    params = data.get("parameters", {})
    if not isinstance(params, dict):
        raise GridError("'parameters' must be a table: [parameters] KEY = value or [values]")
    merged = {k: _values(k, v) for k, v in params.items()}
    merged.update({k: (_normalise(k, v),) for k, v in (values or {}).items() if v is not None})
    seed_list = tuple(range(seeds)) if seeds is not None else _seeds(data["seeds"]) if "seeds" in data else (0,)
    if not seed_list:
        raise GridError("--seeds must be at least 1")
    return Grid(objs, tuple(sorted(merged.items())), seed_list)


def _resolve(obj: str, base: pathlib.Path | None) -> str:
    from .objects import BUILTIN

    if obj in BUILTIN or base is None or pathlib.Path(obj).is_absolute():
        return obj
    return str(base / obj)


def _text(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return format(value, ".12g")
    return str(value)


def safe(text: str) -> str:
    """``text`` with characters outside ``[A-Za-z0-9.+-]`` as ``_`` and no leading dot."""
    out = re.sub(r"[^A-Za-z0-9.+\-]", "_", text)
    return "_" + out[1:] if out.startswith(".") else out


def run_name(object_name: str, parameters: Iterable[tuple[str, Any]], seed: int) -> str:
    """``OBJECT__KEY=VALUE__...__seed=S`` (filesystem-safe; long names end in a hash)."""
    parts = [safe(object_name), *(f"{k}={safe(_text(v))}" for k, v in parameters), f"seed={int(seed)}"]
    name = "__".join(parts)
    if len(name) > _MAX_NAME:
        import hashlib

        digest = hashlib.sha1(name.encode()).hexdigest()[:10]
        name = f"{name[:_MAX_NAME - 20]}__{digest}__seed={int(seed)}"
    return name


def cell_label(object_name: str, varying: Iterable[tuple[str, Any]]) -> str:
    """Report column of a cell: ``ellipse`` or ``ellipse (lambda_mm_per_n=0.5, window=20)``."""
    inner = ", ".join(f"{k}={_text(v)}" for k, v in varying)
    return f"{object_name} ({inner})" if inner else object_name


def cell_config(obj: str, parameters: dict):
    """The RunConfig of one cell (seed 0); ValueError/TypeError when a value is invalid."""
    from .runner import build_config

    controller = ControllerParams.from_paper_units(**{k: v for k, v in parameters.items() if k not in RUN_KEYS})
    run = {k: v for k, v in parameters.items() if k in RUN_KEYS}
    if run.get("max_iterations", 1) < 1:
        raise ValueError(f"max_iterations must be at least 1, got {run['max_iterations']}")
    return build_config(object_name=obj, size=run.get("size"), mass_g=run.get("mass_g"),
                        corner_radius_mm=run.get("corner_radius_mm"), protocol=run.get("protocol"),
                        controller=controller, gravity=run.get("gravity", True),
                        max_iterations=run.get("max_iterations"), seed=0)


def expand(grid: Grid) -> list[Run]:
    """Every run of ``grid`` (object-major, then cells, then seeds), each cell validated.

    Raises GridError (one line: the cell and what is wrong) for the first invalid cell or
    for two runs with the same name.
    """
    keys = [k for k, _ in grid.parameters]
    varying = {k for k, v in grid.parameters if len(v) > 1}
    runs, seen = [], {}
    for obj in grid.objects:
        for combo in itertools.product(*(v for _, v in grid.parameters)):
            cell = tuple(zip(keys, combo))
            try:
                config = cell_config(obj, dict(cell))
            except (ValueError, TypeError) as exc:
                where = ", ".join([obj, *(f"{k}={_text(v)}" for k, v in cell)])
                raise GridError(f"grid cell {where}: {exc}") from None
            label = cell_label(config.spec.name, [(k, v) for k, v in cell if k in varying])
            for seed in grid.seeds:
                name = run_name(config.spec.name, cell, seed)
                if name in seen:
                    raise GridError(f"objects {seen[name]!r} and {obj!r} give the same run name {name!r}; "
                                    "rename one of the files")
                seen[name] = obj
                runs.append(Run(name, obj, label, cell, seed, replace(config, seed=seed)))
    return runs


# ---------------------------------------------------------------------------------- resume


#: ``tactile.run`` keys that may differ between a done recording and the grid: the version,
#: and how the object file was named (its outline, ``object_vertices_mm``, is compared)
_NOT_COMPARED = ("tool_version", "object_source")


def _expected_metadata(run: Run) -> dict[str, str]:
    return {k: v for k, v in run.config.to_metadata().items() if k not in _NOT_COMPARED}


def is_done(run: Run, out_dir) -> bool:
    """Whether ``run`` has a finished recording in ``out_dir`` (see the module docstring).

    Raises GridError when that recording was made with other settings.
    """
    from .recording import META_RUN, META_STATUS, RecordingError, read_metadata

    path = run.path(out_dir)
    if not path.is_file() or run.failed_path(out_dir).exists():
        return False
    try:
        meta = read_metadata(path)
    except (RecordingError, OSError):
        return False
    status = meta.get(META_STATUS, {})
    if status.get("complete") != "true" or status.get("segments", "1") == "0":
        return False
    recorded = meta.get(META_RUN, {})
    for key, value in _expected_metadata(run).items():
        if recorded.get(key) != value:
            raise GridError(f"{path} was made with {key} = {recorded.get(key)!r}, this grid has {value!r}: "
                            "use another --output folder (or delete the file)")
    return True


def plan(runs: list[Run], out_dir) -> tuple[list[Run], list[Run]]:
    """(done, to do) of ``runs`` given the output folder; reads metadata only, writes nothing."""
    done, todo = [], []
    for run in runs:
        (done if is_done(run, out_dir) else todo).append(run)
    return done, todo


def clear(run: Run, out_dir) -> None:
    """Remove what an earlier attempt of ``run`` left (recording, ``.part``, failure note)."""
    path = run.path(out_dir)
    for p in (path, path.with_name(f".{path.name}.part"), run.failed_path(out_dir)):
        p.unlink(missing_ok=True)


# ------------------------------------------------------------------------------- execution


def run_one(run: Run, path: str) -> Outcome:
    """Simulate ``run`` into ``path`` (in a worker); exceptions become a FAILED outcome."""
    from .runner import simulate

    t0 = time.perf_counter()
    try:
        summary = simulate(run.config, path)
    except Exception as exc:  # noqa: BLE001 - isolation: every error of a run is that run's failure
        text = " ".join(f"{type(exc).__name__}: {exc}".split())
        return Outcome(run.name, FAILED, text, 0, time.perf_counter() - t0, traceback.format_exc())
    wall = time.perf_counter() - t0
    if not summary.segments:
        return Outcome(run.name, FAILED, f"{summary.reason}; nothing to manipulate", 0, wall)
    return Outcome(run.name, OK, summary.reason, summary.iterations, wall)


def run_remote(run: Run) -> tuple[Outcome, bytes | None]:
    """A Dask task: :func:`run_one` into a temporary folder; the outcome and the file's bytes."""
    import tempfile

    with tempfile.TemporaryDirectory(prefix="tactile-sweep-") as tmp:
        path = pathlib.Path(tmp) / f"{run.name}.mcap"
        outcome = run_one(run, str(path))
        data = path.read_bytes() if path.is_file() else None
    return outcome, data


def _failure(run: Run, exc: BaseException, text: str = "") -> Outcome:
    """A FAILED outcome for an exception raised outside :func:`run_one` (the worker's, if any)."""
    text = text or f"{type(exc).__name__}: {exc}"
    return Outcome(run.name, FAILED, " ".join(text.split()), traceback="".join(traceback.format_exception(exc)))


def _ignore_sigint() -> None:
    """Worker initializer: Ctrl-C is the parent's to handle (it stops the workers)."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _pool(workers: int):
    """A process pool. The forkserver preloads the simulator only if this process has not
    started its forkserver before (otherwise each worker imports it, about 0.6 s)."""
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    if "forkserver" in multiprocessing.get_all_start_methods():
        ctx = multiprocessing.get_context("forkserver")
        ctx.set_forkserver_preload(["tactile_cli.runner", "tactile_cli.recording"])
    else:
        ctx = multiprocessing.get_context("spawn")
    return ProcessPoolExecutor(max_workers=workers, mp_context=ctx, initializer=_ignore_sigint)


def _stop(pool) -> None:
    """Cancel what has not started and end the workers now (their runs leave ``.part`` files)."""
    processes = list((getattr(pool, "_processes", None) or {}).values())  # shutdown() forgets them
    pool.shutdown(wait=False, cancel_futures=True)
    for process in processes:
        process.terminate()
    for process in processes:
        process.join(timeout=5)


def run_local(runs: list[Run], out_dir, workers: int, fn: Callable = run_one) -> Iterator[Outcome]:
    """Outcomes of ``runs`` as they finish, ``workers`` processes each calling ``fn(run, path)``."""
    from concurrent.futures import as_completed
    from concurrent.futures.process import BrokenProcessPool

    pending, broken_once = list(runs), set()
    while pending:
        retry = []
        pool = _pool(max(1, min(workers, len(pending))))
        try:
            futures = {pool.submit(fn, run, str(run.path(out_dir))): run for run in pending}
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
            _stop(pool)
            raise
        pool.shutdown(wait=True)
        pending = retry


def run_dask(runs: list[Run], out_dir, address: str, fn: Callable = run_remote) -> Iterator[Outcome]:
    """Outcomes of ``runs`` as they finish on the Dask cluster at ``address`` (one task per run)."""
    try:
        from distributed import Client, as_completed
    except ImportError:
        raise SweepError("--scheduler needs dask.distributed: pip install 'tactile-cli[cluster]'") from None
    try:
        client = Client(address, timeout=10, set_as_default=False)
    except (OSError, TimeoutError, ValueError) as exc:
        raise SweepError(f"--scheduler {address}: cannot connect ({' '.join(str(exc).split())})") from None
    import uuid

    tag = uuid.uuid4().hex[:8]
    with client:
        futures = {client.submit(fn, run, key=f"tactile-sweep-{run.name}-{tag}", pure=False): run for run in runs}
        try:
            for fut in as_completed(futures, loop=client.loop):
                run = futures[fut]
                try:
                    outcome, data = fut.result()
                except Exception as exc:  # noqa: BLE001 - a killed worker, a lost task
                    outcome, data = _failure(run, exc), None
                if data is not None:
                    _write_atomic(run.path(out_dir), data)
                fut.release()
                yield outcome
        except BaseException:
            client.cancel(list(futures))
            raise


def _write_atomic(path: pathlib.Path, data: bytes) -> None:
    tmp = path.with_name(f".{path.name}.part")
    tmp.write_bytes(data)
    os.replace(tmp, path)


def write_failure(run: Run, outcome: Outcome, out_dir) -> pathlib.Path:
    """``NAME.failed.json``: what failed, with which parameters (paper units) and metadata."""
    path = run.failed_path(out_dir)
    note = {"run": run.name, "object": run.object, "seed": run.seed, "parameters": dict(run.parameters),
            "error": outcome.reason, "traceback": outcome.traceback, "metadata": run.config.to_metadata()}
    path.write_text(json.dumps(note, indent=2) + "\n", encoding="utf-8")
    return path


def execute(runs: list[Run], out_dir, workers: int | None = None, scheduler: str | None = None,
            on_outcome: Callable[[Outcome], None] | None = None, fn: Callable | None = None) -> list[Outcome]:
    """Run ``runs`` (clearing their stale files first); a failure note for each failed run.

    Local processes unless ``scheduler`` (a Dask address) is given; ``fn`` replaces
    :func:`run_one` (local) or :func:`run_remote` (Dask), for tests.
    """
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


# ---------------------------------------------------------------------------------- report


def report_rows(runs: list[Run], out_dir, on_warning: Callable[[str], None]) -> list[dict]:
    """Table I rows of the done ``runs``, one per (cell, mode); see the module docstring.

    Raises RecordingError when none of the recordings can be read.
    """
    from .report import aggregate, clean, stream_summaries

    label = {str(run.path(out_dir)): run for run in runs}
    summaries = [replace(s, object=label[s.file].cell) for s in stream_summaries(list(label), on_warning)]
    rows = aggregate(summaries)
    ci = {cell: ratio_ci(pairs) for cell, pairs in _variance_pairs(summaries).items()}
    params = {run.cell: dict(run.parameters) for run in runs}
    for row in rows:
        row["force_variance_ratio_ci95"] = ci.get(row["object"])
        row["parameters"] = params.get(row["object"], {})
    return [clean(r) for r in rows]


def _variance_pairs(summaries) -> dict[str, list[tuple[float, float]]]:
    per_file: dict[str, dict] = {}
    for s in summaries:
        per_file.setdefault(s.file, {"cell": s.object})[s.use_curvatures] = s.force_variance_n2
    pairs: dict[str, list] = {}
    for _, d in sorted(per_file.items()):  # by file: the bootstrap does not depend on the order of the grid
        w, wo = d.get(True), d.get(False)
        if w is not None and wo is not None and math.isfinite(w) and math.isfinite(wo):
            pairs.setdefault(d["cell"], []).append((w, wo))
    return pairs


def ratio_ci(pairs: list[tuple[float, float]], resamples: int = BOOTSTRAP_RESAMPLES, seed: int = 0):
    """95 % percentile bootstrap CI of mean(var with) / mean(var without) over paired runs.

    None for fewer than :data:`MIN_BOOTSTRAP_RUNS` runs (a percentile interval from fewer
    resamples of fewer runs says little). Resamples runs with replacement (``numpy`` Generator of
    ``seed``, so the interval is reproducible); a resample whose mean without is 0 is dropped.
    """
    import numpy as np

    if len(pairs) < MIN_BOOTSTRAP_RUNS:
        return None
    a = np.asarray(pairs, dtype=float)
    idx = np.random.default_rng(seed).integers(0, len(a), size=(resamples, len(a)))
    num, den = a[idx, 0].mean(axis=1), a[idx, 1].mean(axis=1)
    ratio = num[den > 0] / den[den > 0]
    if not len(ratio):
        return None
    return [float(np.percentile(ratio, 2.5)), float(np.percentile(ratio, 97.5))]


def format_report(rows: list[dict], fmt: str = "markdown") -> str:
    """:func:`tactile_cli.report.format_rows` plus the ratio CI (a Markdown row, CSV columns)."""
    from .report import format_rows

    if fmt == "json":
        return format_rows(rows, "json")
    if fmt == "csv":
        flat = [{**r, "parameters": ";".join(f"{k}={_text(v)}" for k, v in r["parameters"].items())} for r in rows]
        return format_rows(flat, "csv")
    text = format_rows([{k: v for k, v in r.items() if k != "parameters"} for r in rows], "markdown")
    objects = list(dict.fromkeys(r["object"] for r in rows))
    ci = {r["object"]: r.get("force_variance_ratio_ci95") for r in rows}
    line = ("| variance ratio, 95 % CI (bootstrap over runs) | "
            + " | ".join(f"{c[0]:.2f} - {c[1]:.2f}" if c else "-" for c in (ci[o] for o in objects)) + " |")
    lines = text.split("\n")
    at = next((i + 1 for i, s in enumerate(lines) if s.startswith("| variance ratio with / without")), None)
    if at is None:
        at = next((i for i, s in enumerate(lines) if not s.startswith("|")), len(lines))
    lines.insert(at, line)
    lines.append(f"Variance ratio CI: percentile bootstrap of mean σ² with / mean σ² without over the runs "
                 f"({BOOTSTRAP_RESAMPLES} resamples, both modes of a run resampled together; "
                 f"{MIN_BOOTSTRAP_RUNS} runs or more).")
    return "\n".join(lines)
