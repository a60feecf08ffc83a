"""``tactile report``: the paper's Table I of many recordings, as data and as text.

:func:`~tactile_cli.views.table1_read.stream_summaries` reads recordings one at a time, each
streamed (memory grows neither with their number nor with their length), keeping only each
one's :class:`ModeSummary` rows; :func:`aggregate` groups them into Table I rows per object,
the run parameters that differ between its runs, and mode, averaged over runs with a 95 %
confidence interval; :func:`format_rows` renders the rows (data) as Markdown, CSV or JSON.
The JSON keys are fixed (the README's command-line contract): ``object``,
``use_curvatures``, ``mean_force_n``, ``force_variance_n2``, ``iterations``,
``sim_ms_per_iteration``, ``compute_ms_per_iteration``.
"""

from __future__ import annotations

import math
from typing import Iterable

import numpy as np

from .formats import clean, csv_text, dumps
from .table1_read import ModeSummary, recording_files, stream_summaries, summarize, summarize_streams

__all__ = ["ModeSummary", "aggregate", "format_rows", "recording_files", "stream_summaries", "summarize",
           "summarize_streams", "table_rows"]

FIGURES = (
    ("mean_force_n", "mean F_k", "N", ".3f"),
    ("force_variance_n2", "variance σ² of F_k", "N²", ".3g"),
    ("iterations", "iterations", "", ".0f"),
    ("sim_ms_per_iteration", "simulated time per iteration", "ms", ".1f"),
    ("compute_ms_per_iteration", "compute time per iteration (median)", "ms", ".2f"),
)
#: how the time per iteration is labelled by what it measured (``time_basis`` of the rows)
TIME_LABELS = {"simulated": "simulated time per iteration", "measured": "measured time per iteration"}
MODES = (True, False, None)
#: the note of a table that compares the two halves of one run (rows ``order_confounded``)
ORDER_NOTE = ("Halves of one run: the modes here are compared within each run (as Table I does), and a run's "
              "halves differ by more than the mode: their order (the first half starts from the grasp and holds its "
              "transient, the second from a settled grasp), and the object need not turn equally fast in both. "
              "`tactile experiment claim` compares the modes on equal terms (paired runs, matched turning speed, "
              "both orders).")
#: the footnote of a table whose rows carry ``force_variance_ratio_ci95`` (:mod:`tactile_cli.sweep.report`)
RATIO_CI_NOTE = ("Variance ratio CI: percentile bootstrap of mean σ² with / mean σ² without over the runs "
                 "(both modes of a run resampled together; 5 runs or more).")
MODE_LABEL = {True: "with curvatures", False: "without curvatures", None: "over the whole recording (no phases)"}


#: figures that are positive and spread over orders of magnitude: their interval is log-normal
LOG_NORMAL = ("force_variance_n2", "compute_ms_per_iteration")
CI_NOTE = ("95 % confidence intervals over the runs (2 runs or more): ± = half-width of the Student-t interval; "
           "[low - high] for the variance and the compute time, whose interval is that of the mean of a "
           "log-normal sample (Cox's method), never below 0. Compute time: the median over a run's iterations of "
           "the controller's wall-clock time (a process suspended during an iteration does not move it).")


def _mean_ci(values: list[float], log_normal: bool = False) -> tuple[float, list[float] | None]:
    """Mean and 95 % confidence interval [low, high] of the mean (None for fewer than 2 runs).

    Student-t; with ``log_normal`` (a positive quantity) Cox's interval of the mean of a
    log-normal sample, ``exp(ybar + s^2/2 +- t sqrt(s^2/n + s^4/(2 (n - 1))))`` of the logs
    ``y``, which cannot go below 0 (a value of 0: the Student-t interval cut at 0).
    """
    v = np.array([x for x in values if math.isfinite(x)], dtype=float)
    if not len(v):
        return math.nan, None
    mean = float(v.mean())
    if len(v) < 2:
        return mean, None
    from scipy.stats import t

    q = float(t.ppf(0.975, len(v) - 1))
    if log_normal and np.all(v > 0):
        y = np.log(v)
        s2 = float(y.var(ddof=1))
        centre = float(y.mean()) + s2 / 2
        half = q * math.sqrt(s2 / len(v) + s2 ** 2 / (2 * (len(v) - 1)))
        return mean, [math.exp(centre - half), math.exp(centre + half)]
    half = q * float(v.std(ddof=1)) / math.sqrt(len(v))
    low = mean - half
    return mean, [max(low, 0.0) if log_normal else low, mean + half]


