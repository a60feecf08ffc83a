"""Fit the ``sdh2`` profile's unknowns to Table I's *without-curvatures* statistics, and only to those.

``python -m tactile_cli.experiment.calibrate [--seeds N] [--workers K] [--objects ...] [--dt-ms DT]
[--sensitivity] [--chain] [--unconverged-step]``

Parameters with a published or derived figure keep it (see ``python -m
tactile_cli.plant.profiles``: each parameter's source and plausible range). The unknowns
that Table I can see are fitted here, each within its plausible range:

* ``plant.restart_delay_ms``: how long the axes stand between ``Stop()`` and the next
  ``MoveHand()`` in each iteration; it sets how far a restarted move gets, so the
  iterations per half;
* ``plant.pad_stiffness_n_per_mm``: the pad rubber's stiffness at 4 N, within the range in
  which a finger (pad and joints) is as stiff as in the public grasp recordings
  (``--chain``); with the force loop's gain lambda it sets how hard the grasp force swings;
* ``sensor.response_scale``: the pads' step response as a share of the public PT2 fit
  (0.55 s and 0.10 s, an upper bound since the weights were placed by hand), which shifts
  the swing's period and the mean force.

Targets (:func:`tactile_cli.experiment.table1.targets`): the geometric mean of the
iterations (273) and of the force variance (0.351 N^2) and the mean of the mean forces
(3.98 N) over Table I's four objects without curvatures; each residual is scaled by the
spread of that figure over the four objects. The model's figures are the same statistics
of the second half (+5, 0 without curvatures) of the paper's protocol, pooled over the
project's objects and seeds (common random numbers: the same seeds at every point). The
search is coordinate descent over a grid of each parameter, two rounds; a point where
any run fails (a grasp that does not settle, an object dropped before the second half) is
rejected. At the end it prints the fit's residuals, the values to freeze into the ``sdh2``
defaults, how far the fitted variance is from Table I's, and, once, the with-curvatures
figures those values predict (not used by the fit).

The physics step is set explicitly (``--dt-ms``, default the profile's converged step,
:attr:`~tactile_cli.plant.profile.Profile.converged_dt_s`); a larger step is refused (its
figures are the integration's, not the model's) unless ``--unconverged-step`` is given.

``--sensitivity``: no fit; the without-curvatures figures at the defaults with each
parameter without a fit of its own moved to the ends of its plausible range, one at a time
(which parameter, if any, brings the variance to Table I's). ``--chain``: no fit; each
finger's secant stiffness at 4.5 N (pad, joints and link, pushing a held object) for a
range of pad stiffnesses, against the 2.6-7.4 N/mm of the public grasp recordings.
"""

from __future__ import annotations

import argparse
import math
import multiprocessing
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from . import table1

PROFILE = "sdh2"
#: the grid of each fitted parameter (paper units; each inside the parameter's plausible range)
GRID = {
    "plant.restart_delay_ms": (10.0, 14.0, 18.0, 22.0, 26.0, 30.0, 34.0),
    "plant.pad_stiffness_n_per_mm": (4.8, 6.0, 7.5, 9.0, 11.0),
    "sensor.response_scale": (0.375, 0.5, 0.625, 0.75, 1.0),
}
#: parameters without a fit of their own, and the values ``--sensitivity`` tries: the ends of
#: their plausible ranges (the defaults sit inside)
SENSITIVITY = {
    "plant.joint_stiffness_nm_per_rad": ([100.0, 30.0], [1000.0, 300.0]),
    "plant.pad_exponent": (1.2, 2.5),
    "plant.pad_hysteresis": (0.0, 0.15),
    "plant.pad_travel_mm": (1.0, 2.0),
    "plant.pad_mass_g": (3.0, 8.0),
    "plant.pad_damping_ns_per_mm": None,  # the ends of its plausible range (see _sensitivity_values)
    "plant.deadband_deg": (0.2,),
    "plant.friction": (0.6, 1.2),
    "sensor.gain_counts_per_kpa": (30.0, 60.0),
    "sensor.dead_zone_kpa": (6.9,),
    "sensor.pad_gain_ratio": (0.34,),
    "sensor.gain_mismatch": (0.05, 0.2),
    "sensor.spread_mm": (0.5, 2.0),
    "sensor.frame_integration_ms": (0.0, 32.0),
    "sensor.noise_counts": (0.7, 4.0),
    "sensor.threshold_counts": (10, 150),
    "sensor.creep_rate_per_s": (0.01, 0.03),
    "sensor.creep_time_s": (15.0, 90.0),
    "sensor.hysteresis": (0.0, 0.1),
}
OBJECTS = ("circle", "ellipse", "rounded-rectangle", str(Path(__file__).parents[2] / "recordings" / "egg.json"))
#: the force at which ``--chain`` measures a finger's secant stiffness (N), and the public range (N/mm)
CHAIN_FORCE_N = 4.5
CHAIN_SECANT_N_PER_MM = (2.6, 7.4)
#: the most one pad compresses at that force in the public recordings (all of both fingers' squeeze, halved; mm)
CHAIN_PAD_MM = 1.35


