"""Benchmark: the local curvature against the simulation's truth, on the converged sdh2 twin.

``python -m benchmarks curvature [--runs DIR] [--seeds 0-4] [--dt-ms DT] [--objects ...]
[--profiles sdh2,ideal] [--json] [--save FILE]``

Simulates (or reuses, in ``DIR``) the default protocol on the ``sdh2`` plant at the physics
step ``--dt-ms`` (default: the profile's own default step) and on the ``ideal`` plant (its
default step), for each object and seed, and scores every iteration after the first window
(``k > m``) whose measurement was usable, per profile, object and finger:

* **median / p90**: median and 90th percentile of ``|k - k_true| / k_true`` over the
  iterations with a *used* curvature where the truth is curved;
* **used**: the share of those iterations with a used curvature (``curved``: the share of them
  where the truth is curved, the most a fit that refuses flat faces can use);
* **cover**: the share of the used curvatures whose 95 % interval holds the truth;
* **returned**: the share of the scored iterations where the method returned a curvature at
  all (used or refused by the usability rule), and the median error of those curvatures
  (``raw median``: what a refused free fit would have given);
* the orientation: RMS error of the rolling estimator's gamma (the one every method shares)
  and of the paper's Eq. (2), over every usable iteration, against the truth's turn since
  the first sample;

for ``tactile fit``'s default method (offline ``pad``: every frame, past and future), the
controller's online estimate (the curvatures its step messages recorded), and the other
methods offline (``rolling``, the paper's free regression ``geometric``, ``hyper``,
``tangent``; a circle the usability rule refuses has its reason, and counts in ``returned``).
Then two checks: the ``ideal`` plant's ``rolling`` median within 2 %; and recordings in the
SDH ROS driver's layout (a ROS 1 bag of a twin run's samples at the driver's 5 Hz joint
rate with 30 frames/s, once as recorded and once with f2 lifting off for 2 s) still read,
the last used radius within 10 % of the truth. The scoring reads ``/truth`` only here.

``--save FILE`` writes the JSON document (what ``--json`` prints) to FILE as well;
:func:`load` reads it back and :func:`markdown_table`, :func:`gamma_table` format it.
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

from benchmarks import common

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
    returned: list = dataclasses.field(default_factory=lambda: [0, 0])  # a curvature returned, used or refused
    raw: list = dataclasses.field(default_factory=lambda: [[], []])  # errors of every returned curvature

    def add(self, finger: int, used: bool, kappa: float, low: float, high: float, k_true: float,
            raw_kappa: float = math.nan) -> None:
        self.after[finger] += 1
        self.curved[finger] += math.isfinite(k_true) and k_true > 0
        if math.isfinite(raw_kappa):
            self.returned[finger] += 1
            if math.isfinite(k_true) and k_true > 0:
                self.raw[finger].append(abs(raw_kappa - k_true) / k_true)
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
                     [a + b for a, b in zip(self.curved, other.curved)],
                     [a + b for a, b in zip(self.returned, other.returned)],
                     [a + b for a, b in zip(self.raw, other.raw)])

    def figures(self, finger: int) -> dict:
        e, c = np.array(self.errors[finger]), np.array(self.covered[finger])
        return {"median": float(np.median(e)) if len(e) else math.nan,
                "p90": float(np.percentile(e, 90)) if len(e) else math.nan,
                "used": self.used[finger] / self.after[finger] if self.after[finger] else math.nan,
                "cover": float(c.mean()) if len(c) else math.nan, "n": int(len(e)),
                "curved_share": self.curved[finger] / self.after[finger] if self.after[finger] else math.nan,
                "returned": self.returned[finger] / self.after[finger] if self.after[finger] else math.nan,
                "raw_median": float(np.median(self.raw[finger])) if self.raw[finger] else math.nan,
                "scored": self.after[finger]}


@dataclasses.dataclass
class Orientation:
    """Squared errors of the two orientation estimates (rolling, Eq. (2)) against the truth."""

    rolling: float = 0.0
    paper: float = 0.0
    n: int = 0

    def merge(self, other: "Orientation") -> "Orientation":
        return Orientation(self.rolling + other.rolling, self.paper + other.paper, self.n + other.n)

    def figures(self) -> dict:
        rms = (lambda total: math.degrees(math.sqrt(total / self.n)) if self.n else math.nan)
        return {"rolling_rms_deg": rms(self.rolling), "paper_rms_deg": rms(self.paper), "iterations": self.n}


def true_curvature(truth) -> tuple[float, float]:
    r = np.asarray(truth.contact_radius_m, dtype=float)
    return tuple(1.0 / v if math.isfinite(v) and v > 0 else math.nan for v in r.tolist())


def _signed(est) -> tuple[float, float, float]:
    """(curvature used, 95 % low, high) of a usable estimate (signed as its radius)."""
    kappa = 1.0 / est.radius_m
    half = 1.959963984540054 * float(est.fit.curvature_std_per_m)
    return kappa, kappa - half, kappa + half


def score_recording(path: pathlib.Path) -> dict:
    """Every method offline and the online estimate of one recording, against its truth
    (a :class:`Score` each), and its orientation estimates (``"gamma"``: :class:`Orientation`)."""
    from tactile_cli.offline.fit import iter_fits, offline_pad, pad_inputs
    from tactile_cli.recording import decode, read_recording

    rec = read_recording(path)
    info = decode(rec.metadata, rec.path)
    params = info.controller
    m = params.window
    offline = offline_pad(pad_inputs(rec.measurements, params, info.hand, info.layout), params)
    scores = {name: Score() for name in (*METHODS, "online")}
    gamma = Orientation()
    theta0 = None
    others = tuple(x for x in METHODS if x != "pad")
    for (it, extra), truth, step in zip(iter_fits(rec.measurements, params, info.hand, info.layout, "pad", others,
                                                  offline), rec.truth, rec.steps):
        if theta0 is None:
            theta0 = float(truth.object_pose[2])
        if it.obs is not None:  # as tactile fit's evaluation: the turn since the first sample
            turn = float(truth.object_pose[2]) - theta0
            gamma = gamma.merge(Orientation((it.obs.gamma_rad - turn) ** 2, (it.obs.gamma_paper_rad - turn) ** 2, 1))
        if it.obs is None or it.iteration <= m:
            continue
        k_true = true_curvature(truth)
        for name in METHODS:
            fits = it.fits if name == "pad" else extra[name]
            for i in range(2):
                est = fits[i] if fits else None
                raw = _raw(est)
                if est is not None and est.usable:
                    scores[name].add(i, True, *_signed(est), k_true[i], raw)
                else:
                    scores[name].add(i, False, math.nan, math.nan, math.nan, k_true[i], raw)
        for i, f in enumerate(step.fits):  # the controller's own record (its method's signed curvature)
            if step.use_curvatures:
                scores["online"].add(i, bool(f.used), f.curvature_per_m, f.curvature_low_per_m, f.curvature_high_per_m,
                                     k_true[i], f.curvature_per_m if f.ok else math.nan)
    scores["gamma"] = gamma
    return scores


def _raw(est) -> float:
    """The curvature a fit returned, used or not (NaN when it returned none): the usable
    radius's, else the fit's own (as ``tactile fit``'s evaluation)."""
    if est is None or not est.fit.ok:
        return math.nan
    if est.usable:
        return 1.0 / est.radius_m
    k = float(est.fit.curvature_per_m)
    return k if math.isfinite(k) else math.nan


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


LABELS = {"pad": "pad (`fit`'s default, offline)", "online": "controller online", "rolling": "rolling (offline)",
          "geometric": "geometric (the paper's)", "hyper": "hyper", "tangent": "tangent"}
ROWS = ("pad", "online", "rolling", "geometric", "hyper", "tangent")


#: fewer used curvatures than this: the tables give their number instead of their error and cover
MIN_FITS = 20


def _row(label: str, f: dict) -> str:
    cells = []
    for i in (1, 2):
        x = f[f"f{i}"]
        if x["n"] < MIN_FITS:
            cells.append(f"({x['n']}) | - | {_pct(x['used'], 0)} | -")
            continue
        cells.append(f"{_pct(x['median'])} | {_pct(x['p90'])} | {_pct(x['used'], 0)} | {_pct(x['cover'], 0)}")
    return f"| {label} | " + " | ".join(cells) + " |"


def _pct(x: float, digits: int = 1) -> str:
    return "-" if x is None or not math.isfinite(x) else f"{100 * x:.{digits}f}"


def load(path) -> dict:
    """A document saved with ``--save``."""
    with open(path, encoding="utf-8") as f:
        return json.load(f)


def markdown_table(doc: dict, profile: str, objects=None) -> str:
    """Per object and estimate: per finger the median and p90 relative error of the used
    curvatures (%), the share of iterations with a used one, and their 95 % coverage (with
    fewer than :data:`MIN_FITS` used curvatures, their number in brackets instead)."""
    by_object = doc["profiles"][profile]["objects"]
    lines = ["| object / estimate | f1 median | f1 p90 | f1 used | f1 cover | f2 median | f2 p90 | f2 used | f2 cover |",
             "|---|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for obj in (list(by_object) if objects is None else list(objects)) + ["all"]:
        figures = doc["profiles"][profile]["all"] if obj == "all" else by_object[obj]
        for name in ROWS:
            label = LABELS[name]
            if name == "online":
                label += f" ({doc['profiles'][profile]['default_method']})"
            lines.append(_row(f"{obj}: {label}", figures[name]))
    return "\n".join(lines)


def seeds_table(docs: dict, profile: str, rows=ROWS) -> str:
    """The all-objects figures of several documents side by side (``docs``: label -> document,
    e.g. the default seeds and held-out ones): per estimate, the median error and the shares
    used and covered, f1 / f2."""
    labels = list(docs)
    head = "| estimate |" + "".join(f" {lab}: median error | {lab}: used | {lab}: 95 % cover |" for lab in labels)
    lines = [head, "|---|" + "---:|---:|---:|" * len(labels)]
    for name in rows:
        cells = []
        for lab in labels:
            f = docs[lab]["profiles"][profile]["all"][name]
            def pair(key, digits):
                return " / ".join(f"({f[k]['n']})" if key != "used" and f[k]["n"] < MIN_FITS else
                                  _pct(f[k][key], digits) for k in ("f1", "f2"))
            cells.append(f" {pair('median', 1)} % | {pair('used', 0)} % | {pair('cover', 0)} % |")
        label = LABELS[name] + (f" ({docs[labels[0]]['profiles'][profile]['default_method']})" if name == "online" else "")
        lines.append(f"| {label} |" + "".join(cells))
    return "\n".join(lines)


def refusal_table(doc: dict, profiles=("sdh2", "ideal"), methods=("geometric", "hyper", "tangent", "rolling")) -> str:
    """Per profile and method (all objects, both fingers): the share of the scored iterations
    whose curvature was used, refused without a circle (the short-arc tests, or no fit) and
    refused by the usability rule (a circle whose own figures do not determine its radius),
    and the median error of every circle returned, used or not."""
    lines = ["| profile | method | used | refused: no circle | refused: by the usability rule | error of the circles "
             "returned (median, f1 / f2) |", "|---|---|---:|---:|---:|---:|"]
    for profile in profiles:
        if profile not in doc["profiles"]:
            continue
        for name in methods:
            f = doc["profiles"][profile]["all"][name]
            scored = sum(f[k]["scored"] for k in ("f1", "f2"))
            returned = sum(f[k]["returned"] * f[k]["scored"] for k in ("f1", "f2")) / scored
            used = sum(f[k]["used"] * f[k]["scored"] for k in ("f1", "f2")) / scored
            raw = " / ".join(_pct(f[k]["raw_median"], 0) for k in ("f1", "f2"))
            lines.append(f"| `{profile}` | {LABELS[name]} | {_pct(used, 0)} % | {_pct(1 - returned, 0)} % "
                         f"| {_pct(returned - used, 0)} % | {raw} % |")
    return "\n".join(lines)


def gamma_table(doc: dict, profiles=("sdh2", "ideal")) -> str:
    """Per object: the RMS error of the rolling estimator's and of Eq. (2)'s gamma, per profile."""
    head = "| object |" + "".join(f" `{p}` rolling | `{p}` Eq. (2) |" for p in profiles if p in doc["profiles"])
    lines = [head, "|---|" + "---:|---:|" * sum(p in doc["profiles"] for p in profiles)]
    objects = list(doc["profiles"][profiles[0]]["gamma"])
    for obj in objects:
        cells = []
        for p in profiles:
            if p in doc["profiles"]:
                g = doc["profiles"][p]["gamma"][obj]
                cells.append(f" {g['rolling_rms_deg']:.2f} deg | {g['paper_rms_deg']:.1f} deg |")
        lines.append(f"| {obj} |" + "".join(cells))
    return "\n".join(lines)


def _score_profile(profile: str, objects, seeds, runs: pathlib.Path, dt_ms, t0: float) -> dict:
    table: dict[str, dict] = {}
    gamma: dict[str, Orientation] = {}
    for obj in objects:
        for seed in seeds:
            name = f"sdh2_dt{dt_ms:g}_{obj}_s{seed}.mcap" if profile == "sdh2" else f"{profile}_{obj}_s{seed}.mcap"
            path = simulate(runs / name, obj, seed, profile, dt_ms if profile == "sdh2" else None)
            scores = score_recording(path)
            gamma[obj] = gamma.get(obj, Orientation()).merge(scores.pop("gamma"))
            for key, sc in scores.items():
                table.setdefault(obj, {}).setdefault(key, Score())
                table[obj][key] = table[obj][key].merge(sc)
            print(f"scored {path.name} ({time.perf_counter() - t0:.0f} s)", file=sys.stderr)
    total = {key: Score() for key in ROWS}
    for by in table.values():
        for key in total:
            total[key] = total[key].merge(by[key])
    return {"default_method": _default_method(runs, profile, objects[0], seeds[0], dt_ms),
            "objects": {obj: {key: {f"f{i + 1}": sc.figures(i) for i in range(2)} for key, sc in by.items()}
                        for obj, by in table.items()},
            "all": {key: {f"f{i + 1}": sc.figures(i) for i in range(2)} for key, sc in total.items()},
            "gamma": {obj: g.figures() for obj, g in gamma.items()},
            "curved_share": {obj: by["pad"].figures(0)["curved_share"] for obj, by in table.items()}}


def _default_method(runs: pathlib.Path, profile: str, obj: str, seed: int, dt_ms) -> str:
    """The curvature estimate the controller used in a run of this profile (its recorded parameter)."""
    from tactile_cli.recording import decode, read_recording

    name = f"sdh2_dt{dt_ms:g}_{obj}_s{seed}.mcap" if profile == "sdh2" else f"{profile}_{obj}_s{seed}.mcap"
    rec = read_recording(runs / name)
    return decode(rec.metadata, rec.path).controller.method


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m benchmarks curvature", description=__doc__.split("\n\n")[0])
    parser.add_argument("--runs", default="curvature-runs", help="folder of the recordings (made where missing)")
    parser.add_argument("--seeds", default="0-4", help="seeds, e.g. 0-4 or 0,2")
    parser.add_argument("--objects", default=",".join(OBJECTS))
    parser.add_argument("--profiles", default="sdh2,ideal", help="plant profiles to score every method on")
    parser.add_argument("--dt-ms", type=float, default=None,
                        help="the sdh2 plant's physics step (ms; default: the profile's default step)")
    parser.add_argument("--no-checks", action="store_true", help="skip the ideal and driver-layout checks")
    parser.add_argument("--json", action="store_true", help="one JSON object instead of the tables")
    parser.add_argument("--save", default=None, help="also write the JSON document to this file")
    args = parser.parse_args(argv)
    from tactile_cli.plant.profiles import PROFILES

    if args.dt_ms is None:
        args.dt_ms = PROFILES["sdh2"].defaults()[0].dt_s * 1e3
    steps = {p: (args.dt_ms if p == "sdh2" else PROFILES[p].defaults()[0].dt_s * 1e3) for p in PROFILES}
    runs = pathlib.Path(args.runs)
    runs.mkdir(parents=True, exist_ok=True)
    seeds, objects = parse_seeds(args.seeds), [o for o in args.objects.split(",") if o]
    profiles = [p for p in args.profiles.split(",") if p]
    t0 = time.perf_counter()
    scored = {p: _score_profile(p, objects, seeds, runs, args.dt_ms, t0) for p in profiles}
    checks = {}
    if not args.no_checks:
        if "ideal" in scored:
            checks["ideal_rolling"] = scored["ideal"]["all"]["rolling"]
        else:
            ideal = Score()
            for obj in objects:
                for seed in seeds:
                    path = simulate(runs / f"ideal_{obj}_s{seed}.mcap", obj, seed, "ideal", None)
                    ideal = ideal.merge(score_recording(path)["rolling"])
            checks["ideal_rolling"] = {f"f{i + 1}": ideal.figures(i) for i in range(2)}
        source = runs / f"sdh2_dt{args.dt_ms:g}_circle_s{seeds[0]}.mcap"
        simulate(source, "circle", seeds[0], "sdh2", args.dt_ms)
        checks["driver_layout"] = [driver_check(source, runs, lift) for lift in (False, True)]
    data = {"dt_ms": args.dt_ms, "profile_dt_ms": {p: steps[p] for p in profiles}, "seeds": seeds, "objects": objects, "profiles": scored, "checks": checks}
    if common.emit_json(json.dumps(data, indent=1, allow_nan=True), args.save, args.json):
        return 0
    for profile in profiles:
        step = f"at dt {args.dt_ms:g} ms" if profile == "sdh2" else "at its default step"
        print(f"{profile} plant {step}, default protocol, seeds {args.seeds}; per finger: median and p90 of "
              "|k - k_true| / k_true over the iterations after the first window with a used curvature (%), the share "
              "of those iterations with one (used %), the share of the used ones whose 95 % interval holds the truth "
              "(cover %)\n")
        print(markdown_table(data, profile))
        print("\nshare of the scored iterations where the truth is curved (f1): " +
              ", ".join(f"{obj} {_pct(v, 0)} %" for obj, v in scored[profile]["curved_share"].items()) + "\n")
    print(refusal_table(data, profiles) + "\n")
    print(gamma_table(data, profiles))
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
