"""The paper's narratives (section V, Figs. 6-11) as tests."""

from __future__ import annotations

import pytest
from numpy.testing import assert_allclose

from tbmap.belief import MassFunction, conjunctive, plausibility
from tbmap.evidence import assign, decide, decide_joint, decide_two_step
from tbmap.patterns import AtomicElement, type_frame


def non_vacuous_sets(m: MassFunction) -> set[tuple[str, ...]]:
    return {m.frame.names(k) for k in m.focal if k != m.frame.full}


@pytest.mark.parametrize(
    ("label", "supported"),
    [
        ("W_N", ("O", "T")),  # a single wall: corridor or T-junction
        ("V_SE", ("L", "D")),  # a convex corner: L-turn or dead-end
        ("C_NW", ("L", "T", "X")),  # a concave corner
    ],
)
def test_a_single_element_supports_the_types_the_paper_names(
    label: str, supported: tuple[str, ...]
) -> None:
    m = assign([label], frame="type")
    assert max(non_vacuous_sets(m), key=len) == supported
    assert all(set(s) <= set(supported) for s in non_vacuous_sets(m))


def test_two_adjacent_concave_corners_support_t_and_x() -> None:
    assert non_vacuous_sets(assign("C_SE C_SW", frame="type")) == {("T", "X")}


def test_walls_seen_by_two_robots_stay_o_or_t_by_type_but_are_o_ns_jointly() -> None:
    # Fig. 6, start to t1: robot 1 sees the west wall, robot 2 the east wall.
    robots = ["W_W", "W_E"]
    two_step = decide_two_step(robots)
    assert two_step.type_ambiguous
    assert two_step.type_estimate is None
    assert two_step.candidates == ("O", "T")
    # Step 2: the robots disagree on the T-junction's orientation (T:NES vs T:NSW) ...
    assert two_step.orientation_conflict["T"] == pytest.approx(0.81)
    assert two_step.orientation_conflict["O"] == 0.0
    # ... so the corridor is taken.
    assert two_step.oriented_estimate == "O:NS"
    joint = decide_joint(robots)
    assert joint.oriented_estimate == "O:NS"
    assert joint.type_estimate == "O"


def test_a_corner_and_a_wall_per_robot_leave_no_doubt_at_the_t_junction() -> None:
    # Fig. 6, t2: both robots detect a corner along with a wall.
    robots = ["W_N C_SW", "W_N C_SE"]
    two_step = decide_two_step(robots)
    assert two_step.type_estimate == "T"
    assert not two_step.type_ambiguous
    assert two_step.oriented_estimate == decide_joint(robots).oriented_estimate == "T:ESW"


def test_a_wrong_convex_corner_in_a_corridor_gives_high_conflict() -> None:
    # Fig. 6, t2-t3: one robot erroneously detects a convex corner.
    m = conjunctive(assign("W_W", frame="type"), assign("V_NE", frame="type"))
    assert_allclose(m.conflict, 0.81)
    assert_allclose(decide_two_step(["W_W", "V_NE"]).conflict, 0.81)  # step 1's
    joint = decide_joint(["W_W", "V_NE"])
    assert joint.oriented_mass is not None
    assert_allclose(joint.conflict, joint.oriented_mass.conflict)
    assert joint.conflict > 0.8


def test_a_dead_end_is_l_or_d_by_type_and_d_after_step_two() -> None:
    # Fig. 6, after t3: both robots detect a convex corner.
    robots = ["V_NE", "V_NW"]
    two_step = decide_two_step(robots)
    assert two_step.candidates == ("L", "D")
    assert two_step.oriented_estimate == decide_joint(robots).oriented_estimate == "D:S"


def test_two_concave_corners_with_a_lone_wall_give_t() -> None:
    # Fig. 7, first failure: at a crossing, robot 2 recognises only a segment.
    robots = ["C_SE C_SW", "W_N"]
    assert decide_two_step(robots).type_estimate == "T"
    assert decide_joint(robots).oriented_estimate == "T:ESW"


def test_a_robot_with_no_features_contributes_the_vacuous_assignment() -> None:
    # Fig. 8: robot 2's two parallel segments are closer than min_width: no feature.
    narrow = [AtomicElement("W_E", (0.2, 0.0)), AtomicElement("W_W", (-0.15, 0.0))]
    vacuous = assign(narrow, frame="type")
    assert vacuous == MassFunction.vacuous(type_frame())
    robots = [["C_SE", "C_SW"], narrow]
    m = conjunctive(assign(robots[0], frame="type"), vacuous)
    assert m == assign(robots[0], frame="type")
    # ... so crossing and T-junction cannot be told apart.
    two_step = decide_two_step(robots)
    assert two_step.candidates == ("T", "X")
    assert two_step.oriented_estimate is None


def test_a_concave_corner_with_a_wrongly_convex_one_gives_l() -> None:
    # Fig. 7, third failure: robot 2 sees a convex corner instead of a concave one.
    robots = ["C_SE", "V_NW"]
    assert decide_two_step(robots).type_estimate == "L"
    assert decide_joint(robots).oriented_estimate == "L:ES"


def test_both_robots_seeing_two_concave_corners_give_the_crossing() -> None:
    robots = ["C_NE C_SE", "C_SW C_NW"]
    assert decide_two_step(robots).oriented_estimate == "X:NESW"
    assert decide_joint(robots).oriented_estimate == "X:NESW"


# Figs. 10-11: at a crossing, robot 1 sees a concave corner (right), robot 2 a convex
# corner (wrong: it is concave), robot 3 two opposite concave corners (right).
FAULTY_TEAM = ("C_SE", "V_NW")
FURTHER_ROBOT = "C_NE C_SW"


def test_fig_10_with_zeta_0_the_true_pattern_keeps_no_mass_for_good() -> None:
    m1, m2 = (assign(o, frame="type", zeta=0.0) for o in FAULTY_TEAM)
    m12 = conjunctive(m1, m2)
    assert decide(m12).pattern == "L"
    # m1(A) = 0.6 plus its two B_j holding L: 0.4 * (8 + 7) / 22.
    assert_allclose(m12[("L",)], 0.6 + 0.4 * 15 / 22)
    x = type_frame().mask("X")
    assert plausibility(m12)[x] == 0.0
    m123 = conjunctive(m12, assign(FURTHER_ROBOT, frame="type", zeta=0.0))
    assert m123.conflict == 1.0  # no aggregation can bring X back
    assert decide(m123).top == ()


def test_fig_11_with_zeta_positive_the_true_pattern_stays_plausible_and_is_recovered() -> None:
    m1, m2 = (assign(o, frame="type", zeta=0.1) for o in FAULTY_TEAM)
    m12 = conjunctive(m1, m2)
    assert decide(m12).pattern == "L"
    x = type_frame().mask("X")
    assert plausibility(m12)[x] == pytest.approx(0.0905, abs=1e-4)
    m123 = conjunctive(m12, assign(FURTHER_ROBOT, frame="type", zeta=0.1))
    estimate = decide(m123)
    assert estimate.pattern == "X"
    assert estimate.pignistic["X"] > estimate.pignistic["L"]
    oriented = decide_joint([*FAULTY_TEAM, FURTHER_ROBOT], zeta=0.1)
    assert oriented.oriented_estimate == "X:NESW"
    assert decide_joint([*FAULTY_TEAM, FURTHER_ROBOT], zeta=0.0).oriented_estimate is None
