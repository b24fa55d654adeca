"""The paper's three scenarios end to end, noise-free, 2 robots (SPEC section 10, issue 7)."""

from __future__ import annotations

from pathlib import Path

import pytest

from tbmap.experiments import PHASES, RunResult, run_scenario
from tbmap.sim import load_scenario

SCENARIOS = Path(__file__).resolve().parents[2] / "scenarios"

# Oriented accuracy over scored steps (SPEC section 11), measured noise-free with 2 robots
# (`tbmap run scenarios/NAME.toml --no-noise --out DIR`, summary.json). The target
# is 0.95; these are the figures reached (joint), less a margin of 0.02 (about one scored
# step): paper-1 0.940 (63 of 67 steps), paper-2 0.879 (29 of 33; two-step 30), paper-3
# 0.963 (52 of 54); they were 0.761, 0.500 and 0.789 before the first session's accuracy
# work, 0.930, 0.824, 0.930 after it, 0.943, 0.848, 0.946 after the second. What is still
# lost is asserted below: steps in a junction, L-turn or dead-end cell before the team's
# turn there (its five rays show only the corridor it came from) or at the turn's first
# extraction (a second into it).
MEASURED = {
    "paper-1-corridor-t-deadend": 0.940,
    "paper-2-crossing": 0.879,
    "paper-3-l-turn": 0.963,
}
MARGIN = 0.02


@pytest.fixture(scope="module", params=sorted(MEASURED))
def paper_run(request: pytest.FixtureRequest) -> RunResult:
    name: str = request.param
    return run_scenario(load_scenario(SCENARIOS / f"{name}.toml"), noise=False)


def test_topological_map_holds_exactly_the_true_places_in_order(paper_run: RunResult) -> None:
    true = [place.pattern for place in paper_run.true_places]
    found = [place.pattern for place in paper_run.places]
    assert found == true
    assert paper_run.comparison.exact
    assert paper_run.comparison.correct == len(true)


def test_oriented_accuracy_reaches_the_measured_figure(paper_run: RunResult) -> None:
    name = paper_run.scenario.name
    assert paper_run.accuracy_oriented.accuracy >= MEASURED[name] - MARGIN
    assert paper_run.accuracy_two_step.accuracy >= MEASURED[name] - MARGIN


def test_every_wrong_step_is_before_the_turn_or_early_in_it(paper_run: RunResult) -> None:
    phases = {p: paper_run.summary()[f"wrong_{p}"] for p in PHASES}
    assert phases["corridor"] == phases["after_turn"] == phases["no_turn"] == 0
    # in a turn, only its first extraction (a second into it) is ever wrong
    nth_in_turn = 0
    for record in paper_run.records:
        nth_in_turn = nth_in_turn + 1 if record.turning else 0
        if record.kind == "scored" and record.estimate_joint != record.truth:
            assert nth_in_turn <= 1, record.index


def test_type_estimate_is_ambiguous_in_corridors(paper_run: RunResult) -> None:
    # Paper, Fig. 6: each robot sees one wall, which supports {O, T}; step 1 cannot tell
    # them apart, step 2's orientations can.
    corridor = [
        r for r in paper_run.records if r.kind == "scored" and r.truth and r.truth[0] == "O"
    ]
    assert len(corridor) >= 10
    right = [r for r in corridor if r.estimate_two_step == r.truth]
    assert len(right) >= 0.95 * len(corridor)
    for record in right:
        assert record.two_step is not None
        assert record.estimate_type is None
        assert set(record.two_step.types.top) == {"O", "T"}


def test_type_estimate_in_the_dead_end_is_never_wrong(paper_run: RunResult) -> None:
    # Paper, Fig. 6: a convex corner supports {L, D}, and step 1 stays ambiguous in the
    # dead-end. Here it does not: turning inside the dead-end, each robot sees both of its
    # convex corners (two adjacent convex corners support D alone), so step 1 decides D
    # on every right dead-end step (measured: 12 of 12 in paper-1, noise-free). Asserted:
    # step 1 is D or {L, D}, never L and never wrong.
    dead_end = [
        r for r in paper_run.records if r.kind == "scored" and r.truth and r.truth[0] == "D"
    ]
    if paper_run.scenario.name != "paper-1-corridor-t-deadend":
        assert not dead_end
        return
    right = [r for r in dead_end if r.estimate_two_step == r.truth]
    assert len(right) >= 10
    for record in right:
        assert record.two_step is not None
        assert set(record.two_step.types.top) in ({"D"}, {"L", "D"})
