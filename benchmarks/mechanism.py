"""The mechanism behind the claim: where the force error comes from, and what sets the oracle's ratio.

``python -m benchmarks mechanism [--profile sdh2] [--objects circle,ellipse] [--seeds N]
[--workers N] [--quick] [--save FILE.json] [--figure FILE.png|svg] [--load FILE.json]``

Every run is the claim experiment's paired design (a fresh grasp, ``+5`` without curvatures,
not scored, then ``-5,+0`` in one mode), in three modes: **estimated** (local curvatures,
the controller's estimates), **oracle** (local curvatures, the plant's true curvature at
each contact handed to the controller: ``curvatures = oracle``) and **without** (no local
curvatures). Everything is the profile's default but what a map cell changes.

**The decomposition** (:func:`decompose`). At iteration k the controller commands target
contacts ``P_i,k+1``, the distance between them set by the force loop (``d_k+1 = d_k +
Delta d``, Eq. 14) and their place by the geometry (the virtual circumference, or the local
circles). From the truth: ``g_k`` = the change of the summed penetration of the two targets
into the true outline (at the object's pose of iteration k+1) from that of the contacts
measured at k (at the pose of k), less the change the force loop commanded (``-Delta d``):
the target's position error along the normal that the geometry alone makes. The force
error ``e_k = F_k - F_d`` follows the loop ``e_k+1 = a e_k + sum_j K_j g_k-j + c + r_k+1``
(j = 0..5: the pad's lag spreads a geometric error over several iterations; ``K = sum K_j``
the contact's stiffness along the grip as the measured force sees it, ``a`` what the force
loop keeps of the error; fitted by least squares over every scored iteration of a mode,
one intercept per run). The **geometric part** ``G`` is ``g`` passed through that loop
(``G_k+1 = a G_k + sum_j K_j g_k-j``),
the **rest** ``e - G`` (the force loop's own error, the pad's lag, the noise). Shares are
of the variance of ``e`` (pooled over runs): geometric, rest, and the covariance term
(``2 cov``), which sum to 1.

**The map** (:data:`AXES`): the oracle's variance ratio (oracle / without, paired by object
and seed, 95 % percentile bootstrap interval) and the variance without curvatures, over
the parameters that set the loop: the pad's stiffness x lambda (a 3 x 3 map, multiples of
the defaults), the pad's lag (``sensor.response_scale``) and the joint stiffness, one at a
time. **The autocorrelation** of ``e`` at lags 1-10 iterations per mode (mean over runs):
an oscillating loop alternates in sign, a slow geometric error stays positive.

At most two worker processes; the CPU time of every run is summed and printed.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time

import numpy as np

from benchmarks import common

from benchmarks.converge import mean_ci, paired_ratio
from tactile_cli.experiment.scoring import StepSink

MODES = ("estimated", "oracle", "without")
MAX_WORKERS = common.MAX_WORKERS
LAGS = 10
#: the geometric errors of this many earlier iterations enter the loop fit too (the pad's lag)
G_LAGS = 5
SCORED = {1, 2}
#: the paper's Table I: variance with / without over its four objects (0.10-0.30)
PAPER_BAND = (0.10, 0.30)
#: the map: per axis, the run keys it scales and the multiples of their defaults
AXES = {
    "stiffness_lambda": (("plant.pad_stiffness_n_per_mm", "lambda_mm_per_n"), (0.5, 1.0, 2.0)),
    "response_scale": (("sensor.response_scale",), (0.5, 1.0, 2.0)),
    "joint_stiffness": (("plant.joint_stiffness_nm_per_rad",), (0.5, 1.0, 2.0)),
}


class MechanismSink(StepSink):
    """What the decomposition needs of a run, per iteration: the step's force, distances,
    contacts and targets, and the object's true pose sampled with it."""

    def __init__(self):
        super().__init__()
        self.rows = []
        self.poses = []

    def write_step(self, s):
        super().write_step(s)
        self.rows.append((s.segment, bool(s.use_curvatures), s.force_n, s.d_m, s.d_next_m,
                          np.array(s.p_contact_w, dtype=float), np.array(s.p_target_w, dtype=float)))

    def write_truth(self, t):
        super().write_truth(t)
        self.poses.append(np.array(t.object_pose, dtype=float))


