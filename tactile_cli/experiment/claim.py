"""The claim experiment: does using local curvatures lower the variance of the grasp force?

Table I compares the two halves of one run (with curvatures first, from the blind grasp;
without them second, from a settled grasp), so whichever half holds the grasp transient
loses. This experiment compares the modes on equal terms, on the sweep machinery
(:mod:`tactile_cli.sweep`: one recording per run in one folder, resumable):

* **paired runs**: per object and seed, two runs with the same fresh grasp and the same
  warm-up segment (``+5`` without curvatures, not scored: identical in both runs of a seed,
  and it fills the fit window), then the same scored path (``-5, 0``: 15 deg, as one half of
  Table I) in one mode each;
* **matched turning speed**: the two modes need not turn the object equally fast per
  iteration (Eq. 8 fixes the step of the *estimated* orientation); the faster mode is run
  again with dgamma scaled by the ratio of the measured true turns per iteration (mean over
  the seeds, to 0.001 deg), and compared with the slower mode's paired runs;
* **Table I's protocol, both orders**: ``+5c,-5c,+5,0`` (Table I) and ``+5,-5,+5c,0c``
  (swapped), each half scored, to show what the order does;
* **the oracle** (:attr:`Design.oracle`): the paired runs with curvatures once more with the
  plant's true curvature at each contact handed to the controller (``curvatures =
  oracle``), compared with the same runs without curvatures (which use no curvature, so
  they are the estimated comparison's): what perfect curvatures would give.

Per object: the mean force variance in each mode, their ratio with a percentile bootstrap
95 % interval over seeds (paired), mean force and mean squared error about F_d, iterations
and true turn per iteration per mode, the same for the other designs, and a verdict.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from ..recording import read_recording
from ..sweep import grid as sweep_grid
from ..sweep.report import ratio_ci
from . import table1
from .scoring import ModeScore, score_recording

WARM_UP = "+5"
#: the key of an oracle run's scores: its protocol and this
ORACLE_MARK = " oracle"
SCORED_PATH = ("-5", "+0")
ORDERS = {"table1": "+5c,-5c,+5,+0", "swapped": "+5,-5,+5c,+0c"}
DEFAULT_OBJECTS = ("circle", "ellipse", "rounded-rectangle")
DEFAULT_SEEDS = 10
DGAMMA_DEG = 0.25
#: Table I's ratios of the variances with / without curvatures over its four objects
PAPER_RATIOS = (min(table1.VARIANCE_RATIOS), max(table1.VARIANCE_RATIOS))


def paired_protocol(with_curvatures: bool) -> str:
    """Warm-up (without curvatures, not scored), then the scored path in one mode."""
    suffix = "c" if with_curvatures else ""
    return ",".join([WARM_UP, *(f"{a}{suffix}" for a in SCORED_PATH)])


@dataclass(frozen=True)
class Design:
    """What to run: objects, seeds, the plant profile and any other run option (paper units);
    ``oracle``: also the paired runs with the true curvatures (the oracle rows)."""

    objects: tuple[str, ...] = DEFAULT_OBJECTS
    seeds: int = DEFAULT_SEEDS
    plant: str = "sdh2"
    values: dict = field(default_factory=dict)
    oracle: bool = False


def first_runs(design: Design) -> list[sweep_grid.Run]:
    """The paired runs and both orders of Table I's protocol, every object x seed (and the
    oracle's paired runs with curvatures, when the design asks for them)."""
    protocols = [paired_protocol(True), paired_protocol(False), *ORDERS.values()]
    g = sweep_grid.make_grid({"parameters": {"protocol": protocols}}, None, design.objects, design.seeds,
                             {**design.values, "plant": design.plant})
    return sweep_grid.expand(g) + (oracle_runs(design) if design.oracle else [])


