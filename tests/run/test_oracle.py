"""The oracle ablation: the true curvatures handed to the controller, recorded, refused without truth."""

import json
import math

import numpy as np
import pytest
from click.testing import CliRunner

from tactile_cli.cli import cli
from tactile_cli.errors import ParameterError
from tactile_cli.experiment.claim import Design, first_runs, oracle_runs, paired_protocol, per_object
from tactile_cli.experiment.report import format_claim
from tactile_cli.experiment.scoring import ModeScore
from tactile_cli.model.records import TruthRecord
from tactile_cli.recording import read_recording
from tactile_cli.recording.metadata import decode
from tactile_cli.recording.reader import read_metadata
from tactile_cli.run import runner
from tactile_cli.run.options import run_config


@pytest.fixture(scope="module")
def oracle_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("oracle") / "ellipse.mcap"
    result = CliRunner().invoke(cli, ["simulate", "--quiet", "--object", "ellipse", "--curvatures", "oracle",
                                      "--protocol", "+5,-5c", "-o", str(out)], catch_exceptions=False)
    assert result.exit_code == 0, result.output
    return out, result


def test_the_oracle_is_never_the_default_and_is_recorded_in_the_metadata(oracle_run, tmp_path):
    out, result = oracle_run
    assert "curvatures = oracle" in result.output  # said when it runs (stderr is mixed in)
    assert decode(read_metadata(out)).curvatures == "oracle"
    info = CliRunner().invoke(cli, ["info", str(out), "--format", "json"])
    assert info.exit_code == 0
    data = json.loads(info.output)
    assert data["curvatures"] == "oracle" and data["run"]["curvatures"] == "oracle"
    assert "curvatures = oracle" in CliRunner().invoke(cli, ["info", str(out)]).output
    assert run_config({"object": "circle"}).curvatures == "estimated"
    from tactile_cli.run.metadata import encode_run

    assert "curvatures" not in encode_run(run_config({"object": "circle"}))  # a plain run's metadata as before


def test_the_controllers_circle_is_the_truths_at_every_iteration_that_used_the_oracle(oracle_run):
    rec = read_recording(oracle_run[0])
    truth = {t.stamp_ns: t for t in rec.truth}
    used = 0
    for step in rec.steps:
        for i, fit in enumerate(step.fits):
            if step.use_curvatures and step.stage:
                assert fit.oracle  # every circle of stage 2 was given, none estimated
            if fit.oracle and fit.used:
                used += 1
                radius = truth[step.stamp_ns].contact_radius_m[i]
                assert fit.radius_m == pytest.approx(radius, rel=1e-12)
                assert fit.curvature_per_m == pytest.approx(1.0 / radius, rel=1e-12)
    assert used > 50
    assert not any(f.oracle for s in rec.steps if not s.use_curvatures for f in s.fits)


def test_fit_tells_an_oracle_run_and_does_not_compare_its_given_circles(oracle_run):
    result = CliRunner().invoke(cli, ["fit", str(oracle_run[0])])
    assert result.exit_code == 0, result.output
    assert "an oracle run" in result.output and "given by the oracle" in result.output
    assert "DIFFER" not in result.output


def test_the_oracle_is_refused_where_there_is_no_truth(monkeypatch):
    config = run_config({"object": "circle", "curvatures": "oracle"})
    monkeypatch.setattr(runner.Plant, "has_truth", False)
    with pytest.raises(ParameterError, match="needs the plant's true contacts") as exc:
        runner.run(config)
    assert exc.value.field == "curvatures"
    runner.run(run_config({"object": "circle", "max_iterations": 1, "protocol": "+5"}))  # no oracle: no truth needed


def test_a_bad_curvatures_value_is_one_line_and_exit_2(tmp_path):
    result = CliRunner().invoke(cli, ["simulate", "--curvatures", "true", "-o", str(tmp_path / "x.mcap")])
    assert result.exit_code == 2 and "Traceback" not in result.output
    cfg = tmp_path / "c.toml"
    cfg.write_text('curvatures = "perfect"\n')
    result = CliRunner().invoke(cli, ["simulate", "--config", str(cfg), "-o", str(tmp_path / "x.mcap")])
    assert result.exit_code != 0 and "curvatures" in result.output and "Traceback" not in result.output
    # reading a recording has no oracle to give: the option is not one of fit's
    assert CliRunner().invoke(cli, ["fit", "--curvatures", "oracle", "x.mcap"]).exit_code == 2


def test_the_true_curvature_of_a_truth_sample():
    t = TruthRecord(0, np.zeros(3), np.zeros((2, 2)), np.array([0.02, math.inf]), np.zeros(2))
    assert runner.oracle_curvatures(t) == (50.0, 0.0)
    t = TruthRecord(0, np.zeros(3), np.zeros((2, 2)), np.array([math.nan, 0.0]), np.zeros(2))
    k1, k2 = runner.oracle_curvatures(t)
    assert math.isnan(k1) and k2 == math.inf


def test_a_sweep_passes_the_oracle_down_to_its_runs():
    from tactile_cli.sweep import grid

    g = grid.make_grid({"parameters": {"curvatures": ["estimated", "oracle"]}}, None, ("circle",), 1, {})
    runs = grid.expand(g)
    assert sorted(r.config.curvatures for r in runs) == ["estimated", "oracle"]
    assert any("curvatures=oracle" in r.name for r in runs)


def test_the_claims_oracle_rows_pair_the_oracle_runs_with_the_same_runs_without():
    design = Design(("circle",), 5, "ideal", oracle=True)
    names = [r.name for r in first_runs(design)]
    assert len(names) == len(set(names)) == len(first_runs(Design(("circle",), 5, "ideal"))) + 5
    assert all(r.config.curvatures == "oracle" and dict(r.parameters)["protocol"] == paired_protocol(True)
               for r in oracle_runs(design))
    score = lambda v, used=50: ModeScore(True, 100, 4.0, v, v, 10.0, used)  # noqa: E731
    without = lambda v: ModeScore(False, 100, 4.0, v, v, 10.0, 0)  # noqa: E731
    first = {}
    for s in range(5):
        first[("circle", paired_protocol(True), s)] = {True: score(0.010)}
        first[("circle", paired_protocol(False), s)] = {False: without(0.010 + 0.001 * s)}
        first[("circle", paired_protocol(True) + " oracle", s)] = {True: score(0.002 + 0.0001 * s)}
    row = per_object(design, first, None, "circle", "circle", 4.0)
    assert row["oracle"]["pairs"] == 5 and row["oracle"]["ratio"] == pytest.approx(0.0022 / 0.012)
    assert row["oracle"]["ratio_ci95"] is not None and row["oracle_verdict"].startswith("lower with curvatures")
    text = format_claim([row])
    assert "**ratio oracle / without** (95 % CI)" in text and "oracle / without: lower" in text
    plain = per_object(Design(("circle",), 5, "ideal"), first, None, "circle", "circle", 4.0)
    assert "oracle" not in plain and "oracle" not in format_claim([plain]).split("Paired runs")[0]
