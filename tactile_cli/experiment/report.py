"""Rendering the claim experiment's rows (:func:`tactile_cli.experiment.claim.run_claim`)."""

from __future__ import annotations

import math

from ..views.formats import dumps, fmt


def _pair(a, b, spec: str) -> str:
    return f"{fmt(a, spec)} / {fmt(b, spec)}"


def _ratio(comp: dict | None) -> str:
    if not comp:
        return "-"
    ci = comp.get("ratio_ci95")
    text = fmt(comp.get("ratio", math.nan), ".2f")
    return f"{text} [{ci[0]:.2f}, {ci[1]:.2f}]" if ci else text


def _get(comp: dict | None, mode: str, key: str) -> float:
    return (comp or {}).get(mode, {}).get(key, math.nan)


def _figures(rows: list[dict]) -> list[tuple[str, list[str]]]:
    out = []

    def add(label, fn):
        out.append((label, [fn(r) for r in rows]))

    paired = lambda r: r["paired"]  # noqa: E731
    add("force variance with curvatures [N^2]", lambda r: fmt(_get(paired(r), "with", "force_variance_n2"), ".4f"))
    add("force variance without curvatures [N^2]",
        lambda r: fmt(_get(paired(r), "without", "force_variance_n2"), ".4f"))
    add("**ratio with / without** (95 % CI)", lambda r: f"**{_ratio(paired(r))}**")
    add("mean F_k with / without [N]", lambda r: _pair(_get(paired(r), "with", "mean_force_n"),
                                                       _get(paired(r), "without", "mean_force_n"), ".3f"))
    add("MSE of F_k about F_d with / without [N^2]",
        lambda r: _pair(_get(paired(r), "with", "force_mse_n2"), _get(paired(r), "without", "force_mse_n2"), ".4f"))
    add("iterations with / without", lambda r: _pair(_get(paired(r), "with", "iterations"),
                                                     _get(paired(r), "without", "iterations"), ".0f"))
    add("true turn per iteration with / without [deg]",
        lambda r: _pair(_get(paired(r), "with", "turn_per_iteration_deg"),
                        _get(paired(r), "without", "turn_per_iteration_deg"), ".3f"))
    add("iterations with a local curvature in use (with)",
        lambda r: fmt(_get(paired(r), "with", "curvature_iterations"), ".0f"))
    add("seed pairs", lambda r: str(paired(r)["pairs"]))
    if any("oracle" in r for r in rows):
        oracle = lambda r: r.get("oracle")  # noqa: E731
        add("oracle: force variance with true curvatures [N^2]",
            lambda r: fmt(_get(oracle(r), "with", "force_variance_n2"), ".4f"))
        add("**ratio oracle / without** (95 % CI)", lambda r: f"**{_ratio(oracle(r))}**")
        add("oracle: mean F_k / MSE about F_d [N, N^2]",
            lambda r: _pair(_get(oracle(r), "with", "mean_force_n"), _get(oracle(r), "with", "force_mse_n2"),
                            ".4f"))
        add("oracle: iterations / with a true curvature in use",
            lambda r: _pair(_get(oracle(r), "with", "iterations"), _get(oracle(r), "with", "curvature_iterations"),
                            ".0f"))
        add("oracle: true turn per iteration [deg]",
            lambda r: fmt(_get(oracle(r), "with", "turn_per_iteration_deg"), ".3f"))
        add("oracle: seed pairs", lambda r: str(oracle(r)["pairs"]) if oracle(r) else "-")
    add("matched speed: mode slowed, its dgamma [deg]",
        lambda r: f"{r['matched']['scaled_mode']}, {r['matched']['dgamma_deg']:.3f}" if "matched" in r else "-")
    add("matched speed: ratio with / without (95 % CI)", lambda r: _ratio(r.get("matched")))
    add("matched speed: variance with / without [N^2]",
        lambda r: _pair(_get(r.get("matched"), "with", "force_variance_n2"),
                        _get(r.get("matched"), "without", "force_variance_n2"), ".4f"))
    add("matched speed: true turn per iteration with / without [deg]",
        lambda r: _pair(_get(r.get("matched"), "with", "turn_per_iteration_deg"),
                        _get(r.get("matched"), "without", "turn_per_iteration_deg"), ".3f"))
    add("Table I protocol (+5c,-5c,+5,0): ratio (95 % CI)", lambda r: _ratio(r["orders"]["table1"]))
    add("Table I protocol: iterations with / without",
        lambda r: _pair(_get(r["orders"]["table1"], "with", "iterations"),
                        _get(r["orders"]["table1"], "without", "iterations"), ".0f"))
    add("Table I protocol: variance without [N^2]",
        lambda r: fmt(_get(r["orders"]["table1"], "without", "force_variance_n2"), ".4f"))
    add("halves swapped (+5,-5,+5c,0c): ratio (95 % CI)", lambda r: _ratio(r["orders"]["swapped"]))
    return out


def format_claim(rows: list[dict], style: str = "markdown") -> str:
    """The experiment's table (objects as columns) and one verdict line per object; or JSON."""
    if style == "json":
        return dumps(rows)
    plant = rows[0]["plant"] if rows else "?"
    lines = [f"| plant `{plant}`, {rows[0]['seeds'] if rows else 0} seeds | "
             + " | ".join(r["object"] for r in rows) + " |",
             "|---|" + "---:|" * len(rows)]
    lines += [f"| {label} | " + " | ".join(cells) + " |" for label, cells in _figures(rows)]
    lines.append("")
    lines.append("Paired runs: a fresh grasp, +5 deg without curvatures (not scored), then -5 and 0 deg in one "
                 "mode; ratio = mean variance with / mean variance without, percentile bootstrap over seeds.")
    if any("oracle" in r for r in rows):
        lines.append("Oracle: the runs with curvatures again, the plant's true curvature at each contact handed to "
                     "the controller in place of its estimate (an ablation), against the same runs without.")
    for r in rows:
        line = f"Verdict, {r['object']}: {r['verdict']}"
        if "matched_verdict" in r:
            line += f"; at matched turning speed: {r['matched_verdict']}"
        if "oracle_verdict" in r:
            line += f"; oracle / without: {r['oracle_verdict']}"
        lines.append(line + ".")
    return "\n".join(lines)