def defaults(profile: str) -> dict:
    """The profile's defaults of the mapped keys (paper units)."""
    from tactile_cli.run.options import run_config

    c = run_config({"plant": profile, "object": "circle"})
    return {"plant.pad_stiffness_n_per_mm": c.plant.pad_stiffness_n_per_m * 1e-3,
            "lambda_mm_per_n": c.controller.lambda_m_per_n * 1e3,
            "sensor.response_scale": c.sensor.response_scale,
            "plant.joint_stiffness_nm_per_rad": list(c.plant.joint_stiffness_nm_per_rad)}


def cells_of(base: dict) -> list[dict]:
    """The map's cells: ``{"axis", "multiple", "overrides"}``; the default cell once."""
    def scaled(key, m):
        v = base[key]
        return [x * m for x in v] if isinstance(v, list) else v * m

    out = [{"axis": "default", "multiple": [1.0, 1.0], "overrides": {}}]
    keys, ms = AXES["stiffness_lambda"]
    for mk in ms:
        for ml in ms:
            if mk == ml == 1.0:
                continue
            out.append({"axis": "stiffness_lambda", "multiple": [mk, ml],
                        "overrides": {keys[0]: scaled(keys[0], mk), keys[1]: scaled(keys[1], ml)}})
    for axis in ("response_scale", "joint_stiffness"):
        (key,), ms = AXES[axis]
        out += [{"axis": axis, "multiple": [m], "overrides": {key: scaled(key, m)}} for m in ms if m != 1.0]
    return out


def config_of(profile: str, obj: str, seed: int, mode: str, overrides: dict):
    from tactile_cli.experiment.claim import paired_protocol
    from tactile_cli.run.options import normalise, run_config

    values = {"object": obj, "plant": profile, "seed": seed, "protocol": paired_protocol(mode != "without"),
              **overrides}
    if mode == "oracle":
        values["curvatures"] = "oracle"
    return run_config({k: normalise(k, v) for k, v in values.items()})


def run_task(task) -> dict:
    """One run: ``(cell index, profile, object, seed, mode, overrides as JSON)``."""
    from tactile_cli.experiment.scoring import score
    from tactile_cli.run.runner import run

    cell, profile, obj, seed, mode, overrides = task
    config = config_of(profile, obj, seed, mode, json.loads(overrides))
    sink = MechanismSink()
    cpu0 = time.process_time()
    summary = run(config, sink)
    cpu = time.process_time() - cpu0
    with_c = mode != "without"
    s = score(sink.steps, sink.angles, config.controller.force_target_n, SCORED).get(with_c) if sink.steps else None
    out = {"cell": cell, "object": obj, "seed": seed, "mode": mode, "cpu_s": cpu, "complete": summary.complete,
           "variance": s.force_variance_n2 if s is not None else math.nan}
    out.update(series(sink, config, with_c))
    return out


def series(sink: MechanismSink, config, with_c: bool) -> dict:
    """The scored iterations' force error ``e`` and geometric error ``g`` (m; nan where the
    next iteration is not of the same segment), and where a segment starts."""
    spec, f_d = config.spec, config.controller.force_target_n
    outline = spec.outline(720)
    idx = [i for i, r in enumerate(sink.rows) if r[0] in SCORED and r[1] == with_c and math.isfinite(r[3])]
    e, g, start = [], [], []
    for n, i in enumerate(idx):
        seg, _, force, d, d_next, p, target = sink.rows[i]
        e.append(force - f_d)
        start.append(n == 0 or sink.rows[idx[n - 1]][0] != seg or idx[n - 1] != i - 1)
        nxt = i + 1
        if nxt < len(sink.rows) and sink.rows[nxt][0] == seg and nxt < len(sink.poses) and math.isfinite(d_next):
            now = penetration(p, sink.poses[i], outline).sum()
            then = penetration(target, sink.poses[nxt], outline).sum()
            g.append(float(then - now + (d_next - d)))
        else:
            g.append(math.nan)
    return {"e": e, "g": g, "start": start}


