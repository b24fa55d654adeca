"""Deciding on mass functions: pignistic arg-max, ties, conflict, the two procedures."""

from __future__ import annotations

import dataclasses
import itertools
from types import MappingProxyType

import pytest
from numpy.testing import assert_allclose

from tbmap.belief import Frame, MassFunction, conjunctive
from tbmap.errors import FrameMismatchError
from tbmap.evidence import (
    assign,
    assign_step_two,
    candidate_types,
    decide,
    decide_joint,
    decide_two_step,
    joint_decision,
    orientation_conflict,
    two_step_decision,
)
from tbmap.patterns import default_library, oriented_frame, type_frame


def test_decide_takes_the_pignistic_arg_max_and_reports_the_conflict() -> None:
    frame = Frame(["a", "b", "c"])
    m = MassFunction(frame, {"a": 0.5, ("a", "b"): 0.2, 0: 0.3})
    estimate = decide(m)
    assert estimate.pattern == "a"
    assert estimate.top == ("a",)
    assert not estimate.ambiguous
    assert_allclose(estimate.probability, 0.6 / 0.7)
    assert_allclose(estimate.conflict, 0.3)


def test_a_tie_within_1e_9_is_ambiguous_and_no_estimate() -> None:
    frame = Frame(["a", "b", "c"])
    m = MassFunction(frame, {"a": 0.4 + 5e-10, "b": 0.4, "c": 0.2 - 5e-10})
    estimate = decide(m)
    assert estimate.pattern is None
    assert estimate.ambiguous
    assert estimate.top == ("a", "b")
    assert decide(m, tie_tolerance=1e-12).pattern == "a"


def test_total_conflict_decides_nothing() -> None:
    m = MassFunction(type_frame(), {0: 1.0})
    estimate = decide(m)
    assert (estimate.pattern, estimate.top, estimate.conflict) == (None, (), 1.0)
    assert not estimate.ambiguous
    assert candidate_types(m) == ()


def test_candidate_types_are_the_types_tied_at_the_top_of_step_1() -> None:
    walls = conjunctive(assign("W_W", frame="type"), assign("W_E", frame="type"))
    assert candidate_types(walls) == ("O", "T")
    junction = conjunctive(assign("C_SE C_SW", frame="type"), assign("W_N", frame="type"))
    assert candidate_types(junction) == ("T",)


def test_orientation_conflict_is_the_same_before_or_after_combining() -> None:
    # Conditioning on a type's orientations commutes with the conjunctive rule.
    library = default_library()
    observations = ["W_W", "W_E C_SE", "C_NE"]
    step2 = [assign_step_two(o, ("O", "T", "X")) for o in observations]
    combined = conjunctive(*step2)
    for type_name in ("O", "T", "X"):
        condition = MassFunction.categorical(combined.frame, library.orientations(type_name))
        conditioned = conjunctive(*(conjunctive(m, condition) for m in step2))
        assert_allclose(orientation_conflict(combined, type_name), conditioned.conflict)


def test_the_deciding_halves_match_the_whole_procedures() -> None:
    observations = ["W_W", "W_E"]
    joint = joint_decision(conjunctive(*(assign(o) for o in observations)))
    assert joint == decide_joint(observations)
    step1 = conjunctive(*(assign(o, frame="type") for o in observations))
    step2 = conjunctive(*(assign_step_two(o, candidate_types(step1)) for o in observations))
    assert two_step_decision(step1, step2) == decide_two_step(observations)


def test_both_procedures_return_the_same_kind_of_result() -> None:
    joint, two_step = decide_joint(["W_W", "W_E"]), decide_two_step(["W_W", "W_E"])
    assert joint.oriented_mass is not None
    assert joint.oriented_mass.frame == oriented_frame()
    assert two_step.oriented_mass is not None
    # Step 2 runs on the candidates' orientations only: {O, T} has 6 of the 15.
    assert two_step.oriented_mass.frame.elements == (
        "O:NS",
        "O:EW",
        "T:NES",
        "T:ESW",
        "T:NSW",
        "T:NEW",
    )
    for decision in (joint, two_step):
        assert decision.oriented_estimate == "O:NS"
        assert decision.type_mass.frame == type_frame()
        assert isinstance(decision.orientation_conflict, MappingProxyType)
        assert set(decision.to_json_dict()) == {
            "procedure",
            "oriented",
            "type",
            "type_ambiguous",
            "conflict",
            "orientation_conflict",
        }


def test_no_robot_gives_the_vacuous_combination() -> None:
    decision = decide_joint([])
    assert decision.oriented_mass == MassFunction.vacuous(oriented_frame())
    assert decision.oriented_estimate is None
    assert decision.oriented is not None
    assert decision.oriented.ambiguous


def test_two_step_without_candidates_does_not_run_step_2() -> None:
    # zeta = 0 and contradictory robots: step 1 is total conflict.
    decision = decide_two_step(["W_W W_E", "V_NE V_NW"], zeta=0.0)
    assert decision.candidates == ()
    assert decision.oriented is None
    assert decision.oriented_estimate is None
    assert decision.conflict == 1.0
    assert "not run" in decision.summary()


def test_deciding_halves_check_frames() -> None:
    oriented = assign("W_W")
    with pytest.raises(FrameMismatchError):
        two_step_decision(oriented, None)
    with pytest.raises(FrameMismatchError):
        two_step_decision(assign("W_W", frame="type"), assign("W_W", frame="type"))
    with pytest.raises(FrameMismatchError):
        orientation_conflict(assign("W_W", frame="type"), "O")


def _complete_spreads() -> list[tuple[str, list[list[str]]]]:
    """Every way to spread a pattern's labels over 1-2 robots (3 robots for <= 3 labels)
    so that together they see all of them: the noise-free cases."""
    cases = []
    for pattern in default_library().patterns:
        labels = pattern.sorted_labels()
        for n in (1, 2, 3):
            if n == 3 and len(labels) > 3:
                continue
            for owners in itertools.product(range(1, 2**n), repeat=len(labels)):
                robots = [
                    [x for x, o in zip(labels, owners, strict=True) if o >> r & 1] for r in range(n)
                ]
                cases.append((pattern.name, robots))
    return cases


def test_two_step_and_joint_agree_and_are_right_on_every_noise_free_spread() -> None:
    cases = _complete_spreads()
    assert len(cases) == 2156
    for truth, robots in cases:
        joint = decide_joint(robots)
        two_step = decide_two_step(robots)
        assert joint.oriented_estimate == two_step.oriented_estimate == truth, robots


def test_estimates_and_team_decisions_are_immutable() -> None:
    decision = decide_two_step(["W_W", "W_E"])
    with pytest.raises(dataclasses.FrozenInstanceError):
        decision.types = decision.types  # type: ignore[misc]
    assert decision.oriented is not None
    with pytest.raises(dataclasses.FrozenInstanceError):
        decision.oriented.pattern = "T:NES"  # type: ignore[misc]
    with pytest.raises(TypeError):
        decision.orientation_conflict["T"] = 0.0  # type: ignore[index]
