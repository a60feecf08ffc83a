"""Reports of recordings: the offline fit (``tactile fit``) and Table I (``tactile report``).

Two halves, both fed by :func:`tactile_cli.recording.read_recording` and nothing else:

* :func:`fit_file` replays a recording's joints and texels through the controller's
  perception (:func:`tactile_cli.analysis.fit_recording`), scores every fit method against
  ``/truth`` when the recording has it, and checks the offline circles against the ones the
  controller logged online. :func:`format_fit` prints the result as a table, CSV or JSON.
* :func:`table_rows` streams many recordings (one in memory at a time) into the figures of
  the paper's Table I per object and mode, averaged over runs with a 95 % Student-t
  confidence interval; :func:`format_rows` prints them. :func:`plot_recording` draws the
  paper's Fig. 6 panels of one recording (the only matplotlib user in the package; it is
  imported lazily and drawn on an Agg canvas, never through pyplot).

Units: SI in every record and in JSON/CSV (names carry them: ``_m``, ``_n``, ``_rad``,
``_ms``); mm and degrees only in the human-readable tables and the plots.
"""

from __future__ import annotations

import csv
import io
import json
import math
import pathlib
from dataclasses import dataclass, replace
from typing import Callable, Iterable

import numpy as np

from .analysis import (
    FitResult, evaluate, fit_recording, hand_from_metadata, layout_from_metadata, params_from_metadata, refit,
)
from .params import FIT_METHODS
from .recording import Recording, RecordingError, read_recording

#: Offline and online circles must agree to this (same code, same inputs: measured difference 0).
ONLINE_TOLERANCE = 1e-9


# --------------------------------------------------------------------------- JSON helpers


def clean(value):
    """``value`` with numpy types made plain and non-finite floats made ``None`` (valid JSON)."""
    if isinstance(value, dict):
        return {str(k): clean(v) for k, v in value.items()}
    if isinstance(value, (list, tuple, np.ndarray)):
        return [clean(v) for v in value]
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return float(value) if math.isfinite(value) else None
    return value


def _dumps(value) -> str:
    return json.dumps(clean(value), indent=2, allow_nan=False)


def _fmt(value, spec: str, scale: float = 1.0) -> str:
    return "-" if value is None or not math.isfinite(value) else format(value * scale, spec)


# ------------------------------------------------------------------------------ tactile fit


@dataclass(frozen=True)
class FitReport:
    """An offline fit of one recording and its checks.

    ``truth`` is :func:`analysis.evaluate` of the chosen method and ``methods`` the same for
    every method of :data:`params.FIT_METHODS` (both None without ``/truth``); ``online`` is
    the online/offline comparison of :func:`online_check` (None when the recording has no
    ``/manipulation/step`` or the fit does not use the recording's own method and window).
    """

    recording: Recording
    result: FitResult
    warnings: tuple[str, ...]
    truth: dict | None
    methods: dict | None
    online: dict | None


def fit_file(path, method: str | None = None, window: int | None = None,
             joint_stiffness_nm_per_rad: tuple[float, float] | None = None) -> FitReport:
    """Read a recording and fit it offline; raises RecordingError (one line naming the file).

    ``joint_stiffness_nm_per_rad`` overrides the hand calibration used for the compliance
    compensation (a real hand's recording has none; ``inf`` switches it off).
    """
    rec = read_recording(path, topics="all")
    try:
        layout = layout_from_metadata(rec.metadata)
    except (RecordingError, ValueError) as exc:
        raise RecordingError(f"{rec.path}: {exc}") from None
    recorded = params_from_metadata(rec.metadata)
    params = recorded
    if joint_stiffness_nm_per_rad is not None:
        params = replace(params, joint_stiffness_nm_per_rad=tuple(joint_stiffness_nm_per_rad))
    result = fit_recording(rec.measurements, params, hand_from_metadata(rec.metadata), layout,
                           method=method, window=window)
    warnings = list(rec.warnings)
    truth = methods = online = None
    if rec.truth:
        truth = evaluate(result, rec.truth)
        methods = {m: truth if m == result.method else evaluate(refit(result, m), rec.truth)
                   for m in FIT_METHODS}
    same_settings = (result.method == recorded.fit_method and result.window == recorded.window
                     and params.joint_stiffness_nm_per_rad == recorded.joint_stiffness_nm_per_rad)
    if rec.steps and same_settings:
        online = online_check(rec.steps, result)
        if not online["agree"]:
            diff = max(v for k, v in online.items() if k.startswith("max_abs_diff"))
            warnings.append(f"offline circles differ from the online ones of /manipulation/step (max |difference| "
                            f"{diff:.3g}, {online['flag_mismatches']} flag mismatches, {online['missing']} missing): "
                            "was the recording made by another version of the code?")
    return FitReport(rec, result, tuple(warnings), truth, methods, online)


