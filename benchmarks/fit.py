"""Circle-fit benchmark: this project's fits against PyPI ``circle-fit`` and scikit-image.

``python -m benchmarks fit [--trials N] [--seed S] [--save FILE]``

Every method sees the same points: 30 points equally spaced on an arc of a circle of
radius 30 mm (arcs of 5, 20, 90 and 360 deg), Gaussian noise of 0.05 or 0.5 mm on each
coordinate, a random start angle and centre per trial. The tangent fit is also given the
true inward normal at the arc's end and either the true contact there (noise-free) or the
last (noisy) point as the contact (then with ``contact_std_m=None``: the contact's
uncertainty, estimated from the residuals, enters the curvature's).

Reported per arc, noise and method (Markdown table on stdout):

* RMSE: radius RMSE over the method's accepted fits (mm), and divided by the geometric
  fit's (RMSE / geo);
* median |dR|: median absolute radius error of the accepted fits (mm);
* flagged: fits the method itself marks unusable. Ours: not
  :data:`tactile_cli.estimation.fits.STRICT` (:func:`~tactile_cli.estimation.fits.usable_radius`) (``ok`` is False, or the fit's own figures say
  the radius is not determined: curvature less than 6 of its standard deviations from
  zero, or residual RMS above 10 % of the radius). Peers: an exception or a non-finite
  radius;
* silent bad: accepted fits whose radius is off by more than 50 %;
* us/fit: median wall time of one call (microseconds).

The peers are optional imports; a missing one is reported and skipped. ``--save FILE``
writes the rows as a JSON document (``rows``: arc_deg, noise_mm, method and the figures
above in mm, shares and microseconds; ``versions`` of the peers).
"""

from __future__ import annotations

import argparse
import math
import sys
import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from tactile_cli.estimation import STRICT, CircleFit, fit_geometric, fit_hyper, fit_tangent, usable_radius

RADIUS_M = 0.030
N_POINTS = 30
ARCS_DEG = (5.0, 20.0, 90.0, 360.0)
NOISES_M = (0.05e-3, 0.5e-3)
BAD_REL_ERROR = 0.5          # "silent bad": radius off by more than 50 %


@dataclass(frozen=True)
class Trial:
    """One data set: points (m), true contact at the arc's end (m), inward unit normal."""

    points_m: np.ndarray
    contact_m: np.ndarray
    normal: np.ndarray


@dataclass(frozen=True)
class Outcome:
    """One fit: radius (m, nan when flagged), whether the method flagged it, time (s)."""

    radius_m: float
    flagged: bool
    seconds: float


def make_trials(rng: np.random.Generator, span_deg: float, noise_m: float,
                trials: int) -> list[Trial]:
    """Noisy arc data, the same for every method."""
    full = span_deg >= 360.0
    out = []
    for _ in range(trials):
        center = rng.uniform(-0.01, 0.01, 2)
        t = rng.uniform(0.0, 2.0 * math.pi) + np.linspace(
            0.0, math.radians(span_deg), N_POINTS, endpoint=not full)
        unit = np.c_[np.cos(t), np.sin(t)]
        pts = center + RADIUS_M * unit + rng.normal(0.0, noise_m, (N_POINTS, 2))
        out.append(Trial(pts, center + RADIUS_M * unit[-1], -unit[-1]))
    return out


def _ours(fit: Callable[[Trial], CircleFit]) -> Callable[[Trial], tuple[float, bool]]:
    def run(trial: Trial) -> tuple[float, bool]:
        res = fit(trial)
        if not usable_radius(res, STRICT).usable:
            return math.nan, True
        return res.radius_m, False
    return run


def _peer(fit: Callable[[np.ndarray], float]) -> Callable[[Trial], tuple[float, bool]]:
    def run(trial: Trial) -> tuple[float, bool]:
        try:
            r = float(fit(trial.points_m))
        except Exception:       # a peer's failure mode: count it, do not stop
            return math.nan, True
        return (r, False) if math.isfinite(r) else (math.nan, True)
    return run


def methods() -> tuple[dict[str, Callable[[Trial], tuple[float, bool]]], list[str]]:
    """The methods to compare, and notes on peers that are not installed."""
    table = {
        "hyper (ours)": _ours(lambda t: fit_hyper(t.points_m)),
        "geometric (ours)": _ours(lambda t: fit_geometric(t.points_m)),
        "tangent, true normal (ours)": _ours(
            lambda t: fit_tangent(t.points_m, t.contact_m, t.normal)),
        "tangent, true normal, noisy contact (ours)": _ours(
            lambda t: fit_tangent(t.points_m, t.points_m[-1], t.normal, contact_std_m=None)),
    }
    notes = []
    try:
        import circle_fit
    except ImportError:
        notes.append("circle-fit is not installed: its rows are skipped")
    else:
        table["circle-fit hyperLSQ"] = _peer(lambda p: circle_fit.hyperLSQ(p)[2])
        table["circle-fit taubinSVD"] = _peer(lambda p: circle_fit.taubinSVD(p)[2])
    try:
        from skimage.measure import CircleModel
    except ImportError:
        notes.append("scikit-image is not installed: its rows are skipped")
    else:
        if hasattr(CircleModel, "from_estimate"):           # scikit-image >= 0.26
            def skimage_radius(p):
                model = CircleModel.from_estimate(p)
                return model.radius if model else math.nan
        else:
            def skimage_radius(p):
                model = CircleModel()
                return model.params[2] if model.estimate(p) else math.nan
        table["skimage CircleModel"] = _peer(skimage_radius)
    return table, notes


