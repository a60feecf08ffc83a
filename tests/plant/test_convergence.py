"""The default physics step converges: the claim experiment's figures at dt and dt/2 agree.

``python -m benchmarks converge`` measures it over seeds, objects and both profiles; here one
paired run per step at a fixed seed, on the figures that are stable at one seed (mean force,
iterations, true turn per iteration, peak true contact force; the force variance, heavy-tailed
over seeds, within a looser tolerance). At the old 2 ms step these fail by far (the peak true
force 40-50 % high, the variance 15-35x).
"""

import math

import pytest

from benchmarks import converge
from tactile_cli.experiment import calibrate
from tactile_cli.plant.profiles import PROFILES

#: how far each figure of one seed at dt may be from dt/2's (relative)
ONE_SEED_TOLERANCE = {"mean_force_n": 0.02, "iterations": 0.10, "turn_per_iteration_deg": 0.05,
                      "peak_force_n": 0.15, "force_variance_n2": 0.5}


def _paired(profile, obj, dt_ms, seed, with_curvatures):
    config = converge.config_of(profile, obj, dt_ms, seed, with_curvatures, {})
    return converge.figures_of_run(config, with_curvatures)


def _compare(profile, obj, seed, with_curvatures):
    dt_ms = PROFILES[profile].plant_class().dt_s * 1e3
    coarse, fine = (_paired(profile, obj, d, seed, with_curvatures) for d in (dt_ms, dt_ms / 2))
    assert coarse["scored"] and fine["scored"] and coarse["complete"] == fine["complete"]
    off = {k: coarse[k] / fine[k] - 1.0 for k in ONE_SEED_TOLERANCE}
    bad = {k: f"{v:+.1%}" for k, v in off.items() if not abs(v) <= ONE_SEED_TOLERANCE[k]}
    assert not bad, f"{profile} {obj} seed {seed}: {dt_ms:g} ms against {dt_ms / 2:g} ms: {bad}"


def test_the_default_step_is_each_profiles_converged_step():
    for profile in PROFILES.values():
        assert profile.plant_class().dt_s == profile.converged_dt_s


def test_the_sdh2_default_step_converges_at_one_seed():
    """The ellipse (a polygon: its contacts are the hardest to integrate), without curvatures, at
    a seed whose figures at twice the default step are off (variance, mean force, turn, peak)."""
    _compare("sdh2", "ellipse", 0, False)


@pytest.mark.slow
@pytest.mark.parametrize("profile", ["sdh2", "ideal"])
@pytest.mark.parametrize("obj", ["circle", "ellipse", "rounded-rectangle"])
def test_the_default_step_converges_for_every_object(profile, obj):
    for seed in (0, 1):
        for mode in (True, False):
            _compare(profile, obj, seed, mode)


def test_the_rule_agrees_within_the_tolerance_or_the_interval():
    assert converge.agrees(1.05, None) and not converge.agrees(0.85, [0.7, 0.95])
    assert converge.agrees(1.5, [0.9, 2.0]) and not converge.agrees(1.5, [1.2, 2.0])
    assert not converge.agrees(math.nan, None)


def _table(values_by_dt, key="force_variance_n2"):
    table = {}
    for dt, values in values_by_dt.items():
        by_seed = {s: {k: 1.0 for k, *_ in converge.FIGURES} for s in range(len(values))}
        for s, v in enumerate(values):
            by_seed[s][key] = v
        table[("sdh2", "circle", dt, False)] = {"by_seed": by_seed, "incomplete": 0, "scored": len(values)}
    return table


def test_the_largest_converged_step_needs_every_smaller_comparison_to_agree():
    assert converge.converged_dt(converge.compare(_table({2.0: [1.05] * 10, 1.0: [1.0] * 10, 0.5: [1.0] * 10})),
                                 "sdh2") == 2.0
    assert converge.converged_dt(converge.compare(_table({2.0: [1.5] * 10, 1.0: [1.0] * 10, 0.5: [1.0] * 10})),
                                 "sdh2") == 1.0
    assert converge.converged_dt(converge.compare(_table({2.0: [1.0] * 10, 1.0: [1.0] * 10, 0.5: [2.0] * 10})),
                                 "sdh2") is None


def test_the_calibration_refuses_a_step_that_has_not_converged():
    converged_ms = PROFILES["sdh2"].converged_dt_s * 1e3
    calibrate.check_step(converged_ms)
    calibrate.check_step(converged_ms / 2)
    with pytest.raises(SystemExit, match="converged step"):
        calibrate.check_step(2.0)
    calibrate.check_step(2.0, allow_unconverged=True)
    with pytest.raises(SystemExit, match="converged step"):
        calibrate.main(["--dt-ms", "2", "--seeds", "1"])


def test_the_calibration_searches_inside_each_parameters_plausible_range():
    for key, values in calibrate.GRID.items():
        spec = calibrate.spec_of(key)
        assert spec.plausible is not None, key
        assert all(spec.in_plausible(v) for v in values), key
        assert spec.in_plausible(calibrate.default_of(key)), key
    for key in calibrate.SENSITIVITY:
        spec = calibrate.spec_of(key)
        assert all(spec.in_plausible(v) for v in calibrate._sensitivity_values(key)), key