def online_check(steps, result: FitResult, tol: float = ONLINE_TOLERANCE) -> dict:
    """Compare the circles of ``/manipulation/step`` with the offline ones at the same stamps.

    Every online fit that was computed (``n_points > 0``) is compared: the ok/used flags must
    match and radius, curvature and centre (O) must agree within ``tol``. A run too short
    for stage 2 has nothing to compare (``compared`` 0, ``agree`` true).
    """
    by_stamp = {it.stamp_ns: it for it in result.iterations}
    worst = {"radius_m": 0.0, "curvature_per_m": 0.0, "center_o_m": 0.0}
    compared = flags = missing = 0
    for step in steps:
        for i, online in enumerate(step.fits):
            if online.n_points == 0:  # stage 1, curvatures off or an unusable sample: no fit online
                continue
            it = by_stamp.get(step.stamp_ns)
            if it is None or not it.fits:
                missing += 1
                continue
            fit, r, _ = it.fits[i]
            compared += 1
            if bool(fit.ok) != bool(online.ok) or (r is not None) != bool(online.used):
                flags += 1
                continue
            if fit.ok:
                for key, a, b in (("radius_m", fit.radius_m, online.radius_m),
                                  ("curvature_per_m", fit.curvature_per_m, online.curvature_per_m),
                                  ("center_o_m", fit.center_m, online.center_o_m)):
                    worst[key] = max(worst[key], _max_abs_diff(a, b))
    agree = flags == 0 and missing == 0 and max(worst.values()) <= tol  # vacuously true with no online fit
    return {"compared": compared, "flag_mismatches": flags, "missing": missing,
            **{f"max_abs_diff_{k}": v for k, v in worst.items()}, "tolerance": tol, "agree": agree}


def _max_abs_diff(a, b) -> float:
    a, b = np.atleast_1d(np.asarray(a, dtype=float)), np.atleast_1d(np.asarray(b, dtype=float))
    same = (a == b) | (np.isnan(a) & np.isnan(b))  # inf == inf and nan "==" nan count as equal
    return float(np.max(np.where(same, 0.0, np.abs(a - b)), initial=0.0))


def _fit_entry(finger: int, fit, r, why: str) -> dict:
    radius = abs(r) if r is not None else (fit.radius_m if fit.ok else math.nan)
    return {"finger": finger + 1, "ok": bool(fit.ok), "used": r is not None,
            "radius_m": radius, "curvature_per_m": fit.curvature_per_m,
            "center_o_m": fit.center_m if fit.ok else [math.nan, math.nan],
            "rms_m": fit.rms_m, "curvature_std_per_m": fit.curvature_std_per_m,
            "arc_span_rad": fit.arc_span_rad, "points": fit.n_points,
            "reason": fit.reason if not fit.ok else why}


def iteration_record(it) -> dict:
    """One JSON record of an :class:`analysis.IterationFit` (SI units; None where unknown)."""
    o = it.obs
    nan2, nan22 = [math.nan] * 2, [[math.nan] * 2] * 2
    return {
        "iteration": it.iteration, "stamp_ns": it.stamp_ns, "skipped": it.skipped or None,
        "force_n": o.force_n if o else math.nan,
        "gamma_rad": o.gamma_rad if o else math.nan,
        "gamma_paper_rad": o.gamma_paper_rad if o else math.nan,
        "s_m": o.s_m if o else nan2,
        "p_contact_w": o.p_w if o else nan22,
        "p_mapped_o": o.p_mapped_o if o else nan22,
        "mapping_flagged": bool(o.mapping_flagged) if o else None,
        "fits": [_fit_entry(i, *f) for i, f in enumerate(it.fits)],
    }