def penetration(points_w, pose, outline_o) -> np.ndarray:
    """Signed distance (m) of world points into a convex outline (counter-clockwise, object
    frame) at ``pose`` = (x, y, theta): positive inside."""
    x, y, th = pose
    c, s = math.cos(th), math.sin(th)
    p = np.atleast_2d(points_w) - (x, y)
    p = np.stack([c * p[:, 0] + s * p[:, 1], -s * p[:, 0] + c * p[:, 1]], axis=1)
    a, b = outline_o, np.roll(outline_o, -1, axis=0)
    ab = b - a
    ap = p[:, None, :] - a[None]
    t = np.clip((ap * ab).sum(-1) / (ab * ab).sum(-1), 0.0, 1.0)
    dist = np.linalg.norm(ap - t[..., None] * ab, axis=-1).min(axis=1)
    inside = ((ab[None, :, 0] * ap[..., 1] - ab[None, :, 1] * ap[..., 0]) >= 0).all(axis=1)
    return np.where(inside, dist, -dist)


def decompose(runs: list[dict], lags: int = G_LAGS) -> dict:
    """The loop fit ``e_k+1 = a e_k + sum_j K_j g_k-j + c_run`` (j = 0 .. ``lags``: the pad's
    lag spreads a geometric error's effect over several iterations) over the runs' series, and
    the variance shares of the geometric part and the rest (module docstring)."""
    xs, ys, ids = [], [], []
    for n, r in enumerate(runs):
        e, g, start = np.asarray(r["e"], float), np.asarray(r["g"], float), r["start"]
        for k in range(lags, len(e) - 1):
            window = g[k - lags:k + 1][::-1]
            if not any(start[k - lags + 1:k + 2]) and np.isfinite(window).all():
                xs.append([e[k], *window])
                ys.append(e[k + 1])
                ids.append(n)
    if len(xs) < 10 + lags:
        return {"pairs": len(xs)}
    ids, cols, y = np.array(ids), np.array(xs), np.array(ys)
    for n in set(ids.tolist()):  # one intercept per run: remove each run's means
        m = ids == n
        cols[m] -= cols[m].mean(axis=0)
        y[m] -= y[m].mean()
    coef, *_ = np.linalg.lstsq(cols, y, rcond=None)
    a, ks = float(coef[0]), coef[1:]
    var_e = var_geo = var_rest = 0.0
    for r in runs:
        e, g, start = np.asarray(r["e"], float), np.nan_to_num(np.asarray(r["g"], float)), r["start"]
        if len(e) < 2:
            continue
        geo = np.zeros(len(e))
        for i in range(1, len(e)):
            if start[i]:
                continue
            past = [g[i - 1 - j] if i - 1 - j >= 0 and not any(start[i - j:i]) else 0.0 for j in range(lags + 1)]
            geo[i] = a * geo[i - 1] + float(np.dot(ks, past))
        e0, geo0 = e - e.mean(), geo - geo.mean()
        var_e += float(e0 @ e0)
        var_geo += float(geo0 @ geo0)
        var_rest += float((e0 - geo0) @ (e0 - geo0))
    if var_e <= 0:
        return {"pairs": len(xs)}
    resid = y - cols @ coef
    r2 = 1.0 - float(resid @ resid) / float(y @ y) if float(y @ y) > 0 else math.nan
    return {"pairs": len(xs), "a": a, "stiffness_n_per_mm": float(ks.sum()) * 1e-3, "r2": r2,
            "geometric_share": var_geo / var_e, "rest_share": var_rest / var_e,
            "cross_share": 1.0 - var_geo / var_e - var_rest / var_e,
            "g_std_um": float(np.nanstd(np.concatenate([np.asarray(r["g"], float) for r in runs]))) * 1e6}


def autocorrelation(runs: list[dict], lags: int = LAGS) -> list[float]:
    """Mean over runs of the force error's autocorrelation at lags 1..``lags`` iterations."""
    out = []
    for r in runs:
        e = np.asarray(r["e"], dtype=float)
        if len(e) <= lags + 2:
            continue
        e = e - e.mean()
        den = float(e @ e)
        if den > 0:
            out.append([float(e[:-lag] @ e[lag:]) / den for lag in range(1, lags + 1)])
    return np.mean(out, axis=0).tolist() if out else [math.nan] * lags


