"""Learning and scoring from Python: the scorecard the CLI writes, any learner's labels
scored as the built-in learners' are."""

import json
import subprocess

import numpy as np
import pytest

import spcoslam


@pytest.fixture(scope="module")
def learned(small_session):
    return spcoslam.learn(small_session, "A", particles=4)


def test_learn_gives_the_scorecard_and_model_the_cli_writes(cli, small_session, learned, tmp_path):
    small_session.save(tmp_path / "s")
    subprocess.run(
        [cli, "learn", "--quiet", "--session", tmp_path / "s", "--method", "A", "--particles", "4", "--out", tmp_path / "r"],
        check=True,
    )
    card = json.loads((tmp_path / "r" / "A" / "scorecard.json").read_text())
    timing = {"seconds"}
    assert {k: v for k, v in learned.scorecard.items() if k not in timing} == {
        k: v for k, v in card.items() if k not in timing
    }
    assert learned.model == json.loads((tmp_path / "r" / "A" / "model.json").read_text())
    assert learned.labels == json.loads((tmp_path / "r" / "A" / "labels.json").read_text())
    assert len(learned.steps) == small_session.meta["steps"]
    tum = [line.split() for line in (tmp_path / "r" / "A" / "trajectory.tum").read_text().splitlines() if not line.startswith("#")]
    np.testing.assert_allclose(learned.path[:, :3], [[float(r[0]), float(r[1]), float(r[2])] for r in tum], atol=1e-9)
    grid = learned.map["occupancy"]
    assert grid.dtype == np.int8 and set(np.unique(grid)) <= {-1, 0, 100}
    assert (grid == 100).any() and (grid == 0).any()


def test_score_of_a_methods_own_labels_equals_its_scorecard(small_session, learned, tmp_path):
    scores = spcoslam.score(small_session, learned.labels)
    (tmp_path / "labels.json").write_text(json.dumps(learned.labels))
    assert spcoslam.score(small_session, tmp_path / "labels.json") == scores
    assert spcoslam.score(small_session, str(tmp_path / "labels.json")) == scores
    card = learned.scorecard
    for key in ["best", "prr", "prr_retired", "naming", "shared_concepts", "words", "par_heard"]:
        assert scores[key] == card[key], key


def test_ate_and_the_truth_row_are_the_librarys(small_session, learned):
    truth = small_session.truth["poses"]
    assert spcoslam.ate(truth, truth) == pytest.approx(0.0, abs=1e-12)
    # A path shifted and turned as a whole has no error after the alignment.
    c, s = np.cos(0.3), np.sin(0.3)
    moved = truth.copy()
    moved[:, 0] = c * truth[:, 0] - s * truth[:, 1] + 4.0
    moved[:, 1] = s * truth[:, 0] + c * truth[:, 1] - 2.0
    moved[:, 2] += 0.3
    assert spcoslam.ate(moved, truth) == pytest.approx(0.0, abs=1e-9)
    # One pose 1 m off among n: RMSE about 1/√n (the alignment moves a little).
    off = truth.copy()
    off[0, 0] += 1.0
    assert spcoslam.ate(off, truth) == pytest.approx(1 / np.sqrt(len(truth)), rel=0.05)
    ceiling = spcoslam.truth(small_session)
    assert ceiling["best"]["nmi_c"] == 1.0 and ceiling["method"] == "Truth"
    with pytest.raises(spcoslam.SpcoslamError, match="columns"):
        spcoslam.ate(truth[:, :2], truth[:, :2])


def test_relations_error_is_the_clis(cli, repo, tmp_path):
    relations = repo.parent / "shared" / "data" / "mit-csail" / "mit-csail.relations"
    if not relations.is_file():
        pytest.fail(f"{relations} is missing (the shared data beside the repository)")
    times = sorted({float(line.split()[0]) for line in relations.read_text().splitlines() if line.strip()} | {
        float(line.split()[1]) for line in relations.read_text().splitlines() if line.strip()
    })
    # A trajectory that stands still: every relation's error is its own motion.
    trajectory = np.array([[t, 0.0, 0.0, 0.0] for t in times])
    tum = tmp_path / "still.tum"
    tum.write_text("".join(f"{t:.6f} 0 0 0 0 0 0 1\n" for t in times))
    printed = subprocess.run(
        [cli, "eval", "relations", "--trajectory", tum, "--relations", relations, "--json"],
        check=True, capture_output=True, text=True,
    )
    assert spcoslam.relations_error(trajectory, relations) == pytest.approx(json.loads(printed.stdout))


def test_bad_labels_are_refused_by_field(small_session):
    events = len(small_session.truth["events"])
    with pytest.raises(spcoslam.SpcoslamError, match="events"):
        spcoslam.score(small_session, {"format_version": 1, "events": []})
    labels = {"format_version": 1, "events": [{"concept": 0, "position": 0, "words": ["xyz"]}] * events}
    with pytest.raises(spcoslam.SpcoslamError, match=r"events\[0\].words\[0\]"):
        spcoslam.score(small_session, labels)
    with pytest.raises(spcoslam.SpcoslamError, match="unknown method|method"):
        spcoslam.learn(small_session, "Z")


def test_segment_reads_a_recognizers_lattices_in_any_encoding_as_the_cli_does(cli, repo, tmp_path):
    fixtures = repo / "tests" / "fixtures" / "lattices"
    utf8 = spcoslam.segment(fixtures / "utf8-cost", chains=4)
    sjis = spcoslam.segment(fixtures / "sjis-loglik", weights="loglik", chains=4)
    assert utf8["encodings"] == ["utf-8"] * 6 and sjis["encodings"] == ["shift-jis"] * 6
    assert utf8["words"] == sjis["words"] and utf8["lexicon"] == sjis["lexicon"]
    out = tmp_path / "words.csv"
    subprocess.run([cli, "segment", "--lattices", fixtures / "utf8-cost", "--chains", "4", "--out", out], check=True, capture_output=True)
    rows = [line.split(",") for line in out.read_text().splitlines()[1:]]
    assert [r[1].split() for r in rows] == utf8["words"]
    with pytest.raises(spcoslam.SpcoslamError, match="is negative"):
        spcoslam.segment(fixtures / "sjis-loglik")
    with pytest.raises(spcoslam.SpcoslamError, match="encodings are"):
        spcoslam.segment(fixtures / "utf8-cost", encoding="latin-1")


def test_slam_params_from_a_file_learn_as_the_cli_does(cli, repo, small_session, tmp_path):
    params = repo / "params" / "no-loop-closure.toml"
    result = spcoslam.learn(small_session, "A", particles=4, slam_params=params)
    small_session.save(tmp_path / "s")
    subprocess.run(
        [cli, "learn", "--quiet", "--session", tmp_path / "s", "--method", "A", "--particles", "4",
         "--slam-params", params, "--out", tmp_path / "r"],
        check=True,
    )
    assert result.model == json.loads((tmp_path / "r" / "A" / "model.json").read_text())
    tum = [line.split() for line in (tmp_path / "r" / "A" / "trajectory.tum").read_text().splitlines() if not line.startswith("#")]
    np.testing.assert_allclose(result.path[:, :3], [[float(r[0]), float(r[1]), float(r[2])] for r in tum], atol=1e-9)
    bad = tmp_path / "bad.toml"
    bad.write_text("[loop_closure]\nmin_gap = 3\n")
    with pytest.raises(spcoslam.SpcoslamError, match=r"bad\.toml:2.*min_gap"):
        spcoslam.learn(small_session, "A", particles=4, slam_params=bad)