def spec_of(key: str):
    """The ParamSpec of a ``plant.`` / ``sensor.`` key of the sdh2 profile."""
    from ..plant.profiles import PROFILES

    table, _, name = key.partition(".")
    profile = PROFILES[PROFILE]
    specs = profile.plant_specs if table == "plant" else profile.sensor_specs
    return next(s for s in specs if s.key == name)


def default_of(key: str):
    """The sdh2 default of a ``plant.`` / ``sensor.`` key, in its paper unit."""
    from ..plant.profiles import PROFILES, paper_value

    plant, sensor = PROFILES[PROFILE].defaults()
    spec = spec_of(key)
    value = paper_value(spec, getattr(plant if key.startswith("plant.") else sensor, spec.field))
    return list(value) if isinstance(value, tuple) else value


def _sensitivity_values(key: str):
    values = SENSITIVITY[key]
    if values is None:
        lo, hi = spec_of(key).plausible_spans()[0]
        values = (lo, hi)
    return values


def check_step(dt_ms: float, allow_unconverged: bool = False) -> None:
    """SystemExit (a sentence) for a step above the profile's converged one, unless allowed."""
    from ..plant.profiles import PROFILES

    converged_ms = PROFILES[PROFILE].converged_dt_s * 1e3
    if not (dt_ms > 0 and math.isfinite(dt_ms)):
        raise SystemExit(f"the physics step must be a positive number of ms, got {dt_ms!r}")
    if dt_ms > converged_ms * (1 + 1e-9) and not allow_unconverged:
        raise SystemExit(f"a physics step of {dt_ms:g} ms is larger than the {PROFILE} profile's converged step "
                         f"({converged_ms:g} ms, python -m benchmarks converge): its figures would be the "
                         "integration's, not the model's (--unconverged-step to fit there anyway)")


def _evaluate_one(args):
    """Worker: one default-protocol run; its (with, without) ModeScores, or None if it failed."""
    from ..run.options import normalise, run_config
    from ..run.runner import run
    from .scoring import StepSink, score

    values, = args
    config = run_config({k: normalise(k, v) for k, v in values.items()})
    sink = StepSink()
    summary = run(config, sink)
    if not summary.segments:
        return None
    scores = score(sink.steps, sink.angles, config.controller.force_target_n)
    return scores.get(True), scores.get(False)


def pooled(results, mode: bool) -> dict[str, float]:
    """The pooled figures of one mode over runs: geometric means of iterations and variance,
    mean of the mean forces (runs without that mode are left out)."""
    rows = [r[0 if mode else 1] for r in results if r is not None and r[0 if mode else 1] is not None]
    rows = [r for r in rows if r.iterations > 0 and r.force_variance_n2 > 0]
    if not rows:
        return {"iterations": math.nan, "mean_force_n": math.nan, "force_variance_n2": math.nan, "runs": 0}
    log_mean = lambda xs: math.exp(sum(math.log(x) for x in xs) / len(xs))  # noqa: E731
    return {"iterations": log_mean([r.iterations for r in rows]),
            "mean_force_n": sum(r.mean_force_n for r in rows) / len(rows),
            "force_variance_n2": log_mean([r.force_variance_n2 for r in rows]), "runs": len(rows)}


