"""``tactile fit`` output: the offline fit of a recording as a table, CSV or JSON.

The JSON keys are fixed (the README's command-line contract): ``"fingers"`` (two objects with ``"finger"``,
``"radius_m"``, ``"curvature_per_m"``, ``"center_o_m"``, ``"points"``) and ``"iterations"``.
SI units in JSON and CSV (names carry them); mm and degrees only in the table.
:class:`FitOutput` writes them as the fit goes (the iterations first, one at a time), so the
output of a long recording is never held in memory.
"""

from __future__ import annotations

import csv
import io
import json
import math
from dataclasses import asdict
from typing import Callable

from ..estimation.padrolling import interval
from ..offline.fit import FitReport, FitSummary
from .formats import clean, dumps, fmt


def _fit_entry(finger: int, est) -> dict:
    fit, r, why = est.fit, est.radius_m, est.why
    radius = abs(r) if r is not None else (fit.radius_m if fit.ok else math.nan)
    low, high = interval(fit)
    return {"finger": finger + 1, "ok": bool(fit.ok), "used": r is not None,
            "radius_m": radius, "curvature_per_m": fit.curvature_per_m,
            "center_o_m": fit.center_m if fit.ok else [math.nan, math.nan],
            "rms_m": fit.rms_m, "curvature_std_per_m": fit.curvature_std_per_m,
            "curvature_low_per_m": low, "curvature_high_per_m": high,
            "arc_span_rad": fit.arc_span_rad, "points": fit.n_points,
            "reason": fit.reason if not fit.ok else why}


def radius_interval(curvature_low: float, curvature_high: float) -> tuple[float, float]:
    """The radii (m) of a curvature interval of one sign, (smallest, largest); the largest is
    inf when the interval reaches a flat face (nan, nan when it spans both signs or is unknown)."""
    if not (math.isfinite(curvature_low) and math.isfinite(curvature_high)):
        return math.nan, math.nan
    if curvature_low > 0:
        return 1.0 / curvature_high, 1.0 / curvature_low
    if curvature_high < 0:
        return 1.0 / -curvature_low, 1.0 / -curvature_high
    return (1.0 / max(abs(curvature_low), abs(curvature_high)), math.inf) if (curvature_low == 0 or
                                                                            curvature_high == 0) else (math.nan,
                                                                                                       math.nan)


def contact_text(result: FitSummary) -> str:
    """What the summary line says of the contact: each pad's lift-offs (and how many
    measurements it was off) and the windows' restarts; "" when the contact never broke."""
    parts = [result.contact.text("measurement")] if any(result.contact.liftoffs) else []
    if result.restarts:
        parts.append(f"curvature windows restarted {result.restarts} time{'s' if result.restarts != 1 else ''}")
    return "; ".join(parts)


def iteration_record(it) -> dict:
    """One JSON record of an :class:`analysis.IterationFit` (SI units; None where unknown)."""
    o = it.obs
    nan2, nan22 = [math.nan] * 2, [[math.nan] * 2] * 2
    return {
        "iteration": it.iteration, "stamp_ns": it.stamp_ns, "skipped": it.skipped.text if it.skipped is not None else None,
        "force_n": o.force_n if o else math.nan,
        "gamma_rad": o.gamma_rad if o else math.nan,
        "gamma_paper_rad": o.gamma_paper_rad if o else math.nan,
        "s_m": o.s_m if o else nan2,
        "p_contact_w": o.p_w if o else nan22,
        "p_mapped_o": o.p_mapped_o if o else nan22,
        "mapping_flagged": bool(o.mapping_flagged) if o else None,
        "fits": [_fit_entry(i, est) for i, est in enumerate(it.fits)],
    }


def finger_summary(result: FitSummary, finger: int) -> dict:
    """``radius_m``, ``curvature_per_m``, ``center_o_m`` and ``points`` of the last usable fit."""
    fit, k = result.last_usable(finger)
    if fit is None:
        return {"finger": finger + 1, "radius_m": None, "curvature_per_m": None,
                "center_o_m": [None, None], "points": result.last_points[finger], "fit_iteration": None,
                "curvature_low_per_m": None, "curvature_high_per_m": None}
    low, high = interval(fit)
    return {"finger": finger + 1, "radius_m": fit.radius_m, "curvature_per_m": fit.curvature_per_m,
            "center_o_m": fit.center_m, "points": fit.n_points, "fit_iteration": k,
            "curvature_low_per_m": low, "curvature_high_per_m": high}


def fit_to_dict(report: FitReport) -> dict:
    """The JSON object of ``tactile fit --format json`` but its ``"iterations"`` (keys fixed by
    the README's command-line contract); :class:`FitOutput` writes the iterations first."""
    r = report.result
    out = {"file": str(report.path), "method": r.method, "window": r.window,
           "fingers": [finger_summary(r, i) for i in range(2)], "friction_needed": r.friction_needed,
           "contact": {"lost_measurements": list(r.contact.lost), "liftoffs": list(r.contact.liftoffs),
                       "restarts": r.restarts,
                       "text": contact_text(r)},
           "warnings": list(report.warnings)}
    if report.truth is not None:
        out["truth"] = _evaluation(report.truth)
        out["methods"] = {m: _evaluation(ev) for m, ev in report.methods.items()}
    if report.online is not None:
        out["online_check"] = {**asdict(report.online), "agree": report.online.agree}
    return clean(out)


