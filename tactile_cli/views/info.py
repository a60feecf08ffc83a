"""``tactile info`` output: what a recording holds (:func:`tactile_cli.recording.inspect.describe`),
as text or JSON (SI units and rates in Hz in JSON; ms and mm in the text)."""

from __future__ import annotations

from .formats import dumps, fmt

#: the run parameters the text shows (all of them are in the JSON)
RUN_KEYS = ("object", "protocol", "seed", "curvatures", "paper.force_n", "paper.window", "paper.fit_method", "paper.estimator",
            "paper.lambda_mm_per_n", "paper.dgamma_deg", "paper.mu", "tool_version")


def _rate(hz) -> str:
    return "-" if hz is None else f"{hz:.2f} Hz"


def format_info(data: dict, style: str = "text") -> str:
    """``text`` (aligned sections) or ``json`` (the data as it is)."""
    if style == "json":
        return dumps(data)
    d = data
    status = "complete" if d["complete"] else "truncated (the writer did not finish)"
    lines = [f"recording    {d['file']}",
             f"container    {d['container']}, {d['encoding']} encoding, {status}"
             + (f", format version {d['format_version']}" if d["format_version"] else ""),
             f"duration     {fmt(d['duration_s'], '.3f')} s{_span_note(d)}", "topics"]
    width = max((len(t["topic"]) for t in d["topics"]), default=10)
    for t in d["topics"]:
        lines.append(f"  {t['topic']:<{width}}  {t['type']:<36} {t['count']:>8} msgs  {_rate(t['rate_hz']):>10}")
    if d.get("problem"):
        lines.append(f"samples      none: {d['problem']}")
    else:
        lines += _samples_lines(d)
    c = d["calibration"]
    k1, k2 = c["joint_stiffness_nm_per_rad"]
    lines.append(f"calibration  force per count {c['force_per_count_n'] * 1e3:.4g} mN ({c['sensor']}), texels "
                 f"{c['texel_pitch_m'] * 1e3:g} mm, hand geometry {c['hand']}, joint stiffness {k1:g}, {k2:g} "
                 f"N m/rad ({c['joint_stiffness']})")
    lines.append(f"truth        {'yes (/truth/object_pose, /truth/contacts)' if d['truth'] else 'no'}")
    st = d["status"]
    lines.append("status       " + _status(st))
    run = d["run"]
    if run:
        shown = ", ".join(f"{k.removeprefix('paper.')} = {run[k]}" for k in RUN_KEYS if k in run)
        lines.append(f"run          {shown} ({len(run)} parameters; all in the JSON format)")
    else:
        lines.append("run          none recorded")
    return "\n".join(lines)


def _samples_lines(d: dict) -> list[str]:
    lines = []
    js, tac, samples = d["joint_states"], d["tactile"], d["samples"]
    other = f"; {js['other_publishers']} without the hand's joints, skipped" if js.get("other_publishers") else ""
    lines.append(f"joints       {js['topic']}: {js['samples']} samples at {_rate(js['rate_hz'])} "
                 f"(from {js['messages']} messages, merged by name{other})")
    period = tac["period_ms"]
    jitter = "" if period is None else (f"; period {period['mean']:.1f} ms ± {period['std']:.1f} ms "
                                        f"({period['min']:.1f} ... {period['max']:.1f})")
    lines.append(f"tactile      {tac['topic']}: {tac['frames']} frames at {_rate(tac['rate_hz'])}{jitter}")
    rule = {"as recorded": "each frame as this tool paired it online",
            "nearest": "equal stamps, else the nearest frame within half a frame period"}.get(samples["rule"],
                                                                                               samples["rule"])
    contact = (d.get("contact") or {}).get("text")
    lines.append(f"samples      {samples['paired']} at {_rate(samples['rate_hz'])} ({rule})"
                 + (f"; {contact}" if contact else ""))
    lines.append("matrices     id  what            cells   frames with load  max count")
    for mid, m in d["loaded_matrices"].items():
        mark = " <- pad" if int(mid) in d["pads"]["matrices"] else ""
        lines.append(f"             {mid:>2}  {m['name']:<14}  {m['cells']:<7} {m['share']:>14.0%}  {m['max_count']:>9}{mark}")
    f1, f2 = d["pads"]["matrices"]
    lines.append(f"pads         f1 = matrix {f1}, f2 = matrix {f2} ({d['pads']['source']})")
    return lines


def _status(st: dict | None) -> str:
    """The ``tactile.status`` line (typed, :func:`tactile_cli.recording.metadata.status_data`):
    how the run ended, its segments, the no-slip check."""
    if st is None:
        return "none (not made by simulate)"
    parts = [st["reason"], f"{st['iterations']} iterations"]
    if st["segments"] is not None and st["segments_reached"] is not None:
        parts.append(f"{st['segments_reached']} of {st['segments']} segments reached their target")
    if st["friction_needed"]:
        parts.append("mu needed " + ", ".join(f"{v:.4g}" for v in st["friction_needed"]) + " per segment")
    return ", ".join(parts)


def _span_note(d: dict) -> str:
    """What the duration is: the span of the messages, and, for a simulated run, how its
    simulated time (``tactile.status``) adds the blind grasp before the first message."""
    st, start = d.get("status") or {}, d.get("start_ns")
    sim = st.get("sim_time_s")
    if d.get("duration_s") is None or start is None:
        return ""
    if sim is None or not d.get("run"):
        return " (first to last message)"
    first = start / 1e9
    return (f" (first to last message; the run's {sim:.3f} s simulated, as simulate says, count from the start of "
            f"the blind grasp: {first:.3f} s of grasp before the first message, "
            f"{max(sim - first - d['duration_s'], 0.0):.3f} s of the last motion after the last one)")
