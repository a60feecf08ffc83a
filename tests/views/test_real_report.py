"""Table I and Fig. 6 of real-hand recordings: phases, the sample bag, a driver-layout bag written
here with rosbags, figures for a paper, reports that say what differs."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

from tactile_cli.offline.figures import LogMedian, TableSums
from tactile_cli.recording import read_recording
from tactile_cli.recording.phases import PhaseTopic, timeline_of
from tactile_cli.recording.rosmsgs import typestore
from tactile_cli.views.plots import FigureStyle, draw, plot_data
from tactile_cli.views.table1 import ORDER_NOTE, ModeSummary, aggregate, distinguishing, format_markdown, typed
from tests.conftest import SAMPLES
from tests.helpers import rosbags as RB
from tests.helpers import samples as S
from tests.helpers.cli import invoke, strict_json

SAMPLE_BAG = SAMPLES / "driver-layout" / "ellipse.bag"
MARKER = "/controller/use_curvatures"
FIXED_KEYS = {"object", "use_curvatures", "mean_force_n", "force_variance_n2", "iterations", "sim_ms_per_iteration",
              "compute_ms_per_iteration"}
FIGURES = ("mean_force_n", "force_variance_n2", "iterations", "sim_ms_per_iteration")


@pytest.fixture(scope="module")
def run():
    """The steps of the run the sample bag came from (decoded by mcap_ros2) and what the bag
    holds (rosbags): the figures a test expects are computed from these."""
    return S.steps(SAMPLES / "ellipse.mcap"), S.bag(SAMPLE_BAG)


def ranges_of(run) -> str:
    """The sample bag's phases as time ranges: split between its last sample with curvatures and
    its first without, in seconds from its first message."""
    at = S.switch_s(run[0], run[1].first_ns)
    return f"0-{at}:with,{at}-:without"


def printed(text: str, pattern: str) -> tuple[float, float]:
    """The number a report prints where ``pattern`` has ``(NUMBER)``, and half a unit of its last
    digit (the rounding of what it prints)."""
    m = re.search(pattern.replace("(NUMBER)", r"([0-9.]+(?:e[-+]?[0-9]+)?)"), text)
    assert m, (pattern, text)
    shown = m.group(1)
    mantissa = shown.split("e")[0]
    decimals = len(mantissa.split(".")[1]) if "." in mantissa else 0
    exponent = int(shown.split("e")[1]) if "e" in shown else 0
    return float(shown), 0.5 * 10.0 ** (exponent - decimals) * (1 + 1e-9)


def rows_of(*args) -> list[dict]:
    result = invoke("report", *args, "--format", "json")
    assert result.exit_code == 0, result.stderr
    return strict_json(result.stdout)


def by_mode(rows) -> dict:
    return {r["use_curvatures"]: r for r in rows}


def assert_same_figures(real: list[dict], simulated: list[dict]) -> None:
    """The rows of a recording without steps equal those of the simulated run it came from."""
    assert [r["use_curvatures"] for r in real] == [True, False] == [r["use_curvatures"] for r in simulated]
    for a, b in zip(real, simulated):
        assert a["iterations"] == b["iterations"]
        for key in ("mean_force_n", "force_variance_n2", "sim_ms_per_iteration"):
            assert a[key] == pytest.approx(b[key], rel=1e-9, abs=1e-12), key
        assert a["time_basis"] == "measured" and b["time_basis"] == "simulated"
        assert a["compute_ms_per_iteration"] is None and b["compute_ms_per_iteration"] > 0
    assert real[0]["force_variance_ratio"] == pytest.approx(simulated[0]["force_variance_ratio"], rel=1e-9)


def panel_data(fig) -> list[int]:
    """How many finite data points each panel of a figure draws (lines and scatter points)."""
    counts = []
    for ax in fig.axes:
        n = 0
        for line in ax.get_lines():
            x, y = (np.asarray(v, dtype=float) for v in line.get_data())
            n += int(np.sum(np.isfinite(x) & np.isfinite(y)))
        for c in ax.collections:
            off = np.asarray(c.get_offsets(), dtype=float).reshape(-1, 2)
            n += int(np.sum(np.all(np.isfinite(off), axis=1)))
        n += len(ax.patches)
        counts.append(n)
    return counts


# ------------------------------------------------------------------------ the sample bag


def test_the_sample_bag_gives_table_one_with_both_modes(run):
    rows = rows_of(SAMPLE_BAG, "--phase-topic", MARKER)
    assert [(r["object"], r["use_curvatures"]) for r in rows] == [("ellipse", True), ("ellipse", False)]
    for r in rows:
        assert FIXED_KEYS <= set(r) and isinstance(r["iterations"], int) and r["order_confounded"] is True
    assert_same_figures(rows, rows_of(SAMPLES / "ellipse.mcap"))
    assert rows_of(SAMPLE_BAG, "--phases", ranges_of(run)) == rows
    assert rows_of(SAMPLE_BAG, "--config", SAMPLE_BAG.parent / "hand.toml") == rows


def test_the_sample_bag_in_markdown_says_what_it_measured(run):
    result = invoke("report", SAMPLE_BAG, "--phase-topic", MARKER)
    assert result.exit_code == 0
    text = result.stdout
    assert "measured time per iteration with curvatures [ms]" in text and "simulated time" not in text
    assert ORDER_NOTE in text
    # the ratio of the variances of F_k with / without, numpy's on the run's steps, to the digits printed
    variance = S.mode_variance(run[0])
    ratio, rounding = printed(text, r"\| variance ratio with / without \| (NUMBER) \|")
    assert ratio == pytest.approx(variance[True] / variance[False], abs=rounding)
    mixed = invoke("report", SAMPLE_BAG, SAMPLES / "ellipse.mcap", "--phase-topic", MARKER).stdout
    assert mixed.splitlines()[0] == "| | ellipse (measured) | ellipse |"  # never averaged with the simulation
    ms = S.mode_ms_per_iteration(run[0])[True]  # the bag's samples are the run's steps' stamps
    assert (f"| time per iteration (simulated or measured) with curvatures [ms] | {ms:.1f} (measured) | {ms:.1f} "
            "(simulated) |") in mixed


def test_without_phases_one_line_says_what_it_can_give(run):
    result = invoke("report", SAMPLE_BAG, "--format", "json")
    lines = [w for w in result.stderr.splitlines() if "no phases" in w]
    assert len(lines) == 1
    assert "one row of the whole recording (use_curvatures null" in lines[0]
    assert lines[0].endswith("(use --phases START-END:with,END-:without or --phase-topic TOPIC)")
    (row,) = strict_json(result.stdout)
    assert row["use_curvatures"] is None and row["iterations"] == len(run[1].samples_ns) == run[1].frames


def test_the_sample_bag_figure_agrees_with_its_simulated_run():
    bag = read_recording(SAMPLE_BAG)
    timeline = timeline_of(SAMPLE_BAG, PhaseTopic(MARKER))
    real, sim = plot_data(bag, timeline), plot_data(read_recording(SAMPLES / "ellipse.mcap"))
    assert real.reconstructed and not sim.reconstructed
    assert real.mode == sim.mode
    for name in ("k", "gamma_deg", "force_n", "p_w_mm", "p_o_mm"):
        assert np.allclose(getattr(real, name), getattr(sim, name), rtol=1e-9, atol=1e-9, equal_nan=True), name
    assert real.variance == pytest.approx(sim.variance, rel=1e-9)
    for a, b in zip(real.circles, sim.circles):
        assert a[0] == b[0] and a[1] == pytest.approx(b[1]) and np.allclose(a[2], b[2]) and a[3] and b[3]
    assert sim.outline_o_mm is not None and real.outline_o_mm is None  # the truth only where there is some
    for data in (real, sim):
        assert all(n > 0 for n in panel_data(draw(data)))  # no empty panel


def test_figures_with_and_without_phases_have_no_empty_panel():
    bag = read_recording(SAMPLE_BAG)
    fig = draw(plot_data(bag))
    assert len(fig.axes) == 6 and all(n > 0 for n in panel_data(fig))
    titles = " ".join(ax.get_title() for ax in fig.axes)
    assert "last usable" in titles  # the offline circle, as no phase used one


# ------------------------------------------------------ a driver bag that no test wrote before


@pytest.fixture(scope="module")
def run_and_bags(tmp_path_factory):
    """A short simulated run, and its joint states and tactile frames as the driver lays them out
    (rosbags, the driver's own message definitions, frames on their own clock at twice the
    joint rate), with the phases as a marker topic its controller would publish."""
    folder = tmp_path_factory.mktemp("driver")
    sim = folder / "run.mcap"
    made = invoke("simulate", "--object", "circle", "--protocol", "+2c,-2c,+2,0", "-q", "-o", sim)
    assert made.exit_code == 0, made.stderr
    rec = read_recording(sim)
    bags = {}
    for container in ("bag", "rosbag2-mcap"):
        ros1 = container == "bag"
        T = typestore(ros1).types
        msgs = RB.driver_messages(rec.measurements, ros1, seed=3)
        starts = {}
        for s in rec.steps:
            starts.setdefault(s.segment, (s.stamp_ns, bool(s.use_curvatures)))
        msgs += [("/my_controller/curvatures", t, "std_msgs/msg/Bool", T["std_msgs/msg/Bool"](data=m))
                 for t, m in starts.values()]
        bags[container] = RB.write(rec.measurements, folder / f"real-{container}", container,
                                   messages=sorted(msgs, key=lambda m: m[1]))
    return sim, rec, bags


@pytest.mark.parametrize("container", ["bag", "rosbag2-mcap"])
def test_a_driver_bag_gives_the_table_one_of_its_run(run_and_bags, container):
    sim, rec, bags = run_and_bags
    bag = bags[container]
    rows = rows_of(bag, "--phase-topic", "/my_controller/curvatures")
    assert_same_figures(rows, rows_of(sim))
    first = min(RB.driver_messages(rec.measurements[:1], container == "bag", seed=3), key=lambda m: m[1])[1]
    switch = next(s.stamp_ns for s in rec.steps if not s.use_curvatures)
    at = (switch - first) / 1e9 - 0.03  # between the last sample with curvatures and the first without
    assert rows_of(bag, "--phases", f"0-{at:.4f}:with,{at:.4f}-:without") == rows


def test_a_driver_bag_figure_agrees_with_its_run(run_and_bags, tmp_path):
    sim, rec, bags = run_and_bags
    bag = bags["bag"]
    real = plot_data(read_recording(bag), timeline_of(bag, PhaseTopic("/my_controller/curvatures")))
    ref = plot_data(rec)
    assert real.mode == ref.mode and real.variance == pytest.approx(ref.variance, rel=1e-9)
    for name in ("force_n", "gamma_deg", "p_w_mm", "p_o_mm"):
        assert np.allclose(getattr(real, name), getattr(ref, name), rtol=1e-9, atol=1e-9, equal_nan=True), name
    assert all(n > 0 for n in panel_data(draw(real)))
    out = tmp_path / "plots"
    result = invoke("report", bag, sim, "--phase-topic", "/my_controller/curvatures", "--plots", out)
    assert result.exit_code == 0, result.stderr
    assert sorted(p.name for p in out.iterdir()) == ["real-bag.png", "run.png"]


# ------------------------------------------------------------------------ figures for a paper


def test_figures_as_svg_and_pdf(tmp_path, run):
    for fmt, magic in (("svg", b"<?xml"), ("pdf", b"%PDF")):
        out = tmp_path / fmt
        result = invoke("report", SAMPLES / "ellipse.mcap", "--plots", out, "--figure-format", fmt)
        assert result.exit_code == 0, result.stderr
        (figure,) = out.iterdir()
        assert figure.name == f"ellipse.{fmt}" and figure.read_bytes().startswith(magic)
    svg = (tmp_path / "svg" / "ellipse.svg").read_text()
    assert "with curvatures" in svg  # text stays text (searchable, editable): the variances of F_k, as numpy's
    labels = re.findall(r"σ² = ([0-9.e+-]+) N²", svg)
    variance = S.mode_variance(run[0])
    assert len(labels) == 2
    for label, mode in zip(labels, (True, False)):
        shown, rounding = printed(f"σ² = {label} N²", r"σ² = (NUMBER) N²")
        assert shown == pytest.approx(variance[mode], abs=rounding), (label, mode)
    from PIL import Image

    out = tmp_path / "png"
    assert invoke("report", SAMPLES / "ellipse.mcap", "--plots", out, "--dpi", "150").exit_code == 0
    with Image.open(out / "ellipse.png") as im:
        assert im.size[0] == round(3.5 * 150)
    assert invoke("report", SAMPLES / "ellipse.mcap", "--plots", out, "--figure-format", "gif").exit_code == 2
    assert invoke("report", SAMPLES / "ellipse.mcap", "--plots", out, "--dpi", "10").exit_code == 2


def test_a_figure_is_one_column_wide_and_readable():
    fig = draw(plot_data(read_recording(SAMPLES / "ellipse.mcap")), FigureStyle())
    width, height = fig.get_size_inches()
    assert width == pytest.approx(3.5)
    sizes = [t.get_fontsize() for ax in fig.axes for t in (*ax.get_xticklabels(), ax.xaxis.label, ax.title)]
    sizes += [t.get_fontsize() for leg in (*[ax.get_legend() for ax in fig.axes], *fig.legends) if leg
              for t in leg.get_texts()]
    assert min(sizes) >= 6.0  # pt, printed at this size
    colours = {}
    for ax in fig.axes[2:]:  # the scatter panels: the modes differ in colour and in marker
        for c in ax.collections:
            colours.setdefault(tuple(np.round(c.get_facecolor()[0][:3], 3)), set()).add(id(c.get_paths()[0]))
    assert len(colours) == 2
    titles = [ax.get_title() for ax in fig.axes[4:]]
    assert all("last $C" in t for t in titles)
    assert len(fig.axes[4].get_lines()) == 1  # the true outline in O


# -------------------------------------------------------------------- reports that say what differs


def test_headers_name_what_differs_and_json_is_typed(tmp_path):
    ideal = tmp_path / "circle-ideal.mcap"
    assert invoke("simulate", "--object", "circle", "--plant", "ideal", "--protocol", "+2c,0", "-q", "-o",
                  ideal).exit_code == 0
    result = invoke("report", ideal, SAMPLES / "circle.mcap")
    assert result.stdout.splitlines()[0] == "| | circle (plant=ideal) | circle (plant=sdh2) |"
    rows = rows_of(ideal, SAMPLES / "circle.mcap")
    assert [r["varying"] for r in rows] == [{"plant": "ideal"}] * 2 + [{"plant": "sdh2"}] * 2
    three = tmp_path / "circle-ideal-3n.mcap"
    assert invoke("simulate", "--object", "circle", "--plant", "ideal", "--protocol", "+2c,0", "--force-n", "3",
                  "-q", "-o", three).exit_code == 0
    rows = rows_of(ideal, three, SAMPLES / "circle.mcap")
    assert [r["varying"] for r in rows][::2] == [{"force_n": 4.0, "plant": "ideal"}, {"force_n": 3.0, "plant": "ideal"},
                                                 {"force_n": 4.0, "plant": "sdh2"}]


def test_recorded_values_are_typed():
    assert typed("True") is True and typed("False") is False and typed("None") is None
    assert typed("(400.0, 80.0)") == [400.0, 80.0] and typed("'ramp'") == "ramp" and typed("0.25") == 0.25
    assert typed("[]") == [] and typed("(inf, inf)") == ["inf", "inf"] and typed("30") == 30
    for text in ("ellipse", "+5c,-5c,+5,+0", "+5", "1e", "rolling"):
        assert typed(text) == text


def test_the_fewest_parameters_that_tell_groups_apart():
    cells = [{"plant": "ideal", "plant.dt_ms": "1.0", "force_n": "4.0"},
             {"plant": "sdh2", "plant.dt_ms": "2.0", "plant.restart_delay_ms": "26", "force_n": "4.0"},
             {"plant": "sdh2", "plant.dt_ms": "2.0", "plant.restart_delay_ms": "30", "force_n": "4.0"}]
    assert distinguishing(cells) == ["plant", "plant.restart_delay_ms"]
    # a controller default that follows from the profile (fit_method: pad on sdh2, rolling on ideal)
    profiles = [{"fit_method": "'rolling'", "plant": "ideal"}, {"fit_method": "'pad'", "plant": "sdh2"}]
    assert distinguishing(profiles) == ["plant"]
    assert distinguishing([*profiles, {"fit_method": "'rolling'", "plant": "sdh2"}]) == ["plant", "fit_method"]
    assert distinguishing([{"a": 1}, {"a": 1}]) == [] and distinguishing([]) == []


def test_halves_of_one_run_are_flagged_and_separate_runs_are_not():
    halves = [ModeSummary("a", "x", True, 4.0, 0.1, 10, 60.0, 1.0), ModeSummary("a", "x", False, 4.0, 0.2, 10, 60.0, 1.0)]
    rows = aggregate(halves)
    assert all(r["order_confounded"] for r in rows) and ORDER_NOTE in format_markdown(rows)
    assert "tactile experiment claim" in ORDER_NOTE
    apart = [ModeSummary("a", "x", True, 4.0, 0.1, 10, 60.0, 1.0), ModeSummary("b", "x", False, 4.0, 0.2, 10, 60.0, 1.0)]
    rows = aggregate(apart)
    assert not any(r.get("order_confounded") for r in rows) and ORDER_NOTE not in format_markdown(rows)


def test_the_sweep_report_flags_the_halves(tmp_path):
    result = invoke("sweep", "--object", "circle", "--plant", "ideal", "--protocol", "+2c,0", "--seeds", "1",
                    "--workers", "1", "-q", "-o", tmp_path / "s")
    assert result.exit_code == 0, result.stderr
    assert ORDER_NOTE in result.stdout


def test_compute_time_is_robust_to_a_suspended_process():
    class Step:
        def __init__(self, k, mode):
            self.stamp_ns, self.use_curvatures, self.stage, self.force_n, self.d_m = k * 60_000_000, mode, 0, 4.0, 0.05

    sums = TableSums()
    for k in range(100):
        sums.add(Step(k, k < 50), 123.7 if k == 10 else 0.0002 + 1e-6 * k)  # one iteration stopped for 2 minutes
    fig = sums.result()
    assert fig[True].compute_ms_per_iteration == pytest.approx(0.2245, rel=0.01)
    assert fig[False].compute_ms_per_iteration == pytest.approx(0.2745, rel=0.01)
    assert fig[True].ms_per_iteration == pytest.approx(60.0) and fig[False].ms_per_iteration == pytest.approx(60.0)
    m = LogMedian()
    assert math.isnan(m.value)
    for x in (1.0, 2.0, 3.0):
        m.add(x)
    assert m.value == pytest.approx(2.0, rel=0.003)


def test_fit_takes_the_same_phases(run):
    result = invoke("fit", SAMPLE_BAG, "--phase-topic", MARKER, "--format", "json")
    assert result.exit_code == 0, result.stderr
    data = strict_json(result.stdout)
    report = by_mode(rows_of(SAMPLE_BAG, "--phase-topic", MARKER))
    assert [p["use_curvatures"] for p in data["phases"]] == [True, False]
    for p in data["phases"]:
        r = report[p["use_curvatures"]]
        assert p["iterations"] == r["iterations"] and p["force_variance_n2"] == pytest.approx(r["force_variance_n2"])
    assert {it["use_curvatures"] for it in data["iterations"]} == {True, False}
    phases = ranges_of(run)
    table = invoke("fit", SAMPLE_BAG, "--phases", phases).stdout
    lines = table.splitlines()
    header = next(line for line in lines if line.startswith("mode "))
    right = header.index("iterations") + len("iterations")  # the column's numbers end under its name
    for mode, iterations in S.mode_iterations(run[0]).items():
        name = "with curvatures" if mode else "without curvatures"
        (line,) = [line for line in lines if line.startswith(name + " ")]
        assert line[:right].split() == [*name.split(), str(iterations)] and line[right] == " ", line
    assert f"phases (the phases given: {phases.replace(',', ', ')} s from the first message)" in table
    csv_text = invoke("fit", SAMPLE_BAG, "--phase-topic", MARKER, "--format", "csv").stdout
    assert "use_curvatures" in csv_text.splitlines()[0].split(",")


def test_samples_outside_the_phases_and_empty_phases_are_said(run):
    bag = run[1]
    end = max(1, round((bag.last_ns - bag.first_ns) / 3e9))  # a third of the recording with curvatures,
    late = math.ceil((bag.last_ns - bag.first_ns) / 1e9) + 10  # and a phase after its end
    phases = f"0-{end}:with,{late}-{late + 100}:without"
    inside = sum(bag.first_ns <= t < bag.first_ns + end * 10**9 for t in bag.samples_ns)
    outside = len(bag.samples_ns) - inside
    assert 0 < inside < len(bag.samples_ns)
    result = invoke("report", SAMPLE_BAG, "--phases", phases, "--format", "json")
    assert result.exit_code == 0
    assert (f"{outside} of {len(bag.samples_ns)} samples lie outside the phases ({phases.replace(',', ', ')}, from "
            "the phases given) and are left out") in result.stderr
    assert f"phase {late}-{late + 100}:without holds no sample" in result.stderr
    (row,) = strict_json(result.stdout)
    assert row["use_curvatures"] is True and row["iterations"] == inside
    assert "order_confounded" not in row


def test_a_list_parameter_is_a_list_in_json(tmp_path):
    a, b = tmp_path / "g.mcap", tmp_path / "ng.mcap"
    assert invoke("simulate", "--object", "circle", "--plant", "ideal", "--protocol", "+2c,0", "-q", "-o", a).exit_code == 0
    assert invoke("simulate", "--object", "circle", "--plant", "ideal", "--protocol", "+2c,0", "--no-gravity", "-q",
                  "-o", b).exit_code == 0
    rows = rows_of(a, b)
    assert [r["varying"] for r in rows][::2] == [{"plant.gravity_m_s2": [0.0, -9.81]}, {"plant.gravity_m_s2": [0.0, 0.0]}]
    assert invoke("report", a, b).stdout.splitlines()[0] == \
        "| | circle (plant.gravity_m_s2=0.0,-9.81) | circle (plant.gravity_m_s2=0.0,0.0) |"