def summarise(cell: dict, results: list[dict]) -> dict:
    """One cell's figures per mode, and the paired ratios to the mode without."""
    by_mode = {m: sorted((r for r in results if r["mode"] == m), key=lambda r: (r["object"], r["seed"]))
               for m in MODES}
    out = dict(cell)
    out["modes"] = {}
    for m, runs in by_mode.items():
        ok = [r for r in runs if math.isfinite(r["variance"])]
        out["modes"][m] = {"runs": len(runs), "scored": len(ok), "incomplete": sum(not r["complete"] for r in runs),
                           "variance_n2": float(np.mean([r["variance"] for r in ok])) if ok else math.nan,
                           "variance_ci95": mean_ci([r["variance"] for r in ok]),
                           "decomposition": decompose(ok), "autocorrelation": autocorrelation(ok)}
    without = {(r["object"], r["seed"]): r["variance"] for r in by_mode["without"]}
    for m in ("oracle", "estimated"):
        pairs = [(r["variance"], without[(r["object"], r["seed"])]) for r in by_mode[m]
                 if (r["object"], r["seed"]) in without]
        pairs = [p for p in pairs if all(math.isfinite(v) for v in p)]
        ratio, ci = paired_ratio(pairs) if pairs else (math.nan, None)
        out[f"{m}_ratio"], out[f"{m}_ratio_ci95"], out[f"{m}_pairs"] = ratio, ci, len(pairs)
    return out


def run_all(tasks, workers: int) -> list[dict]:
    return common.run_all(run_task, tasks, workers)


def measure(profile: str, objects, seeds: int, workers: int, cells=None) -> dict:
    """Every cell's runs and figures, as the document ``--save`` writes."""
    base = defaults(profile)
    cells = cells if cells is not None else cells_of(base)
    tasks = [(n, profile, obj, seed, mode, json.dumps(c["overrides"]))
             for n, c in enumerate(cells) for obj in objects for seed in range(seeds) for mode in MODES]
    t0, cpu0 = time.perf_counter(), time.process_time()
    results = run_all(tasks, workers)
    wall = time.perf_counter() - t0
    cpu = sum(r["cpu_s"] for r in results) + time.process_time() - cpu0
    summaries = [summarise(c, [r for r in results if r["cell"] == n]) for n, c in enumerate(cells)]
    return {"profile": profile, "objects": list(objects), "seeds": seeds, "defaults": base, "runs": len(tasks),
            "workers": min(workers, MAX_WORKERS), "wall_s": wall, "cpu_s": cpu, "paper_band": list(PAPER_BAND),
            "cells": summaries}


def _f(x, spec=".3f"):
    return "nan" if x is None or not math.isfinite(x) else format(x, spec)


def _ci(ci, spec=".2f"):
    return f" [{ci[0]:{spec}}, {ci[1]:{spec}}]" if ci else ""


def describe(cell: dict, base: dict) -> str:
    """A cell's parameters as text (paper units)."""
    if cell["axis"] == "default":
        return "default"
    parts = []
    for key, value in cell["overrides"].items():
        text = ",".join(f"{v:g}" for v in value) if isinstance(value, list) else f"{value:g}"
        parts.append(f"{key}={text}")
    return ", ".join(parts)


def map_table(doc: dict) -> str:
    """Every cell: variance without, the oracle's and the estimate's ratios (Markdown)."""
    lines = ["| cell | var without [N^2] (95 % CI) | oracle / without (95 % CI) | estimated / without (95 % CI) |",
             "|---|---|---|---|"]
    for c in doc["cells"]:
        wo = c["modes"]["without"]
        lines.append(f"| {describe(c, doc['defaults'])} | {_f(wo['variance_n2'], '.4f')}"
                     f"{_ci(wo['variance_ci95'], '.4f')} | {_f(c['oracle_ratio'], '.2f')}{_ci(c['oracle_ratio_ci95'])} "
                     f"| {_f(c['estimated_ratio'], '.2f')}{_ci(c['estimated_ratio_ci95'])} |")
    return "\n".join(lines)


def decomposition_table(doc: dict, axis: str = "default") -> str:
    """The default cell's decomposition and autocorrelation per mode (Markdown)."""
    cell = next(c for c in doc["cells"] if c["axis"] == axis)
    lines = ["| mode | var F [N^2] | K [N/mm] | a | geometric share | rest share | 2 cov share | "
             "std g [um] | autocorrelation lag 1 / 2 / 5 / 10 |", "|---|---:|---:|---:|---:|---:|---:|---:|---|"]
    for m in MODES:
        f = cell["modes"][m]
        d, r = f["decomposition"], f["autocorrelation"]
        lines.append(f"| {m} | {_f(f['variance_n2'], '.4f')} | {_f(d.get('stiffness_n_per_mm'), '.2f')} | "
                     f"{_f(d.get('a'), '.2f')} | {_f(d.get('geometric_share'), '.2f')} | "
                     f"{_f(d.get('rest_share'), '.2f')} | {_f(d.get('cross_share'), '.2f')} | "
                     f"{_f(d.get('g_std_um'), '.1f')} | "
                     + " / ".join(_f(r[i], ".2f") for i in (0, 1, 4, 9)) + " |")
    return "\n".join(lines)