def oracle_runs(design: Design) -> list[sweep_grid.Run]:
    """The paired runs with curvatures, the true ones handed to the controller."""
    g = sweep_grid.make_grid({}, None, design.objects, design.seeds,
                             {**design.values, "plant": design.plant, "protocol": paired_protocol(True),
                              "curvatures": "oracle"})
    return sweep_grid.expand(g)


def _is_oracle(run) -> bool:
    return dict(run.parameters).get("curvatures") == "oracle"


def matched_runs(design: Design, obj: str, fast_with: bool, dgamma_deg: float) -> list[sweep_grid.Run]:
    """The faster mode's paired runs again at ``dgamma_deg``."""
    g = sweep_grid.make_grid({}, None, (obj,), design.seeds, {**design.values, "plant": design.plant,
                                                             "protocol": paired_protocol(fast_with),
                                                             "dgamma_deg": dgamma_deg})
    return sweep_grid.expand(g)


def _scores(runs, out_dir, scored_of: Callable[[str], set | None]) -> dict[tuple[str, str, int], dict]:
    """(object, protocol, seed) -> {mode: ModeScore} of the runs whose recordings exist."""
    out = {}
    for run in runs:
        path = run.path(out_dir)
        if not path.is_file():
            continue
        rec = read_recording(path)
        protocol = dict(run.parameters)["protocol"] + (ORACLE_MARK if _is_oracle(run) else "")
        out[(run.object, protocol, run.seed)] = score_recording(rec, run.config.controller.force_target_n,
                                                                scored_of(protocol.removesuffix(ORACLE_MARK)))
    return out


def _scored_segments(protocol: str):
    return {1, 2} if protocol in (paired_protocol(True), paired_protocol(False)) else None


def _mode_figures(scores: list[ModeScore], force_target_n: float) -> dict:
    if not scores:
        return {"runs": 0}
    mean = lambda xs: float(np.mean(xs)) if len(xs) else math.nan  # noqa: E731
    return {"runs": len(scores), "force_variance_n2": mean([s.force_variance_n2 for s in scores]),
            "mean_force_n": mean([s.mean_force_n for s in scores]),
            "force_mse_n2": mean([s.force_mse_n2 for s in scores]),
            "iterations": mean([s.iterations for s in scores]),
            "turn_per_iteration_deg": mean([s.turn_per_iteration_deg for s in scores]),
            "curvature_iterations": mean([s.curvature_iterations for s in scores])}


def _comparison(with_scores: dict[int, ModeScore], without_scores: dict[int, ModeScore], f_d: float) -> dict:
    """Both modes' figures and the paired ratio of mean variances with its bootstrap CI."""
    seeds = sorted(set(with_scores) & set(without_scores))
    pairs = [(with_scores[s].force_variance_n2, without_scores[s].force_variance_n2) for s in seeds]
    pairs = [p for p in pairs if all(math.isfinite(v) for v in p)]
    ratio = (float(np.mean([p[0] for p in pairs]) / np.mean([p[1] for p in pairs]))
             if pairs and np.mean([p[1] for p in pairs]) > 0 else math.nan)
    return {"with": _mode_figures([with_scores[s] for s in seeds], f_d),
            "without": _mode_figures([without_scores[s] for s in seeds], f_d),
            "ratio": ratio, "ratio_ci95": ratio_ci(pairs), "pairs": len(pairs)}


def verdict(ratio: float, ci, comparison: dict | None = None) -> str:
    """One line: what the paired ratio says about the claim (nothing when the runs with
    curvatures never used one: then both modes ran the same steps)."""
    lo, hi = PAPER_RATIOS
    if comparison is not None and comparison["with"].get("runs") and not comparison["with"]["curvature_iterations"]:
        return ("no comparison: the runs with curvatures never used one (their scored segments ended before "
                "stage 2)")
    if ci is None or not math.isfinite(ratio):
        return "too few runs for an interval"
    where = (f"{ratio:.2f} [{ci[0]:.2f}, {ci[1]:.2f}]; Table I: {lo:.2f}-{hi:.2f}")
    if ci[1] < 1.0:
        size = "the interval reaches Table I's range" if ci[0] <= hi else "by less than in Table I"
        return f"lower with curvatures, {size} ({where})"
    if ci[0] > 1.0:
        return f"higher with curvatures: contrary to the claim ({where})"
    return f"no significant difference ({where})"


