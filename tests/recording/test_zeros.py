"""A reader whose cost follows the content: zeros where an MCAP record should start (a
preallocated or crash-zeroed file) end the read at once, naming the byte, in constant
memory, however many zeros follow. The large files are sparse (``truncate``): no disk space."""

from __future__ import annotations

import os
import resource
import struct
import time

import pytest

from tactile_cli.recording import RecordingError, open_recording, read_recording
from tactile_cli.recording.schema import MCAP_MAGIC
from tests.helpers import samples as S
from tests.helpers.guarded import run_cli

GB = 1 << 30


def _sparse(path, size: int):
    with open(path, "ab") as f:
        f.truncate(size)
    if os.stat(path).st_blocks * 512 > 64 << 20:  # a file system without holes would fill the disk
        path.unlink()
        pytest.skip("the file system does not keep sparse files sparse")
    return path


def _peak_rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def _record_starts(data: bytes) -> list[int]:
    pos, out = len(MCAP_MAGIC), []
    while pos + 9 <= len(data):
        out.append(pos)
        pos += 9 + struct.unpack_from("<Q", data, pos + 1)[0]
    return out


@pytest.fixture()
def magic_then_zeros(tmp_path):
    path = tmp_path / "zeros.mcap"
    path.write_bytes(MCAP_MAGIC)
    return _sparse(path, 4 * GB)


def test_a_magic_and_4_gb_of_zeros_is_one_line_in_under_a_second_each(magic_then_zeros):
    path = magic_then_zeros
    run_cli("info", path)  # imports
    before = _peak_rss_mb()
    for args in (["info", path], ["fit", path], ["report", path], ["replay", path, "--save", path.with_suffix(".rrd")]):
        t = time.monotonic()
        result = run_cli(*args)
        took = time.monotonic() - t
        assert took < 1.0, (args, took)
        assert result.escaped is None
        expected = 0 if args[0] == "info" else 1
        assert result.code == expected, (args, result.stderr)
        text = result.stdout if args[0] == "info" else result.stderr
        assert "truncated at byte 8, zeros where a record should start" in text, text
    assert _peak_rss_mb() - before < 100  # nothing of the 4 GB is held


def _chunk_starts(data: bytes) -> list[int]:
    """Where the data section's chunks start (op 0x06): a record there holds messages, whichever
    the sample's chunking (a record after the last chunk, its message index, holds none)."""
    return [p for p in _record_starts(data) if data[p] == 0x06]


def _whole(samples) -> int:
    """The sample's measurements: its tactile frames, counted by the mcap library."""
    return S.count(samples / "ellipse.mcap", "/tactile_data")


def test_zeros_after_a_cut_recording_end_the_read_at_the_cut(samples, tmp_path):
    data = (samples / "ellipse.mcap").read_bytes()
    cut = 2 * len(data) // 3
    while data[cut - 1] == 0:  # the zeros start at the cut: the byte before is none
        cut -= 1
    path = tmp_path / "cut.mcap"
    path.write_bytes(data[:cut])
    _sparse(path, cut + 2 * GB)
    t = time.monotonic()
    with open_recording(path) as rec:
        n = sum(1 for _ in rec.measurements())
        warnings = list(rec.warnings)
    assert time.monotonic() - t < 1.0
    assert 0 < n < _whole(samples)
    assert f"recording is truncated at byte {cut}: zeros where a record should start (a preallocated or " \
           "zero-filled file?); read up to the last complete chunk before it" in warnings
    # the same as the file cut there without zeros: the record the zeros cut is left out
    plain = tmp_path / "plain.mcap"
    plain.write_bytes(data[:cut])
    assert n == len(read_recording(plain, topics="measurements").measurements)


def test_a_zeroed_run_where_a_record_starts_ends_the_read_there(samples, tmp_path):
    data = bytearray((samples / "ellipse.mcap").read_bytes())
    chunks = _chunk_starts(bytes(data))
    assert len(chunks) >= 3
    at = chunks[len(chunks) // 3]
    data[at:at + 100_000] = bytes(100_000)
    path = tmp_path / "hole.mcap"
    path.write_bytes(bytes(data))
    rec = read_recording(path)
    assert 0 < len(rec.measurements) < _whole(samples) and not rec.complete
    assert any(w.startswith(f"recording is truncated at byte {at}: zeros") for w in rec.warnings), rec.warnings


def test_zeros_after_a_finished_recording_are_ignored_and_said(samples, tmp_path):
    data = (samples / "ellipse.mcap").read_bytes()
    path = tmp_path / "padded.mcap"
    path.write_bytes(data)
    _sparse(path, len(data) + GB)
    rec = read_recording(path)
    assert rec.complete and len(rec.steps) == S.count(samples / "ellipse.mcap", "/manipulation/step")
    assert f"{GB} bytes after the end of the recording (byte {len(data)}) ignored (they start with zeros)" \
        in rec.warnings


def test_a_second_file_after_the_first_is_still_refused(samples, tmp_path):
    data = (samples / "ellipse.mcap").read_bytes()
    path = tmp_path / "two.mcap"
    path.write_bytes(data + data[:1000])
    with pytest.raises(RecordingError, match=f"holds more than one MCAP file .*near byte {len(data)}"):
        read_recording(path)


def test_a_record_longer_than_the_file_is_a_truncation(samples, tmp_path):
    data = bytearray((samples / "ellipse.mcap").read_bytes())
    chunks = _chunk_starts(bytes(data))
    assert len(chunks) >= 3
    at = chunks[len(chunks) // 2]
    data[at + 1:at + 9] = struct.pack("<Q", 1 << 40)
    path = tmp_path / "long.mcap"
    path.write_bytes(bytes(data))
    rec = read_recording(path, topics="measurements")
    assert not rec.complete and 0 < len(rec.measurements) < _whole(samples)