def finger_summary(result: FitResult, finger: int) -> dict:
    """``radius_m``, ``curvature_per_m``, ``center_o_m`` and ``points`` of the last usable fit."""
    fit, k = result.last_usable(finger)
    if fit is None:
        last = next((it.obs for it in reversed(result.iterations) if it.obs is not None), None)
        points = len(last.windows[finger]) if last is not None else 0
        return {"finger": finger + 1, "radius_m": None, "curvature_per_m": None,
                "center_o_m": [None, None], "points": points, "fit_iteration": None}
    return {"finger": finger + 1, "radius_m": fit.radius_m, "curvature_per_m": fit.curvature_per_m,
            "center_o_m": fit.center_m, "points": fit.n_points, "fit_iteration": k}


def fit_to_dict(report: FitReport) -> dict:
    """The JSON object of ``tactile fit --format json`` (keys fixed by ``cli.md``)."""
    r = report.result
    out = {"file": str(report.recording.path), "method": r.method, "window": r.window,
           "fingers": [finger_summary(r, i) for i in range(2)],
           "iterations": [iteration_record(it) for it in r.iterations],
           "warnings": list(report.warnings)}
    if report.truth is not None:
        out["truth"] = report.truth
        out["methods"] = report.methods
    if report.online is not None:
        out["online_check"] = report.online
    return clean(out)


def _csv_row(rec: dict) -> dict:
    row = {k: rec[k] for k in ("iteration", "stamp_ns", "skipped", "force_n", "gamma_rad", "gamma_paper_rad")}
    for i in range(2):
        row[f"s{i + 1}_m"] = rec["s_m"][i]
    for key in ("p_contact_w", "p_mapped_o"):
        for i in range(2):
            row[f"{key}{i + 1}_x_m"], row[f"{key}{i + 1}_y_m"] = rec[key][i]
    row["mapping_flagged"] = rec["mapping_flagged"]
    fits = {f["finger"]: f for f in rec["fits"]}
    for i in (1, 2):
        f = fits.get(i, {})
        for key in ("ok", "used", "radius_m", "curvature_per_m", "rms_m", "curvature_std_per_m", "points",
                    "reason"):
            row[f"f{i}_{key}"] = f.get(key)
        row[f"f{i}_center_o_x_m"], row[f"f{i}_center_o_y_m"] = f.get("center_o_m", [None, None])
    return row


def _csv(rows: list[dict]) -> str:
    buf = io.StringIO()
    if rows:
        writer = csv.DictWriter(buf, fieldnames=list(rows[0]), lineterminator="\n")
        writer.writeheader()
        writer.writerows({k: "" if v is None else v for k, v in row.items()} for row in rows)
    return buf.getvalue()