def turn_rates(comparison: dict) -> tuple[float, float]:
    return comparison["with"].get("turn_per_iteration_deg", math.nan), \
        comparison["without"].get("turn_per_iteration_deg", math.nan)


def matched_dgamma(comparison: dict, dgamma_deg: float = DGAMMA_DEG) -> tuple[bool, float] | None:
    """(the faster mode is with curvatures, its scaled dgamma in deg), or None without rates."""
    w, wo = turn_rates(comparison)
    if not (math.isfinite(w) and math.isfinite(wo) and w > 0 and wo > 0):
        return None
    fast_with = w > wo
    scaled = dgamma_deg * (min(w, wo) / max(w, wo))
    return fast_with, max(0.001, round(scaled, 3))


def per_object(design: Design, first: dict, matched, obj: str, name: str, f_d: float) -> dict:
    """The figures of one object (``obj`` as given, ``name`` to show), as data."""
    def got(protocol):
        return {s: first[(obj, protocol, s)] for s in range(design.seeds) if (obj, protocol, s) in first}

    by_mode = {m: {s: v[m] for s, v in got(paired_protocol(m)).items() if m in v} for m in (True, False)}
    paired = _comparison(by_mode[True], by_mode[False], f_d)
    orders = {}
    for order, protocol in ORDERS.items():
        both = got(protocol)
        orders[order] = _comparison({s: v[True] for s, v in both.items() if True in v},
                                    {s: v[False] for s, v in both.items() if False in v}, f_d)
    row = {"object": name, "plant": design.plant, "seeds": design.seeds, "paired": paired, "orders": orders,
           "verdict": verdict(paired["ratio"], paired["ratio_ci95"], paired)}
    if design.oracle:
        scores = got(paired_protocol(True) + ORACLE_MARK)
        oracle = _comparison({s: v[True] for s, v in scores.items() if True in v}, by_mode[False], f_d)
        row["oracle"] = oracle
        row["oracle_verdict"] = verdict(oracle["ratio"], oracle["ratio_ci95"], oracle)
    if matched is not None:
        fast_with, dgamma, scores = matched
        fast = {s: v[fast_with] for s, v in scores.items() if fast_with in v}
        slow = by_mode[not fast_with]
        comp = _comparison(fast if fast_with else slow, slow if fast_with else fast, f_d)
        comp.update(scaled_mode="with" if fast_with else "without", dgamma_deg=dgamma)
        row["matched"] = comp
        row["matched_verdict"] = verdict(comp["ratio"], comp["ratio_ci95"], comp)
    return row


def run_claim(design: Design, out_dir, execute: Callable[[list], object]) -> list[dict]:
    """Run (or resume) the experiment in ``out_dir``; one row per object.

    ``execute(runs)`` runs those of ``runs`` not done yet (the command line's: the sweep's
    ``plan`` and ``execute`` with its workers or scheduler and progress).
    """
    runs = first_runs(design)
    execute(runs)
    first = _scores(runs, out_dir, _scored_segments)
    f_d = runs[0].config.controller.force_target_n
    rows = []
    for obj in design.objects:
        name = next(r.config.spec.name for r in runs if r.object == obj)
        row = per_object(design, first, None, obj, name, f_d)
        plan = matched_dgamma(row["paired"])
        if plan is not None:
            fast_with, dgamma = plan
            more = matched_runs(design, obj, fast_with, dgamma)
            execute(more)
            scores = {k[2]: v for k, v in _scores(more, out_dir, _scored_segments).items()}
            row = per_object(design, first, (fast_with, dgamma, scores), obj, name, f_d)
        rows.append(row)
    return rows