def residuals(figures: dict[str, float]) -> dict[str, float]:
    """Each figure's distance from Table I's centre, in units of its spread over the objects."""
    out = {}
    for key, (centre, spread) in table1.targets().items():
        value = figures[key]
        out[key] = (math.log(value / centre) / spread) if key != "mean_force_n" else (value - centre) / spread
    return out


class Evaluator:
    """Runs every object x seed at a parameter point at one physics step, in a process pool; caches points."""

    def __init__(self, objects, seeds: int, workers: int, dt_ms: float):
        self.objects, self.seeds, self.dt_ms = objects, seeds, dt_ms
        ctx = multiprocessing.get_context("forkserver" if "forkserver" in multiprocessing.get_all_start_methods()
                                          else "spawn")
        self.pool = ProcessPoolExecutor(workers, mp_context=ctx)
        self.cache: dict[tuple, list] = {}

    def results(self, point: dict[str, float]):
        key = tuple(sorted((k, tuple(v) if isinstance(v, list) else v) for k, v in point.items()))
        if key not in self.cache:
            jobs = [({"object": obj, "seed": seed, "plant": PROFILE, "plant.dt_ms": self.dt_ms, **point},)
                    for obj in self.objects for seed in range(self.seeds)]
            self.cache[key] = list(self.pool.map(_evaluate_one, jobs))
        return self.cache[key]

    def cost(self, point) -> tuple[float, dict, dict]:
        results = self.results(point)
        figures = pooled(results, False)
        if any(r is None or r[1] is None for r in results):  # a failed grasp or an object dropped before
            return math.inf, figures, {}  # the second half: not a hand that works as in Table I
        res = residuals(figures)
        return sum(r * r for r in res.values()), figures, res


def _row(label, cost) -> str:
    f = cost[1]
    target = table1.targets()["force_variance_n2"][0]
    return (f"| {label} | {f['iterations']:.0f} | {f['mean_force_n']:.3f} | {f['force_variance_n2']:.4f} | "
            f"{target / f['force_variance_n2']:.1f} | {cost[0]:.2f}{' (a run failed)' if cost[0] == math.inf else ''} |")


def _sensitivity(ev: Evaluator, point: dict, base) -> int:
    """The figures at ``point`` with each parameter without a fit moved to its range's ends, one at a time."""
    print("\n| without curvatures | iterations | mean F [N] | variance [N^2] | Table I's variance / this | cost |\n"
          "|---|---:|---:|---:|---:|---:|")
    print(_row("defaults", base), flush=True)
    closest = ("defaults", base[1]["force_variance_n2"])
    for key in SENSITIVITY:
        for value in _sensitivity_values(key):
            cost = ev.cost({**point, key: value})
            print(_row(f"{key} = {value}", cost), flush=True)
            if cost[0] < math.inf and cost[1]["force_variance_n2"] > closest[1]:
                closest = (f"{key} = {value}", cost[1]["force_variance_n2"])
    target = table1.targets()["force_variance_n2"][0]
    print(f"\nclosest to Table I's variance ({target:.3f} N^2): {closest[0]}, {closest[1]:.4f} N^2 "
          f"({target / closest[1]:.1f}x below)")
    ev.pool.shutdown()
    return 0


