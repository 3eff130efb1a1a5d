"""The stepping simulator from Python: frames as the session's, collisions refused,
teaching with its truth beside, and a drive to a goal."""

import math

import numpy as np
import pytest

import spcoslam


def test_the_first_frame_and_a_step_are_the_sessions_and_the_kinematics(small_scenario, small_session):
    sim = spcoslam.Sim(small_scenario)
    start = sim.observe()
    assert start["frame"] == 0
    np.testing.assert_array_equal(start["ranges"], small_session.scans[0])
    np.testing.assert_array_equal(start["odometry"], small_session.odometry[0])
    x, y, theta = sim.true_pose()
    period = sim.frame_period
    assert period == pytest.approx(1 / sim.lidar["rate_hz"])
    v = 0.3
    moved = sim.step(v, 0.0)
    assert moved["frame"] == sim.frame == 1
    assert moved["time"] == pytest.approx(period)
    nx, ny, ntheta = sim.true_pose()
    assert math.hypot(nx - x, ny - y) == pytest.approx(v * period, abs=1e-12)
    assert ntheta == pytest.approx(theta, abs=1e-12)
    again = spcoslam.Sim(small_scenario)
    np.testing.assert_array_equal(again.step(v, 0.0)["ranges"], moved["ranges"])


def test_a_move_into_a_wall_raises_collision_and_the_frame_does_not_advance(small_scenario):
    sim = spcoslam.Sim(small_scenario)
    ranges = sim.observe()["ranges"]
    beams = len(ranges)
    # Turn to face the nearest wall (beam k at angle min_angle + k · 360°/beams).
    nearest = int(np.argmin(ranges))
    turn = (nearest * 2 * math.pi / beams) - math.pi
    while abs(turn) > 1e-9:
        w = max(-1.0, min(1.0, turn / sim.frame_period))
        sim.step(0.0, w)
        turn -= w * sim.frame_period
    with pytest.raises(spcoslam.Collision):
        for _ in range(1000):
            sim.step(0.5, 0.0)
    frame, pose = sim.frame, sim.true_pose()
    with pytest.raises(spcoslam.Collision, match="frame"):
        sim.step(0.5, 0.0)
    assert sim.frame == frame
    np.testing.assert_array_equal(sim.true_pose(), pose)
    with pytest.raises(spcoslam.SpcoslamError, match="finite"):
        sim.step(float("nan"), 0.0)


def test_teaching_gives_the_learners_part_and_the_truth_beside_it(small_scenario):
    sim = spcoslam.Sim(small_scenario)
    places = sim.places
    taught = sim.teach(2)
    assert taught["step"] == 1
    assert taught["truth"]["event"]["place"] == places[2]["id"]
    assert taught["truth"]["event"]["name"] == places[2]["name"]
    assert taught["truth"]["utterance"]["name"] == places[2]["name"]
    assert taught["image"].dtype == np.uint32 and taught["image"].sum() > 0
    lattice = taught["lattice"]
    assert lattice["nodes"] == int(lattice["target"].max()) + 1
    assert "truth" not in lattice
    assert sim.teach(2)["step"] == 2
    with pytest.raises(spcoslam.SpcoslamError, match="places 0.."):
        sim.teach(len(places))


def test_navigate_drives_to_a_goal_the_lidar_has_seen(small_scenario):
    sim = spcoslam.Sim(small_scenario)
    for _ in range(32):  # a turn on the spot: the map sees all around
        sim.step(0.0, 2 * math.pi / (32 * sim.frame_period))
    ranges = sim.observe()["ranges"]
    x, y, theta = sim.true_pose()
    far = int(np.argmax(ranges))
    bearing = theta - math.pi + far * 2 * math.pi / len(ranges)
    reach = min(3.0, float(ranges[far]) - 1.0)
    goal = [x + reach * math.cos(bearing), y + reach * math.sin(bearing)]
    drive = sim.navigate(goal)
    assert drive["outcome"] == "stopped", drive
    gx, gy = drive["goal"]  # the goal, or the free cell nearest it (clear of walls)
    assert math.hypot(gx - goal[0], gy - goal[1]) <= 1.0
    end = drive["path"][-1]
    assert math.hypot(end[0] - gx, end[1] - gy) < 0.3
    assert drive["bumps"] == 0
    assert sim.frame == len(drive["path"]) - 1 + 32
    # A learner's own estimate of the poses makes the map: here one scan, placed where
    # the robot truly is, is enough to drive back to a start it can see.
    here = np.array([sim.true_pose()])
    back = sim.navigate([x, y], poses=here, frames=[sim.frame])
    assert back["outcome"] == "stopped", back
    gx, gy = back["goal"]  # the start, or the free cell nearest it on this sparser map
    assert math.hypot(gx - x, gy - y) <= 1.0
    assert math.hypot(back["path"][-1][0] - gx, back["path"][-1][1] - gy) < 0.3
    with pytest.raises(spcoslam.SpcoslamError, match="driven by an earlier navigate"):
        sim.navigate([x, y], poses=np.array([[x, y, 0.0], [x, y, 0.0]]), frames=[40, sim.frame])
