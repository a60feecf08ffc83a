"""Benchmark: the local curvature against the simulation's truth, on the converged sdh2 twin.

``python -m benchmarks curvature [--runs DIR] [--seeds 0-4] [--dt-ms 0.5] [--objects ...] [--json]``

Simulates (or reuses, in ``DIR``) the default protocol on the ``sdh2`` plant at the physics
step ``--dt-ms`` (0.5 ms: converged within 10-20 %; the default 2 ms is not) and on the
``ideal`` plant, for each object and seed, and scores every iteration after the first window
(``k > m``) whose measurement was usable, per object and finger:

* **median / p90**: median and 90th percentile of ``|k - k_true| / k_true`` over the
  iterations with a *used* curvature where the truth is curved;
* **used**: the share of those iterations with a used curvature (``curved``: the share of them
  where the truth is curved, the most a fit that refuses flat faces can use);
* **cover**: the share of the used curvatures whose 95 % interval holds the truth;

for ``tactile fit``'s default method (offline ``pad``: every frame, past and future), the
controller's online estimate (the curvatures its step messages recorded), and the other
methods offline (``rolling``, the paper's free regression ``geometric``, ``hyper``,
``tangent``: their p90 is over the circles they returned, the rest refused with a reason).
Then two checks: the ``ideal`` plant's ``rolling`` median within 2 %; and recordings in the
SDH ROS driver's layout (a ROS 1 bag of a twin run's samples at the driver's 5 Hz joint
rate with 30 frames/s, once as recorded and once with f2 lifting off for 2 s) still read,
the last used radius within 10 % of the truth. The scoring reads ``/truth`` only here.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import pathlib
import sys
import time

import numpy as np

OBJECTS = ("circle", "ellipse", "rounded-rectangle")
#: where :func:`benchmarks.longrec.driver_recording` starts its clock (its first joint state), ns
DRIVER_T0_NS = 1_700_000_000 * 1_000_000_000
METHODS = ("pad", "rolling", "geometric", "hyper", "tangent")


def parse_seeds(text: str) -> list[int]:
    out = []
    for part in text.split(","):
        a, _, b = part.partition("-")
        out += list(range(int(a), int(b) + 1)) if b else [int(a)]
    return out


def simulate(path: pathlib.Path, obj: str, seed: int, profile: str, dt_ms: float | None) -> pathlib.Path:
    """The run's recording (made once; an existing file is reused)."""
    if path.exists():
        return path
    from tactile_cli.run.options import run_config
    from tactile_cli.run.runner import simulate as run_simulation

    values = {"object": obj, "seed": seed, "plant": profile}
    if dt_ms is not None:
        values["plant.dt_ms"] = dt_ms
    run_simulation(run_config(values), path, force=True)
    return path


@dataclasses.dataclass
class Score:
    """Per finger: the scored iterations, the used ones, their errors and coverage."""

    after: list = dataclasses.field(default_factory=lambda: [0, 0])
    used: list = dataclasses.field(default_factory=lambda: [0, 0])
    errors: list = dataclasses.field(default_factory=lambda: [[], []])
    covered: list = dataclasses.field(default_factory=lambda: [[], []])
    curved: list = dataclasses.field(default_factory=lambda: [0, 0])  # iterations where the truth is curved

    def add(self, finger: int, used: bool, kappa: float, low: float, high: float, k_true: float) -> None:
        self.after[finger] += 1
        self.curved[finger] += math.isfinite(k_true) and k_true > 0
        if not used:
            return
        self.used[finger] += 1
        if math.isfinite(k_true) and k_true > 0 and math.isfinite(kappa):
            self.errors[finger].append(abs(kappa - k_true) / k_true)
            self.covered[finger].append(bool(low <= k_true <= high))

    def merge(self, other: "Score") -> "Score":
        return Score([a + b for a, b in zip(self.after, other.after)], [a + b for a, b in zip(self.used, other.used)],
                     [a + b for a, b in zip(self.errors, other.errors)],
                     [a + b for a, b in zip(self.covered, other.covered)],
                     [a + b for a, b in zip(self.curved, other.curved)])

    def figures(self, finger: int) -> dict:
        e, c = np.array(self.errors[finger]), np.array(self.covered[finger])
        return {"median": float(np.median(e)) if len(e) else math.nan,
                "p90": float(np.percentile(e, 90)) if len(e) else math.nan,
                "used": self.used[finger] / self.after[finger] if self.after[finger] else math.nan,
                "cover": float(c.mean()) if len(c) else math.nan, "n": int(len(e)),
                "curved_share": self.curved[finger] / self.after[finger] if self.after[finger] else math.nan}


def true_curvature(truth) -> tuple[float, float]:
    r = np.asarray(truth.contact_radius_m, dtype=float)
    return tuple(1.0 / v if math.isfinite(v) and v > 0 else math.nan for v in r.tolist())


def _signed(est) -> tuple[float, float, float]:
    """(curvature used, 95 % low, high) of a usable estimate (signed as its radius)."""
    kappa = 1.0 / est.radius_m
    half = 1.959963984540054 * float(est.fit.curvature_std_per_m)
    return kappa, kappa - half, kappa + half