def finger_secant(values: dict, finger: int, force_n: float = CHAIN_FORCE_N, step_mm: float = 0.05,
                  hold_s: float = 0.5) -> float:
    """One finger's secant stiffness (N/mm) at ``force_n``: the true normal force over the
    motor-side approach from first contact, pushing a held 40 x 30 mm rounded rectangle along
    the pad normal in steps of ``step_mm``, each held ``hold_s`` (as the public grasp
    recordings measure a finger: the gap from the reported axis angles)."""
    import numpy as np

    from ..model.hand import finger_ik, pad_point_w
    from ..plant.world import Plant
    from ..run.grasp import grasp_pose
    from ..run.options import normalise, run_config

    cfg = run_config({k: normalise(k, v) for k, v in
                      {"object": "rounded-rectangle", "size": "40x30", "plant": PROFILE, **values}.items()})
    q_open, pose, _ = grasp_pose(cfg, np.random.default_rng(0))
    plant = Plant(cfg.hand, cfg.plant, cfg.layout, cfg.sensor, cfg.spec, q_open, (pose[0], pose[1], 0.0),
                  np.random.default_rng(0))

    def force():
        return sum(f for _, f, _ in plant.pad_contacts(finger))

    q = q_open.copy()
    for _ in range(10000):
        if force() > 0:
            break
        q[2 * finger] += math.radians(0.01)
        plant.command(q, stop_first=False)
        plant.advance(0.01)
    plant.advance(0.2)
    s0 = plant.pad_contacts(finger)[0][0]
    q_motor = plant.joints_motor()[2 * finger:2 * finger + 2].copy()
    p, n = pad_point_w(cfg.hand, finger, q_motor, s0)
    previous, depth = (0.0, force()), 0.0
    while depth < 5e-3:
        depth += step_mm * 1e-3
        res = finger_ik(cfg.hand, finger, p + depth * n, s0, q_near=q_motor)
        q[2 * finger:2 * finger + 2] = res.q_rad
        plant.command(q, stop_first=False)
        plant.advance(hold_s)
        now = (depth, force())
        if now[1] >= force_n:
            (d1, f1), (d2, f2) = previous, now
            at = d1 + (force_n - f1) * (d2 - d1) / (f2 - f1)
            return force_n / at * 1e-3
        previous = now
    return math.nan


def _chain(dt_ms: float) -> int:
    base = default_of("plant.pad_stiffness_n_per_mm")
    stiffnesses = sorted({*GRID["plant.pad_stiffness_n_per_mm"], 3.5, 14.0, 20.0, 30.0, base})
    lo, hi = CHAIN_SECANT_N_PER_MM
    n, travel = default_of("plant.pad_exponent"), default_of("plant.pad_travel_mm")
    print(f"a finger's secant stiffness at {CHAIN_FORCE_N:g} N (joints "
          f"{default_of('plant.joint_stiffness_nm_per_rad')} N m/rad; the public grasp recordings: {lo:g}-{hi:g} N/mm) "
          f"and one pad's elastic compression at {CHAIN_FORCE_N:g} N (exponent {n:g}, travel {travel:g} mm; the "
          f"recordings: at most {CHAIN_PAD_MM:g} mm)"
          f"\n\n| pad stiffness at 4 N [N/mm] | pad compression [mm] | finger 1 [N/mm] | finger 2 [N/mm] | "
          "in the public ranges |\n|---:|---:|---:|---:|---|")
    for k in stiffnesses:
        values = {"plant.dt_ms": dt_ms, "plant.pad_stiffness_n_per_mm": k}
        a, b = finger_secant(values, 0), finger_secant(values, 1)
        pad = n * 4.0 / k * (CHAIN_FORCE_N / 4.0) ** (1.0 / n)  # the rubber's law: F = 4 N (delta / delta_ref)^n
        inside = all(lo <= x <= hi for x in (a, b)) and pad <= CHAIN_PAD_MM
        print(f"| {k:g}{' (default)' if k == base else ''} | {pad:.2f}{' (beyond the travel)' if pad > travel else ''} "
              f"| {a:.2f} | {b:.2f} | {'yes' if inside else 'no'} |", flush=True)
    return 0


