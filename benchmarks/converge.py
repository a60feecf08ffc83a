"""Convergence in the physics step: the claim experiment's paired figures at dt, dt/2, dt/4, ...

``python -m benchmarks converge [--profile sdh2,ideal] [--objects ...] [--seeds N]
[--first-seed K] [--dt-ms BASE] [--levels N] [--set KEY=VALUE ...] [--workers N] [--json]
[--save FILE]``

Each run is the claim experiment's paired design (:func:`tactile_cli.experiment.claim.paired_protocol`):
a fresh grasp, the warm-up ``+5`` without curvatures (not scored), then ``-5,+0`` in one
mode; both modes, every object and seed, at the physics steps BASE, BASE/2, ... (``--levels``
of them; BASE defaults to the profile's own step). Everything else is the profile's
default, except what ``--set`` changes. Every time of both profiles (iteration period,
restart delay, tactile frames and their averaging, ramps) is a time, not a number of
steps, so a smaller step changes the integration only.

Per (profile, object, dt, mode), over the seeds: the force variance of the scored part
(mean over seeds, with a 95 % percentile bootstrap interval over seeds), the mean force,
iterations, the object's true turn per iteration (deg) and the peak true contact force over
the scored part (the larger pad's normal force at the iterations' samples, from the
plant's truth, ``/truth/contacts``; mean over seeds of each run's peak).

**The convergence rule** (:func:`agrees`). A figure at step dt *agrees* with the next
smaller step dt/2 when either ``|x(dt) / x(dt/2) - 1| <= 10 %`` (x the mean over seeds), or
the 95 % percentile bootstrap interval of that ratio, resampling the seeds paired (the same
seeds at both steps), contains 1. Runs are paired by seed over the seeds that scored at
both steps; the number of runs that did not complete their protocol must also be equal at
both steps. A profile *converges at* dt when every figure of every object and mode agrees
at dt and at every smaller tested step but the last (whose next is not run): the largest
such dt is reported. The rule is lenient for the variance (10 seeds give intervals of
+-30-50 %): read the ratios, not only the verdict.

No files are written; each run's steps and truth go to an in-memory sink. At most two
worker processes (a machine's cores are often shared).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time

import numpy as np

from benchmarks import common

from tactile_cli.experiment.scoring import StepSink

#: the figures compared between steps: (key, heading, format)
FIGURES = (
    ("force_variance_n2", "var F [N^2]", "{:.4f}"),
    ("mean_force_n", "mean F [N]", "{:.3f}"),
    ("iterations", "iterations", "{:.1f}"),
    ("turn_per_iteration_deg", "turn/it [deg]", "{:.4f}"),
    ("peak_force_n", "peak true F [N]", "{:.2f}"),
)
#: a figure agrees with the next smaller step within this share (or within its interval)
TOLERANCE = 0.10
#: the scored segments of the paired design (the warm-up, segment 0, is not scored)
SCORED = {1, 2}
MAX_WORKERS = common.MAX_WORKERS


class FigureSink(StepSink):
    """What the figures need of a run: per iteration its step and the truth sampled with it
    (the object's orientation and the larger pad's true normal force)."""

    def __init__(self):
        super().__init__()
        self.forces = []

    def write_truth(self, t):
        super().write_truth(t)
        self.forces.append(float(max(t.contact_force_n)))


def config_of(profile: str, obj: str, dt_ms: float, seed: int, with_curvatures: bool, overrides: dict,
              protocol: str | None = None):
    """The RunConfig of one run of the paired design (paper units in ``overrides``; ``protocol``
    another one than the paired design's)."""
    from tactile_cli.experiment.claim import paired_protocol
    from tactile_cli.run.options import normalise, run_config

    values = {"object": obj, "plant": profile, "seed": seed,
              "protocol": protocol or paired_protocol(with_curvatures), "plant.dt_ms": dt_ms}
    values.update(overrides)
    return run_config({k: normalise(k, v) for k, v in values.items()})


def figures_of_run(config, mode: bool, scored=SCORED) -> dict:
    """One run of ``config``: its figures in ``mode`` over the ``scored`` segments (NaN when it
    scored nothing), how it ended and its cost."""
    from tactile_cli.experiment.scoring import score
    from tactile_cli.run.runner import run

    sink = FigureSink()
    t0 = time.perf_counter()
    cpu0 = time.process_time()
    summary = run(config, sink)
    out = {"complete": summary.complete, "reason": summary.reason, "wall_s": time.perf_counter() - t0,
           "cpu_s": time.process_time() - cpu0, "physics_steps": summary.physics_steps,
           "sim_time_s": summary.sim_time_s}
    scores = score(sink.steps, sink.angles, config.controller.force_target_n, scored) if sink.steps else {}
    s = scores.get(mode)
    rows = [i for i, st in enumerate(sink.steps) if st.segment in scored and bool(st.use_curvatures) == mode]
    if s is None or not rows:
        out.update({k: math.nan for k, *_ in FIGURES}, scored=False)
        return out
    out.update(force_variance_n2=s.force_variance_n2, mean_force_n=s.mean_force_n, iterations=float(s.iterations),
               turn_per_iteration_deg=s.turn_per_iteration_deg, peak_force_n=max(sink.forces[i] for i in rows),
               scored=True)
    return out


def run_task(task) -> dict:
    """One run of the benchmark: ``(profile, object, dt_ms, seed, with_curvatures, overrides)``."""
    profile, obj, dt_ms, seed, mode, overrides = task
    config = config_of(profile, obj, dt_ms, seed, mode, dict(overrides))
    return {"profile": profile, "object": obj, "dt_ms": dt_ms, "seed": seed, "with_curvatures": mode,
            **figures_of_run(config, mode)}


def mean_ci(values, resamples: int | None = None, seed: int = 0):
    """95 % percentile bootstrap interval of the mean of ``values`` (None below the sweep
    report's minimum number of runs)."""
    from tactile_cli.sweep.report import BOOTSTRAP_RESAMPLES, MIN_BOOTSTRAP_RUNS

    a = np.asarray([v for v in values if math.isfinite(v)], dtype=float)
    if len(a) < MIN_BOOTSTRAP_RUNS:
        return None
    idx = np.random.default_rng(seed).integers(0, len(a), size=(resamples or BOOTSTRAP_RESAMPLES, len(a)))
    m = a[idx].mean(axis=1)
    return [float(np.percentile(m, 2.5)), float(np.percentile(m, 97.5))]


def paired_ratio(pairs):
    """Ratio of the means of paired values (x at dt, x at dt/2) and its 95 % percentile
    bootstrap interval (the claim experiment's :func:`~tactile_cli.sweep.report.ratio_ci`)."""
    from tactile_cli.sweep.report import ratio_ci

    a = np.asarray(pairs, dtype=float).reshape(-1, 2)
    if not len(a) or a[:, 1].mean() == 0:
        return math.nan, None
    return float(a[:, 0].mean() / a[:, 1].mean()), ratio_ci([tuple(p) for p in a.tolist()])


def agrees(ratio: float, ci) -> bool:
    """The rule: within :data:`TOLERANCE` of 1, or the paired interval holds 1."""
    return bool(math.isfinite(ratio) and (abs(ratio - 1.0) <= TOLERANCE or (ci is not None and ci[0] <= 1.0 <= ci[1])))


def cells(results: list[dict]) -> dict:
    """(profile, object, dt_ms, mode) -> figures over the seeds."""
    out = {}
    keys = sorted({(r["profile"], r["object"], r["dt_ms"], r["with_curvatures"]) for r in results},
                  key=lambda k: (k[0], k[1], -k[2], not k[3]))
    for key in keys:
        runs = sorted((r for r in results if (r["profile"], r["object"], r["dt_ms"], r["with_curvatures"]) == key),
                      key=lambda r: r["seed"])
        ok = [r for r in runs if r["scored"]]
        cell = {"runs": len(runs), "scored": len(ok), "incomplete": sum(not r["complete"] for r in runs),
                "reasons": sorted({r["reason"] for r in runs if not r["complete"]}),
                "wall_s": float(np.mean([r["wall_s"] for r in runs])),
                "cpu_s": float(np.mean([r.get("cpu_s", math.nan) for r in runs])),
                "physics_steps": float(np.mean([r["physics_steps"] for r in runs])),
                "by_seed": {r["seed"]: {k: r[k] for k, *_ in FIGURES} for r in ok}}
        for k, *_ in FIGURES:
            vals = [r[k] for r in ok if math.isfinite(r[k])]
            cell[k] = float(np.mean(vals)) if vals else math.nan
        cell["force_variance_ci95"] = mean_ci([r["force_variance_n2"] for r in ok])
        out[key] = cell
    return out


def compare(table: dict) -> dict:
    """(profile, object, mode, dt) -> per figure the ratio to dt's next smaller step, its
    interval and whether they agree (the rule of the module docstring)."""
    out = {}
    for profile, obj, mode in sorted({(k[0], k[1], k[3]) for k in table}):
        dts = sorted((k[2] for k in table if (k[0], k[1], k[3]) == (profile, obj, mode)), reverse=True)
        for coarse, fine in zip(dts, dts[1:]):
            a, b = table[(profile, obj, coarse, mode)], table[(profile, obj, fine, mode)]
            seeds = sorted(set(a["by_seed"]) & set(b["by_seed"]))
            row = {"fine_dt_ms": fine, "pairs": len(seeds),
                   "incomplete_equal": a["incomplete"] == b["incomplete"] and a["scored"] == b["scored"]}
            agree_all = row["incomplete_equal"] and len(seeds) > 0
            for k, *_ in FIGURES:
                pairs = [(a["by_seed"][s][k], b["by_seed"][s][k]) for s in seeds]
                pairs = [p for p in pairs if all(math.isfinite(v) for v in p)]
                ratio, ci = paired_ratio(pairs)
                row[k] = {"ratio": ratio, "ci95": ci, "agree": agrees(ratio, ci)}
                agree_all = agree_all and row[k]["agree"]
            row["agree"] = bool(agree_all)
            out[(profile, obj, mode, coarse)] = row
    return out


def converged_dt(comparison: dict, profile: str):
    """The largest dt of ``profile`` at which every figure agrees at it and every smaller
    compared step (None if even the finest comparison disagrees)."""
    dts = sorted({k[3] for k in comparison if k[0] == profile})
    best = None
    for dt in dts:  # from the finest comparison upwards
        if all(v["agree"] for k, v in comparison.items() if k[0] == profile and k[3] == dt):
            best = dt
        else:
            break
    return best


def _fmt(value, fmt):
    return "nan" if not (isinstance(value, (int, float)) and math.isfinite(value)) else fmt.format(value)


def figures_table(table: dict, profile: str, costs: bool = True) -> str:
    """The figures of one profile's cells as a Markdown table."""
    lines = ["| object | dt [ms] | mode | runs | var F [N^2] (95 % CI) | mean F [N] | iterations | "
             "turn/it [deg] | peak true F [N] |" + (" CPU/run [s] |" if costs else ""),
             "|---|---:|---|---:|---|---:|---:|---:|---:|" + ("---:|" if costs else "")]
    for key, c in table.items():
        if key[0] != profile:
            continue
        _, obj, dt, mode = key
        ci = c["force_variance_ci95"]
        var = _fmt(c["force_variance_n2"], "{:.4f}") + (f" ({ci[0]:.4f}-{ci[1]:.4f})" if ci else "")
        runs = f"{c['scored']}" + (f" ({c['incomplete']} incomplete)" if c["incomplete"] else "")
        lines.append(f"| {obj} | {dt:g} | {'with' if mode else 'without'} | {runs} | {var} | "
                     f"{_fmt(c['mean_force_n'], '{:.3f}')} | {_fmt(c['iterations'], '{:.1f}')} | "
                     f"{_fmt(c['turn_per_iteration_deg'], '{:.4f}')} | {_fmt(c['peak_force_n'], '{:.2f}')} |"
                     + (f" {_fmt(c.get('cpu_s'), '{:.2f}')} |" if costs else ""))
    return "\n".join(lines)


def ratios_table(comparison: dict, profile: str) -> str:
    """Each figure's paired ratio to the next smaller step of one profile, as a Markdown table."""
    lines = ["| object | mode | dt -> dt/2 [ms] | " + " | ".join(h for _, h, _ in FIGURES) + " | agree |",
             "|---|---|---|" + "---|" * len(FIGURES) + "---|"]
    for key, row in comparison.items():
        if key[0] != profile:
            continue
        _, obj, mode, coarse = key
        parts = []
        for k, *_ in FIGURES:
            f = row[k]
            ci = f["ci95"]
            text = _fmt(f["ratio"], "{:.2f}") + (f" [{ci[0]:.2f}, {ci[1]:.2f}]" if ci else "")
            parts.append(text + ("" if f["agree"] else " *"))
        inc = "" if row["incomplete_equal"] else " (incomplete runs differ)"
        lines.append(f"| {obj} | {'with' if mode else 'without'} | {coarse:g} -> {row['fine_dt_ms']:g} | "
                     + " | ".join(parts) + f" | {'yes' if row['agree'] else 'no'}{inc} |")
    return "\n".join(lines)


def verdict_line(comparison: dict, profile: str) -> str:
    dt = converged_dt(comparison, profile)
    return (f"{profile}: converged at dt = {dt:g} ms (the largest step whose figures agree with the next smaller "
            "one, and so on down)" if dt is not None else f"{profile}: not converged at any tested step")


RULE = ("a figure at dt agrees with dt/2 when |x(dt)/x(dt/2) - 1| <= 10 % (x: mean over seeds) or the 95 % "
        "bootstrap interval of that ratio (seeds resampled paired) holds 1, and both steps have as many incomplete "
        "runs; * = disagrees")


def format_tables(table: dict, comparison: dict, costs: bool = True) -> str:
    lines = []
    for profile in sorted({k[0] for k in table}):
        lines += [f"\n### {profile}\n", figures_table(table, profile, costs), "",
                  f"ratio of each figure at dt to dt's next smaller step, paired by seed, 95 % bootstrap interval; "
                  f"{RULE}", "", ratios_table(comparison, profile), "", verdict_line(comparison, profile)]
    return "\n".join(lines)


def load(path) -> tuple[dict, dict, dict]:
    """A document saved with ``--save``: (its cells as :func:`cells` gives them, their
    :func:`compare`, the document)."""
    with open(path, encoding="utf-8") as f:
        doc = json.load(f)
    table = {}
    for c in doc["cells"]:
        c = dict(c)
        key = (c.pop("profile"), c.pop("object"), c.pop("dt_ms"), c.pop("with_curvatures"))
        c["by_seed"] = {int(s): v for s, v in c["by_seed"].items()}
        table[key] = c
    return table, compare(table), doc


def parse_set(items) -> dict:
    """``--set KEY=VALUE`` options (a JSON value, else the text), normalised as run options."""
    from tactile_cli.run.options import SPECS, normalise

    out = {}
    for item in items or ():
        key, sep, text = item.partition("=")
        key = key.strip()
        if not sep or key not in SPECS:
            raise SystemExit(f"--set {item!r}: expected KEY=VALUE with a known key")
        try:
            value = json.loads(text)
        except json.JSONDecodeError:
            value = text
        out[key] = normalise(key, value)
    return out


def tasks_of(profiles, objects, seeds: int, base_dt_ms, levels: int, overrides: dict, first_seed: int = 0) -> list:
    """Every run of the benchmark, the costliest (smallest step) first."""
    from tactile_cli.plant.profiles import PROFILES

    tasks = []
    frozen = tuple(sorted(overrides.items()))
    for profile in profiles:
        base = base_dt_ms if base_dt_ms is not None else PROFILES[profile].plant_class().dt_s * 1e3
        for level in range(levels):
            dt = base / 2 ** level
            for obj in objects:
                for seed in range(first_seed, first_seed + seeds):
                    for mode in (True, False):
                        tasks.append((profile, obj, dt, seed, mode, frozen))
    return sorted(tasks, key=lambda t: t[2])  # so that two workers finish together


def run_all(tasks, workers: int) -> list[dict]:
    return common.run_all(run_task, tasks, workers)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m benchmarks converge", description=__doc__.splitlines()[0])
    ap.add_argument("--profile", default="sdh2,ideal", help="plant profiles, comma-separated (default sdh2,ideal)")
    ap.add_argument("--objects", default="circle,ellipse,rounded-rectangle")
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--first-seed", type=int, default=0, help="seeds FIRST .. FIRST + N - 1 (default 0)")
    ap.add_argument("--dt-ms", type=float, default=None, help="the largest step (default: the profile's)")
    ap.add_argument("--levels", type=int, default=3, help="steps dt, dt/2, ... (default 3: dt, dt/2, dt/4)")
    ap.add_argument("--set", action="append", metavar="KEY=VALUE",
                    help="another run option for every run (e.g. plant.joint_stiffness_nm_per_rad=[1200,240])")
    ap.add_argument("--workers", type=int, default=MAX_WORKERS, help=f"worker processes (at most {MAX_WORKERS})")
    ap.add_argument("--no-costs", action="store_true", help="leave out the CPU seconds per run (a table to compare)")
    ap.add_argument("--json", action="store_true", help="print the figures as one JSON document")
    ap.add_argument("--save", default=None, help="also write the JSON document to this file")
    args = ap.parse_args(argv)
    overrides = parse_set(args.set)
    tasks = tasks_of(args.profile.split(","), args.objects.split(","), args.seeds, args.dt_ms, max(args.levels, 2),
                     overrides, args.first_seed)
    t0, cpu0 = time.perf_counter(), time.process_time()
    results = run_all(tasks, args.workers)
    wall = time.perf_counter() - t0
    cpu = sum(r["cpu_s"] for r in results) + time.process_time() - cpu0
    table = cells(results)
    comparison = compare(table)
    if args.json or args.save:
        doc = {"overrides": {k: list(v) if isinstance(v, tuple) else v for k, v in overrides.items()},
               "seeds": args.seeds, "first_seed": args.first_seed, "wall_s": wall, "cpu_s": cpu,
               "cells": [{"profile": k[0], "object": k[1], "dt_ms": k[2], "with_curvatures": k[3], **v}
                         for k, v in table.items()],
               "comparison": [{"profile": k[0], "object": k[1], "with_curvatures": k[2], "dt_ms": k[3], **v}
                              for k, v in comparison.items()],
               "converged_dt_ms": {p: converged_dt(comparison, p) for p in sorted({k[0] for k in table})}}
        if common.emit_json(json.dumps(doc, default=str), args.save, args.json):
            return 0
    if overrides:
        print("options: " + ", ".join(f"{k}={v}" for k, v in overrides.items()))
    print(format_tables(table, comparison, costs=not args.no_costs))
    print(f"\n{len(tasks)} runs on {min(args.workers, MAX_WORKERS)} worker(s): {wall:.0f} s wall, {cpu:.0f} s CPU")
    return 0


if __name__ == "__main__":
    sys.exit(main())
