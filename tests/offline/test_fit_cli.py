"""Tests of ``tactile fit`` (tactile_cli.fitcmd + the fit half of tactile_cli.report), via CliRunner."""

from __future__ import annotations

import csv
import io
import math
import pathlib
import sys
import types

import pytest
from click.testing import CliRunner
from mcap_ros2.writer import Writer as Ros2Writer

from tactile_cli.recording import schema as R
from tactile_cli.offline.fit import fit_recording
from tests.helpers.cli import invoke, strict_json, calibration
from tactile_cli.cli import cli
from tactile_cli.cli.fit import fit
from tactile_cli.estimation.fits import FIT_METHODS
from tactile_cli.recording import RecordingWriter, read_recording
from tactile_cli.model.records import Ending, RunStatus
from tactile_cli.offline.fit import refit

SAMPLES = pathlib.Path(__file__).resolve().parents[2] / "recordings"
ELLIPSE = SAMPLES / "ellipse.mcap"
FINGER_KEYS = {"finger", "radius_m", "curvature_per_m", "center_o_m", "points"}
TOP_KEYS = {"fingers", "iterations", "method", "window", "file", "warnings"}
ITERATION_KEYS = {"iteration", "stamp_ns", "skipped", "force_n", "gamma_rad", "gamma_paper_rad", "s_m",
                  "p_contact_w", "p_mapped_o", "mapping_flagged", "fits"}
FIT_KEYS = {"finger", "ok", "used", "radius_m", "curvature_per_m", "center_o_m", "rms_m", "curvature_std_per_m",
            "points", "reason"}


@pytest.fixture(scope="module")
def ellipse_json():
    result = CliRunner().invoke(fit, [str(ELLIPSE), "--format", "json"], catch_exceptions=False)
    assert result.exit_code == 0, result.output
    return strict_json(result.stdout)


@pytest.fixture(scope="module")
def fresh(tmp_path_factory):
    """A short run made now (the sample files may predate code changes): stage 2 from k = 9."""
    out = tmp_path_factory.mktemp("fresh") / "run.mcap"
    result = CliRunner().invoke(cli, ["simulate", "--object", "ellipse", "--protocol", "+3c,0", "--window", "8",
                                      "--seed", "1", "-q", "-o", str(out)], catch_exceptions=False)
    assert result.exit_code == 0, result.output
    return out


_ROLLING = {}


def rolling_fit(path) -> dict:
    """``tactile fit PATH --method rolling --format json`` (made once per file)."""
    if path not in _ROLLING:
        _ROLLING[path] = strict_json(invoke("fit", path, "--format", "json", "--method", "rolling").stdout)
    return _ROLLING[path]


def write_driver_like(src: pathlib.Path, dst: pathlib.Path, tactile_offset_ns: int = 2_000_000,
                      pads=(3, 5)) -> int:
    """What a ROS 2 SDH2 driver records: only /joint_states and /tactile_data, no metadata.

    Joint names in another order than ours; tactile stamps a little after the joint stamps;
    the distal pads of f1 and f2 as matrices ``pads``.
    """
    ms = read_recording(src, topics="measurements").measurements
    names = list(reversed(R.ALL_JOINT_NAMES))
    with open(dst, "wb") as f:
        w = Ros2Writer(f)
        js = w.register_msgdef(R.TYPE_JOINT_STATE, R.MSGDEFS[R.TYPE_JOINT_STATE])
        ts = w.register_msgdef(R.TYPE_TACTILE, R.MSGDEFS[R.TYPE_TACTILE])
        for m in ms:
            value = dict(zip(R.JOINT_NAMES, m.joints_rad.tolist()), sdh_knuckle_joint=math.pi / 2)
            w.write_message(R.TOPIC_JOINTS, js, {
                "header": _header(m.stamp_ns), "name": names,
                "position": [value.get(n, 0.0) for n in names], "velocity": [], "effort": []},
                log_time=m.stamp_ns)
            t = m.stamp_ns + tactile_offset_ns
            matrices = []
            for mid in range(6):
                cy = 13 if mid % 2 else 14
                data = {pads[0]: m.texels1, pads[1]: m.texels2}.get(mid)
                matrices.append({"matrix_id": mid, "cells_x": 6, "cells_y": cy,
                                 "tactile_array": [0] * 6 * cy if data is None else data.ravel().tolist()})
            w.write_message(R.TOPIC_TACTILE, ts, {"header": _header(t), "tactile_matrix": matrices}, log_time=t)
        w.finish()
    return len(ms)