def _line(point) -> str:
    return ", ".join(f"{k} = {v:g}" for k, v in point.items())


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m tactile_cli.experiment.calibrate", description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=4, help="seeds per object at each point (default 4)")
    ap.add_argument("--workers", type=int, default=min(2, os.cpu_count() or 1))
    ap.add_argument("--objects", default=",".join(OBJECTS), help="comma-separated objects (default: the four)")
    ap.add_argument("--rounds", type=int, default=2)
    ap.add_argument("--dt-ms", type=float, default=None,
                    help="physics step (default: the profile's converged step; a larger one is refused)")
    ap.add_argument("--unconverged-step", action="store_true", help="accept a step above the converged one")
    ap.add_argument("--start", default="", help="starting point, KEY=VALUE,... (default: the current defaults)")
    ap.add_argument("--sensitivity", action="store_true",
                    help="no fit: the without-curvatures figures with each other parameter at its range's ends")
    ap.add_argument("--chain", action="store_true", help="no fit: a finger's stiffness for a range of pad stiffnesses")
    args = ap.parse_args(argv)
    from ..plant.profiles import PROFILES

    dt_ms = args.dt_ms if args.dt_ms is not None else PROFILES[PROFILE].converged_dt_s * 1e3
    check_step(dt_ms, args.unconverged_step)
    if args.chain:
        return _chain(dt_ms)
    point = {k: float(default_of(k)) for k in GRID}
    for item in filter(None, args.start.split(",")):
        k, _, v = item.partition("=")
        point[k.strip()] = float(v)
    ev = Evaluator(args.objects.split(","), args.seeds, args.workers, dt_ms)
    t0, cpu0 = time.perf_counter(), time.process_time()
    print(f"physics step {dt_ms:g} ms; targets (Table I without curvatures, over its 4 objects): " + ", ".join(
        f"{k} {c:.4g} (spread {s:.3g}{' in log' if k != 'mean_force_n' else ''})" for k, (c, s) in table1.targets().items()))
    best = ev.cost(point)
    print(f"start: {_line(point)}: cost {best[0]:.3f}", flush=True)
    if args.sensitivity:
        return _sensitivity(ev, point, best)
    for round_ in range(args.rounds):
        for key, values in GRID.items():
            for value in values:
                trial = {**point, key: value}
                cost = ev.cost(trial)
                print(f"  round {round_ + 1} {key} = {value:g}: cost {cost[0]:.3f}"
                      f"{' (a run failed)' if cost[0] == math.inf else ''} "
                      f"(iterations {cost[1]['iterations']:.0f}, mean F {cost[1]['mean_force_n']:.3f} N, "
                      f"variance {cost[1]['force_variance_n2']:.4f} N^2, runs {cost[1]['runs']})", flush=True)
                if cost[0] < best[0]:
                    best, point = cost, trial
    cost, figures, res = best
    targets = table1.targets()
    print(f"\nfit ({time.perf_counter() - t0:.0f} s wall, {len(ev.objects)} objects x {args.seeds} seeds per point, "
          f"{len(ev.cache)} points): {_line(point)}")
    print(f"without curvatures: iterations {figures['iterations']:.0f} (Table I {targets['iterations'][0]:.0f}), "
          f"mean F {figures['mean_force_n']:.3f} N ({targets['mean_force_n'][0]:.3f}), variance "
          f"{figures['force_variance_n2']:.4f} N^2 ({targets['force_variance_n2'][0]:.4f})")
    print("residuals (in spreads over Table I's objects): " + ", ".join(f"{k} {v:+.2f}" for k, v in res.items())
          + f"; cost (sum of squares) {cost:.3f}")
    print(f"Table I's variance is {targets['force_variance_n2'][0] / figures['force_variance_n2']:.1f}x the fit's "
          f"(its four objects: {min(r[1] for r in table1.WITHOUT_CURVATURES):.3f}-"
          f"{max(r[1] for r in table1.WITHOUT_CURVATURES):.3f} N^2)")
    with_ = pooled(ev.results(point), True)
    w = table1.targets(table1.WITH_CURVATURES)
    print(f"with curvatures, predicted at the fit (computed once, not fitted): iterations {with_['iterations']:.0f}, "
          f"mean F {with_['mean_force_n']:.3f} N, variance {with_['force_variance_n2']:.4f} N^2 "
          f"(Table I: {w['iterations'][0]:.0f}, {w['mean_force_n'][0]:.3f}, {w['force_variance_n2'][0]:.4f})")
    ev.pool.shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
