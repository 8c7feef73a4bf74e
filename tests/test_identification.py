"""The paper's claims: full identification with recognition (Fig. 7), a plateau without (Fig. 6)."""

import numpy as np
import pytest

import des_swarm as ds
from des_swarm.config import EXTENSIONS_OFF
from des_swarm.model.circumnavigation import (
    FOLLOW,
    ROUND,
    TRACK,
    Circumnavigator,
    Params,
    rotation_angle,
    round_target,
)


@pytest.mark.parametrize("paper_only", [True, False], ids=["paper", "defaults"])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_recognition_identifies_every_cell(seed, paper_only):
    extra = EXTENSIONS_OFF if paper_only else {}
    r = ds.run(ds.load(overrides={"sim.t_max": 200.0, **extra}), seed=seed)
    s = r.summary
    assert s["completed"] and s["coverage"] == 1.0
    assert s["fill_precision"] == 1.0 and s["fill_false_cells"] == 0
    if paper_only:  # the paper's recogniser alone recognises both (the hull fill may be first)
        assert s["obstacle_0_recognised_at"] is not None
        assert s["obstacle_1_recognised_at"] is not None
    assert s["min_obstacle_distance"] > 2.0 and s["min_agent_distance"] > 6.0


def test_without_recognition_coverage_levels_off_below_full():
    r = ds.run(ds.load(overrides={"sim.t_max": 150.0, "recognition.enabled": False}), seed=0)
    cov = np.array([row["coverage"] for row in r.timeseries])
    t = np.array([row["t"] for row in r.timeseries])
    assert cov[-1] < 0.99
    late = cov[t >= 120.0]
    assert late.max() - late.min() < 0.01  # a plateau: less than 1 % gained in the last 30 s
    assert r.summary["fill_cells"] == 0


def test_circumnavigation_keeps_the_obstacle_abeam():
    # eq. (19)-(20): the temporary target direction is perpendicular to the obstacle direction.
    nav = Circumnavigator(Params())
    p, v = np.array([0.0, -6.5]), np.array([1.0, 0.0])
    target = np.array([0.0, 30.0])  # straight through the obstacle
    point = np.array([0.0, 0.0])  # closest obstacle point, left of the heading
    assert nav.step(p, v, target, point, 6.5, 0) == "start"
    assert nav.mode == FOLLOW and nav.sense == 1
    direction = nav.p_tt - p
    assert abs(direction @ (point - p)) < 1e-9 * np.linalg.norm(direction)
    assert direction[0] > 0  # the tangent nearest the heading


def test_rotation_angle_matches_eq_19():
    assert rotation_angle(0.3, 0.5, +1) == pytest.approx(0.5 - 0.3 - np.pi / 2)
    assert rotation_angle(0.3, -0.5, -1) == pytest.approx(-0.5 - 0.3 + np.pi / 2)


def test_extremity_rounding_and_leaving():
    prm = Params()
    nav = Circumnavigator(prm)
    p, v = np.array([0.0, -6.5]), np.array([1.0, 0.0])
    target = np.array([40.0, 0.0])
    nav.step(p, v, target, np.array([0.0, 0.0]), 6.5, 0)
    # The obstacle falls out of d_tan: eq. (22) around the last point, at d_tan from it.
    p2 = np.array([2.0, -7.5])
    assert nav.step(p2, v, target, np.array([0.0, 0.0]), 7.8, 0) == "round"
    assert nav.mode == ROUND
    assert np.linalg.norm(nav.p_tt) == pytest.approx(prm.d_tan)
    expected = round_target(p2, np.zeros(2), prm.d_tan, prm.delta, +1)
    np.testing.assert_allclose(nav.p_tt, expected)
    # Heading at the target within omega: leave (eq. 23).
    p3 = np.array([8.0, -8.0])
    heading = target - p3
    assert nav.step(p3, heading, target, np.array([0.0, 0.0]), 11.0, 0) == "leave"
    assert nav.mode == TRACK and not nav.active


