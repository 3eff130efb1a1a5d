"""Sessions cross into Python as the arrays the command-line tool's files hold."""

import json
import math
import subprocess

import numpy as np
import pytest

import spcoslam


def test_the_same_seed_gives_the_arrays_of_the_cli_session_files(cli, small_scenario, tmp_path):
    out = tmp_path / "cli"
    subprocess.run(
        [cli, "simulate", "--quiet", "--scenario", small_scenario, "--seed", "5", "--out", out],
        check=True,
    )
    session = spcoslam.simulate(small_scenario, seed=5)
    assert session.meta == json.loads((out / "session.json").read_text())

    # The observations, read here without the library: numpy loads the arrays directly.
    lines = [json.loads(line) for line in (out / "observations.jsonl").read_text().splitlines()]
    assert len(session) == len(lines) == session.meta["frames"]
    scans = np.load(out / "scans.npy")
    odometry = np.load(out / "odometry.npy")
    assert scans.dtype == np.float32 and odometry.dtype == np.float64
    assert session.scans.dtype == np.float32
    assert session.scans.shape == (len(lines), session.meta["lidar"]["beams"])
    np.testing.assert_array_equal(session.scans, scans)
    np.testing.assert_array_equal(session.odometry, odometry)
    np.testing.assert_array_equal(session.times, [line["time"] for line in lines])
    taught = [line for line in lines if line.get("teaching")]
    np.testing.assert_array_equal(session.teaching_frames, [line["frame"] for line in taught])
    np.testing.assert_array_equal(session.images, [line["teaching"]["image"] for line in taught])

    # The lattices are the files' OpenFst text; their arcs are that text's lines.
    fsts = sorted((out / "lattices").glob("step-*.fst"))
    assert [lattice["fst"] for lattice in session.lattices] == [f.read_text() for f in fsts]
    queries = sorted((out / "lattices").glob("query-*.fst"))
    assert [q["fst"] for q in session.queries] == [f.read_text() for f in queries]
    first = session.lattices[0]
    arcs = [line.split() for line in first["fst"].splitlines() if len(line.split()) == 5]
    assert [int(a[0]) for a in arcs] == list(first["source"])
    assert [int(a[1]) for a in arcs] == list(first["target"])
    assert [a[2] for a in arcs] == first["syllable"]
    np.testing.assert_allclose(-first["log_prob"], [float(a[4]) for a in arcs], rtol=0, atol=1e-12)

    # The truth: TUM poses (yaw from the quaternion), the teaching events.
    tum = [line.split() for line in (out / "truth" / "poses.tum").read_text().splitlines() if not line.startswith("#")]
    yaw = [2 * math.atan2(float(r[6]), float(r[7])) for r in tum]
    poses = session.truth["poses"]
    np.testing.assert_allclose(poses[:, :2], [[float(r[1]), float(r[2])] for r in tum], atol=1e-9)
    np.testing.assert_allclose(np.cos(poses[:, 2] - yaw), 1.0, atol=1e-9)
    events = [json.loads(line) for line in (out / "truth" / "teaching.jsonl").read_text().splitlines()]
    assert session.truth["events"] == events
    grid = session.truth["map"]
    assert grid["occupied"].dtype == np.bool_ and grid["occupied"].any()


def test_a_session_saved_and_loaded_is_the_same_and_a_full_directory_is_refused(small_session, tmp_path):
    saved = spcoslam.Session.load(small_session.save(tmp_path / "s"))
    np.testing.assert_array_equal(saved.scans, small_session.scans)
    # truth/poses.tum holds each heading as a quaternion: equal to the last bit or two.
    np.testing.assert_allclose(saved.truth["poses"], small_session.truth["poses"], rtol=0, atol=1e-12)
    assert [q["fst"] for q in saved.queries] == [q["fst"] for q in small_session.queries]
    with pytest.raises(spcoslam.SpcoslamError, match="not empty|--force|force"):
        small_session.save(tmp_path / "s")
    small_session.save(tmp_path / "s", force=True)


def test_bad_input_raises_the_cli_message_naming_file_line_and_field(cli, tmp_path, repo):
    scenario = tmp_path / "bad.toml"
    scenario.write_text(f'world = "{repo / "worlds" / "office.toml"}"\nsteps = 8\n\n[lidar]\nbeams = -3\n')
    with pytest.raises(spcoslam.SpcoslamError) as raised:
        spcoslam.simulate(scenario)
    printed = subprocess.run(
        [cli, "simulate", "--scenario", scenario, "--out", tmp_path / "o"], capture_output=True, text=True
    )
    assert printed.returncode != 0
    message = str(raised.value)
    assert "bad.toml:5:" in message and "beams" in message
    assert message in printed.stderr
    with pytest.raises(spcoslam.SpcoslamError, match="session.json"):
        spcoslam.Session.load(tmp_path)


def test_a_learner_in_the_loop_sees_every_frame_as_it_is_made(small_scenario, small_session):
    seen = []
    spcoslam.simulate(small_scenario, on_frame=seen.append)
    assert [o["frame"] for o in seen] == list(range(len(small_session)))
    np.testing.assert_array_equal(np.stack([o["ranges"] for o in seen]), small_session.scans)
    taught = [o for o in seen if "teaching" in o]
    assert [o["frame"] for o in taught] == list(small_session.teaching_frames)
    assert [o["teaching"]["lattice"]["fst"] for o in taught] == [la["fst"] for la in small_session.lattices]


def test_an_exception_in_the_callback_stops_the_simulation_and_is_raised(small_scenario):
    def stop(observation):
        if observation["frame"] == 10:
            raise KeyError("enough")

    with pytest.raises(KeyError, match="enough"):
        spcoslam.simulate(small_scenario, on_frame=stop)


def test_a_session_beyond_the_memory_budget_is_refused_with_its_estimate():
    before = spcoslam.max_memory()
    assert before > 0
    try:
        spcoslam.set_max_memory("10M")
        assert spcoslam.max_memory() == 10 << 20
        with pytest.raises(spcoslam.SpcoslamError, match=r"frames of 360 beams.*above the memory budget of 10\.0 MiB"):
            spcoslam.simulate()
        with pytest.raises(spcoslam.SpcoslamError, match="unknown unit"):
            spcoslam.set_max_memory("4Q")
        with pytest.raises(spcoslam.SpcoslamError, match="at least one byte"):
            spcoslam.set_max_memory(0)
    finally:
        spcoslam.set_max_memory(before)
    assert spcoslam.max_memory() == before