def _header(stamp_ns: int) -> dict:
    return {"stamp": {"sec": stamp_ns // 10**9, "nanosec": stamp_ns % 10**9}, "frame_id": ""}


# ------------------------------------------------------------------------------ formats


def test_help_has_examples():
    for name in ("fit", "report"):
        result = invoke(name, "--help")
        assert result.exit_code == 0 and "Example" in result.output


def test_table(tmp_path):
    result = invoke("fit", ELLIPSE)
    assert result.exit_code == 0, result.output
    out = result.stdout
    n = len(read_recording(ELLIPSE).measurements)
    assert f"{n} iterations" in out and "radius [mm]" in out and "centre in O [mm]" in out
    for method in FIT_METHODS:  # the comparison against truth
        assert f"\n{method} " in out
    assert "gamma RMS: rolling estimator" in out and "paper Eq. (2)" in out
    assert "online circles" in out


def test_json_keys(ellipse_json):
    j = ellipse_json
    assert TOP_KEYS | {"truth", "methods", "online_check"} <= set(j)
    assert [f["finger"] for f in j["fingers"]] == [1, 2]
    for f in j["fingers"]:
        assert FINGER_KEYS <= set(f)
        # pad offline: the readings its kernel used, every circle fit: the window's mapped points
        assert f["radius_m"] > 0 and len(f["center_o_m"]) == 2 and f["points"] >= j["window"]
        assert f["curvature_per_m"] == pytest.approx(1 / f["radius_m"])
        assert f["curvature_low_per_m"] < f["curvature_per_m"] < f["curvature_high_per_m"]
    assert len(j["iterations"]) == len(read_recording(ELLIPSE).measurements)
    for it in j["iterations"]:
        assert set(it) == ITERATION_KEYS
        for fe in it["fits"]:
            assert FIT_KEYS <= set(fe)
    assert [it["iteration"] for it in j["iterations"]] == list(range(len(j["iterations"])))
    assert set(j["methods"]) == set(FIT_METHODS)
    assert j["methods"][j["method"]] == j["truth"]
    assert {"gamma_rms_deg", "gamma_paper_rms_deg", "mapped_rms_mm", "curvature"} <= set(j["truth"])
    assert j["method"] == "pad" and j["window"] == 30 and j["file"].endswith("ellipse.mcap")  # the sdh2 default
    assert j["contact"] == {"lost_measurements": [0, 0], "liftoffs": [0, 0], "restarts": 0, "text": ""}


def test_csv_one_row_per_iteration():
    result = invoke("fit", ELLIPSE, "--format", "csv")
    assert result.exit_code == 0
    rows = list(csv.DictReader(io.StringIO(result.stdout)))
    assert len(rows) == len(read_recording(ELLIPSE).measurements)
    assert {"iteration", "force_n", "gamma_rad", "f1_radius_m", "f2_center_o_y_m", "p_mapped_o2_x_m"} <= set(rows[0])
    assert float(rows[-1]["f1_radius_m"]) > 0


def test_window_and_method_change_the_result(ellipse_json):
    base = ellipse_json["fingers"]
    w = strict_json(invoke("fit", ELLIPSE, "--format", "json", "--window", "12", "--method", "rolling").stdout)
    g = strict_json(invoke("fit", ELLIPSE, "--format", "json", "--method", "geometric").stdout)
    assert w["window"] == 12 and g["method"] == "geometric"
    assert w["fingers"][0]["points"] == 12
    for other in (w, g):
        assert [f["radius_m"] for f in other["fingers"]] != [f["radius_m"] for f in base]
        assert "online_check" not in other  # not the recording's own method and window


def test_refit_equals_fit_recording():
    rec = read_recording(ELLIPSE)
    meta = rec.metadata
    args = (rec.measurements, *calibration(meta))
    direct = fit_recording(*args, method="tangent", window=15)
    reused = refit(fit_recording(*args, method="rolling", window=15), "tangent")
    assert reused.method == "tangent"
    for a, b in zip(direct.iterations, reused.iterations):
        assert len(a.fits) == len(b.fits)
        for ea, eb in zip(a.fits, b.fits):
            fa, fb = ea.fit, eb.fit
            assert (ea.radius_m, ea.why, fa.ok) == (eb.radius_m, eb.why, fb.ok)
            assert fa.curvature_per_m == fb.curvature_per_m or (math.isnan(fa.curvature_per_m)
                                                                and math.isnan(fb.curvature_per_m))


# ------------------------------------------------------------------ online == offline


def test_offline_circles_equal_online(fresh):
    result = invoke("fit", fresh, "--format", "json")
    assert result.exit_code == 0
    check = strict_json(result.stdout)["online_check"]
    assert check["compared"] > 0 and check["agree"], check
    assert check["flag_mismatches"] == 0 and check["missing"] == 0
    for key in ("max_abs_diff_radius_m", "max_abs_diff_curvature_per_m", "max_abs_diff_center_o_m"):
        assert check[key] <= 1e-9
    assert "agree" in invoke("fit", fresh).stdout
    assert "warning" not in result.stderr


# ------------------------------------------------------------ driver-like recordings


def test_recording_with_only_joints_and_texels(tmp_path, ellipse_json):
    path = tmp_path / "driver.mcap"
    n = write_driver_like(ELLIPSE, path)
    result = invoke("fit", path, "--format", "json")
    assert result.exit_code == 0, result.output
    j = strict_json(result.stdout)
    assert len(j["iterations"]) == n
    assert "truth" not in j and "methods" not in j and "online_check" not in j
    # same joints and texels, SDH2 defaults = the sample's parameters: the same circles (of the
    # rolling estimate: the pad model reads the frames' own stamps, which the driver's clock set)
    assert j["method"] == "pad"
    j = strict_json(invoke("fit", path, "--format", "json", "--method", "rolling").stdout)
    for a, b in zip(j["fingers"], rolling_fit(ELLIPSE)["fingers"]):
        assert a["radius_m"] == pytest.approx(b["radius_m"], rel=1e-12)
    table = invoke("fit", path).stdout
    assert "against /truth" not in table and "online circles" not in table


def test_pads_that_never_carry_load_name_the_ones_that_do(tmp_path, ellipse_json):
    path = tmp_path / "v1layout.mcap"
    write_driver_like(ELLIPSE, path, pads=(1, 5))  # the raw DSA numbering: f1's distal pad as matrix 1
    result = invoke("fit", path, "--format", "json")
    assert result.exit_code == 0
    assert "matrix 3 never carries load, matrix 1 does" in result.stderr and "(use --pads 1,5)" in result.stderr
    assert strict_json(result.stdout)["fingers"][0]["radius_m"] is None
    report = invoke("report", path)  # report reads with the same options: the same advice
    assert "matrix 3 never carries load, matrix 1 does" in report.stderr and "(use --pads 1,5)" in report.stderr
    fixed = strict_json(invoke("fit", path, "--format", "json", "--pads", "1,5").stdout)
    rolling = strict_json(invoke("fit", path, "--format", "json", "--pads", "1,5", "--method", "rolling").stdout)
    for a, b in zip(rolling["fingers"], rolling_fit(ELLIPSE)["fingers"]):
        assert a["radius_m"] == pytest.approx(b["radius_m"], rel=1e-12)
    config = tmp_path / "hand.toml"
    config.write_text("pads = [1, 5]\n")
    assert strict_json(invoke("fit", path, "--format", "json", "--config", config).stdout)["fingers"] == fixed["fingers"]
    for bad in ("3", "3,3", "a,b", "1,2,3"):
        assert invoke("fit", path, "--pads", bad).exit_code == 2
    config.write_text("pads = [1, 5]\npad = 3\n")
    result = invoke("fit", path, "--config", config)
    assert result.exit_code == 2 and "hand.toml: pad: unknown key" in result.stderr


def test_truncated_recording_warns(tmp_path):
    src = read_recording(ELLIPSE)
    part = tmp_path / "cut.mcap"
    meta = {k: src.metadata[k] for k in ("tactile.run", "tactile.sensor")}
    with RecordingWriter(part, metadata=meta, chunk_size=8 * 1024, compression="none") as w:
        for m in src.measurements:
            w.write_measurement(m)
        w.close(RunStatus(True, Ending.COMPLETE, 0))
    data = part.read_bytes()
    part.write_bytes(data[: int(len(data) * 0.7)])
    result = invoke("fit", part, "--format", "json")
    assert result.exit_code == 0, result.output
    assert "warning: " in result.stderr and "truncated" in result.stderr
    j = strict_json(result.stdout)
    assert 0 < len(j["iterations"]) < len(src.measurements)
    assert any("truncated" in w for w in j["warnings"])


# --------------------------------------------------------------------------- errors


def test_missing_file_is_one_line_exit_1(tmp_path):
    missing = tmp_path / "nope.mcap"
    result = invoke("fit", missing)
    assert result.exit_code == 1
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and str(missing) in lines[0] and "Traceback" not in result.stderr


def test_not_mcap_exit_1(tmp_path):
    bad = tmp_path / "notes.mcap"
    bad.write_text("hello")
    result = invoke("fit", bad)
    assert result.exit_code == 1 and str(bad) in result.stderr


@pytest.mark.parametrize("args", [("--window", "2"), ("--method", "magic"), ("--format", "xml")])
def test_bad_options_exit_2(args):
    assert invoke("fit", ELLIPSE, *args).exit_code == 2


def test_output_file_atomic_and_no_overwrite(tmp_path):
    out = tmp_path / "fit.json"
    result = invoke("fit", ELLIPSE, "--format", "json", "--output", out)
    assert result.exit_code == 0 and result.stdout == ""
    first = strict_json(out.read_text())
    assert len(first["fingers"]) == 2
    again = invoke("fit", ELLIPSE, "--format", "json", "--output", out)
    assert again.exit_code == 2 and "exists" in again.stderr
    clash = invoke("fit", ELLIPSE, "--format", "csv", "--output", out, "--force")
    assert clash.exit_code == 2 and "does not match" in clash.stderr  # a CSV table in a .json file: refused
    assert strict_json(out.read_text()) == first
    csv_out = tmp_path / "fit.csv"
    assert invoke("fit", ELLIPSE, "--output", csv_out).exit_code == 0  # the format from the suffix
    assert csv_out.read_text().startswith("iteration,")
    assert oct(csv_out.stat().st_mode & 0o777) == oct(0o666 & ~_umask())  # the umask, not 0600
    assert sorted(p.name for p in tmp_path.iterdir()) == ["fit.csv", "fit.json"]  # no temporary files left
    assert invoke("fit", ELLIPSE, "--output", tmp_path / "no" / "such" / "dir.txt").exit_code == 2


def _umask() -> int:
    import os

    mask = os.umask(0)
    os.umask(mask)
    return mask


def test_rerun_export(tmp_path, monkeypatch):
    calls = []

    def save_replay(recording, path, selection=None, fit=None, force=False):
        calls.append((recording, path, fit))
        pathlib.Path(path).write_bytes(b"rrd")
        return types.SimpleNamespace(target=pathlib.Path(path), warnings=())

    fake = types.SimpleNamespace(save_replay=save_replay, OfflineFit=lambda *a: a)
    monkeypatch.setitem(sys.modules, "tactile_cli.views.replay_viewer", fake)
    out = tmp_path / "run.rrd"
    result = invoke("fit", ELLIPSE, "--rerun", out, "--method", "tangent")
    assert result.exit_code == 0, result.output
    (recording, path, fit), = calls
    assert path == out and recording == ELLIPSE and fit == ("tangent", None, None, {})
    assert invoke("fit", ELLIPSE, "--rerun", out).exit_code == 2  # exists, no --force


def test_rerun_unavailable_is_a_clear_error(tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "tactile_cli.views.replay_viewer", None)  # import fails
    result = invoke("fit", ELLIPSE, "--rerun", tmp_path / "run.rrd")
    assert result.exit_code == 1
    assert "--rerun" in result.stderr and "Traceback" not in result.stderr


def test_short_run_has_nothing_to_compare(tmp_path):
    out = tmp_path / "short.mcap"
    assert invoke("simulate", "--object", "circle", "--protocol", "+1c", "-q", "-o", out).exit_code == 0
    result = invoke("fit", out, "--format", "json")
    check = strict_json(result.stdout)["online_check"]
    assert check["compared"] == 0 and check["agree"] and "warning" not in result.stderr
    assert "never reached stage 2" in invoke("fit", out).stdout


def test_rerun_export_for_real(tmp_path):
    pytest.importorskip("rerun")
    from tests.helpers.rrd import Rrd

    out = tmp_path / "run.rrd"
    result = invoke("fit", ELLIPSE, "--format", "json", "--rerun", out, "--method", "geometric")
    assert result.exit_code == 0, result.output
    assert "wrote" in result.stderr and len(strict_json(result.stdout)["fingers"]) == 2
    rrd = Rrd(out)
    n = len(read_recording(ELLIPSE).measurements)
    assert rrd.rows("object/circles") == n  # one row per iteration, the offline fits
    labels = [label for row in rrd.column("object/circles", "Ellipses2D:labels") for label in (row or [])]
    assert labels and all("(offline geometric)" in label for label in labels)


def test_joint_stiffness_override_changes_the_compensation(tmp_path):
    # the ideal plant's compliance is its joints' (40, 8 N m/rad, the controller's default calibration)
    ideal = tmp_path / "ideal.mcap"
    assert invoke("simulate", "--quiet", "--plant", "ideal", "--object", "ellipse", "-o", str(ideal)).exit_code == 0
    base = strict_json(invoke("fit", ideal, "--format", "json").stdout)
    rigid = strict_json(invoke("fit", ideal, "--format", "json", "--joint-stiffness", "inf,inf").stdout)
    # without the compliance compensation the orientation estimate tracks the truth worse
    assert rigid["truth"]["gamma_rms_deg"] > 2 * base["truth"]["gamma_rms_deg"]
    assert "online_check" not in rigid or rigid["online_check"] is None
    # the sdh2 sample's joints are stiffer (400, 80: the recorded calibration, its plant's); the
    # first simulated hand's (40, 8) over-compensates them: the override changes the estimate
    sdh2 = strict_json(invoke("fit", ELLIPSE, "--format", "json", "--joint-stiffness", "40,8").stdout)
    default = strict_json(invoke("fit", ELLIPSE, "--format", "json").stdout)
    assert sdh2["truth"]["gamma_rms_deg"] != default["truth"]["gamma_rms_deg"]
    bad = CliRunner().invoke(cli, ["fit", str(ELLIPSE), "--joint-stiffness", "40"])
    assert bad.exit_code == 2 and "--joint-stiffness" in bad.output


def test_calibration_given_for_a_recording_without_one(tmp_path):
    path = tmp_path / "driver.mcap"
    write_driver_like(ELLIPSE, path)
    base = invoke("fit", path, "--format", "json")
    assert "no tactile.sensor" in base.stderr and "no joint calibration" in base.stderr
    doubled = invoke("fit", path, "--format", "json", "--force-per-count-mn", str(2 * 2.9e3 / 4095))
    assert "no tactile.sensor" not in doubled.stderr
    f0, f1 = (strict_json(r.stdout)["iterations"][0]["force_n"] for r in (base, doubled))
    assert f1 == pytest.approx(2 * f0)
    config = tmp_path / "hand.toml"
    config.write_text('joint_stiffness = [inf, inf]\nforce_per_count_mn = 0.708\n')
    rigid = invoke("fit", path, "--format", "json", "--config", config)
    assert rigid.exit_code == 0 and "no joint calibration" not in rigid.stderr
    assert strict_json(rigid.stdout)["fingers"] != strict_json(base.stdout)["fingers"]
    assert invoke("fit", path, "--force-per-count-mn", "-1").exit_code == 2


def test_a_recording_with_truth_and_an_unusable_sample_is_scored_without_it():
    # a calibration that leaves some samples below the contact threshold: their fits are
    # skipped by every method scored against the truth (this once raised KeyError)
    result = CliRunner().invoke(fit, [str(ELLIPSE), "--format", "json", "--force-per-count-mn", "0.01"],
                                catch_exceptions=False)
    assert result.exit_code == 0, result.output
    data = strict_json(result.stdout)
    assert any(it["skipped"] for it in data["iterations"])
    assert set(data["methods"]) == set(FIT_METHODS)


def test_pads_read_the_wrong_way_round_are_named_and_not_blamed_on_the_code():
    result = CliRunner().invoke(fit, [str(ELLIPSE), "--pads", "5,3"], catch_exceptions=False)
    assert result.exit_code == 0, result.output
    err = result.stderr
    assert "both fingers' circles are concave" in err and "(use --pads 3,5)" in err
    assert "another version of the code" not in err  # its steps came from other pads: not compared
    right = CliRunner().invoke(fit, [str(ELLIPSE)], catch_exceptions=False)
    assert "concave" not in right.stderr