def format_fit_table(report: FitReport) -> str:
    """Human-readable summary: last circles (mm), online check, per-method scores against truth."""
    r = report.result
    usable = sum(it.obs is not None for it in r.iterations)
    lines = [f"{report.recording.path.name}: {len(r.iterations)} iterations ({usable} usable), "
             f"method {r.method}, window m = {r.window}", "",
             "finger  last usable fit  radius [mm]  curvature [1/m]  centre in O [mm]    points"]
    for i in range(2):
        f = finger_summary(r, i)
        if f["radius_m"] is None:
            lines.append(f"{i + 1:6d}  none             {'-':>11}  {'-':>15}  {'-':>16}  {f['points']:8d}")
            continue
        cx, cy = (v * 1e3 for v in f["center_o_m"])
        lines.append(f"{i + 1:6d}  iteration {f['fit_iteration']:<5d}  {_fmt(f['radius_m'], '11.2f', 1e3)}"
                     f"  {_fmt(f['curvature_per_m'], '15.2f')}  {f'({cx:.2f}, {cy:.2f})':>16}  {f['points']:8d}")
    if report.online is not None:
        o = report.online
        diff = max(o[k] for k in o if k.startswith("max_abs_diff"))
        if not o["compared"]:
            lines += ["", "online circles (/manipulation/step): none (the run never reached stage 2)"]
        else:
            verdict = "agree" if o["agree"] else f"DIFFER (flags {o['flag_mismatches']}, missing {o['missing']})"
            lines += ["", f"online circles (/manipulation/step): {o['compared']} fits compared, "
                          f"max |offline - online| = {diff:.3g}, {verdict}"]
    if report.methods:
        t = report.truth
        lines += ["", "against /truth (median |k_fit - k_true| / k_true over the fitted iterations; "
                      "usable = share the controller could use):",
                  "method       curv. err f1  curv. err f2  usable f1  usable f2"]
        for m, ev in report.methods.items():
            c = ev.get("curvature", [{}, {}])
            mark = " *" if m == r.method else "  "
            lines.append(f"{m:<10}{mark}  {_fmt(c[0].get('median_rel_error'), '11.1%')}  "
                         f"{_fmt(c[1].get('median_rel_error'), '12.1%')}  "
                         f"{_fmt(c[0].get('usable_share'), '9.0%')}  {_fmt(c[1].get('usable_share'), '9.0%')}")
        mapped = t.get("mapped_rms_mm", [math.nan, math.nan])
        lines += [f"(* = this fit) mapped-point RMS: f1 {_fmt(mapped[0], '.3f')} mm, f2 {_fmt(mapped[1], '.3f')} mm",
                  f"gamma RMS: rolling estimator {_fmt(t.get('gamma_rms_deg'), '.3f')} deg, "
                  f"paper Eq. (2) {_fmt(t.get('gamma_paper_rms_deg'), '.3f')} deg"]
    return "\n".join(lines)


def format_fit(report: FitReport, fmt: str = "table") -> str:
    """``table``, ``csv`` (one row per iteration) or ``json``."""
    if fmt == "json":
        return _dumps(fit_to_dict(report))
    if fmt == "csv":
        return _csv([_csv_row(clean(iteration_record(it))) for it in report.result.iterations]).rstrip("\n")
    return format_fit_table(report)


# ---------------------------------------------------------------------------- tactile report

#: Table I figures: (key, label, unit, format).
FIGURES = (
    ("mean_force_n", "mean F_k", "N", ".3f"),
    ("force_variance_n2", "variance σ² of F_k", "N²", ".3g"),
    ("iterations", "iterations", "", ".0f"),
    ("sim_ms_per_iteration", "simulated time per iteration", "ms", ".1f"),
    ("compute_ms_per_iteration", "compute time per iteration", "ms", ".2f"),
)
MODES = (True, False, None)
MODE_LABEL = {True: "with curvatures", False: "without curvatures", None: "from tactile frames (no steps)"}


@dataclass(frozen=True)
class ModeSummary:
    """Table I figures of one recording in one mode (``use_curvatures`` None: no controller record)."""

    file: str
    object: str
    use_curvatures: bool | None
    mean_force_n: float
    force_variance_n2: float
    iterations: int
    sim_ms_per_iteration: float
    compute_ms_per_iteration: float