def _evaluation(ev) -> dict | None:
    if ev is None:
        return None
    out = asdict(ev)
    out["mapped_rms_mm"] = list(ev.mapped_rms_mm)
    out["curvature"] = [asdict(c) for c in ev.curvature]
    return out


def _csv_row(rec: dict) -> dict:
    row = {k: rec[k] for k in ("iteration", "stamp_ns", "skipped", "force_n", "gamma_rad", "gamma_paper_rad")}
    for i in range(2):
        row[f"s{i + 1}_m"] = rec["s_m"][i]
    for key in ("p_contact_w", "p_mapped_o"):
        for i in range(2):
            row[f"{key}{i + 1}_x_m"], row[f"{key}{i + 1}_y_m"] = rec[key][i]
    row["mapping_flagged"] = rec["mapping_flagged"]
    if "use_curvatures" in rec:  # the run's phase (with phases given)
        row["use_curvatures"] = rec["use_curvatures"]
    fits = {f["finger"]: f for f in rec["fits"]}
    for i in (1, 2):
        f = fits.get(i, {})
        for key in ("ok", "used", "radius_m", "curvature_per_m", "rms_m", "curvature_std_per_m", "points",
                    "reason", "curvature_low_per_m", "curvature_high_per_m"):
            row[f"f{i}_{key}"] = f.get(key)
        row[f"f{i}_center_o_x_m"], row[f"f{i}_center_o_y_m"] = f.get("center_o_m", [None, None])
    return row


def format_fit_table(report: FitReport) -> str:
    """Human-readable summary: last circles (mm), online check, per-method scores against truth."""
    r = report.result
    usable = r.n_usable
    contact = contact_text(r)
    lines = [f"{report.path.name}: {r.n_iterations} iterations ({usable} usable), "
             f"method {r.method}, window m = {r.window}" + (f"; {contact}" if contact else ""), "",
             "finger  last usable fit  radius [mm]  curvature [1/m]  95 % interval [1/m]  centre in O [mm]    points"]
    for i in range(2):
        f = finger_summary(r, i)
        if f["radius_m"] is None:
            lines.append(f"{i + 1:6d}  none             {'-':>11}  {'-':>15}  {'-':>19}  {'-':>16}  {f['points']:8d}")
            continue
        centre = "({}, {})".format(*(fmt(v, ".2f", 1e3) for v in f["center_o_m"]))
        low, high = f["curvature_low_per_m"], f["curvature_high_per_m"]
        band = f"{low:.1f} ... {high:.1f}" if math.isfinite(low) and math.isfinite(high) else "-"
        lines.append(f"{i + 1:6d}  iteration {f['fit_iteration']:<5d}  {fmt(f['radius_m'], '11.2f', 1e3)}"
                     f"  {fmt(f['curvature_per_m'], '15.2f')}  {band:>19}  {centre:>16}  {f['points']:8d}")
    mu = r.friction_needed
    if mu == mu:
        lines += ["", f"no-slip check: the contacts needed mu >= {mu:.2f} (the contact line up to "
                      f"{math.degrees(math.atan(mu)):.1f} deg from a pad normal; the controller assumes mu = "
                      f"{r.params.mu:.2f}); the orientation estimate and the mapping assume rolling without slip"]
    if report.online is not None:
        o = report.online
        if not o.compared and o.oracle:
            lines += ["", f"online circles (/manipulation/step): {o.oracle} given by the oracle (true curvatures), "
                          "none estimated to compare"]
        elif not o.compared:
            lines += ["", "online circles (/manipulation/step): none (the run never reached stage 2)"]
        else:
            verdict = (f"agree within the cross-platform tolerance (relative {o.rtol:.0e})" if o.agree else
                       f"DIFFER (flags {o.flag_mismatches}, missing {o.missing}, {o.beyond} values beyond "
                       f"relative {o.rtol:.0e})")
            lines += ["", f"online circles (/manipulation/step): {o.compared} fits compared, "
                          f"max |offline - online| = {o.max_abs_diff:.3g} (relative {o.max_rel_diff:.2g}), {verdict}"]
    if report.methods:
        t = report.truth
        lines += ["", "against /truth (median |k_fit - k_true| / k_true over the fitted iterations; "
                      "usable = share the controller could use; 95 % cover = share of the usable fits whose 95 % "
                      "interval holds the truth):",
                  "method       curv. err f1  curv. err f2  usable f1  usable f2  95 % cover f1  f2"]
        for m, ev in report.methods.items():
            c = ev.curvature
            mark = " *" if m == r.method else "  "
            lines.append(f"{m:<10}{mark}  {fmt(c[0].median_rel_error, '11.1%')}  "
                         f"{fmt(c[1].median_rel_error, '12.1%')}  "
                         f"{fmt(c[0].usable_share, '9.0%')}  {fmt(c[1].usable_share, '9.0%')}"
                         f"  {fmt(c[0].coverage, '13.0%')}  {fmt(c[1].coverage, '3.0%')}")
        mapped = t.mapped_rms_mm
        lines += [f"(* = this fit) mapped-point RMS: f1 {fmt(mapped[0], '.3f')} mm, f2 {fmt(mapped[1], '.3f')} mm",
                  f"gamma RMS: {r.params.estimator} estimator {fmt(t.gamma_rms_deg, '.3f')} deg, "
                  f"paper Eq. (2) {fmt(t.gamma_paper_rms_deg, '.3f')} deg"]
    return "\n".join(lines)


