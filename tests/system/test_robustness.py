"""Nothing lost, no traceback, no silent wrong answer: regressions of what broke."""

import contextlib
import os
import shutil
import signal
import stat
import subprocess
import sys
import time
from pathlib import Path

import pytest
from click.testing import CliRunner

from tactile_cli.cli import cli
from tactile_cli.recording import read_metadata, read_recording

SAMPLE = Path(__file__).resolve().parents[2] / "recordings" / "ellipse.mcap"
QUICK = ["--object", "circle", "--protocol", "+1c,0", "--window", "3", "-q"]
LONGER = ["--object", "circle", "--protocol", "+5c,-5c", "-q"]


def invoke(*args):
    return CliRunner().invoke(cli, [str(a) for a in args])


def tactile(*args, **kwargs):
    return subprocess.Popen([sys.executable, "-m", "tactile_cli", *map(str, args)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, **kwargs)


def one_error_line(result) -> str:
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("Error: ") and "Traceback" not in result.output, result.output
    return lines[0]


# --------------------------------------------------------------------------- data lost


@pytest.mark.parametrize("args, config", [(["--seed", "-1"], None), ([], "max_iterations = 0\n"),
                                          ([], "seed = -3\n")])
def test_a_failing_run_under_force_leaves_the_good_recording(tmp_path, args, config):
    good = tmp_path / "good.mcap"
    shutil.copy(SAMPLE, good)
    extra = []
    if config:
        (tmp_path / "run.toml").write_text(config)
        extra = ["--config", tmp_path / "run.toml"]
    result = invoke("simulate", "-o", good, "--force", "-q", *args, *extra)
    assert result.exit_code == 2
    one_error_line(result)
    assert good.read_bytes() == SAMPLE.read_bytes()
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(["good.mcap", *(["run.toml"] if config else [])])


def test_a_crash_mid_run_keeps_the_target_and_the_data_so_far(tmp_path, monkeypatch):
    from tactile_cli.run import runner

    good = tmp_path / "good.mcap"
    shutil.copy(SAMPLE, good)
    calls = {"n": 0}
    real_step = runner.step

    def crash_later(*args, **kwargs):
        calls["n"] += 1
        if calls["n"] > 20:  # iterations have been recorded by then
            raise RuntimeError("a bug in the controller")
        return real_step(*args, **kwargs)

    monkeypatch.setattr(runner, "step", crash_later)
    with pytest.raises(RuntimeError) as info:
        CliRunner().invoke(cli, ["simulate", "-o", str(good), "--force", *LONGER], catch_exceptions=False)
    assert good.read_bytes() == SAMPLE.read_bytes()
    (part,) = tmp_path.glob(".good.mcap.*.part")
    assert str(part) in " ".join(getattr(info.value, "__notes__", []))
    rec = read_recording(part)
    assert rec.complete and rec.metadata["tactile.status"]["reason"].startswith("error: RuntimeError")
    assert len(rec.steps) == 20


def test_special_files_and_inputs_are_never_replaced(tmp_path):
    copy = tmp_path / "e.mcap"
    shutil.copy(SAMPLE, copy)
    before = copy.read_bytes()
    for args in (["simulate", "-o", "/dev/null", "--force", *QUICK], ["fit", copy, "-o", copy, "--force"],
                 ["fit", copy, "--rerun", copy, "--force"], ["replay", copy, "--save", copy, "--force"]):
        result = invoke(*args)
        assert result.exit_code == 2, (args, result.output)
        assert "not a regular file" in result.stderr or "is an input" in result.stderr
    assert copy.read_bytes() == before and stat.S_ISCHR(os.stat("/dev/null").st_mode)
    fifo = tmp_path / "pipe.mcap"
    os.mkfifo(fifo)
    assert invoke("simulate", "-o", fifo, "--force", *QUICK).exit_code == 2 and stat.S_ISFIFO(fifo.stat().st_mode)


def test_two_simulates_into_one_file_never_mix(tmp_path):
    out = tmp_path / "x.mcap"
    procs = [tactile("simulate", *QUICK, "--seed", seed, "-o", out) for seed in (0, 1)]
    results = [(p.wait(timeout=120), *p.communicate()) for p in procs]
    ok = [r for r in results if r[0] == 0]
    failed = [r for r in results if r[0] != 0]
    assert len(ok) == 1 and len(failed) == 1, results
    err = failed[0][2]
    assert "Traceback" not in err and ("exists" in err or "meanwhile" in err) and err.count("\n") == 1
    seed = read_metadata(out)["tactile.run"]["seed"]
    assert f"(seed {seed})" in ok[0][1]  # the file holds what the successful run reported


def _locked(path: Path) -> bool:
    import fcntl

    if not path.exists():
        return False
    with open(path) as f:
        try:
            fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            return True
        fcntl.flock(f, fcntl.LOCK_UN)
        return False


def test_two_sweeps_into_one_folder(tmp_path):
    out = tmp_path / "sweep"
    args = ["sweep", *LONGER, "--seeds", 4, "--workers", 1, "-o", out, "--format", "json"]
    first = tactile(*args)
    deadline = time.time() + 60
    while time.time() < deadline and not _locked(out / ".tactile-sweep.lock"):
        time.sleep(0.02)
    second = subprocess.run([sys.executable, "-m", "tactile_cli", *map(str, args)], capture_output=True, text=True,
                            timeout=120)
    code, _, err = first.wait(timeout=120), *first.communicate()
    assert code == 0, err
    assert second.returncode == 1 and "in use by another sweep" in second.stderr, second.stderr
    assert second.stderr.strip().count("\n") <= 1 and "Traceback" not in second.stderr
    assert not list(out.glob("*.failed.json")) and len(list(out.glob("*.mcap"))) == 4


def _descendants(pid: int) -> set[int]:
    children: dict[int, list[int]] = {}
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            with contextlib.suppress(OSError, IndexError, ValueError):
                ppid = int((entry / "stat").read_text().rsplit(")", 1)[1].split()[1])
                children.setdefault(ppid, []).append(int(entry.name))
    out, todo = set(), [pid]
    while todo:
        for child in children.get(todo.pop(), []):
            out.add(child)
            todo.append(child)
    return out


def _alive(pid: int) -> bool:
    try:
        state = (Path("/proc") / str(pid) / "stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


@pytest.mark.skipif(not Path("/proc").is_dir(), reason="needs /proc")
def test_killing_a_sweep_leaves_no_worker_behind(tmp_path):
    slow = ["--object", "circle", "--dgamma-deg", "0.02", "--patience", "100000", "-q"]
    proc = tactile("sweep", *slow, "--seeds", 4, "--workers", 2, "-o", tmp_path / "s")
    deadline = time.time() + 60
    workers: set[int] = set()
    while time.time() < deadline and len(list((tmp_path / "s").glob(".*.part"))) < 2:
        time.sleep(0.1)
    workers = _descendants(proc.pid)
    assert workers, "no worker processes seen"
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=10)
    deadline = time.time() + 15
    while time.time() < deadline and any(_alive(p) for p in workers):
        time.sleep(0.1)
    assert not [p for p in workers if _alive(p)], "workers outlived their sweep"


def test_a_finished_run_corrupted_later_is_redone_on_resume(tmp_path):
    out = tmp_path / "s"
    assert invoke("sweep", *QUICK, "--seeds", 2, "--workers", 1, "-o", out).exit_code == 0
    victim = sorted(out.glob("*.mcap"))[0]
    data = bytearray(victim.read_bytes())
    middle = len(data) // 2
    data[middle:middle + 64] = bytes(64)  # a damaged chunk; the metadata at the end still says complete
    victim.write_bytes(bytes(data))
    result = invoke("sweep", *QUICK[:-1], "--seeds", 2, "--workers", 1, "-o", out)  # with progress
    assert result.exit_code == 0 and "1 already complete" in result.stderr and "1 to run" in result.stderr
    assert read_recording(victim).complete


# ------------------------------------------------------------------------ full disks, read-only folders


@pytest.fixture
def small_disk(tmp_path):
    """A 96 kB tmpfs (root on Linux); else the test is skipped (see the injected ENOSPC test)."""
    mount = tmp_path / "disk"
    mount.mkdir()
    done = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=96k", "tmpfs", str(mount)], capture_output=True)
    if done.returncode != 0:
        pytest.skip("cannot mount a tmpfs here")
    try:
        yield mount
    finally:
        subprocess.run(["umount", "-l", str(mount)], capture_output=True)


@pytest.fixture
def read_only(tmp_path):
    """A folder nobody may write into: a read-only tmpfs as root, else a chmod 555 folder."""
    folder = tmp_path / "ro"
    folder.mkdir()
    if os.geteuid() == 0:
        done = subprocess.run(["mount", "-t", "tmpfs", "-o", "ro,size=16k", "tmpfs", str(folder)],
                              capture_output=True)
        if done.returncode != 0:
            pytest.skip("root, and cannot mount a read-only tmpfs")
        try:
            yield folder
        finally:
            subprocess.run(["umount", "-l", str(folder)], capture_output=True)
    else:
        folder.chmod(0o555)
        yield folder
        folder.chmod(0o755)


def test_a_full_disk_is_one_line_and_leaves_nothing(small_disk, tmp_path):
    result = invoke("simulate", "-o", small_disk / "x.mcap", "--object", "ellipse", "-q")
    assert result.exit_code == 1 and "No space left on device" in one_error_line(result)
    assert list(small_disk.iterdir()) == []  # the temporary file does not stay to fill the disk
    for args in (["fit", SAMPLE, "-o", small_disk / "fit.json"], ["fit", SAMPLE, "--rerun", small_disk / "f.rrd"],
                 ["replay", SAMPLE, "--save", small_disk / "r.rrd"]):  # the .rrd writers: see views/replay_viewer
        result = invoke(*args)
        assert result.exit_code == 1 and "No space left on device" in one_error_line(result), args
        assert list(small_disk.iterdir()) == []
    result = invoke("sweep", *LONGER, "--seeds", 3, "--workers", 1, "-o", small_disk / "s")
    assert result.exit_code == 1 and "Traceback" not in result.output
    assert not [p for p in (small_disk / "s").glob("*.failed.json") if p.stat().st_size == 0]


def test_report_plots_on_a_full_disk(small_disk):
    result = invoke("report", SAMPLE, "--plots", small_disk / "plots")
    assert result.exit_code == 1 and "No space left on device" in one_error_line(result)


def test_stdout_on_a_full_device_is_one_line():
    with open("/dev/full", "w") as full:
        done = subprocess.run([sys.executable, "-m", "tactile_cli", "fit", str(SAMPLE), "--format", "json"],
                              stdout=full, stderr=subprocess.PIPE, text=True, timeout=120)
    assert done.returncode == 1 and "Traceback" not in done.stderr
    assert done.stderr.strip().count("\n") == 0 and "stdout" in done.stderr


def test_read_only_folders_are_refused_before_any_work(read_only):
    for args, option in ((["report", SAMPLE, "--plots", read_only], "--plots"),
                         (["report", SAMPLE, "--plots", read_only / "new"], "--plots"),
                         (["sweep", *QUICK, "-o", read_only / "new"], "--output"),
                         (["simulate", *QUICK, "-o", read_only / "x.mcap"], "--output"),
                         (["fit", SAMPLE, "-o", read_only / "x.json"], "--output")):
        result = invoke(*args)
        assert result.exit_code == 2 and option in one_error_line(result), args
        assert result.stdout == ""  # refused up front, not after printing the table


def test_an_injected_enospc_discards_the_recording(tmp_path, monkeypatch):
    """The same without a tmpfs: the writer's file says the disk is full after 20 kB."""
    import errno

    from tactile_cli.recording import writer

    class FullFile:
        """The raw file of a disk that is full after 20 kB."""

        def __init__(self, raw):
            self.raw, self.n = raw, 0

        def write(self, data):
            self.n += len(data)
            if self.n > 20_000:
                raise OSError(errno.ENOSPC, "No space left on device")
            return self.raw.write(data)

        def __getattr__(self, name):
            return getattr(self.raw, name)

    real_init = writer._DirectFile.__init__
    monkeypatch.setattr(writer._DirectFile, "__init__", lambda self, raw, name: real_init(self, FullFile(raw), name))
    result = invoke("simulate", "-o", tmp_path / "x.mcap", "--object", "ellipse", "-q")
    assert result.exit_code == 1 and "x.mcap: No space left on device" in one_error_line(result)
    assert list(tmp_path.iterdir()) == []


# ------------------------------------------------------------------------------ hangs and tracebacks


@pytest.mark.parametrize("address", ["not an address", "", "tcp://", "host:port"])
def test_a_bad_scheduler_address_is_a_usage_error_at_once(tmp_path, address):
    result = invoke("sweep", *QUICK, "--scheduler", address, "-o", tmp_path / "s")
    assert result.exit_code == 2 and "not a scheduler address" in one_error_line(result)
    assert not (tmp_path / "s").exists()


def test_a_scheduler_without_workers_says_so(tmp_path, monkeypatch):
    distributed = pytest.importorskip("distributed")
    from tactile_cli.sweep import cluster

    monkeypatch.setattr(cluster, "WORKER_TIMEOUT_S", 1)
    with distributed.LocalCluster(n_workers=0, processes=False, dashboard_address=None) as local:
        result = invoke("sweep", *QUICK, "--scheduler", local.scheduler_address, "-o", tmp_path / "s")
    assert result.exit_code == 1 and "no worker joined within 1 s" in one_error_line(result)


def test_a_directory_where_a_temporary_name_could_be_does_not_matter(tmp_path):
    (tmp_path / ".x.mcap.part").mkdir()  # the old fixed temporary name
    assert invoke("simulate", *QUICK, "-o", tmp_path / "x.mcap").exit_code == 0


def test_a_long_output_name_is_one_line(tmp_path):
    result = invoke("simulate", *QUICK, "-o", tmp_path / ("x" * 300 + ".mcap"))
    assert result.exit_code == 2 and "too long" in one_error_line(result)


def test_plots_and_replay_colour_the_fingers_alike():
    """Issue 13, item 26: the plots coloured f1 blue and f2 orange, the replay the other way."""
    pytest.importorskip("rerun")
    from tactile_cli.views import plots, replay

    for hex_colour, rgb in zip(plots.FINGER_COLOURS, replay.FINGER_COLORS):
        assert tuple(int(hex_colour[i:i + 2], 16) for i in (1, 3, 5)) == tuple(int(c) for c in rgb)


def test_the_summary_says_how_many_segments_reached_their_target(tmp_path):
    """Issue 13, item 15: a run whose segments stopped early read "complete" and nothing else."""
    result = invoke("simulate", "--object", "ellipse", "--protocol", "+5c,-25", "-q", "-o", tmp_path / "x.mcap")
    assert result.exit_code == 0
    assert "1 of 2 segments reached their target" in result.stdout.splitlines()[0]
    assert "1 of 2 protocol segments did not reach their target" in result.stderr


def test_a_run_that_ends_in_its_first_segment_counts_its_segments_once_and_prints_no_nan(tmp_path):
    result = invoke("simulate", "--plant", "ideal", "--protocol", "+3c,0", "--force-n", "0.01", "-q",
                    "-o", tmp_path / "x.mcap")
    assert result.exit_code == 0, result.output
    assert "0 of 1 segments reached their target" in result.stdout.splitlines()[0]
    assert ("1 of 2 protocol segments did not reach their target (see the termination column); 1 of 2 were not run"
            in result.stderr)
    assert "nan" not in result.stdout


def test_a_window_stage_2_can_never_reach_is_refused_and_an_unused_one_is_said(tmp_path):
    """Issue 13, item 13: --window 100000 --protocol +5c said "curvatures yes" and never used them."""
    result = invoke("simulate", "--window", 100000, "--protocol", "+5c", "-o", tmp_path / "x.mcap")
    assert result.exit_code == 2 and "--window" in one_error_line(result) and "never start" in result.stderr
    result = invoke("simulate", "--plant", "ideal", "--window", 150, "--protocol", "+5c,-5c", "-q",
                    "-o", tmp_path / "y.mcap")  # both segments reach their targets in fewer iterations
    assert result.exit_code == 0 and "yes, unused" in result.stdout


@pytest.mark.parametrize("args", [["--protocol", ""], ["--protocol", "+5c,,0"], ["-o", ""]])
def test_empty_values_are_errors_not_defaults(tmp_path, args):
    """Issue 13, item 13: an empty --protocol ran the default, an empty item was dropped, -o '' ignored."""
    result = CliRunner().invoke(cli, ["simulate", *QUICK[:-1], *(["-o", str(tmp_path / "x.mcap")] if "-o" not in args
                                                                  else []), *args])
    assert result.exit_code == 2 and "Traceback" not in result.output
    assert not (tmp_path / "x.mcap").exists()


def test_a_slipping_run_is_flagged_and_a_rolling_one_is_not(tmp_path):
    """Issue 13, item 12: an estimate 5 deg off the truth ended "orientation reached" without a
    word. With too little friction the contacts slip and the rolling estimate goes wrong; the
    summary, the warnings, the status metadata and ``fit`` now say what the grasp needed."""
    import json
    import math

    from tactile_cli.estimation.noslip import friction_needed

    low = tmp_path / "low.toml"
    low.write_text("[plant]\nfriction = 0.12\n")
    out = tmp_path / "slip.mcap"
    result = invoke("simulate", "--plant", "ideal", "--config", low, "-q", "-o", out)
    assert result.exit_code == 0, result.output
    header = result.stdout.splitlines()[1]
    assert "mu needed" in header
    slipped = [line for line in result.stderr.splitlines() if "from the truth" in line]
    assert slipped and all("they slipped" in line for line in slipped), result.stderr
    status = read_metadata(out)["tactile.status"]
    per_segment = [float(v) for v in status["friction_needed"].split(",")]
    assert len(per_segment) == int(status["segments"])
    assert max(per_segment) >= 0.9 * 0.12  # a slipping contact sits on the real friction cone
    rec = read_recording(out)
    for seg, value in enumerate(per_segment):  # the figure from the recorded steps alone
        steps = [s for s in rec.steps if s.segment == seg and s.d_m == s.d_m]
        assert value == pytest.approx(max(friction_needed(s.p_contact_w, s.normal_w) for s in steps), rel=1e-3)
    fitted = invoke("fit", out, "--format", "json")
    assert fitted.exit_code == 0
    assert json.loads(fitted.stdout)["friction_needed"] == pytest.approx(max(per_segment), rel=1e-3)
    assert "no-slip check" in invoke("fit", out).stdout

    good = invoke("simulate", "--plant", "ideal", "-q", "-o", tmp_path / "good.mcap")
    assert good.exit_code == 0 and "from the truth" not in good.stderr and "slip" not in good.stderr
    for line in good.stdout.splitlines()[2:]:  # every segment ends within 2 deg of the truth
        est, true = (float(v.rstrip("°")) for v in line.split()[6:8])
        assert abs(est - true) < 2.0 and not math.isnan(float(line.split()[8]))


def test_a_recording_without_iterations_says_why_from_its_status(tmp_path):
    out = tmp_path / "dropped.mcap"
    made = invoke("simulate", "--plant", "ideal", "--mass-g", "1500", "-q", "-o", out)
    assert made.exit_code == 1 and out.exists()
    result = invoke("fit", out)
    assert result.exit_code == 1
    assert "found: no topics (its tactile.status: object dropped" in result.stderr