def summarize(rec: Recording) -> tuple[ModeSummary, ...]:
    """Per-mode figures of one recording.

    With ``/manipulation/step``: the steps of the segments with ``use_curvatures`` true and
    false. F_k statistics over the steps with a measured contact line (``d_m`` finite, as
    ``simulate``'s own summary); variance is the population variance; iterations = steps;
    simulated time of a step = stamp of the next step minus its own (the last step gets the
    median), summed per mode and divided by its iterations (E10); compute time = mean
    ``controller_s`` of ``/manipulation/timing`` at the mode's stamps.

    Without steps (e.g. a real-hand recording): one summary of mode None from the tactile
    frames: F_k = mean of both pads' forces over the samples with both pads in contact,
    time per iteration = mean sample period from the stamps, compute time unknown (nan).
    """
    name = rec.metadata.get("tactile.run", {}).get("object") or rec.path.stem
    if not rec.steps:
        return (_frames_summary(rec, name),)
    stamps = np.array([s.stamp_ns for s in rec.steps], dtype=np.int64)
    dt = np.diff(stamps).astype(float)
    dt = np.append(dt, np.median(dt) if len(dt) else math.nan)
    timing = {t.stamp_ns: t.controller_s for t in rec.timing}
    out = []
    for mode in (True, False):
        idx = [i for i, s in enumerate(rec.steps) if bool(s.use_curvatures) is mode]
        if not idx:
            continue
        steps = [rec.steps[i] for i in idx]
        forces = np.array([s.force_n for s in steps if math.isfinite(s.d_m)])
        compute = [timing[s.stamp_ns] for s in steps if s.stamp_ns in timing]
        out.append(ModeSummary(
            file=str(rec.path), object=name, use_curvatures=mode,
            mean_force_n=float(forces.mean()) if len(forces) else math.nan,
            force_variance_n2=float(forces.var()) if len(forces) else math.nan,
            iterations=len(steps), sim_ms_per_iteration=float(dt[idx].sum()) / len(idx) * 1e-6,
            compute_ms_per_iteration=float(np.mean(compute)) * 1e3 if compute else math.nan))
    return tuple(out)


def _frames_summary(rec: Recording, name: str) -> ModeSummary:
    from .pad import pad_contact

    layout = layout_from_metadata(rec.metadata)
    threshold = params_from_metadata(rec.metadata).contact_threshold_n
    forces = []
    for m in rec.measurements:
        c = [pad_contact(t, layout, threshold) for t in (m.texels1, m.texels2)]
        if c[0].in_contact and c[1].in_contact:
            forces.append(0.5 * (c[0].force_n + c[1].force_n))
    forces = np.array(forces)
    stamps = np.array([m.stamp_ns for m in rec.measurements], dtype=float)
    period = float(np.mean(np.diff(stamps))) * 1e-6 if len(stamps) > 1 else math.nan
    return ModeSummary(str(rec.path), name, None, float(forces.mean()) if len(forces) else math.nan,
                       float(forces.var()) if len(forces) else math.nan, len(rec.measurements), period, math.nan)


def recording_files(paths: Iterable) -> tuple[list[pathlib.Path], list[str]]:
    """Files of ``paths``: files as given, folders as their ``*.mcap`` (non-recursive, sorted)."""
    files, warnings = [], []
    for p in map(pathlib.Path, paths):
        if p.is_dir():
            found = sorted(f for f in p.glob("*.mcap") if f.is_file())
            if not found:
                warnings.append(f"{p}: folder has no .mcap files")
            files.extend(found)
        else:
            files.append(p)
    return files, warnings


def stream_summaries(paths: Iterable, on_warning: Callable[[str], None], plots_dir=None,
                     on_progress: Callable[[int, int, pathlib.Path], None] | None = None) -> list[ModeSummary]:
    """Read the recordings one at a time, keeping only their :class:`ModeSummary` rows.

    Unreadable files and recording warnings go to ``on_warning``; with ``plots_dir`` each
    recording's Fig. 6 is written there as ``<stem>.png``. Raises RecordingError when no
    file could be read.
    """
    files, warnings = recording_files(paths)
    for w in warnings:
        on_warning(w)
    out: list[ModeSummary] = []
    read, names = 0, set()
    for n, f in enumerate(files):
        if on_progress is not None:
            on_progress(n, len(files), f)
        try:
            rec = read_recording(f, topics="all")
            summaries = summarize(rec)
        except (RecordingError, ValueError) as exc:
            text = str(exc)
            on_warning(text if text.startswith(str(f)) else f"{f}: {text}")
            continue
        read += 1
        for w in rec.warnings:
            on_warning(f"{f}: {w}")
        if not rec.steps:
            on_warning(f"{f}: no /manipulation/step (not made by simulate): force statistics from the "
                       "tactile frames, mode null")
        out.extend(summaries)
        if plots_dir is not None:
            stem, i = f.stem, 1
            while stem in names:
                i += 1
                stem = f"{f.stem}-{i}"
            names.add(stem)
            plot_recording(rec, pathlib.Path(plots_dir) / f"{stem}.png")
        del rec
    if not read:
        raise RecordingError(f"no readable recording among {len(files)} file(s)"
                             + (f" ({', '.join(map(str, files[:3]))}{', ...' if len(files) > 3 else ''})"
                                if files else ""))
    return out


