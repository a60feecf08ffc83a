"""Benchmark: one default `simulate` run against bare pymunk stepping of the same scene.

``python -m benchmarks sim [--object NAME[,NAME...]] [--plant sdh2|ideal[,...]] [--repeat N] [--json] [--save FILE]``
prints the wall time of a whole run including the recording, split into physics, sensor
model, controller and logging, and its ratio to stepping the same pymunk space (fingers,
object, grasp) the same number of times with nothing else going on. Each repeat measures both, one after the other
in this process, so that the ratio holds on a loaded machine; the figures are medians over
the repeats (the table shows the fastest run's split).

``--json`` prints one line instead: ``ratio`` (whole run / bare stepping, median over runs;
``ratio_c`` the same against Chipmunk's ``cpSpaceStep`` called directly, as the run's physics
loops do, without pymunk's ``Space.step`` wrapper),
``controller_us`` (median controller step over every iteration of every run: observe, fits,
targets, IK), ``logging_share``, ``sensor_share``, ``physics_share`` and ``controller_share``
(of the whole run, medians over runs), ``ratio_floor`` (median over runs of the ratio the run
would have if its physics and its blind grasp cost no more than their bare stepping: what the
rest of the run costs alone; no change inside the physics loops can take the ratio below it),
and the run's size.

Several objects or plants (comma-separated) are measured one after another, each as above.
``--save FILE`` writes a JSON document: ``runs``, one entry per (plant, object) with the
``--json`` figures and ``parts``, the fastest run's wall time per part (s); and ``cpus``, the
machine's CPU count.
"""

from __future__ import annotations

import argparse
import json
import statistics
import tempfile
import time
from pathlib import Path

PARTS = ("physics", "sensor", "controller", "logging", "grasp")


def bare_stepping(config, steps: int, block: int = 500) -> tuple[float, float]:
    """Seconds for ``steps`` bare ``space.step`` calls on the run's scene after the grasp, and
    for as many calls of Chipmunk's own step (``cpSpaceStep``, what the run's loops call; the
    difference is pymunk's ``Space.step`` wrapper), in alternating blocks of ``block`` steps."""
    from tactile_cli.run.grasp import blind_grasp
    from tactile_cli.run.runner import make_plant

    plant, a0 = make_plant(config)
    blind_grasp(plant, config, a0, lambda support: None)
    space, dt = plant.space, config.plant.dt_s
    c_step, c_space = plant.engine.step, plant.engine.space
    bare = c_level = 0.0
    done = 0
    while done < steps:
        n = min(block, steps - done)
        t0 = time.perf_counter()
        for _ in range(n):
            space.step(dt)
        t1 = time.perf_counter()
        for _ in range(n):
            c_step(c_space, dt)
        bare, c_level, done = bare + t1 - t0, c_level + time.perf_counter() - t1, done + n
    return bare, c_level


def floor_ratio(total_s: float, stepping_s: float, bare_s: float) -> float:
    """The ratio of a run of ``total_s`` whose parts that step the physics (``stepping_s``: the
    iterations' physics and the blind grasp, whose steps the bare stepping ``bare_s`` counts
    too) took only the bare stepping: the lower bound the rest of the run sets (the
    controller, the sensor model, logging, setup; the grasp's own few measurements are
    counted as stepping, so the bound is, if anything, low)."""
    return (total_s - max(stepping_s - bare_s, 0.0)) / bare_s


class _KeepTiming:
    """A sink that hands everything to the recording writer and keeps the timing records."""

    def __init__(self, writer):
        self.writer = writer
        self.timing = []
        self.write_measurement = writer.write_measurement
        self.write_step = writer.write_step
        self.write_truth = writer.write_truth

    def write_timing(self, t):
        self.timing.append(t)
        self.writer.write_timing(t)


def timed_simulate(config, output):
    """:func:`tactile_cli.run.runner.simulate` (the same recording), keeping each iteration's timing.

    Returns ``(summary, timing records, wall seconds of the whole call)``.
    """
    from tactile_cli.run.runner import simulate

    sinks = []

    def keep(writer):
        sinks.append(_KeepTiming(writer))
        return sinks[-1]

    t0 = time.perf_counter()
    summary = simulate(config, output, sink=keep)
    return summary, sinks[0].timing, time.perf_counter() - t0