class FitOutput:
    """Writes ``tactile fit`` output through ``write(text)``: :meth:`iteration` for each
    iteration as it comes (CSV rows; JSON records, the ``"iterations"`` list first), then
    :meth:`finish` with the report (the table, or the rest of the JSON object).

    With the run's phases (``timeline``, :class:`~tactile_cli.recording.phases.Timeline`)
    each iteration says its mode (``use_curvatures``: true, false, or null outside every
    phase) and the output ends with Table I's figures per mode (:class:`PhaseFigures`)."""

    def __init__(self, style: str, write: Callable[[str], object], timeline=None):
        self.style, self._write = style, write
        self._n = 0
        self._csv = None
        self.phases = PhaseFigures(timeline) if timeline is not None else None

    def _record(self, it) -> dict:
        rec = iteration_record(it)
        if self.phases is not None:
            rec["use_curvatures"] = self.phases.add(it)
        return rec

    def iteration(self, it) -> None:
        if self.style == "json":
            self._write(('{\n  "iterations": [\n' if not self._n else ",\n") + _indent(dumps(self._record(it)), 4))
        elif self.style == "csv":
            row = _csv_row(clean(self._record(it)))
            buf = io.StringIO()
            if self._csv is None:
                self._csv = list(row)
                csv.DictWriter(buf, fieldnames=self._csv, lineterminator="\n").writeheader()
            csv.DictWriter(buf, fieldnames=self._csv, lineterminator="\n").writerow(
                {k: "" if v is None else v for k, v in row.items()})
            self._write(buf.getvalue())
        elif self.phases is not None:
            self.phases.add(it)
        self._n += 1

    def finish(self, report: FitReport) -> None:
        if self.style == "table":
            extra = "" if self.phases is None else "\n\n" + self.phases.table()
            self._write(format_fit_table(report) + extra + "\n")
        elif self.style == "json":
            data = fit_to_dict(report)
            if self.phases is not None:
                data["phases"] = self.phases.rows()
            rest = json.dumps(data, indent=2, allow_nan=False)[1:].lstrip("\n")
            head = '{\n  "iterations": [],\n' if not self._n else "\n  ],\n"
            self._write(head + rest + "\n")


class PhaseFigures:
    """Table I's figures per mode of the iterations of a fit, in the run's phases
    (:class:`~tactile_cli.offline.figures.TableSums` of the reconstructed steps: as
    ``tactile report`` computes them for the same recording)."""

    def __init__(self, timeline):
        from ..offline.figures import TableSums

        self.timeline = timeline
        self._sums = TableSums(skip_none=True)

    def add(self, it) -> bool | None:
        """One iteration; its mode (None: in no phase)."""
        from ..offline.reconstruct import reconstruct

        step = next(reconstruct((it,), self.timeline))
        self._sums.add(step)
        return step.use_curvatures

    def rows(self) -> list[dict]:
        """One object per mode: ``use_curvatures``, ``iterations``, ``mean_force_n``,
        ``force_variance_n2``, ``ms_per_iteration`` (measured), ``phases`` (the ranges)."""
        out = []
        for mode, m in self._sums.result().items():
            f = m.figures
            out.append(clean({"use_curvatures": mode, "iterations": f.iterations, "mean_force_n": f.mean_force_n,
                              "force_variance_n2": f.force_variance_n2, "ms_per_iteration": m.ms_per_iteration}))
        return out

    def table(self) -> str:
        lines = [f"phases ({self.timeline.source}: {self.timeline.describe()} s from the first message):",
                 "mode                 iterations  mean F_k [N]  variance of F_k [N^2]  time per iteration [ms]"]
        for r in self.rows():
            name = "with curvatures" if r["use_curvatures"] else "without curvatures"
            lines.append(f"{name:<19}  {r['iterations']:10d}  {fmt(r['mean_force_n'], '12.3f')}  "
                         f"{fmt(r['force_variance_n2'], '21.4g')}  {fmt(r['ms_per_iteration'], '23.1f')}")
        if len(lines) == 2:
            lines.append("(no sample in any phase)")
        return "\n".join(lines)


def _indent(text: str, n: int) -> str:
    pad = " " * n
    return "\n".join(pad + line for line in text.splitlines())


def format_fit(report: FitReport, style: str = "table", iterations=()) -> str:
    """The whole output as one text (``iterations``: the report's, for CSV and JSON)."""
    parts: list[str] = []
    out = FitOutput(style, parts.append)
    for it in iterations:
        out.iteration(it)
    out.finish(report)
    return "".join(parts).rstrip("\n")
