"""A recording checked against its own account of its iterations (``tactile.status`` and the
steps' numbers), by every reader: a missing range or a short file is one warning line, and
``report`` leaves such a run out of Table I unless asked (``--allow-incomplete``), marked."""

from __future__ import annotations

import json
from dataclasses import dataclass

import pytest

from tactile_cli.recording import read_recording
from tactile_cli.recording.account import Account, Ranges, ranges_text
from tests.helpers import samples as S
from tests.helpers.cli import strict_json
from tests.helpers.guarded import run_cli
from tests.helpers.mutate import messages, rewrite

STATUS = "tactile.status"
STEP = "/manipulation/step"
MEASURED = ("/joint_states", "/tactile_data")


@dataclass(frozen=True)
class Cuts:
    """Where the damaged copies of the sample lose their messages, chosen from its own steps: a
    simulated run logs all the messages of an iteration at its step's stamp, so dropping what is
    logged from step ``cut``'s stamp on leaves iterations 0 ... cut - 1, by construction."""

    n: int  # the sample's iterations (its steps, counted by the mcap library)
    cut: int  # the first iteration a cut file misses; a hole misses cut ... end - 1
    end: int
    cut_ns: int
    end_ns: int
    held: dict  # per mode, the iterations that a copy with the hole still holds

    @property
    def cut_text(self) -> str:
        return (f"holds {self.cut} of the {self.n} iterations its tactile.status names: iterations "
                f"{self.cut}-{self.n - 1} missing")

    @property
    def hole_text(self) -> str:
        return (f"holds {self.n - (self.end - self.cut)} of the {self.n} iterations its tactile.status names: "
                f"iterations {self.cut}-{self.end - 1} missing")


@pytest.fixture(scope="module")
def cuts(samples) -> Cuts:
    run = S.steps(samples / "ellipse.mcap")
    n = len(run)
    assert [s.iteration for s in run] == list(range(n)) and n >= 6
    assert int(messages(samples / "ellipse.mcap")[2][STATUS]["iterations"]) == n  # the status names them all
    cut, end = n // 3, 2 * n // 3
    kept = [s for s in run if not cut <= s.iteration < end]
    return Cuts(n, cut, end, run[cut].log_time, run[end].log_time, S.mode_iterations(kept))


MESSAGES = {  # the line each kind of damage gives, from the figures of the cut
    "cut": lambda c: c.cut_text,
    "hole": lambda c: c.hole_text,
    "step hole": lambda c: c.hole_text,
    "hole, no status": lambda c: (f"iterations {c.cut}-{c.end - 1} missing ({c.end - c.cut} of the {c.n} that the "
                                  "/manipulation/step numbers run to)"),
}


def test_ranges_hold_any_order_and_name_the_gaps():
    r = Ranges()
    for k in [0, 1, 2, 5, 3, 9, 8, 2]:
        r.add(k)
    assert r.count == 7 and r.ranges() == [(0, 4), (5, 6), (8, 10)]
    assert r.gaps(0, 12) == [(4, 5), (6, 8), (10, 12)]
    assert r.beyond(9) == 1 and r.top == 10
    assert ranges_text([(4, 5), (6, 8)]) == "4, 6-7"
    assert ranges_text([(k, k + 1) for k in range(0, 20, 2)]).endswith("and 4 more ranges")


def test_an_account_without_steps_counts_the_samples():
    a = Account(505, steps=False)
    a.sampling()
    for t in range(139):
        a.sample(t)
    assert a.incomplete
    assert a.finish() == ["holds 139 samples of the 505 iterations its tactile.status names (no "
                          "/manipulation/step to tell which are missing)"]


@pytest.fixture(scope="module")
def damaged(samples, cuts, tmp_path_factory):
    """The sample as a filter or a lost chunk leaves it (its metadata kept): cut at the first
    third of its iterations, or with a hole over the second third."""
    src = samples / "ellipse.mcap"
    folder = tmp_path_factory.mktemp("damaged")
    hole = lambda t: cuts.cut_ns <= t < cuts.end_ns  # noqa: E731
    _, _, meta = messages(src)
    without_status = {k: v for k, v in meta.items() if k != STATUS}
    return {
        "cut": rewrite(src, folder / "cut.mcap", lambda tp, t, d: d if t < cuts.cut_ns else None),
        "hole": rewrite(src, folder / "hole.mcap", lambda tp, t, d: None if hole(t) else d),
        "step hole": rewrite(src, folder / "step.mcap", lambda tp, t, d: None if tp == STEP and hole(t) else d),
        "sample hole": rewrite(src, folder / "samples.mcap",
                               lambda tp, t, d: None if tp in MEASURED and hole(t) else d),
        "hole, no status": rewrite(src, folder / "nostatus.mcap", lambda tp, t, d: None if hole(t) else d,
                                   metadata=without_status),
        "cut, no steps": rewrite(src, folder / "nosteps.mcap",
                                 lambda tp, t, d: None if tp == STEP or t >= cuts.cut_ns else d),
        "reversed": rewrite(src, folder / "reversed.mcap", order=lambda items: items[::-1]),
    }