def score_recording(path: pathlib.Path) -> dict[str, Score]:
    """Every method offline and the online estimate of one recording, against its truth."""
    from tactile_cli.offline.fit import iter_fits, offline_pad, pad_inputs
    from tactile_cli.recording import decode, read_recording

    rec = read_recording(path)
    info = decode(rec.metadata, rec.path)
    params = info.controller
    m = params.window
    offline = offline_pad(pad_inputs(rec.measurements, params, info.hand, info.layout), params)
    scores = {name: Score() for name in (*METHODS, "online")}
    others = tuple(x for x in METHODS if x != "pad")
    for (it, extra), truth, step in zip(iter_fits(rec.measurements, params, info.hand, info.layout, "pad", others,
                                                  offline), rec.truth, rec.steps):
        if it.obs is None or it.iteration <= m:
            continue
        k_true = true_curvature(truth)
        for name in METHODS:
            fits = it.fits if name == "pad" else extra[name]
            for i in range(2):
                est = fits[i] if fits else None
                if est is not None and est.usable:
                    scores[name].add(i, True, *_signed(est), k_true[i])
                else:
                    scores[name].add(i, False, math.nan, math.nan, math.nan, k_true[i])
        for i, f in enumerate(step.fits):  # the controller's own record (its method's signed curvature)
            if step.use_curvatures:
                scores["online"].add(i, bool(f.used), f.curvature_per_m, f.curvature_low_per_m, f.curvature_high_per_m,
                                     k_true[i])
    return scores


def driver_check(source: pathlib.Path, out_dir: pathlib.Path, lift: bool) -> dict:
    """A twin run's samples in the SDH ROS driver's layout (a ROS 1 bag: the driver's joint
    states at the run's iteration rate with the mimic joint, 30 tactile frames/s on their own
    clock, no metadata), f2 lifting off for 10 samples with ``lift``: ``tactile fit``'s last
    used radius and the median error of its used radii, against the truth of the same samples."""
    from tactile_cli.offline.fit import fit_file
    from tactile_cli.recording import RecordingWriter, read_recording

    from .longrec import driver_recording

    rec = read_recording(source)
    ms = list(rec.measurements)
    if lift:  # f2 off the object for 10 samples in the middle of the run, then on again
        mid = len(ms) // 2
        for k in range(mid, mid + 10):
            ms[k] = dataclasses.replace(ms[k], texels2=np.zeros_like(ms[k].texels2))
    stem = source.stem.replace(".", "_") + ("-lift" if lift else "")  # no dot: the bag writer sets the suffix
    base = out_dir / f"{stem}-samples.mcap"
    keep = {k: v for k, v in rec.metadata.items() if k in ("tactile.format", "tactile.sensor")}  # the pads as written
    with RecordingWriter(base, metadata=keep, force=True) as w:
        for meas in ms:
            w.write_measurement(meas)
    period = float(np.median(np.diff([m.stamp_ns for m in ms]))) * 1e-9
    bag = out_dir / f"{stem}-driver.bag"
    bag.unlink(missing_ok=True)
    bag = driver_recording(base, bag, seconds=len(ms) * period, container="bag", joint_hz=1.0 / period)
    errors = [[], []]
    jp = int(1e9 / (1.0 / period))  # the bag's joint period (ns), as longrec lays the samples out
    truth_of = {}  # iteration -> the source sample whose joints and texels it holds (by its stamp)

    def collect(it):
        j = round((it.stamp_ns - DRIVER_T0_NS) / jp)
        truth_of[it.iteration] = j
        if it.obs is not None and it.fits and 0 <= j < len(rec.truth):
            for i, est in enumerate(it.fits):
                r_true = float(rec.truth[j].contact_radius_m[i])
                if est.usable and math.isfinite(r_true) and r_true > 0:
                    errors[i].append(abs(abs(est.radius_m) - r_true) / r_true)

    report = fit_file(bag, on_iteration=collect)
    out = {"file": bag.name, "lift_off": lift, "method": report.result.method,
           "contact": {"liftoffs": list(report.result.contact.liftoffs), "restarts": report.result.restarts}}
    for i in range(2):
        fit, k = report.result.last_usable(i)
        r_true = float(rec.truth[min(truth_of[k], len(rec.truth) - 1)].contact_radius_m[i]) if k >= 0 else math.nan
        r = fit.radius_m if fit is not None else math.nan
        out[f"f{i + 1}"] = {"radius_m": r, "true_radius_m": r_true, "iteration": k,
                            "rel_error": abs(r - r_true) / r_true if math.isfinite(r) else math.nan,
                            "median_rel_error": float(np.median(errors[i])) if errors[i] else math.nan}
    return out


def _row(label: str, s: Score, p90: bool = False) -> str:
    cells = []
    for i in range(2):
        f = s.figures(i)
        cells.append(f"{_pct(f['median'])} | {_pct(f['p90'])} | {_pct(f['used'], 0)} | {_pct(f['cover'], 0)}")
    return f"| {label} | " + " | ".join(cells) + " |"