def _mean_ci(values: list[float]) -> tuple[float, list[float] | None]:
    """Mean and 95 % Student-t confidence interval [low, high] (None for fewer than 2 runs)."""
    v = np.array([x for x in values if math.isfinite(x)], dtype=float)
    if not len(v):
        return math.nan, None
    mean = float(v.mean())
    if len(v) < 2:
        return mean, None
    from scipy.stats import t

    half = float(t.ppf(0.975, len(v) - 1) * v.std(ddof=1) / math.sqrt(len(v)))
    return mean, [mean - half, mean + half]


def aggregate(summaries: Iterable[ModeSummary]) -> list[dict]:
    """One row per object and mode (objects in first-seen order): means, CIs and run counts.

    Each row also holds ``force_variance_ratio``: the object's mean variance with curvatures
    over its mean variance without (the paper's claim: 0.1-0.3), None when a mode is missing.
    """
    groups: dict[tuple, list[ModeSummary]] = {}
    for s in summaries:
        groups.setdefault((s.object, s.use_curvatures), []).append(s)
    objects = list(dict.fromkeys(obj for obj, _ in groups))
    rows = []
    for obj in objects:
        obj_rows = []
        for mode in MODES:
            runs = groups.get((obj, mode))
            if not runs:
                continue
            row = {"object": obj, "use_curvatures": mode, "runs": len(runs)}
            for key, *_ in FIGURES:
                row[key], row[f"{key}_ci95"] = _mean_ci([getattr(s, key) for s in runs])
            if row["runs"] == 1 or float(row["iterations"]).is_integer():
                row["iterations"] = int(row["iterations"])
            row["files"] = [s.file for s in runs]
            obj_rows.append(row)
        ratio = _ratio(obj_rows)
        for row in obj_rows:
            row["force_variance_ratio"] = ratio
        rows.extend(obj_rows)
    return [clean(r) for r in rows]


def _ratio(rows: list[dict]) -> float:
    var = {r["use_curvatures"]: r["force_variance_n2"] for r in rows}
    w, wo = var.get(True), var.get(False)
    if w is None or wo is None or not (math.isfinite(w) and math.isfinite(wo)) or wo <= 0:
        return math.nan
    return w / wo


def table_rows(paths: Iterable, on_warning: Callable[[str], None], plots_dir=None, on_progress=None) -> list[dict]:
    """Stream the recordings and aggregate them into Table I rows (see :func:`aggregate`)."""
    return aggregate(stream_summaries(paths, on_warning, plots_dir, on_progress))


def _cell(row: dict | None, key: str, spec: str) -> str:
    if row is None or row.get(key) is None:
        return "-"
    text = format(row[key], spec)
    ci = row.get(f"{key}_ci95")
    if ci:
        text += f" ± {format((ci[1] - ci[0]) / 2, spec)}"
    return text


def format_markdown(rows: list[dict]) -> str:
    """The paper's Table I: one column per object, figures per mode as rows."""
    objects = list(dict.fromkeys(r["object"] for r in rows))
    cell = {(r["object"], r["use_curvatures"]): r for r in rows}
    lines = ["| | " + " | ".join(objects) + " |", "|---|" + "---:|" * len(objects)]
    for mode in MODES:
        if not any((o, mode) in cell for o in objects):
            continue
        for key, label, unit, spec in FIGURES:
            name = f"{label} {MODE_LABEL[mode]}" + (f" [{unit}]" if unit else "")
            lines.append(f"| {name} | " + " | ".join(_cell(cell.get((o, mode)), key, spec) for o in objects) + " |")
    ratio = {r["object"]: r.get("force_variance_ratio") for r in rows}
    lines.append("| variance ratio with / without | "
                 + " | ".join("-" if ratio[o] is None else f"{ratio[o]:.2f}" for o in objects) + " |")
    runs = {o: "/".join(str(cell[(o, m)]["runs"]) for m in MODES if (o, m) in cell) for o in objects}
    lines.append("| runs | " + " | ".join(runs[o] for o in objects) + " |")
    lines += ["", "Means over runs; ± = half-width of the 95 % Student-t confidence interval (2 runs or more). "
                  "Variance: population variance of F_k within a run. Paper (real SDH2): variance ratio 0.10-0.30."]
    return "\n".join(lines)