def measure(config, repeat: int) -> tuple[list, dict]:
    """``repeat`` runs, each followed by its bare stepping; the rows and the median figures."""
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(repeat):
            summary, timing, total = timed_simulate(config, Path(tmp) / f"run{i}.mcap")
            bare, c_level = bare_stepping(config, summary.physics_steps)
            rows.append((total, bare, summary, timing, c_level))
    med = statistics.median
    share = {key: med(getattr(r[2].wall, key) / r[0] for r in rows) for key in PARTS}
    controller = [t.controller_s for r in rows for t in r[3]]
    summary = rows[0][2]
    figures = {
        "object": summary.object, "plant": config.profile, "iterations": summary.iterations,
        "physics_steps": summary.physics_steps,
        "repeat": repeat, "ratio": round(med(r[0] / r[1] for r in rows), 3),
        "controller_us": round(1e6 * med(controller), 1) if controller else None,
        "logging_share": round(share["logging"], 4), "sensor_share": round(share["sensor"], 4),
        "physics_share": round(share["physics"], 4), "controller_share": round(share["controller"], 4),
        "total_s": round(med(r[0] for r in rows), 4), "bare_s": round(med(r[1] for r in rows), 4),
        "ratio_c": round(med(r[0] / r[4] for r in rows), 3), "bare_c_s": round(med(r[4] for r in rows), 4),
        "ratio_floor": round(med(floor_ratio(r[0], r[2].wall.physics + r[2].wall.grasp, r[1]) for r in rows), 3),
    }
    return rows, figures


def parts_of(rows) -> dict:
    """The fastest run's wall time per part (s), with ``other``, ``total`` and ``bare``."""
    total, bare, summary, _, c_level = min(rows, key=lambda r: r[0])
    w = {k: getattr(summary.wall, k) for k in PARTS}
    return {**{k: round(v, 4) for k, v in w.items()}, "other": round(total - sum(w.values()), 4),
            "total": round(total, 4), "bare": round(bare, 4), "bare_c": round(c_level, 4),
            "sim_time_s": round(summary.sim_time_s, 3)}


def main(argv=None) -> int:
    import os

    from tactile_cli.run.config import RunConfig
    from tactile_cli.model.objects import make_object
    from tactile_cli.plant.profiles import DEFAULT_PROFILE, NAMES

    ap = argparse.ArgumentParser(prog="python -m benchmarks sim", description=__doc__.splitlines()[0])
    ap.add_argument("--object", default="ellipse", help="object, or several comma-separated")
    ap.add_argument("--plant", default=DEFAULT_PROFILE, help=f"plant profile ({', '.join(NAMES)}), or several")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--json", action="store_true", help="one JSON line of median figures instead of the table")
    ap.add_argument("--save", default=None, help="also write the figures of every run as one JSON document")
    args = ap.parse_args(argv)
    plants = [p for p in args.plant.split(",") if p]
    for p in plants:
        if p not in NAMES:
            ap.error(f"argument --plant: invalid choice: {p!r} (choose from {', '.join(NAMES)})")
    saved = []
    for plant in plants:
        for obj in [o for o in args.object.split(",") if o]:
            rows, figures = measure(RunConfig(make_object(obj), profile=plant), max(args.repeat, 1))
            saved.append({**figures, "parts": parts_of(rows)})
            if args.json:
                print(json.dumps(figures), flush=True)
            else:
                _print_table(rows, figures, plant, args.repeat)
    if args.save:
        with open(args.save, "w", encoding="utf-8") as f:
            f.write(json.dumps({"repeat": args.repeat, "cpus": os.cpu_count(), "runs": saved}, indent=1) + "\n")
    return 0


def _print_table(rows, figures, plant, repeat) -> None:
    total, bare, summary, _, c_level = min(rows, key=lambda r: r[0])
    w = {k: getattr(summary.wall, k) for k in PARTS}
    print(f"object {summary.object}, plant {plant}, {summary.iterations} iterations, {summary.physics_steps} physics steps "
          f"({summary.sim_time_s:.1f} s simulated), best of {repeat}")
    print()
    print("| part | wall [s] | per iteration [ms] |")
    print("|---|---:|---:|")
    n = max(summary.iterations, 1)
    for key in PARTS:
        print(f"| {key} | {w.get(key, 0.0):.3f} | {1e3 * w.get(key, 0.0) / n:.3f} |")
    other = total - sum(w.values())
    print(f"| other (setup, file close) | {other:.3f} | {1e3 * other / n:.3f} |")
    print(f"| **whole run incl. recording** | **{total:.3f}** | {1e3 * total / n:.3f} |")
    print(f"| bare pymunk, same scene, same {summary.physics_steps} steps | {bare:.3f} | "
          f"{1e6 * bare / summary.physics_steps:.1f} us/step |")
    print(f"| the same through Chipmunk's cpSpaceStep (without pymunk's Space.step) | {c_level:.3f} | "
          f"{1e6 * c_level / summary.physics_steps:.1f} us/step |")
    print()
    print(f"ratio whole run / bare pymunk stepping: {total / bare:.2f}x "
          f"(median over runs {figures['ratio']:.2f}x; against cpSpaceStep {figures['ratio_c']:.2f}x)")
    print(f"with its physics and grasp at the bare stepping's cost, the run would be {figures['ratio_floor']:.2f}x "
          "(median; the floor the rest of the run sets)")
    print(f"controller step: median {figures['controller_us']:.0f} us; shares of the run (medians): logging "
          f"{100 * figures['logging_share']:.1f} %, sensor {100 * figures['sensor_share']:.1f} %, physics "
          f"{100 * figures['physics_share']:.1f} %, controller {100 * figures['controller_share']:.1f} %")
    print()
