"""Tactile counts are checked where they are decoded, whatever their type (another writer's
``float32`` schema): NaN, infinite and out-of-range counts drop their frame with one warning
that counts them; no numpy warning reaches the user (the suite makes them errors)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from tactile_cli.recording import read_recording
from tactile_cli.recording.samples import NOT_FINITE, NOT_NUMBERS, OUT_OF_RANGE, checked_counts
from tests.helpers import samples as S
from tests.helpers.cli import strict_json
from tests.helpers.mutate import retyped_tactile
from tests.helpers.guarded import run_cli

SAMPLE_NAME = "ellipse.mcap"
TACTILE = "/tactile_data"


@pytest.fixture(scope="module")
def frames(samples) -> tuple[int, int]:
    """The sample's tactile frames (counted by the mcap library) and how many of them are every 10th."""
    n = S.count(samples / SAMPLE_NAME, TACTILE)
    return n, len(range(0, n, 10))


def test_checked_counts_refuse_what_no_12_bit_reading_is():
    assert checked_counts(np.array([0, 4095], np.int16), 4095)[0].dtype == np.int64
    assert checked_counts(np.array([-1, 3], np.int16), 4095)[1] == OUT_OF_RANGE
    assert checked_counts(np.array([1.0, np.nan], np.float32), 4095)[1] == NOT_FINITE
    assert checked_counts(np.array([np.inf], np.float32), 4095)[1] == NOT_FINITE
    assert checked_counts(np.array([3e38], np.float32), 4095)[1] == OUT_OF_RANGE
    assert checked_counts(np.array(["a"]), 4095)[1] == NOT_NUMBERS
    counts, why, rounded = checked_counts(np.array([1.4, 2.6], np.float64), 4095)
    assert counts.tolist() == [1, 3] and why is None and rounded
    assert checked_counts(np.array([], np.float32), 4095)[0].size == 0


@pytest.fixture(scope="module")
def retyped(samples, tmp_path_factory):
    """The sample with float32 counts: as they were, NaN / +inf / 3e38 in every 10th frame."""
    folder = tmp_path_factory.mktemp("retyped")
    src = samples / SAMPLE_NAME
    bad = {"same": None, "nan": np.nan, "inf": np.inf, "huge": 3e38}
    return {name: retyped_tactile(src, folder / f"{name}.mcap",
                                  lambda n, a, v=value: a if v is None or n % 10 else np.full_like(a, v))
            for name, value in bad.items()}


def test_float32_counts_read_as_the_int16_ones(retyped, samples):
    a = read_recording(samples / SAMPLE_NAME, topics="measurements").measurements
    b = read_recording(retyped["same"], topics="measurements").measurements
    assert len(a) == len(b)
    for x, y in zip(a, b):
        assert x.stamp_ns == y.stamp_ns and np.array_equal(x.texels1, y.texels1) and y.texels1.dtype == np.int64


@pytest.mark.parametrize("kind, text", [
    ("nan", "{} tactile frames hold counts that are NaN or infinite (not a 12-bit DSA reading) and were dropped"),
    ("inf", "{} tactile frames hold counts that are NaN or infinite (not a 12-bit DSA reading) and were dropped"),
    ("huge", "{} tactile frames hold counts outside 0 ... 4095 (not a 12-bit DSA reading) and were dropped"),
])
def test_non_finite_counts_drop_their_frames_with_one_warning(retyped, frames, kind, text):
    n, bad = frames
    rec = read_recording(retyped[kind])
    assert len(rec.measurements) == n - bad  # a measurement per frame, but the dropped ones
    assert [w for w in rec.warnings if "tactile frames hold counts" in w] == [text.format(bad)]
    for m in rec.measurements:
        assert m.texels1.dtype == np.int64 and 0 <= m.texels1.min() and m.texels1.max() <= 4095


@pytest.mark.parametrize("kind", ["nan", "inf", "huge"])
def test_every_reader_reads_non_finite_counts_without_a_traceback_or_a_numpy_warning(retyped, frames, tmp_path, kind):
    path = retyped[kind]
    for args in (["info", path], ["info", path, "--format", "json"], ["fit", path, "--format", "json"],
                 ["report", path, "--format", "json"], ["replay", path, "--save", tmp_path / f"{kind}.rrd"]):
        result = run_cli(*args)
        assert result.code == 0 and result.escaped is None, (args, result.stderr, result.escaped)
        assert "Traceback" not in result.stderr and "RuntimeWarning" not in result.stderr, result.stderr
        assert "Error" not in result.stderr
    fit = strict_json(run_cli("fit", path, "--format", "json").stdout)
    iterations = [it["iteration"] for it in fit["iterations"]]
    assert len(iterations) == len(set(iterations)) == frames[0] - frames[1]  # the dropped frames are no iterations
    assert not any(it["skipped"] for it in fit["iterations"])  # no frame read as 'contact lost'
    info = json.loads(run_cli("info", path, "--format", "json").stdout)
    assert all(0 <= m["max_count"] <= 4095 for m in info["loaded_matrices"].values())


def test_counts_that_are_not_whole_numbers_are_rounded_and_said(samples, frames, tmp_path):
    path = retyped_tactile(samples / SAMPLE_NAME, tmp_path / "half.mcap", lambda n, a: a + 0.25)
    rec = read_recording(path, topics="measurements")
    n = frames[0]
    assert f"{n} of {n} tactile frames hold counts that are not whole numbers: rounded to the nearest count" \
        in rec.warnings
    original = read_recording(samples / SAMPLE_NAME, topics="measurements").measurements
    assert all(np.array_equal(a.texels2, b.texels2) for a, b in zip(original, rec.measurements))
