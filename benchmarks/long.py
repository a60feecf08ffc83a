"""The long-recording half of ``python -m benchmarks offline``: streaming and linearity.

Each command runs in a fresh process; wall time and peak resident memory (``wait4``) are
reported. The recordings are made in a temporary folder from the ellipse sample
(:mod:`benchmarks.longrec`) and removed afterwards.
"""

from __future__ import annotations

import os
import pathlib
import subprocess
import sys
import tempfile
import time

from .longrec import driver_recording, tiled_run

TARGET_HOUR_S = 30.0
TARGET_REPLAY_S = 60.0
TARGET_REPLAY_MIB = 1024.0
REPLAY_ITERATIONS = 15_000


def run_tactile(*args) -> tuple[float, float, int]:
    """``tactile ARGS`` in a fresh process: (wall s, peak RSS MiB, exit status)."""
    code = "import sys; from tactile_cli.cli import main; main()"
    env = {**os.environ, "CI": "true"}  # rerun writes no analytics files
    t = time.perf_counter()
    proc = subprocess.Popen([sys.executable, "-c", code, *map(str, args)], stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL, env=env)
    _, status, usage = os.wait4(proc.pid, 0)
    proc.returncode = os.waitstatus_to_exitcode(status)
    return time.perf_counter() - t, usage.ru_maxrss / 1024, proc.returncode


RAW_MCAP = ("import sys; from mcap.reader import make_reader; from mcap_ros2.decoder import DecoderFactory\n"
            "with open(sys.argv[1], 'rb') as f:\n"
            "    sum(1 for _ in make_reader(f, decoder_factories=[DecoderFactory()]).iter_decoded_messages())")


def run_raw_mcap(path) -> tuple[float, float, int]:
    """Every message of ``path`` decoded by the ``mcap`` library and ``mcap_ros2`` in a fresh
    process (the baseline a user's own script sets): (wall s, peak RSS MiB, exit status)."""
    t = time.perf_counter()
    proc = subprocess.Popen([sys.executable, "-c", RAW_MCAP, str(path)], stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    _, status, usage = os.wait4(proc.pid, 0)
    proc.returncode = os.waitstatus_to_exitcode(status)
    return time.perf_counter() - t, usage.ru_maxrss / 1024, proc.returncode


def long_recordings(sample: pathlib.Path, seconds: float = 3600.0) -> dict:
    """Print the long-recording tables (see the module docstring); return their figures."""
    out: dict = {"driver": [], "replay": []}
    with tempfile.TemporaryDirectory() as tmp:
        tmp = pathlib.Path(tmp)
        print("\n## tactile fit of a driver recording (joint states 5 Hz + mimic, 30 frames/s), fresh process\n")
        print("| container | length | joint samples | frames | wall [s] | peak RSS [MiB] |\n|---|---:|---:|---:|---:|---:|")
        worst = 0.0
        for container in ("bag", "rosbag2"):
            for length in (seconds / 6, seconds):
                path = driver_recording(sample, tmp / f"{container}-{int(length)}", length, container)
                wall, mib, code = run_tactile("fit", path, "--format", "json", "-o", tmp / "fit.json", "--force")
                if length == seconds:
                    worst = max(worst, wall)
                state = "" if code == 0 else f" (exit {code})"
                print(f"| {container} | {length / 60:.0f} min | {int(length * 5)} | {int(length * 30)} | "
                      f"{wall:.1f}{state} | {mib:.0f} |")
                entry = {"container": container, "seconds": length, "joint_samples": int(length * 5),
                         "frames": int(length * 30), "wall_s": wall, "peak_mib": mib, "exit": code}
                inner = sorted(pathlib.Path(path).glob("*.mcap")) if pathlib.Path(path).is_dir() else []
                if inner:  # a rosbag2 folder with MCAP storage: the raw library reads its file
                    raw_wall, raw_mib, raw_code = run_raw_mcap(inner[0])
                    entry.update(raw_mcap_s=raw_wall, raw_mcap_mib=raw_mib, raw_mcap_exit=raw_code)
                    print(f"| {container}: baseline, raw mcap + mcap_ros2 | {length / 60:.0f} min | | | "
                          f"{raw_wall:.1f} | {raw_mib:.0f} |")
                out["driver"].append(entry)
        print(f"\none hour fitted in {worst:.1f} s at most (target < {TARGET_HOUR_S:.0f} s): "
              f"{'ok' if worst < TARGET_HOUR_S else 'TOO SLOW'}")
        print(f"\n## replay --save and fit --rerun of a {REPLAY_ITERATIONS}-iteration run, fresh process\n")
        print("| command | iterations | wall [s] | peak RSS [MiB] |\n|---|---:|---:|---:|")
        for n in (REPLAY_ITERATIONS // 4, REPLAY_ITERATIONS):
            run = tiled_run(sample, tmp / f"run{n}.mcap", n)
            wall, mib, code = run_raw_mcap(run)
            print(f"| baseline: raw mcap + mcap_ros2, every message | {n} | {wall:.1f} | {mib:.0f} |")
            out["replay"].append({"command": "raw mcap", "iterations": n, "wall_s": wall, "peak_mib": mib, "exit": code})
            for label, args in (("replay --save", ("replay", run, "--save", tmp / "r.rrd", "--force")),
                                ("fit --rerun", ("fit", run, "--rerun", tmp / "f.rrd", "--force"))):
                wall, mib, code = run_tactile(*args)
                state = "" if code == 0 else f" (exit {code})"
                ok = "" if n < REPLAY_ITERATIONS else (" ok" if wall < TARGET_REPLAY_S and mib < TARGET_REPLAY_MIB
                                                        else " TOO MUCH")
                print(f"| {label} | {n} | {wall:.1f}{state}{ok} | {mib:.0f} |")
                out["replay"].append({"command": label, "iterations": n, "wall_s": wall, "peak_mib": mib, "exit": code})
    return out