def _pct(x: float, digits: int = 1) -> str:
    return "-" if not math.isfinite(x) else f"{100 * x:.{digits}f}"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m benchmarks curvature", description=__doc__.split("\n\n")[0])
    parser.add_argument("--runs", default="curvature-runs", help="folder of the recordings (made where missing)")
    parser.add_argument("--seeds", default="0-4", help="seeds, e.g. 0-4 or 0,2")
    parser.add_argument("--objects", default=",".join(OBJECTS))
    parser.add_argument("--dt-ms", type=float, default=0.5, help="the sdh2 plant's physics step (ms)")
    parser.add_argument("--no-checks", action="store_true", help="skip the ideal and driver-layout checks")
    parser.add_argument("--json", action="store_true", help="one JSON object instead of the tables")
    args = parser.parse_args(argv)
    runs = pathlib.Path(args.runs)
    runs.mkdir(parents=True, exist_ok=True)
    seeds, objects = parse_seeds(args.seeds), [o for o in args.objects.split(",") if o]
    t0 = time.perf_counter()
    table: dict[str, dict[str, Score]] = {}
    for obj in objects:
        for seed in seeds:
            path = simulate(runs / f"sdh2_dt{args.dt_ms:g}_{obj}_s{seed}.mcap", obj, seed, "sdh2", args.dt_ms)
            for name, s in score_recording(path).items():
                table.setdefault(obj, {}).setdefault(name, Score())
                table[obj][name] = table[obj][name].merge(s)
            print(f"scored {path.name} ({time.perf_counter() - t0:.0f} s)", file=sys.stderr)
    checks = {}
    if not args.no_checks:
        ideal = Score()
        for obj in objects:
            for seed in seeds:
                path = simulate(runs / f"ideal_{obj}_s{seed}.mcap", obj, seed, "ideal", None)
                ideal = ideal.merge(score_recording(path)["rolling"])
        checks["ideal_rolling"] = {f"f{i + 1}": ideal.figures(i) for i in range(2)}
        source = runs / f"sdh2_dt{args.dt_ms:g}_circle_s{seeds[0]}.mcap"
        simulate(source, "circle", seeds[0], "sdh2", args.dt_ms)
        checks["driver_layout"] = [driver_check(source, runs, lift) for lift in (False, True)]
    data = {"plant": "sdh2", "dt_ms": args.dt_ms, "seeds": seeds,
            "objects": {obj: {name: {f"f{i + 1}": s.figures(i) for i in range(2)} for name, s in by.items()}
                        for obj, by in table.items()}, "checks": checks}
    if args.json:
        print(json.dumps(data, indent=1, allow_nan=True))
        return 0
    print(f"sdh2 plant at dt {args.dt_ms:g} ms, default protocol, seeds {args.seeds}; per finger: median and p90 of "
          "|k - k_true| / k_true over the iterations after the first window with a used curvature (%), the share of "
          "those iterations with one (used %), the share of the used ones whose 95 % interval holds the truth "
          "(cover %)\n")
    print("| object / estimate | f1 median | f1 p90 | f1 used | f1 cover | f2 median | f2 p90 | f2 used | f2 cover |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|")
    labels = {"pad": "fit default (pad, offline)", "online": "controller online (pad)", "rolling": "rolling (offline)",
              "geometric": "geometric (the paper's)", "hyper": "hyper", "tangent": "tangent"}
    for obj, by in table.items():
        for name in ("pad", "online", "rolling", "geometric", "hyper", "tangent"):
            print(_row(f"{obj}: {labels[name]}", by[name]))
    total = {name: Score() for name in ("pad", "online", "rolling", "geometric", "hyper", "tangent")}
    for by in table.values():
        for name in total:
            total[name] = total[name].merge(by[name])
    for name, s in total.items():
        print(_row(f"all: {labels[name]}", s))
    curved = {obj: by["pad"].figures(0)["curved_share"] for obj, by in table.items()}
    print("\nshare of the scored iterations where the truth is curved (f1): " +
          ", ".join(f"{obj} {_pct(v, 0)} %" for obj, v in curved.items()))
    if checks:
        ideal = checks["ideal_rolling"]
        print(f"\nideal plant, rolling: median {_pct(ideal['f1']['median'])} / {_pct(ideal['f2']['median'])} % "
              f"(f1 / f2; target <= 2 %), used {_pct(ideal['f1']['used'], 0)} / {_pct(ideal['f2']['used'], 0)} %")
        for d in checks["driver_layout"]:
            parts = [f"f{i}: {_pct(d[f'f{i}']['rel_error'])} % off ({d[f'f{i}']['radius_m'] * 1e3:.2f} mm, truth "
                     f"{d[f'f{i}']['true_radius_m'] * 1e3:.2f} mm; median over the run "
                     f"{_pct(d[f'f{i}']['median_rel_error'])} %)" for i in (1, 2)]
            how = "f2 lifting off for 10 samples" if d["lift_off"] else "as recorded"
            print(f"driver layout, {d['method']} ({how})"
                  f": last used radius {', '.join(parts)}; lift-offs {d['contact']['liftoffs']}, windows restarted "
                  f"{d['contact']['restarts']} (target: within 10 %)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