def test_the_damaged_copies_lose_what_the_cuts_say(damaged, cuts):
    """The construction itself, counted by the mcap library: the steps each copy still holds."""
    assert S.count(damaged["cut"], STEP) == cuts.cut
    assert S.count(damaged["hole"], STEP) == S.count(damaged["step hole"], STEP) == cuts.n - (cuts.end - cuts.cut)
    assert S.count(damaged["sample hole"], STEP) == cuts.n
    assert S.count(damaged["sample hole"], "/tactile_data") == cuts.n - (cuts.end - cuts.cut)
    no_steps = damaged["cut, no steps"]
    assert S.count(no_steps, STEP) == 0 and S.count(no_steps, "/tactile_data") == cuts.cut


@pytest.mark.parametrize("kind", list(MESSAGES))
def test_every_reader_names_the_iterations_missing_in_one_line(damaged, cuts, tmp_path, kind):
    path = damaged[kind]
    text = MESSAGES[kind](cuts)
    for args in (["info", path], ["fit", path, "--format", "json"], ["report", path, "--allow-incomplete"],
                 ["replay", path, "--save", tmp_path / "x.rrd", "--force"]):
        result = run_cli(*args)
        assert result.code == 0 and result.escaped is None, (args, result.stderr)
        lines = [line for line in result.stderr.splitlines() if "missing" in line and "iterations" in line]
        assert lines == [f"warning: {path}: {text}"], (args, result.stderr)


def test_the_cut_file_is_left_out_of_table_1_unless_asked_then_marked(damaged, cuts, samples):
    path, CUT = damaged["cut"], cuts.cut_text
    assert cuts.cut <= S.mode_iterations(S.steps(samples / "ellipse.mcap"))[True]  # the cut falls in the first mode
    refused = run_cli("report", path, "--format", "json")
    assert refused.code == 1 and refused.escaped is None
    assert refused.stdout == ""
    assert (f"warning: {path}: left out of Table I, it misses iterations (reported, marked, when incomplete runs are "
            "allowed)") in refused.stderr
    assert refused.stderr.strip().splitlines()[-1] == (
        "Error: no complete recording among 1 file(s): 1 miss iterations they state (reported, marked, when "
        "incomplete runs are allowed)")
    rows = strict_json(run_cli("report", path, "--format", "json", "--allow-incomplete").stdout)
    assert [r["iterations"] for r in rows] == [cuts.cut]
    assert rows[0]["incomplete"] == [f"{path}: {CUT}"]
    table = run_cli("report", path, "--allow-incomplete").stdout
    assert f"| iterations with curvatures | {cuts.cut} (incomplete) |" in table
    assert f"reported as asked (incomplete runs allowed): {path}: {CUT}." in table


def test_a_run_with_a_hole_does_not_enter_table_1_beside_complete_runs(damaged, cuts, samples):
    hole, full, other = damaged["hole"], samples / "ellipse.mcap", samples / "circle.mcap"
    whole = S.mode_iterations(S.steps(full))
    assert cuts.held != whole  # the hole takes iterations of a mode
    result = run_cli("report", hole, other, "--format", "json")
    assert result.code == 0
    assert {r["object"] for r in strict_json(result.stdout)} == {"circle"}
    # the damaged copy and the whole run: the whole one counts, whichever comes first
    for order in ((hole, full), (full, hole)):
        for extra in ((), ("--allow-incomplete",)):
            rows = strict_json(run_cli("report", *order, "--format", "json", *extra).stdout)
            assert [r["iterations"] for r in rows] == [whole[True], whole[False]]
            assert not any("incomplete" in r for r in rows)
    marked = strict_json(run_cli("report", hole, other, "--format", "json", "--allow-incomplete").stdout)
    ellipse = [r for r in marked if r["object"] == "ellipse"]
    assert [r["iterations"] for r in ellipse] == [cuts.held[True], cuts.held[False]]
    assert all(r["incomplete"] for r in ellipse)
    csv = run_cli("report", hole, other, "--format", "csv", "--allow-incomplete").stdout
    assert csv.splitlines()[0].endswith(",files,incomplete,force_variance_ratio")


def test_samples_missing_where_the_steps_are_whole_are_named_and_table_1_keeps_the_run(damaged, cuts, samples):
    path = damaged["sample hole"]
    fit = run_cli("fit", path, "--format", "json")
    assert fit.code == 0
    assert (f"warning: {path}: iterations {cuts.cut}-{cuts.end - 1} have no joint state with its tactile frame "
            f"({cuts.end - cuts.cut} of the {cuts.n} steps read)") in fit.stderr
    rows = strict_json(run_cli("report", path, "--format", "json").stdout)  # its figures come from the steps
    whole = S.mode_iterations(S.steps(samples / "ellipse.mcap"))
    assert [r["iterations"] for r in rows] == [whole[True], whole[False]]
    assert not any("incomplete" in r for r in rows)


def test_a_status_without_steps_counts_the_samples(damaged, cuts):
    path = damaged["cut, no steps"]
    result = run_cli("report", path, "--format", "json")
    assert result.code == 1
    assert (f"{path}: holds {cuts.cut} samples of the {cuts.n} iterations its tactile.status names (no "
            "/manipulation/step to "
            "tell which are missing)") in result.stderr


def test_whole_recordings_in_any_order_have_nothing_to_say(samples, damaged):
    for name in ("ellipse", "circle", "egg", "rounded-rectangle"):
        assert not [w for w in read_recording(samples / f"{name}.mcap").warnings if "iteration" in w]
    info = json.loads(run_cli("info", damaged["reversed"], "--format", "json").stdout)
    assert not [w for w in info["warnings"] if "iteration" in w]
