"""fit, report and info hold a bounded amount whatever the recording's length.

tracemalloc peaks of the library calls on a recording and on one several times as long
(the ROS 1 bag reader's index is the one part that grows, about 170 bytes per message, so
the driver recordings here are rosbag2 folders with MCAP storage; an MCAP file's own index
grows by one entry per 256 kB chunk)."""

from __future__ import annotations

import pathlib

import pytest

from tactile_cli.offline.fit import fit_file
from benchmarks.longrec import driver_recording, tiled_run
from benchmarks.offline import peak_bytes
from tactile_cli.recording.inspect import describe
from tactile_cli.recording.samples import REORDER_FRAMES
from tactile_cli.views.fit import FitOutput
from tactile_cli.views.table1 import table_rows

SAMPLE = pathlib.Path(__file__).resolve().parents[2] / "recordings" / "ellipse.mcap"


peak = peak_bytes


def _fit_json(path):
    out = FitOutput("json", lambda text: None)
    out.finish(fit_file(path, on_iteration=out.iteration))


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    folder = tmp_path_factory.mktemp("runs")
    return [tiled_run(SAMPLE, folder / f"r{n}.mcap", n) for n in (800, 1600)]  # one 256 kB chunk and more


def test_fit_keeps_no_iteration_and_the_reader_no_backlog(monkeypatch):
    """The fast check of the same: no IterationFit outlives its turn, the per-topic queues stay short."""
    import gc
    import weakref

    from tactile_cli.recording import reader

    longest = [0]
    stream = reader._Demux.stream

    def watched(self, topic):
        for item in stream(self, topic):
            longest[0] = max(longest[0], max(len(q) for q in self._queues.values()))
            yield item

    monkeypatch.setattr(reader._Demux, "stream", watched)
    refs = []
    report = fit_file(SAMPLE, on_iteration=lambda it: refs.append(weakref.ref(it)))
    gc.collect()
    assert report.result.n_iterations == len(refs) > 100
    assert sum(r() is not None for r in refs) <= 1
    # messages held for the topics read in step with one another: the frames' reorder buffer ahead
    assert longest[0] <= 4 * (REORDER_FRAMES + 2)


@pytest.mark.slow
def test_fit_and_info_of_a_driver_recording_do_not_grow_with_its_length(tmp_path):
    short, long = (driver_recording(SAMPLE, tmp_path / f"d{s}", s, "rosbag2") for s in (40, 160))  # past the first 1 MiB chunk
    _fit_json(short), describe(short)  # warm up: imports, compiled deserialisers
    assert peak(lambda: _fit_json(long)) < 1.25 * peak(lambda: _fit_json(short))
    assert peak(lambda: describe(long)) < 1.25 * peak(lambda: describe(short))


@pytest.mark.slow
def test_report_of_a_run_does_not_grow_with_its_length(runs):
    short, long = runs
    quiet = lambda text: None  # noqa: E731
    table_rows([short], quiet)
    assert peak(lambda: table_rows([long], quiet)) < 1.2 * peak(lambda: table_rows([short], quiet))


@pytest.mark.slow
def test_fit_of_a_run_with_truth_grows_by_a_few_numbers_per_iteration(runs, tmp_path):
    # from 800 to 1600 iterations the peak also takes one-off transients of the reader (about
    # 100 kB, whichever chunk they fall in); from 1600 to 3200 it grows by the doubles per
    # fitted iteration that the evaluation keeps for its medians (5 methods, 2 fingers, and the
    # usable fits' own: about 110 bytes) and by what the offline pad estimate keeps of every
    # iteration to fit over its whole contact (its contact coordinates, normal angles and time,
    # then its curvatures, float32: 60 bytes) with its regression's float64 working copies of
    # the contact's readings (about 150 bytes); measured 300-460 bytes
    short, longer = runs[1], tiled_run(SAMPLE, tmp_path / "r3200.mcap", 3200)
    _fit_json(longer)  # warm up: whatever the reader and the fits keep once sized for the longest
    grow = peak(lambda: _fit_json(longer)) - peak(lambda: _fit_json(short))
    assert grow / 1600 < 600  # bytes per iteration: the curvature errors and the pad estimate's history


@pytest.mark.slow
def test_report_of_a_driver_recording_with_phases_does_not_grow_with_its_length(tmp_path):
    """The reconstruction of a recording without steps (Table I per phase) holds one sample at a time."""
    from tactile_cli.recording.phases import parse_phases

    short, long = (driver_recording(SAMPLE, tmp_path / f"d{s}", s, "rosbag2") for s in (40, 160))
    quiet = lambda text: None  # noqa: E731
    phases = parse_phases("0-10:with,10-:without")
    table_rows([short], quiet, phases=phases)  # warm up
    assert peak(lambda: table_rows([long], quiet, phases=phases)) < 1.2 * peak(lambda: table_rows([short], quiet,
                                                                                                  phases=phases))