def findings(doc: dict) -> list[str]:
    """What the document says, in sentences (for the documentation page)."""
    cells = doc["cells"]
    default = next(c for c in cells if c["axis"] == "default")
    lo, hi = doc["paper_band"]
    out = [f"At the default twin the oracle's ratio (oracle / without) is {_f(default['oracle_ratio'], '.2f')}"
           f"{_ci(default['oracle_ratio_ci95'])} and the estimate's {_f(default['estimated_ratio'], '.2f')}"
           f"{_ci(default['estimated_ratio_ci95'])}; the variance without curvatures is "
           f"{_f(default['modes']['without']['variance_n2'], '.4f')} N^2."]
    finite = [c for c in cells if c["oracle_ratio"] is not None and math.isfinite(c["oracle_ratio"])]
    if finite:
        best = min(finite, key=lambda c: c["oracle_ratio"])
        worst = max(finite, key=lambda c: c["oracle_ratio"])
        out.append(f"Over the map the oracle's ratio runs from {best['oracle_ratio']:.2f}"
                   f"{_ci(best['oracle_ratio_ci95'])} ({describe(best, doc['defaults'])}) to "
                   f"{worst['oracle_ratio']:.2f}{_ci(worst['oracle_ratio_ci95'])} ({describe(worst, doc['defaults'])}).")
        inside = [c for c in finite if c["oracle_ratio"] <= hi]
        reach = [c for c in finite if c["oracle_ratio_ci95"] and c["oracle_ratio_ci95"][0] <= hi]
        if inside:
            out.append(f"Table I's {lo:.2f}-{hi:.2f} holds the oracle's ratio at: "
                       + "; ".join(describe(c, doc["defaults"]) for c in inside) + ".")
        elif reach:
            out.append(f"No cell's ratio lies in Table I's {lo:.2f}-{hi:.2f}; the interval reaches it at: "
                       + "; ".join(describe(c, doc["defaults"]) for c in reach) + ".")
        else:
            out.append(f"No cell of the map reaches Table I's {lo:.2f}-{hi:.2f}, not even within its interval.")
    return out


def load(path) -> dict:
    with open(path, encoding="utf-8") as f:
        return json.load(f)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m benchmarks mechanism", description=__doc__.splitlines()[0])
    ap.add_argument("--profile", default="sdh2")
    ap.add_argument("--objects", default="circle,ellipse")
    ap.add_argument("--seeds", type=int, default=4)
    ap.add_argument("--workers", type=int, default=MAX_WORKERS, help=f"worker processes (at most {MAX_WORKERS})")
    ap.add_argument("--quick", action="store_true", help="the default cell only (the decomposition, no map)")
    ap.add_argument("--save", default=None, help="write the JSON document to this file")
    ap.add_argument("--load", default=None, help="read a saved document instead of running")
    ap.add_argument("--figure", default=None, help="draw the mechanism figure to this .png or .svg file")
    args = ap.parse_args(argv)
    if args.load:
        doc = load(args.load)
    else:
        cells = [{"axis": "default", "multiple": [1.0, 1.0], "overrides": {}}] if args.quick else None
        doc = measure(args.profile, args.objects.split(","), args.seeds, args.workers, cells)
    if args.save:
        with open(args.save, "w", encoding="utf-8") as f:
            f.write(json.dumps(doc, indent=1) + "\n")
    if args.figure:
        from benchmarks.mechanism_figure import draw

        draw(doc, args.figure)
    print(f"profile {doc['profile']}, objects {', '.join(doc['objects'])}, {doc['seeds']} seeds per object\n")
    print(decomposition_table(doc) + "\n")
    print(map_table(doc) + "\n")
    print("\n".join(findings(doc)))
    print(f"\n{doc['runs']} runs on {doc['workers']} worker(s): {doc['wall_s']:.0f} s wall, {doc['cpu_s']:.0f} s CPU")
    return 0


if __name__ == "__main__":
    sys.exit(main())
