"""The example learner written in Python (examples/own_learner.py), scored end to end:
its scores equal the same metrics computed here from the truth with numpy."""

import importlib.util
import subprocess
import sys

import numpy as np

import spcoslam


def load_example(repo):
    spec = importlib.util.spec_from_file_location("own_learner", repo / "examples" / "own_learner.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def contingency(a, b):
    _, a = np.unique(a, return_inverse=True)
    _, b = np.unique(b, return_inverse=True)
    table = np.zeros((a.max() + 1, b.max() + 1))
    np.add.at(table, (a, b), 1)
    return table


def nmi(a, b):
    """Normalised mutual information, arithmetic-mean normalisation."""
    p = contingency(a, b) / len(a)
    pa, pb = p.sum(axis=1), p.sum(axis=0)
    nz = p > 0
    mi = (p[nz] * np.log(p[nz] / np.outer(pa, pb)[nz])).sum()
    entropy = lambda q: -(q[q > 0] * np.log(q[q > 0])).sum()
    h = (entropy(pa) + entropy(pb)) / 2
    return 1.0 if h == 0 else mi / h


def ari(a, b):
    """Adjusted Rand index (Hubert and Arabie)."""
    table = contingency(a, b)
    pairs = lambda x: (x * (x - 1) / 2).sum()
    index, rows, cols = pairs(table), pairs(table.sum(axis=1)), pairs(table.sum(axis=0))
    expected = rows * cols / (len(a) * (len(a) - 1) / 2)
    top = (rows + cols) / 2 - expected
    return 1.0 if top == 0 else (index - expected) / top


def test_the_python_learner_is_scored_as_numpy_computes_it(repo, small_session):
    example = load_example(repo)
    labels = example.own_labels(small_session, k=4)
    scores = spcoslam.score(small_session, labels)
    concept = [e["concept"] for e in labels["events"]]
    names = [e["name"] for e in small_session.truth["events"]]
    places = [e["place"] for e in small_session.truth["events"]]
    assert abs(scores["best"]["nmi_c"] - nmi(concept, names)) < 1e-12
    assert abs(scores["best"]["nmi_i"] - nmi(concept, places)) < 1e-12
    assert abs(scores["best"]["ari_c"] - ari(concept, names)) < 1e-12
    assert abs(scores["best"]["ear_l"] - max(0.0, 1 - abs(len(set(concept)) - len(set(names))) / len(set(names)))) < 1e-12
    assert scores["prr"] is not None and scores["words"]["words"] == len(labels["events"])


def test_the_example_script_runs_and_prints_its_scores(repo, small_scenario):
    printed = subprocess.run(
        [sys.executable, repo / "examples" / "own_learner.py", small_scenario, "--clusters", "4"],
        check=True, capture_output=True, text=True,
    ).stdout
    assert "k-means on odometry, k = 4" in printed and "NMI(C) " in printed and "PRR " in printed
