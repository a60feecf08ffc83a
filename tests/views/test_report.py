"""Tests of ``tactile report`` (tactile_cli.fitcmd + the Table I half of tactile_cli.report)."""

from __future__ import annotations

import csv
import io
import math
import pathlib
import os
import shutil
import tracemalloc

import numpy as np
import pytest
from click.testing import CliRunner
from mcap_ros2.writer import Writer as Ros2Writer
from scipy.stats import t as student_t

from tactile_cli.recording import schema as R
from tests.helpers.cli import invoke, strict_json
from tactile_cli.cli import cli
from tactile_cli.run.config import RunConfig
from tactile_cli.model.objects import make_object
from tactile_cli.recording import read_recording
from tactile_cli.views.table1 import aggregate, summarize, table_rows

SAMPLES = pathlib.Path(__file__).resolve().parents[2] / "recordings"
OBJECTS = ("circle", "egg", "ellipse", "rounded-rectangle")  # sorted file order
ROW_KEYS = {"object", "use_curvatures", "mean_force_n", "force_variance_n2", "iterations", "sim_ms_per_iteration",
            "compute_ms_per_iteration", "runs"}
FIGURES = ("mean_force_n", "force_variance_n2", "iterations", "sim_ms_per_iteration", "compute_ms_per_iteration")
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def seeds(tmp_path_factory):
    """Two short runs of one object with different seeds (long enough to reach stage 2)."""
    folder = tmp_path_factory.mktemp("seeds")
    paths = []
    for seed in (1, 2):
        out = folder / f"circle-{seed}.mcap"
        result = CliRunner().invoke(cli, ["simulate", "--object", "circle", "--seed", str(seed), "--protocol",
                                          "+4c,0", "-q", "-o", str(out)], catch_exceptions=False)
        assert result.exit_code == 0, result.output
        paths.append(out)
    return paths


