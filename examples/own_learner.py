"""A learner of one's own, in Python, scored end to end by spcoslam.

It does no SLAM and no word segmentation: it clusters the places it was taught at by
where its odometry says it stood (k-means), takes each utterance's acoustically best
syllables as one word, and answers a test utterance with the cluster whose utterances
share the longest run of syllables with it. `spcoslam.score` puts it on the scorecard
beside the built-in learners (the same metrics as `spcoslam eval labels`).

    pip install ./python && python examples/own_learner.py [SCENARIO.toml] [--seed N]
"""

import argparse

import numpy as np

import spcoslam


def best_syllables(lattice):
    """The syllables of the best arc out of each node, from the start to the end."""
    node, heard = 0, []
    while node < lattice["nodes"] - 1:
        out = np.flatnonzero(lattice["source"] == node)
        arc = out[np.argmax(lattice["log_prob"][out])]
        heard.append(lattice["syllable"][arc])
        node = int(lattice["target"][arc])
    return heard


def shared_run(a, b):
    """The length of the longest run of syllables in both `a` and `b`."""
    longest = [[0] * (len(b) + 1) for _ in range(len(a) + 1)]
    for i, x in enumerate(a):
        for j, y in enumerate(b):
            longest[i + 1][j + 1] = longest[i][j] + 1 if x == y else 0
    return max(max(row) for row in longest)


def kmeans(points, k, rounds=50):
    """k-means from the farthest-point start (deterministic)."""
    centers = [points[0]]
    while len(centers) < k:
        gap = np.min([np.linalg.norm(points - c, axis=1) for c in centers], axis=0)
        centers.append(points[np.argmax(gap)])
    centers = np.array(centers)
    for _ in range(rounds):
        labels = np.argmin(np.linalg.norm(points[:, None] - centers[None], axis=2), axis=1)
        centers = np.array([points[labels == j].mean(axis=0) if (labels == j).any() else centers[j] for j in range(k)])
    return labels, centers


def own_labels(session, k):
    """This learner's labels of `session` (the `labels.json` schema)."""
    where = session.odometry[session.teaching_frames.astype(int), :2]
    concept, centers = kmeans(where, min(k, len(where)))
    heard = [best_syllables(lattice) for lattice in session.lattices]
    answers = []
    for query in session.queries:
        q = best_syllables(query)
        runs = [max((shared_run(q, heard[t]) for t in np.flatnonzero(concept == j)), default=0) for j in range(len(centers))]
        answers.append(centers[int(np.argmax(runs))].tolist())
    events = [{"concept": int(c), "position": int(c), "words": ["".join(h)]} for c, h in zip(concept, heard)]
    return {"format_version": 1, "events": events, "answers": answers}


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario", nargs="?", help="scenario file [default: the embedded office]")
    parser.add_argument("--seed", type=int, help="seed [default: the scenario's]")
    parser.add_argument("--clusters", type=int, default=10, help="k of k-means (default 10)")
    args = parser.parse_args()
    session = spcoslam.simulate(args.scenario, seed=args.seed)
    scores = spcoslam.score(session, own_labels(session, args.clusters))
    best = scores["best"]
    print(f"{session!r}: k-means on odometry, k = {args.clusters}")
    print(f"NMI(C) {best['nmi_c']:.3f}  ARI(C) {best['ari_c']:.3f}  PRR {scores['prr']:.2f}  token F {scores['words']['token']['f']:.3f}")


if __name__ == "__main__":
    main()