def format_rows(rows: list[dict], fmt: str = "markdown") -> str:
    """``markdown`` (Table I), ``csv`` (one line per row, CIs as ``_ci95_low/_high``) or ``json``."""
    if fmt == "json":
        return _dumps(rows)
    if fmt == "csv":
        flat = []
        for r in rows:
            out = {}
            for k, v in r.items():
                if k.endswith("_ci95"):
                    out[f"{k}_low"], out[f"{k}_high"] = v if v else (None, None)
                elif k == "files":
                    out[k] = ";".join(v)
                else:
                    out[k] = v
            flat.append(out)
        return _csv(flat).rstrip("\n")
    return format_markdown(rows)


# --------------------------------------------------------------------------------- plots

_FINGER_COLOURS = ("tab:blue", "tab:orange")


def plot_recording(rec: Recording, path) -> pathlib.Path:
    """Fig. 6 of the paper for one recording, as a PNG at ``path``.

    Panels: orientation gamma_k (estimated, true from ``/truth/object_pose`` relative to the
    first sample, target gamma_d); contact force F_k with F_d (``controller.force_target_n``)
    and a dashed line where the curvatures stop being used; contact points P_i in W; mapped
    points P_i^o in O with the last circles C_i^o the controller used (zoomed to the points,
    like the paper's insets). Shaded: the iterations with local curvatures.
    """
    from matplotlib.figure import Figure  # Agg canvas, no pyplot state
    from matplotlib.patches import Circle

    path = pathlib.Path(path)
    steps = rec.steps
    name = rec.metadata.get("tactile.run", {}).get("object") or rec.path.stem
    fig = Figure(figsize=(13, 7.6))
    grid = fig.add_gridspec(2, 4, height_ratios=(1.0, 1.0), left=0.06, right=0.985, bottom=0.07, top=0.91,
                            wspace=0.38, hspace=0.3)
    ax_g, ax_f = fig.add_subplot(grid[0, :2]), fig.add_subplot(grid[0, 2:])
    ax_w = [fig.add_subplot(grid[1, i]) for i in (0, 1)]
    ax_o = [fig.add_subplot(grid[1, i]) for i in (2, 3)]
    fig.suptitle(f"{name} ({rec.path.name})", fontsize=13)
    if not steps:
        for ax in (ax_g, ax_f, *ax_w, *ax_o):
            ax.text(0.5, 0.5, "no /manipulation/step", ha="center", va="center", transform=ax.transAxes)
        fig.savefig(path, dpi=100)
        return path

    k = np.array([s.iteration for s in steps])
    mode = np.array([bool(s.use_curvatures) for s in steps])
    stop = next((s.iteration for a, s in zip(steps, steps[1:]) if a.use_curvatures and not s.use_curvatures), None)

    ax_g.plot(k, np.degrees([s.gamma_rad for s in steps]), color="tab:blue", lw=1.6, label=r"estimated $\gamma_k$")
    if rec.truth:
        th0 = rec.truth[0].object_pose[2]
        true_by_stamp = {t.stamp_ns: t.object_pose[2] - th0 for t in rec.truth}
        g_true = np.array([true_by_stamp.get(s.stamp_ns, math.nan) for s in steps])
        ax_g.plot(k, np.degrees(g_true), color="black", lw=1, alpha=0.75, label=r"true $\gamma$ (simulation)")
    ax_g.step(k, np.degrees([s.gamma_target_rad for s in steps]), where="post", color="tab:red", ls=":", lw=1.5,
              label=r"target $\gamma_d$")
    ax_g.set(xlabel="iteration k", ylabel=r"orientation $\gamma$ [deg]")

    ax_f.plot(k, [s.force_n for s in steps], color="tab:green", lw=1.2, label=r"$F_k$")
    f_d = params_from_metadata(rec.metadata).force_target_n
    ax_f.axhline(f_d, color="gray", ls="--", lw=1, label=rf"$F_d$ = {f_d:g} N")
    ax_f.set(xlabel="iteration k", ylabel="contact force F [N]")
    for ax in (ax_g, ax_f):
        for n, (a, b) in enumerate(_runs(k, mode)):
            ax.axvspan(a, b, color="tab:purple", alpha=0.08, lw=0, label=None if n else "with curvatures")
        if stop is not None:
            ax.axvline(stop, color="k", ls="--", lw=1, label="curvatures off")
        ax.set_xlim(k[0], k[-1])
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="lower left", bbox_to_anchor=(0.0, 1.0), ncol=5, frameon=False,
                  handlelength=1.6, columnspacing=1.0)

    p_w = np.array([s.p_contact_w for s in steps]) * 1e3
    p_o = np.array([s.p_mapped_o for s in steps]) * 1e3
    for i in range(2):
        for m, label, style in ((True, "with curvatures", dict(marker="o", s=12, alpha=0.85)),
                                (False, "without", dict(marker="x", s=14, alpha=0.55))):
            sel = mode == m
            if sel.any():
                ax_w[i].scatter(p_w[sel, i, 0], p_w[sel, i, 1], color=_FINGER_COLOURS[i], label=label, **style)
                ax_o[i].scatter(p_o[sel, i, 0], p_o[sel, i, 1], color=_FINGER_COLOURS[i], label=label, **style)
        ax_w[i].set(title=rf"f{i + 1}: contact points $P_{i + 1}$ in W", xlabel="x [mm]", ylabel="y [mm]")
        ax_o[i].set(title=rf"f{i + 1}: mapped points $P_{i + 1}^o$ in O", xlabel="x [mm]", ylabel="y [mm]")
        _zoom(ax_w[i], p_w[:, i])
        _zoom(ax_o[i], p_o[:, i])
        last = next((s.fits[i] for s in reversed(steps) if s.fits[i].used), None)
        if last is not None and np.all(np.isfinite(last.center_o_m)):
            c = np.asarray(last.center_o_m) * 1e3
            ax_o[i].add_patch(Circle(c, last.radius_m * 1e3, fill=False, color="k", lw=1.2,
                                     label=rf"last $C_{i + 1}^o$, r = {last.radius_m * 1e3:.1f} mm"))
        else:
            ax_o[i].text(0.03, 0.03, "no usable circle fit", transform=ax_o[i].transAxes, fontsize=8)
        for ax in (ax_w[i], ax_o[i]):
            ax.set_aspect("equal", adjustable="box")
            ax.grid(alpha=0.3)
            ax.legend(fontsize=7, loc="upper left")
    fig.savefig(path, dpi=100)
    return path


def _runs(k: np.ndarray, mask: np.ndarray):
    """(first, last) iteration of each run of consecutive True in ``mask``."""
    edges = np.flatnonzero(np.diff(np.concatenate([[0], mask.astype(int), [0]])))
    return [(k[a], k[b - 1]) for a, b in zip(edges[::2], edges[1::2])]


def _zoom(ax, pts: np.ndarray, min_span_mm: float = 2.0) -> None:
    """Limit an axis to the points (the paper's zoomed regions), at least ``min_span_mm`` wide."""
    pts = pts[np.all(np.isfinite(pts), axis=1)]
    if not len(pts):
        return
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    mid, half = (lo + hi) / 2, max(float((hi - lo).max()) / 2 * 1.25, min_span_mm / 2)
    ax.set_xlim(mid[0] - half, mid[0] + half)
    ax.set_ylim(mid[1] - half, mid[1] + half)