def run_methods(table: dict[str, Callable[[Trial], tuple[float, bool]]],
                trials: list[Trial]) -> dict[str, list[Outcome]]:
    """Fit every trial with every method, timing each call.

    The methods take turns on each trial so that a change of machine load affects them
    alike.
    """
    out: dict[str, list[Outcome]] = {name: [] for name in table}
    clock = time.perf_counter
    for trial in trials:
        for name, run in table.items():
            t0 = clock()
            radius, flagged = run(trial)
            out[name].append(Outcome(radius, flagged, clock() - t0))
    return out


def summarise(outcomes: list[Outcome]) -> dict[str, float]:
    """RMSE (m), median |dR| (m), flagged and silent-bad fractions, median time (s)."""
    radius = np.array([o.radius_m for o in outcomes])
    flagged = np.array([o.flagged for o in outcomes])
    err = radius[~flagged] - RADIUS_M
    silent_bad = np.count_nonzero(np.abs(err) > BAD_REL_ERROR * RADIUS_M)
    return {
        "rmse": float(np.sqrt(np.mean(err ** 2))) if err.size else math.nan,
        "median": float(np.median(np.abs(err))) if err.size else math.nan,
        "flagged": float(np.mean(flagged)),
        "silent_bad": silent_bad / len(outcomes),
        "seconds": float(np.median([o.seconds for o in outcomes])),
    }


def _fmt(x: float, spec: str) -> str:
    if not math.isfinite(x):
        return "n/a" if math.isnan(x) else "inf"
    if abs(x) >= 1e4:
        return f"{x:.2g}"
    return format(x, spec)


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark and print the Markdown table; returns 0."""
    parser = argparse.ArgumentParser(prog="python -m benchmarks fit",
                                     description=__doc__.split("\n\n")[0])
    parser.add_argument("--trials", type=int, default=500, help="trials per arc and noise")
    parser.add_argument("--seed", type=int, default=20261213, help="random seed")
    parser.add_argument("--save", default=None, help="also write the rows as a JSON document to this file")
    args = parser.parse_args(argv)
    saved = []
    table, notes = methods()
    for note in notes:
        print(f"note: {note}", file=sys.stderr)
    rng = np.random.default_rng(args.seed)
    print(f"{N_POINTS} points, R = {RADIUS_M * 1e3:.0f} mm, {args.trials} trials per row, "
          f"seed {args.seed}\n")
    print("| arc | noise (mm) | method | RMSE (mm) | RMSE / geo | median abs dR (mm) | "
          "flagged | silent bad | us/fit |")
    print("|---:|---:|---|---:|---:|---:|---:|---:|---:|")
    with warnings.catch_warnings(), np.errstate(all="ignore"):
        warnings.simplefilter("ignore")
        for span in ARCS_DEG:
            for noise in NOISES_M:
                trials = make_trials(rng, span, noise, args.trials)
                stats = {name: summarise(outcomes)
                         for name, outcomes in run_methods(table, trials).items()}
                ref = stats["geometric (ours)"]["rmse"]
                for name, st in stats.items():
                    ratio = st["rmse"] / ref if ref > 0.0 else math.nan
                    saved.append({"arc_deg": span, "noise_mm": noise * 1e3, "method": name,
                                  "rmse_mm": st["rmse"] * 1e3, "rmse_over_geo": ratio, "median_mm": st["median"] * 1e3,
                                  "flagged": st["flagged"], "silent_bad": st["silent_bad"],
                                  "us_per_fit": st["seconds"] * 1e6})
                    print(f"| {span:.0f} deg | {noise * 1e3:.2f} | {name} | "
                          f"{_fmt(st['rmse'] * 1e3, '.3f')} | {_fmt(ratio, '.3f')} | "
                          f"{_fmt(st['median'] * 1e3, '.3f')} | {st['flagged']:.1%} | "
                          f"{st['silent_bad']:.1%} | {st['seconds'] * 1e6:.0f} |")
    print("\nflagged: ours = not usable_radius(fit, STRICT): ok is False, |curvature| < 6 curvature_std "
          "or rms > 10 % of the radius (the fit's own figures); peers = "
          "exception or non-finite radius. silent bad = "
          f"accepted but radius off by > {BAD_REL_ERROR:.0%}. RMSE and median over accepted "
          "fits; RMSE / geo relative to the geometric fit's RMSE on the same data.")
    if args.save:
        import json
        from importlib import metadata

        versions = {}
        for dist in ("circle-fit", "scikit-image", "numpy"):
            try:
                versions[dist] = metadata.version(dist)
            except metadata.PackageNotFoundError:
                versions[dist] = None
        doc = {"trials": args.trials, "seed": args.seed, "points": N_POINTS, "radius_mm": RADIUS_M * 1e3,
               "versions": versions, "notes": notes, "rows": saved}
        with open(args.save, "w", encoding="utf-8") as f:
            f.write(json.dumps(doc, indent=1, allow_nan=True) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
