"""``tactile fit`` with the pad-model estimate: its interval's coverage of the truth on a fixed
seed, windows that restart after a lift-off (and say so in fit's and info's summary line)."""

from __future__ import annotations

import dataclasses
import math
import pathlib

import numpy as np
import pytest

from tactile_cli.offline.fit import fit_file, fit_recording
from tactile_cli.recording import RecordingWriter, decode, read_recording
from tests.helpers.cli import invoke, strict_json

SAMPLES = pathlib.Path(__file__).resolve().parents[2] / "recordings"


def test_the_intervals_hold_the_truth_on_a_fixed_seed():
    """recordings/circle.mcap (sdh2, seed 0): the offline pad estimate is within 10 % of the
    truth at the median, on every iteration after the first window, and its 95 % intervals hold
    the truth at least 85 % of the time; the free regression refuses what it cannot fit."""
    report = fit_file(SAMPLES / "circle.mcap")
    assert report.result.method == "pad"
    for score in report.truth.curvature:
        assert score.used_median_rel_error < 0.10 and score.usable_share > 0.8
        assert 0.85 <= score.coverage <= 1.0
    for method in ("geometric", "hyper", "tangent"):
        for score in report.methods[method].curvature:
            assert score.usable_share < 0.1  # refused: the arc is too short for the scatter


@pytest.fixture(scope="module")
def lifted(tmp_path_factory):
    """recordings/circle.mcap with f2 off the object for 10 iterations in the middle."""
    rec = read_recording(SAMPLES / "circle.mcap")
    ms = list(rec.measurements)
    mid = len(ms) // 2
    for k in range(mid, mid + 10):
        ms[k] = dataclasses.replace(ms[k], texels2=np.zeros_like(ms[k].texels2))
    path = tmp_path_factory.mktemp("lift") / "lifted.mcap"
    with RecordingWriter(path, metadata={k: v for k, v in rec.metadata.items() if k != "tactile.status"}) as w:
        for m, t in zip(ms, rec.truth):
            w.write_measurement(m)
            w.write_truth(t)
    return path, mid


def test_a_window_never_spans_a_lift_off(lifted):
    path, mid = lifted
    rec = read_recording(path)
    info = decode(rec.metadata)
    result = fit_recording(rec.measurements, info.controller, info.hand, info.layout, method="rolling")
    its = result.iterations
    assert all(it.obs is None for it in its[mid:mid + 10])
    after = its[mid + 10]
    assert after.obs.restart.startswith("contact regained after") and after.obs.contact == 1
    assert len(after.obs.windows[0]) == 1  # the mapped points of the new contact only
    assert all(len(it.obs.windows[1]) == min(k + 1, info.controller.window)
               for k, it in enumerate(its[mid + 10:mid + 50]))
    pad = fit_recording(rec.measurements, info.controller, info.hand, info.layout, method="pad")
    k = mid + 20
    assert pad.iterations[k].fits[1].fit.n_points <= len(its) - mid - 10  # its kernel: readings after the gap only
    # after the gap the new contact's own readings give the circle (within 15 %: the frames after
    # this lift-off are the run's own, whose pads never unloaded, so their creep did not decay as
    # the pads' model has it do over the 10 empty frames)
    truth = 1 / 0.015
    for i in range(2):
        kappa = [it.fits[i].fit.curvature_per_m for it in pad.iterations[mid + 10:] if it.fits and it.fits[i].usable]
        assert len(kappa) > 100 and np.median(np.abs(np.array(kappa) - truth)) / truth < 0.15


def test_fit_and_info_name_the_lift_off_in_their_summary_line(lifted):
    path, _ = lifted
    table = invoke("fit", path)
    assert table.exit_code == 0, table.output
    first = table.stdout.splitlines()[0]
    assert "f2 lost contact 1 time (10 measurements); curvature windows restarted 1 time" in first
    j = strict_json(invoke("fit", path, "--format", "json").stdout)
    assert j["contact"]["liftoffs"] == [0, 1] and j["contact"]["lost_measurements"] == [0, 10]
    assert j["contact"]["restarts"] == 1
    info = invoke("info", path)
    assert info.exit_code == 0, info.output
    line = next(x for x in info.stdout.splitlines() if x.startswith("samples"))
    assert line.endswith("; f2 lost contact 1 time (10 samples)")
    data = strict_json(invoke("info", path, "--format", "json").stdout)
    assert data["contact"]["liftoffs"] == [0, 1]
    plain = invoke("fit", SAMPLES / "circle.mcap").stdout.splitlines()[0]
    assert "lost contact" not in plain and "restarted" not in plain