def _varying(runs: list[ModeSummary]) -> set[str]:
    """The parameters that take more than one value among runs (of those that have parameters)."""
    keys = {k for s in runs for k in s.parameters}
    with_params = [s for s in runs if s.parameters]
    return {k for k in keys if len({s.parameters.get(k) for s in with_params}) > 1}


def distinguishing(cells: list[dict]) -> list[str]:
    """The fewest parameters, in order of preference, that tell ``cells`` apart (each cell:
    {parameter: value} of one group): the plant profile first (the 50 ``plant.*`` values and
    the controller defaults that follow from it, such as ``fit_method``, come after it), then
    the other top-level parameters, then the keys of tables, each alphabetically; a parameter
    is kept when it tells apart two cells that the kept ones do not."""
    keys = sorted({k for c in cells for k in c}, key=lambda k: (k != "plant", "." in k, k))
    kept: list[str] = []
    for key in keys:
        seen: dict = {}
        for c in cells:
            seen.setdefault(tuple(c.get(k) for k in kept), set()).add(c.get(key))
        if any(len(values) > 1 for values in seen.values()):
            kept.append(key)
    return kept


def typed(text):
    """A run parameter as recorded (a ``repr`` text) as the value it stands for: ``"True"``
    -> True, ``"(400.0, 80.0)"`` -> [400.0, 80.0], ``"'ramp'"`` -> ``"ramp"``; a text that
    ``repr`` would not write so (``ellipse``, ``+5c,0``, ``+5``) stays a text; infinity is
    ``"inf"`` (JSON has no number for it)."""
    from ..recording.metadata import literal

    if not isinstance(text, str):
        return text
    try:
        value = literal(text)
    except ValueError:
        return text
    if repr(value) != text.strip():
        return text
    return _json_safe(value)


