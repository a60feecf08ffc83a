"""The summary ``tactile simulate`` prints: the run, then one line per protocol segment.

``mu needed`` is the friction the segment's contacts needed to roll without slip
(:mod:`tactile_cli.estimation.noslip`); :func:`slip_warnings` compares it and the estimate
with the simulation's truth.
"""

from __future__ import annotations

import math

from ..model.outcomes import Kind


def reached(summary) -> tuple[int, int]:
    """(segments that reached their target, segments of the protocol that ran)."""
    return sum(s.stop.kind is Kind.SUCCESS for s in summary.segments), len(summary.segments)


def _mode(s) -> str:
    """``yes`` when the segment used local curvatures, ``yes, unused`` when it never reached them."""
    if not s.use_curvatures:
        return "no"
    return "yes" if s.stage2_iterations else "yes, unused"


def format_summary(summary, path, span_ns: tuple[int, int] | None = None) -> str:
    """Text of a :class:`tactile_cli.run.runner.RunSummary` written to ``path`` (degrees, N);
    ``span_ns``: the log times of the recording's first and last messages (simulated time,
    from the start of the grasp), to say how the simulated time splits (:func:`time_split`)."""
    done, ran = reached(summary)
    lines = [f"{summary.object} (seed {summary.seed}): {summary.iterations} iterations, "
             f"{summary.sim_time_s:.1f} s simulated{time_split(summary.sim_time_s, span_ns)}, {summary.reason}, "
             f"{done} of {ran} segments reached their "
             f"target -> {path}",
             "segment  target   curvatures  iterations  mean F [N]  var F [N^2]  gamma est  gamma true  mu needed  "
             "termination"]
    for s in summary.segments:
        lines.append(
            f"{s.segment + 1:7d}  {math.degrees(s.gamma_target_rad):+5.1f}°  {_mode(s):>11}"
            f"  {s.iterations:10d}  {_number(s.mean_force_n, 10, 3)}  {_number(s.force_variance_n2, 11, 5)}"
            f"  {math.degrees(s.gamma_estimated_rad):+8.2f}°  {math.degrees(s.gamma_true_rad):+9.2f}°"
            f"  {_number(s.friction_needed, 9, 2)}  {s.termination}"
        )
    return "\n".join(lines)


def time_split(sim_time_s: float, span_ns: tuple[int, int] | None) -> str:
    """How a run's simulated time (from the start of the blind grasp) splits against its
    recording, whose messages are stamped in simulated time: `` (3.9 s of blind grasp before
    the first recorded message, 36.3 s recorded (the recording's duration), 0.07 s after
    the last)``; empty without the span."""
    if span_ns is None:
        return ""
    first, last = (t / 1e9 for t in span_ns)
    after = max(sim_time_s - last, 0.0)
    return (f" ({first:.3f} s of blind grasp before the first recorded message + {last - first:.3f} s recorded, the "
            f"recording's duration, + {after:.3f} s of the last motion after it)")


def _number(value: float, width: int, digits: int) -> str:
    """A figure of the table, or ``-`` when the segment has none (no measured contact)."""
    return f"{value:{width}.{digits}f}" if math.isfinite(value) else f"{'-':>{width}}"


def not_reached(summary, segments: int) -> str | None:
    """The warning for a run whose protocol of ``segments`` did not all reach their target."""
    done, ran = reached(summary)
    if done == segments:
        return None
    missed, skipped = ran - done, segments - ran
    parts = [f"{missed} of {segments} protocol segments did not reach their target (see the termination column)"
             if missed else None,
             f"{skipped} of {segments} were not run (the run ended before them)" if skipped else None]
    return "; ".join(p for p in parts if p)


#: an orientation estimate further than this from the truth at the end of a segment is
#: reported: the largest error of the sample recordings (no slip) is 1.4 deg (the egg; sdh2,
#: the compliance compensation's under-turn, README Limitations)
ESTIMATE_WARN_RAD = math.radians(2.0)


def slip_warnings(summary, plant_friction: float, assumed_mu: float) -> list[str]:
    """Warnings (simulation only: they read the truth) for segments whose estimate went wrong,
    and for a grasp that needed more friction than the controller assumes."""
    out, beyond = [], []
    for s in summary.segments:
        err = s.gamma_estimated_rad - s.gamma_true_rad
        needed = s.friction_needed
        if abs(err) > ESTIMATE_WARN_RAD:
            why = (f"the contacts needed mu >= {needed:.2f} and the plant has {plant_friction:.2f}: they slipped"
                   if needed >= 0.9 * plant_friction else
                   f"the contacts needed mu >= {needed:.2f} of the plant's {plant_friction:.2f}")
            out.append(f"segment {s.segment + 1}: the orientation estimate ends {math.degrees(err):+.1f} deg from "
                       f"the truth ({why}; the estimator assumes rolling without slip)")
        elif needed > assumed_mu:
            beyond.append(s)
    if beyond:
        names = ", ".join(str(s.segment + 1) for s in beyond)
        most = max(s.friction_needed for s in beyond)
        out.append(f"segment{'s' if len(beyond) > 1 else ''} {names}: the contacts needed mu up to {most:.2f}, more "
                   f"than the {assumed_mu:.2f} the controller assumes (mu): on a real object they may slip")
    return out
