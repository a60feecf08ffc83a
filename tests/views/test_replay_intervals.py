"""The rerun view of every used curvature with its 95 % interval (online and offline)."""

from __future__ import annotations

import math
import pathlib

import numpy as np
import pytest

rr = pytest.importorskip("rerun")
from tests.helpers.rrd import Rrd  # noqa: E402
from tactile_cli.offline.fit import fit_recording  # noqa: E402
from tactile_cli.recording import decode, read_recording  # noqa: E402
from tactile_cli.views import replay_viewer as replay  # noqa: E402
from tactile_cli.views.replay_data import curvature_intervals  # noqa: E402

SAMPLE = pathlib.Path(__file__).resolve().parents[2] / "recordings" / "circle.mcap"


def test_the_curvature_and_its_interval_are_series(tmp_path):
    recording = read_recording(SAMPLE)
    rrd = Rrd(replay.save_rrd(recording, tmp_path / "circle.rrd"))
    for name in ("f1", "f1_low", "f1_high", "f2", "f2_low", "f2_high"):
        assert rrd.rows(f"series/curvature/{name}") == len(recording.steps)
    assert rrd.rows("series/curvature/true_f1") > 0
    stamps, values = curvature_intervals(recording, None)
    used = np.isfinite(values[:, 0, 0])
    assert used.sum() > 100 and np.all(values[used, 0, 1] <= values[used, 0, 0])
    assert np.all(values[used, 0, 0] <= values[used, 0, 2])


def test_the_offline_fits_intervals_replace_the_controllers():
    recording = read_recording(SAMPLE)
    info = decode(recording.metadata)
    result = fit_recording(recording.measurements, info.controller, info.hand, info.layout)
    _, online = curvature_intervals(recording, None)
    _, offline = curvature_intervals(recording, result)
    k = len(recording.steps) // 2
    assert math.isfinite(offline[k, 0, 0]) and offline[k, 0, 0] != online[k, 0, 0]  # the smoothed estimate
    assert offline[k, 0, 1] < 1 / 0.015 < offline[k, 0, 2]  # holding the circle's truth
