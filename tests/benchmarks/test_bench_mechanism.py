"""The mechanism benchmark's pieces: the penetration into an outline and the loop decomposition."""

import math

import numpy as np
import pytest

from benchmarks.mechanism import autocorrelation, cells_of, decompose, penetration


def test_penetration_is_positive_inside_the_outline_at_its_pose():
    t = np.linspace(0, 2 * math.pi, 720, endpoint=False)
    circle = np.stack([0.01 * np.cos(t), 0.01 * np.sin(t)], axis=1)
    pose = (0.1, 0.2, 0.3)
    d = penetration([[0.1 + 0.009, 0.2], [0.1 - 0.0105, 0.2], [0.1, 0.2]], pose, circle)
    assert d == pytest.approx([0.001, -0.0005, 0.01], abs=2e-6)


def test_the_decomposition_recovers_a_known_loop_and_its_geometric_share():
    rng = np.random.default_rng(0)
    runs = []
    for _ in range(4):
        g = rng.normal(0, 1e-5, 400)
        e = np.zeros(400)
        for k in range(399):
            e[k + 1] = 0.5 * e[k] + 2000.0 * g[k] + rng.normal(0, 0.001)
        runs.append({"e": e.tolist(), "g": g.tolist(), "start": [k == 0 for k in range(400)]})
    d = decompose(runs)
    assert d["a"] == pytest.approx(0.5, abs=0.05) and d["stiffness_n_per_mm"] == pytest.approx(2.0, rel=0.1)
    # variance of the geometric part: 0.02^2 / (1 - 0.25); of the noise: 0.001^2 / 0.75
    assert d["geometric_share"] == pytest.approx(0.02 ** 2 / (0.02 ** 2 + 0.001 ** 2), abs=0.03)
    assert d["geometric_share"] + d["rest_share"] + d["cross_share"] == pytest.approx(1.0)
    acf = autocorrelation(runs)
    assert len(acf) == 10 and acf[0] == pytest.approx(0.5, abs=0.1)


def test_the_map_scales_the_defaults_and_holds_the_default_cell_once():
    base = {"plant.pad_stiffness_n_per_mm": 8.0, "lambda_mm_per_n": 0.25, "sensor.response_scale": 0.5,
            "plant.joint_stiffness_nm_per_rad": [400.0, 80.0]}
    cells = cells_of(base)
    assert len(cells) == 1 + 8 + 2 + 2 and sum(c["axis"] == "default" for c in cells) == 1
    joint = [c["overrides"] for c in cells if c["axis"] == "joint_stiffness"]
    assert {"plant.joint_stiffness_nm_per_rad": [800.0, 160.0]} in joint
