"""simulate and info say how the simulated time splits against the recording's span."""

from __future__ import annotations

import re

import pytest

from tactile_cli.recording import read_recording
from tests.conftest import SAMPLES
from tests.helpers.cli import invoke


def test_simulate_and_info_explain_the_simulated_time(tmp_path):
    out = tmp_path / "c.mcap"
    made = invoke("simulate", "--object", "circle", "--plant", "ideal", "--protocol", "+2c,0", "-q", "-o", out)
    assert made.exit_code == 0
    line = made.stdout.splitlines()[0]
    m = re.search(r"iterations, ([\d.]+) s simulated \(([\d.]+) s of blind grasp before the first recorded message "
                  r"\+ ([\d.]+) s recorded, the recording's duration, \+ ([\d.]+) s of the last motion after it\), "
                  r"complete, ", line)
    assert m, line
    shown, grasp, recorded, after = map(float, m.groups())
    total = read_recording(out).metadata["tactile.status"]["sim_time_s"]
    total = float(total)
    assert shown == pytest.approx(total, abs=0.05) and total == pytest.approx(grasp + recorded + after, abs=2e-3)
    rec = read_recording(out)
    assert recorded == pytest.approx((rec.steps[-1].stamp_ns - rec.measurements[0].stamp_ns) / 1e9, abs=1e-3)
    assert grasp == pytest.approx(rec.measurements[0].stamp_ns / 1e9, abs=1e-3)
    info = invoke("info", out).stdout
    assert f"duration     {recorded:.3f} s (first to last message; the run's {total:.3f} s simulated, as simulate " \
           f"says, count from the start of the blind grasp: {grasp:.3f} s of grasp before the first message" in info


def test_info_of_a_recording_without_a_run_says_what_its_duration_is():
    from tests.helpers import samples as S

    path = SAMPLES / "driver-layout" / "ellipse.bag"
    bag = S.bag(path)  # its first and last message, read with rosbags
    info = invoke("info", path).stdout
    assert f"duration     {(bag.last_ns - bag.first_ns) / 1e9:.3f} s (first to last message)" in info