def test_an_agent_held_at_rest_while_rounding_turns_its_temporary_target_round():
    """A stall while rounding places p_tt by eq. (22) with the reversed sense at once.

    Teammates pulled towards the same corner can hold each other at rest short of
    their temporary targets; with p_tt renewed only on reach they would stay so for
    ever (a crowded scene froze all three agents for 260 s that way).
    """
    prm = Params(stall_time=5.0)
    nav = Circumnavigator(prm)
    target = np.array([40.0, 0.0])
    nav.step(np.array([0.0, -6.5]), np.array([1.0, 0.0]), target, np.zeros(2), 6.5, 0, 0.0)
    p = np.array([2.0, -7.5])
    nav.step(p, np.array([1.0, 0.0]), target, np.zeros(2), 7.8, 0, 0.05)
    nav.path_blocked = True  # the map shows the obstacle in the way: no eq. (23) leave
    before = nav.p_tt.copy()
    events = [nav.step(p, np.zeros(2), target, None, 7.8, None, 0.1 + 0.05 * k) for k in range(120)]
    assert events.count("reverse") == 1 and nav.mode == ROUND and nav.sense == -1
    np.testing.assert_allclose(nav.p_tt, round_target(p, np.zeros(2), prm.d_tan, prm.delta, -1))
    assert np.linalg.norm(nav.p_tt - before) > 1.0


def test_shapes_can_travel_as_compact_messages():
    r = ds.run(ds.load(overrides={"sim.t_max": 200.0, "recognition.share_shapes": True}), seed=2)
    m = ds.messages_frame(r)
    shapes = m[m.kind == "shape"].drop_duplicates(["sender", "seq"])
    assert len(shapes) >= 1
    header = r.config.radio.header_bytes
    assert set(shapes["size"]) <= {header + 15, header + 3 + 8 * 4}  # circle, or the 4-gon
    assert r.summary["fill_precision"] == 1.0
    received = ds.events_frame(r)
    assert (received.kind == "shape_received").any()


def test_a_concave_corner_keeps_following_with_the_same_sense():
    """docs/design.md, concave corners, steps 1-2: the closest point jumps, the agent turns on.

    An L's concave corner at the origin: side 1 is y = 0 (obstacle below), side
    2 is x = 0 (obstacle to the right). At the bisector the closest point jumps
    from side 1 to side 2; the navigator stays in FOLLOW with its sense (no
    eq. 23 leave, no new sense) and eq. (20) turns it up along side 2.
    """
    nav = Circumnavigator(Params())
    v = np.array([1.0, 0.0])
    target = np.array([40.0, 0.0])  # beyond the corner, through the obstacle
    assert nav.step(np.array([-9.0, 6.5]), v, target, np.array([-9.0, 0.0]), 6.5, 0) == "start"
    sense = nav.sense
    assert nav.step(np.array([-6.6, 6.5]), v, target, np.array([-6.6, 0.0]), 6.5, 0) is None
    p = np.array([-6.4, 6.5])
    assert nav.step(p, v, target, np.array([0.0, 6.5]), 6.4, 0) is None  # the jump
    assert nav.mode == FOLLOW and nav.sense == sense and nav.obstacle == 0
    direction = (nav.p_tt - p) / np.linalg.norm(nav.p_tt - p)
    np.testing.assert_allclose(direction, (0.0, 1.0), atol=1e-9)  # along side 2, away from y = 0


def _round_vertex(nav, a, b, radius=6.8, steps=40):
    """Feed the navigator an agent going round vertex ``a`` from below, the closest point
    held at ``a``, until it is equidistant from ``a`` and ``b`` (the jump to ``b``)."""
    target = np.array([40.0, 40.0])
    p = None
    for k in range(steps + 1):
        ang = -np.pi / 2 + (np.pi / 2 - 0.3) * k / steps  # from below a round to its right
        p = a + radius * np.array([np.cos(ang), np.sin(ang)])
        v = np.array([-np.sin(ang), np.cos(ang)])
        nav.step(p, v, target, a.copy(), radius, 0)
    mid = (a + b) / 2
    p = mid + np.array([0.0, -np.sqrt(max(radius**2 - (np.linalg.norm(b - a) / 2) ** 2, 0.01))])
    event = nav.step(p, np.array([1.0, 0.0]), target, b.copy(), float(np.linalg.norm(b - p)), 0)
    return p, target, event