def write_driver_like(src: pathlib.Path, dst: pathlib.Path) -> int:
    """Only /joint_states and /tactile_data, no metadata (a real SDH2 driver's recording)."""
    ms = read_recording(src, topics="measurements").measurements
    with open(dst, "wb") as f:
        w = Ros2Writer(f)
        js = w.register_msgdef(R.TYPE_JOINT_STATE, R.MSGDEFS[R.TYPE_JOINT_STATE])
        ts = w.register_msgdef(R.TYPE_TACTILE, R.MSGDEFS[R.TYPE_TACTILE])
        for m in ms:
            header = {"stamp": {"sec": m.stamp_ns // 10**9, "nanosec": m.stamp_ns % 10**9}, "frame_id": ""}
            w.write_message(R.TOPIC_JOINTS, js, {"header": header, "name": list(R.JOINT_NAMES),
                                                 "position": m.joints_rad.tolist(), "velocity": [], "effort": []},
                            log_time=m.stamp_ns)
            matrices = [{"matrix_id": mid, "cells_x": 6, "cells_y": 13, "tactile_array": t.ravel().tolist()}
                        for mid, t in ((3, m.texels1), (5, m.texels2))]
            w.write_message(R.TOPIC_TACTILE, ts, {"header": header, "tactile_matrix": matrices}, log_time=m.stamp_ns)
        w.finish()
    return len(ms)


# ------------------------------------------------------------------------ formats


def test_markdown_default_folder(monkeypatch):
    monkeypatch.chdir(SAMPLES.parent)  # default PATH: recordings/
    result = invoke("report")
    assert result.exit_code == 0, result.output
    lines = result.stdout.splitlines()
    assert lines[0] == "| | " + " | ".join(OBJECTS) + " |"
    labels = [line.split("|")[1].strip() for line in lines[2:] if line.startswith("|")]
    for wanted in ("mean F_k with curvatures [N]", "variance σ² of F_k without curvatures [N²]",
                   "iterations with curvatures", "simulated time per iteration without curvatures [ms]",
                   "compute time per iteration (median) with curvatures [ms]", "variance ratio with / without", "runs"):
        assert wanted in labels
    assert all(line.count("|") == len(OBJECTS) + 2 for line in lines if line.startswith("|"))


def test_json_rows():
    result = invoke("report", SAMPLES, "--format", "json")
    assert result.exit_code == 0
    rows = strict_json(result.stdout)
    assert [(r["object"], r["use_curvatures"]) for r in rows] == [(o, m) for o in OBJECTS for m in (True, False)]
    motion_ms = RunConfig(make_object("circle")).plant.motion_time_s * 1e3  # the samples' (default) profile
    for r in rows:
        assert ROW_KEYS <= set(r)
        assert r["runs"] == 1 and all(r[f"{k}_ci95"] is None for k in FIGURES)
        assert 3.0 < r["mean_force_n"] < 5.0 and r["force_variance_n2"] >= 0
        assert isinstance(r["iterations"], int) and r["iterations"] > 0
        assert r["sim_ms_per_iteration"] == pytest.approx(motion_ms)  # E10: one motion time per iteration
        assert 0 < r["compute_ms_per_iteration"] < 1000


def test_csv_rows():
    result = invoke("report", SAMPLES, "--format", "csv")
    rows = list(csv.DictReader(io.StringIO(result.stdout)))
    assert len(rows) == 2 * len(OBJECTS)
    assert ROW_KEYS | {"mean_force_n_ci95_low", "force_variance_ratio"} <= set(rows[0])


def test_summary_matches_the_steps():
    rec = read_recording(SAMPLES / "ellipse.mcap")
    by_mode = {s.use_curvatures: s for s in summarize(rec)}
    for mode in (True, False):
        forces = np.array([s.force_n for s in rec.steps if s.use_curvatures is mode])
        assert by_mode[mode].iterations == len(forces)
        assert by_mode[mode].mean_force_n == pytest.approx(forces.mean())
        assert by_mode[mode].force_variance_n2 == pytest.approx(forces.var())  # population variance
    assert by_mode[True].iterations + by_mode[False].iterations == len(rec.steps)


# -------------------------------------------------------------------- aggregation


def test_two_seeds_aggregate_with_ci(seeds):
    result = invoke("report", *seeds, "--format", "json")
    assert result.exit_code == 0, result.output
    rows = strict_json(result.stdout)
    assert [(r["object"], r["use_curvatures"], r["runs"]) for r in rows] == [("circle", True, 2), ("circle", False, 2)]
    singles = [strict_json(invoke("report", p, "--format", "json").stdout) for p in seeds]
    for i, row in enumerate(rows):
        for key in FIGURES:
            values = np.array([s[i][key] for s in singles])
            assert row[key] == pytest.approx(values.mean())
            lo, hi = row[f"{key}_ci95"]
            q = student_t.ppf(0.975, 1)
            if key in ("force_variance_n2", "compute_ms_per_iteration"):  # log-normal (Cox): never below 0
                y = np.log(values)
                half = q * math.sqrt(y.var(ddof=1) / 2 + y.var(ddof=1) ** 2 / 2)
                centre = y.mean() + y.var(ddof=1) / 2
                assert (lo, hi) == pytest.approx((math.exp(centre - half), math.exp(centre + half)), rel=1e-12)
                assert 0 < lo
            else:
                half = q * values.std(ddof=1) / math.sqrt(2)
                assert (hi - lo) / 2 == pytest.approx(half, abs=1e-12)
                assert lo <= row[key] <= hi
    ratio = rows[0]["force_variance_n2"] / rows[1]["force_variance_n2"]
    assert rows[0]["force_variance_ratio"] == pytest.approx(ratio)
    md = invoke("report", *seeds).stdout
    assert " ± " in md and "| runs | 2/2 |" in md


def test_folder_argument_and_non_mcap_input(tmp_path, seeds):
    for p in seeds:
        shutil.copy(p, tmp_path / p.name)
    (tmp_path / "notes.txt").write_text("not a recording")  # ignored: folders give their *.mcap
    result = invoke("report", tmp_path, "--format", "json")
    assert result.exit_code == 0 and result.stderr == ""
    assert strict_json(result.stdout)[0]["runs"] == 2
    # a non-MCAP file named on the command line: a warning, the others are still reported
    bad = tmp_path / "bad.mcap"
    bad.write_bytes(b"not mcap at all")
    result = invoke("report", tmp_path / "notes.txt", *seeds, "--format", "json")
    assert result.exit_code == 0
    assert result.stderr.startswith("warning: ") and "notes.txt" in result.stderr
    assert strict_json(result.stdout)[0]["runs"] == 2
    result = invoke("report", tmp_path, "--format", "json")  # bad.mcap in the folder now
    assert result.exit_code == 0 and "bad.mcap" in result.stderr
    bad.unlink()
    (tmp_path / "broken.mcap").symlink_to(tmp_path / "gone.mcap")  # a broken link and a FIFO: warned about
    os.mkfifo(tmp_path / "pipe.bag")
    result = invoke("report", tmp_path, "--format", "json")
    assert result.exit_code == 0 and strict_json(result.stdout)[0]["runs"] == 2
    assert "broken.mcap: no such file" in result.stderr and "pipe.bag: not a regular file" in result.stderr


def test_nothing_readable_exit_1(tmp_path):
    (tmp_path / "a.mcap").write_text("x")
    result = invoke("report", tmp_path / "a.mcap", tmp_path / "missing.mcap")
    assert result.exit_code == 1
    assert "no readable recording" in result.stderr and "Traceback" not in result.stderr
    empty = tmp_path / "empty"
    empty.mkdir()
    assert invoke("report", empty).exit_code == 1


def test_recording_without_steps_is_mode_null(tmp_path, seeds):
    path = tmp_path / "driver.mcap"
    n = write_driver_like(seeds[0], path)
    result = invoke("report", path, seeds[0], "--format", "json")
    assert result.exit_code == 0
    assert "no phases and no /manipulation/step: one row of the whole recording" in result.stderr
    assert "(use --phases START-END:with,END-:without or --phase-topic TOPIC)" in result.stderr
    rows = strict_json(result.stdout)
    null = [r for r in rows if r["use_curvatures"] is None]
    assert len(null) == 1 and null[0]["object"] == "driver" and null[0]["iterations"] == n
    assert 3.0 < null[0]["mean_force_n"] < 5.0 and null[0]["compute_ms_per_iteration"] is None
    assert null[0]["time_basis"] == "measured"
    table = invoke("report", path).stdout
    assert "over the whole recording (no phases)" in table and "measured time per iteration" in table


# -------------------------------------------------------------------------- plots


def test_plots_are_pngs(tmp_path, seeds):
    out = tmp_path / "figures"
    result = invoke("report", *seeds, "--plots", out)
    assert result.exit_code == 0, result.output
    pngs = sorted(out.iterdir())
    assert [p.name for p in pngs] == ["circle-1.png", "circle-2.png"]
    from PIL import Image

    for p in pngs:
        assert p.read_bytes()[:8] == PNG_MAGIC
        with Image.open(p) as im:
            width, height = im.size
            assert width == 1050 and 1.8 * width < height < 2.6 * width  # one column (3.5 in) at 300 dpi
            assert np.unique(np.asarray(im.convert("L"))).size > 20  # drawn, not blank
    assert invoke("report", *seeds, "--plots", tmp_path / "no" / "such").exit_code == 2
    (tmp_path / "file").write_text("")
    assert invoke("report", *seeds, "--plots", tmp_path / "file").exit_code == 2


# ---------------------------------------------------------------------- streaming


def test_memory_does_not_grow_with_files(seeds):
    quiet = lambda text: None  # noqa: E731
    table_rows(seeds * 2, quiet)  # warm up (imports, caches)

    def peak(paths):
        tracemalloc.start()
        try:
            table_rows(paths, quiet)
            return tracemalloc.get_traced_memory()[1]
        finally:
            tracemalloc.stop()

    assert peak(seeds * 6) < 1.5 * peak(seeds * 2)


def test_same_file_twice_counts_once(seeds):
    result = invoke("report", seeds[0], seeds[0], seeds[0].parent, "--format", "json")
    assert result.exit_code == 0
    assert [r["runs"] for r in strict_json(result.stdout)] == [2, 2]  # seeds[0] once, and seeds[1] from the folder
    assert "given more than once, read once" in result.stderr


def test_the_same_run_under_two_names_counts_once(seeds, tmp_path):
    """Copies of one run (or a sweep resumed with another spelling of a value) would count
    one seed twice and narrow the intervals."""
    for name in ("a.mcap", "b.mcap"):
        shutil.copy(seeds[0], tmp_path / name)
    shutil.copy(seeds[1], tmp_path / "c.mcap")
    result = invoke("report", tmp_path, "--format", "json")
    assert result.exit_code == 0
    assert [r["runs"] for r in strict_json(result.stdout)] == [2, 2]
    assert "b.mcap: the same run as" in result.stderr and "a.mcap" in result.stderr and "counted once" in result.stderr


def test_runs_are_grouped_by_every_parameter_that_differs():
    from tactile_cli.views.table1 import ModeSummary, format_markdown
    from tactile_cli.views.table1_read import run_parameters

    def run(file, force, var, seed, mu="0.4"):
        params = run_parameters({"seed": seed, "tool_version": "x", "paper.force_n": force, "paper.mu": mu,
                                 "controller.force_target_n": force, "plant.friction": "1.0"})
        return ModeSummary(file, "circle", True, float(force), var, 10, 60.0, 1.0, params)

    runs = [run("a", "3.0", 0.01, "1"), run("b", "4.0", 0.02, "1"), run("c", "3.0", 0.03, "2"),
            run("d", "4.0", 0.04, "2"), ModeSummary("e", "ellipse", True, 4.0, 0.1, 10, 60.0, 1.0,
                                                     run_parameters({"paper.force_n": "4.0", "seed": "0"}))]
    rows = aggregate(runs)
    assert [(r["object"], r["varying"], r["runs"]) for r in rows] == [
        ("circle", {"force_n": 3.0}, 2), ("circle", {"force_n": 4.0}, 2), ("ellipse", {}, 1)]
    assert rows[0]["mean_force_n"] == 3.0 and rows[1]["force_variance_n2"] == pytest.approx(0.03)
    assert format_markdown(rows).splitlines()[0] == "| | circle (force_n=3.0) | circle (force_n=4.0) | ellipse |"
    assert "seed" not in runs[0].parameters and "controller.force_target_n" not in runs[0].parameters


def test_intervals_of_positive_quantities_stay_above_zero():
    from tactile_cli.views.table1 import ModeSummary

    rows = aggregate([ModeSummary(str(i), "x", True, 4.0, var, 10, 60.0, ms, {})
                      for i, (var, ms) in enumerate([(1e-4, 0.01), (5e-3, 0.9), (2e-4, 0.02)])])
    (row,) = rows
    for key in ("force_variance_n2", "compute_ms_per_iteration"):
        lo, hi = row[f"{key}_ci95"]
        assert 0 < lo < hi
    with_zero = aggregate([ModeSummary(str(i), "x", True, 4.0, var, 10, 60.0, 1.0, {}) for i, var in
                           enumerate([0.0, 5e-3])])[0]["force_variance_n2_ci95"]
    assert with_zero[0] == 0.0 and with_zero[1] > 0


def test_aggregate_keeps_object_order():
    from tactile_cli.views.table1 import ModeSummary

    rows = aggregate([ModeSummary("b.mcap", "b", True, 4.0, 0.1, 10, 60.0, 1.0),
                      ModeSummary("a.mcap", "a", False, 4.0, 0.2, 10, 60.0, 1.0),
                      ModeSummary("b2.mcap", "b", False, 4.0, 0.4, 12, 60.0, math.nan)])
    assert [(r["object"], r["use_curvatures"]) for r in rows] == [("b", True), ("b", False), ("a", False)]
    assert rows[0]["force_variance_ratio"] == pytest.approx(0.25) and rows[2]["force_variance_ratio"] is None
    assert rows[1]["compute_ms_per_iteration"] is None


def test_a_recording_whose_curvatures_were_never_used_is_said(tmp_path):
    out = tmp_path / "short.mcap"
    made = invoke("simulate", "--plant", "ideal", "--object", "circle", "--protocol", "+0.2c",
                  "-q", "-o", out)
    assert made.exit_code == 0 and "yes, unused" in made.stdout
    result = invoke("report", out)
    assert result.exit_code == 0
    assert "its segments with curvatures never used one" in result.stderr
    assert "never used" not in invoke("report", SAMPLES / "circle.mcap").stderr