def _json_safe(value):
    """Tuples as lists, and infinity and NaN (which JSON cannot hold) as the texts ``inf``, ``nan``."""
    if isinstance(value, (tuple, list)):
        return [_json_safe(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return repr(value)
    return value


def aggregate(summaries: Iterable[ModeSummary]) -> list[dict]:
    """One row per object, differing parameters and mode (objects in first-seen order): means,
    CIs and run counts.

    Runs of one object are grouped by every run parameter that differs between them (a sweep
    of ``force_n`` 3 and 4 in one folder gives two columns); each row names those in
    ``"varying"`` ({parameter: value}; empty when its runs agree). Each row also holds
    ``force_variance_ratio``: the group's mean variance with curvatures over its mean
    variance without (the paper's claim: 0.1-0.3), None when a mode is missing.
    """
    summaries = list(summaries)
    by_object: dict[str, list[ModeSummary]] = {}
    for s in summaries:
        by_object.setdefault(s.object, []).append(s)
    varying = {obj: sorted(_varying(runs)) for obj, runs in by_object.items()}
    groups: dict[tuple, list[ModeSummary]] = {}
    for s in summaries:  # (a real run's rows, measured, are never averaged with a simulation's)
        cell = tuple((k, s.parameters.get(k)) for k in varying[s.object]) if s.parameters else ()
        groups.setdefault((s.object, cell, s.time_basis, s.use_curvatures), []).append(s)
    cells = list(dict.fromkeys((obj, cell, basis) for obj, cell, basis, _ in groups))
    shown = {obj: distinguishing([dict(c) for o, c, _ in cells if o == obj]) for obj in by_object}
    rows = []
    for obj, cell, basis in cells:
        obj_rows = []
        both = _files_with_both_modes([s for mode in MODES for s in groups.get((obj, cell, basis, mode), ())])
        for mode in MODES:
            runs = groups.get((obj, cell, basis, mode))
            if not runs:
                continue
            values = dict(cell)
            row = {"object": obj, "use_curvatures": mode, "runs": len(runs),
                   "varying": {k: typed(values[k]) for k in shown[obj] if k in values}}
            for key, *_ in FIGURES:
                row[key], row[f"{key}_ci95"] = _mean_ci([getattr(s, key) for s in runs], key in LOG_NORMAL)
            if row["runs"] == 1 or float(row["iterations"]).is_integer():
                row["iterations"] = int(row["iterations"])
            row["time_basis"] = basis
            if mode is not None and any(s.file in both for s in runs):
                row["order_confounded"] = True  # the two halves of one run: see ORDER_NOTE
            row["files"] = [s.file for s in runs]
            incomplete = [f"{s.file}: {s.incomplete}" for s in runs if s.incomplete]
            if incomplete:  # (only with incomplete runs allowed: marked)
                row["incomplete"] = incomplete
            obj_rows.append(row)
        ratio = _ratio(obj_rows)
        for row in obj_rows:
            row["force_variance_ratio"] = ratio
        rows.extend(obj_rows)
    return [clean(r) for r in rows]


def _files_with_both_modes(summaries: list[ModeSummary]) -> set[str]:
    """The files that hold both modes (the two halves of one run's protocol)."""
    modes: dict[str, set] = {}
    for s in summaries:
        modes.setdefault(s.file, set()).add(s.use_curvatures)
    return {f for f, m in modes.items() if {True, False} <= m}


def _ratio(rows: list[dict]) -> float:
    var = {r["use_curvatures"]: r["force_variance_n2"] for r in rows}
    w, wo = var.get(True), var.get(False)
    if w is None or wo is None or not (math.isfinite(w) and math.isfinite(wo)) or wo <= 0:
        return math.nan
    return w / wo


def table_rows(paths: Iterable, on_warning, plots_dir=None, on_progress=None, selection=None,
               allow_incomplete: bool = False, phases=None, figure=None) -> list[dict]:
    """Stream the recordings and aggregate them into Table I rows (see :func:`aggregate`); a
    recording that misses iterations it states is left out, or with ``allow_incomplete``
    kept and its rows marked (``"incomplete"``: the findings). ``phases``: the modes of the
    recordings without steps (:func:`~tactile_cli.views.table1_read.stream_summaries`);
    ``figure``: the plots' format and resolution."""
    return aggregate(stream_summaries(paths, on_warning, plots_dir, on_progress, selection, allow_incomplete,
                                      phases, figure))


def _cell(row: dict | None, key: str, spec: str) -> str:
    if row is None or row.get(key) is None:
        return "-"
    text = format(row[key], spec)
    ci = row.get(f"{key}_ci95")
    if ci and key in LOG_NORMAL:
        text += f" [{format(ci[0], spec)} - {format(ci[1], spec)}]"
    elif ci:
        text += f" ± {format((ci[1] - ci[0]) / 2, spec)}"
    return text


def column_label(row: dict, measured_apart: bool = False) -> str:
    """The column of a row: its object, with the parameters that set its runs apart (and,
    with ``measured_apart``, ``measured`` for a real run's among a simulation's)."""
    varying = row.get("varying") or {}
    parts = [f"{k}={_shown(v)}" for k, v in varying.items()]
    if measured_apart and row.get("time_basis") == "measured":
        parts.append("measured")
    return row["object"] + (f" ({', '.join(parts)})" if parts else "")


def _shown(value) -> str:
    """A parameter's value in a column header: ``ideal``, ``3.0``, ``40,8``, ``on``."""
    if isinstance(value, bool):
        return "on" if value else "off"
    if isinstance(value, (list, tuple)):
        return ",".join(_shown(v) for v in value)
    return str(value)


#: the mark of a figure computed from runs that miss iterations (reported as asked)
INCOMPLETE_MARK = " (incomplete)"


def format_markdown(rows: list[dict]) -> str:
    """The paper's Table I: one column per object (and differing parameters), figures per mode as rows."""
    bases: dict[str, set] = {}
    for r in rows:
        bases.setdefault(r["object"], set()).add(r.get("time_basis", "simulated"))
    labelled = [(column_label(r, len(bases[r["object"]]) > 1), r) for r in rows]
    objects = list(dict.fromkeys(label for label, _ in labelled))
    cell = {(label, r["use_curvatures"]): r for label, r in labelled}
    lines = ["| | " + " | ".join(objects) + " |", "|---|" + "---:|" * len(objects)]
    for mode in MODES:
        if not any((o, mode) in cell for o in objects):
            continue
        bases = {(cell.get((o, mode)) or {}).get("time_basis", "simulated") for o in objects if (o, mode) in cell}
        for key, label, unit, spec in FIGURES:
            mixed = False
            if key == "sim_ms_per_iteration":  # labelled by what it measured
                mixed = len(bases) > 1
                label = "time per iteration (simulated or measured)" if mixed else TIME_LABELS.get(next(iter(bases)),
                                                                                                     label)
            name = f"{label} {MODE_LABEL[mode]}" + (f" [{unit}]" if unit else "")
            lines.append(f"| {name} | " + " | ".join(
                _cell(cell.get((o, mode)), key, spec)
                + (f" ({cell[(o, mode)].get('time_basis')})" if mixed and (o, mode) in cell else "")
                + (INCOMPLETE_MARK if (cell.get((o, mode)) or {}).get("incomplete") else "") for o in objects) + " |")
    ratio = {label: r.get("force_variance_ratio") for label, r in labelled}
    lines.append("| variance ratio with / without | "
                 + " | ".join("-" if ratio[o] is None else f"{ratio[o]:.2f}" for o in objects) + " |")
    ratio_ci = {label: r.get("force_variance_ratio_ci95") for label, r in labelled}
    has_ci = any("force_variance_ratio_ci95" in r for r in rows)
    if has_ci:
        lines.append("| variance ratio, 95 % CI (bootstrap over runs) | "
                     + " | ".join(f"{c[0]:.2f} - {c[1]:.2f}" if c else "-" for c in (ratio_ci[o] for o in objects))
                     + " |")
    runs = {o: "/".join(str(cell[(o, m)]["runs"]) for m in MODES if (o, m) in cell) for o in objects}
    lines.append("| runs | " + " | ".join(runs[o] for o in objects) + " |")
    lines += ["", f"Means over runs. {CI_NOTE} "
                  "Variance: population variance of F_k within a run. Paper (real SDH2): variance ratio 0.10-0.30."]
    if has_ci:
        lines.append(RATIO_CI_NOTE)
    if any(r.get("order_confounded") for r in rows):
        lines.append(ORDER_NOTE)
    incomplete = list(dict.fromkeys(note for r in rows for note in r.get("incomplete", ())))
    if incomplete:
        lines.append("Marked (incomplete): figures of runs that miss some of the iterations they state, reported as "
                     "asked (incomplete runs allowed): " + "; ".join(incomplete) + ".")
    return "\n".join(lines)


def format_rows(rows: list[dict], style: str = "markdown") -> str:
    """``markdown`` (Table I), ``csv`` (one line per row, CIs as ``_ci95_low/_high``) or ``json``."""
    if style == "json":
        return dumps(rows)
    if style == "csv":
        flat = []
        for r in rows:
            out = {}
            for k, v in r.items():
                if k.endswith("_ci95"):
                    out[f"{k}_low"], out[f"{k}_high"] = v if v else (None, None)
                elif k in ("files", "incomplete"):
                    out[k] = ";".join(v)
                elif k in ("parameters", "varying"):
                    out[k] = ";".join(f"{name}={_shown(value)}" for name, value in (v or {}).items())
                else:
                    out[k] = v
            flat.append(out)
        keys = list(dict.fromkeys(k for row in flat for k in row))  # ("incomplete" only where there are some)
        return csv_text([{k: row.get(k) for k in keys} for row in flat]).rstrip("\n")
    return format_markdown(rows)