def test_a_bay_mouth_between_2_d_o_and_2_d_tan_lowers_the_following_distance():
    """docs/design.md, bays, step 4 (``circumnavigation.enter_bays``): a jump of the closest
    point from a vertex held still to a point 2 d_o < w < 2 d_tan away is a bay's mouth;
    the agent follows at max(d_o + margin, w / 2 - margin) until back out over it."""
    a, b = np.array([0.0, 0.0]), np.array([13.0, 0.0])  # the bay lies above the line a-b
    nav = Circumnavigator(Params(bay_d_o=6.0, bay_margin=0.3))
    p, target, event = _round_vertex(nav, a, b)
    assert event == "bay" and nav.d_in == pytest.approx(max(6.3, 13.0 / 2 - 0.3))
    # 6.5 m from both corners: not near at d_in, so eq. (22) rounds a at d_in, into the bay
    assert nav.mode == ROUND and np.linalg.norm(nav.p_tt - a) == pytest.approx(nav.d_in)
    inside = np.array([6.5, 3.0])
    nav.step(inside, np.array([0.0, 1.0]), target, np.array([0.0, 3.0]), 6.5, 0)
    assert nav.d_in is not None  # in the bay: still the lower distance
    out = np.array([6.5, -2.0])
    nav.step(out, np.array([0.0, -1.0]), target, np.array([0.0, 0.0]), 6.8, 0)
    assert nav.d_in is None  # back over the mouth: d_tan again
    # Off (the default), or a mouth narrower than 2 d_o, or wider than 2 d_tan: no change.
    on = Params(bay_d_o=6.0)
    for prm, far in ((Params(), 13.0), (on, 11.0), (on, 15.0)):
        nav = Circumnavigator(prm)
        _, _, event = _round_vertex(nav, a, np.array([far, 0.0]))
        assert nav.d_in is None and event != "bay"


def test_a_bay_mouth_is_found_while_the_following_distance_hovers_about_d_tan():
    """The potential field holds a circumnavigating agent about d_tan from the surface,
    a little above it half the time (eq. 22 rounds it then). The mouth must still be
    found: the vertex held still is kept however far, above d_tan, the agent swings."""
    a, b = np.array([0.0, 0.0]), np.array([13.0, 0.0])
    target = np.array([40.0, 40.0])
    for wobble in (0.0, 0.1):
        nav = Circumnavigator(Params(bay_d_o=6.0, d_tan=7.0))
        for k in range(41):
            radius = 6.9 + wobble * (k % 2) * 2  # 6.9, 7.1, 6.9, ... with the wobble
            ang = -np.pi / 2 + (np.pi / 2 - 0.3) * k / 40
            p = a + radius * np.array([np.cos(ang), np.sin(ang)])
            nav.step(p, np.array([-np.sin(ang), np.cos(ang)]), target, a.copy(), radius, 0)
        p = (a + b) / 2 + np.array([0.0, -np.sqrt(6.9**2 - 6.5**2)])
        event = nav.step(p, np.array([1.0, 0.0]), target, b.copy(), 6.9, 0)
        assert event == "bay" and nav.d_in == pytest.approx(6.3), wobble


def test_a_concave_corner_is_not_a_bay_mouth():
    """The closest point of a concave corner moves along a side before it jumps: no mouth,
    even where the jump is as long as a bay's mouth (an acute corner)."""
    nav = Circumnavigator(Params(bay_d_o=6.0))
    v = np.array([1.0, 0.0])
    target = np.array([40.0, 0.0])
    for x in np.linspace(-12.0, -6.6, 30):  # the foot moves with the agent along y = 0
        nav.step(np.array([x, 6.9]), v, target, np.array([x, 0.0]), 6.9, 0)
    p = np.array([-6.4, 6.9])
    # The closest point jumps 13.8 m to a side above the agent, within d_tan: a mouth's
    # length, but the point before it was a moving foot, not a vertex.
    nav.step(p, v, target, np.array([-6.4, 13.8]), 6.9, 0)
    assert nav.d_in is None


def test_a_target_on_the_free_side_is_tracked_not_followed_round():
    """``circumnavigation.free_side``: an agent 6.5 m above a long wall y = 0 (obstacle
    below) whose target lies up and ahead, on its side of the tangent at the closest
    point, tracks the target; one whose target lies below the wall's line, or whose map
    shows an occupied cell on the line to it, or with the switch off, follows the wall."""
    p, v, q = np.array([0.0, 6.5]), np.array([1.0, 0.0]), np.array([0.0, 0.0])
    beside, behind = np.array([30.0, 20.0]), np.array([30.0, -20.0])
    for prm, target, clear, mode in (
        (Params(free_side=True), beside, True, TRACK),
        (Params(free_side=True), behind, True, FOLLOW),
        (Params(free_side=True), beside, False, FOLLOW),
        (Params(), beside, True, FOLLOW),
    ):
        nav = Circumnavigator(prm)
        nav.line_clear = clear
        nav.step(p, v, target, q, 6.5, 0)
        assert nav.mode == mode and nav.active == (mode != TRACK)
    # Following the wall when the target comes round to the free side: back to tracking.
    nav = Circumnavigator(Params(free_side=True))
    nav.line_clear = True
    assert nav.step(p, v, behind, q, 6.5, 0) == "start"
    assert nav.step(p + v, v, beside, q + v, 6.5, 0) == "free_side"
    assert nav.mode == TRACK and nav.p_tt is None
