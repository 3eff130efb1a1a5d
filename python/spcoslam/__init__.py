"""spcoslam: a simulation-in-the-loop testbed for online spatial-concept and lexical
acquisition with SLAM (SpCoSLAM, Taniguchi et al., IROS 2017), from Python.

- ``simulate(scenario=None, seed=None, on_frame=None) -> Session``: a teaching session
  (odometry, scans, images, lattices as numpy arrays; the truth beside them);
  ``Session.load(dir)`` / ``session.save(dir)`` read and write the directories the
  ``spcoslam`` command writes.
- ``Sim(scenario=None, seed=None)``: the stepping simulator, ``sim.step(v, w)`` one frame
  at a time, ``sim.teach(place)``, ``sim.navigate(goal, poses, frames)``.
- ``learn(session, method="A", particles=30, seed=None) -> Result``: a built-in learner,
  scored against the truth.
- ``score(session, labels) -> dict``: any learner's labels scored as the built-in ones
  are (the ``labels.json`` schema of ``spcoslam eval labels``); ``ate``,
  ``relations_error``; ``truth(session)``, the ceiling the model itself reaches.
- ``segment(lattices_dir, encoding=None, weights="cost")``: a real recognizer's lattices
  (OpenFst text in UTF-8, Shift-JIS or EUC-JP) segmented online into words.
- ``set_max_memory(size)`` (bytes, or ``"512M"``, ``"4G"``), ``max_memory()``: the
  process's memory budget (default half this machine's memory), as ``--max-memory``.

Errors raise ``SpcoslamError`` with the command-line tool's message; a move into a wall
raises ``Collision``. Long calls let go of the interpreter and stop on Ctrl-C.
"""

from __future__ import annotations

from dataclasses import dataclass
from os import PathLike
from typing import Any, Dict, List, Optional, Union

import numpy as np

from ._native import (
    Collision,
    Session,
    Sim,
    SpcoslamError,
    __version__,
    ate,
    max_memory,
    relations_error,
    score,
    segment,
    set_max_memory,
    simulate,
    truth,
)
from ._native import learn as _learn

__all__ = [
    "Collision",
    "Result",
    "Session",
    "Sim",
    "SpcoslamError",
    "__version__",
    "ate",
    "learn",
    "max_memory",
    "relations_error",
    "score",
    "segment",
    "set_max_memory",
    "simulate",
    "truth",
]


@dataclass(frozen=True)
class Result:
    """What a built-in learner learned from a session, scored.

    - ``scorecard``: the scorecard (as ``scorecard.json``: ``best`` and ``mean`` NMI, ARI,
      EAR; ``prr``; ``naming``; ``words``; ``ate``; ``queries`` …);
    - ``steps``: per teaching step, the max-weight particle's scores (as ``steps.csv``);
    - ``model``: the max-weight particle's model (as ``model.json``);
    - ``labels``: its labels of the session (as ``labels.json``: ``score`` takes them);
    - ``path``: ``(n, 4)`` time, x, y, θ at the filter updates;
    - ``map``: ``occupancy`` (``(height, width)``, 0 free, 100 occupied, −1 unknown;
      row 0 the bottom row), ``origin``, ``resolution``.
    """

    scorecard: Dict[str, Any]
    steps: List[Dict[str, Any]]
    model: Dict[str, Any]
    labels: Dict[str, Any]
    path: np.ndarray
    map: Dict[str, Any]


def learn(
    session: Session,
    method: str = "A",
    particles: int = 30,
    seed: Optional[int] = None,
    slam_params: Optional[Union[str, PathLike[str]]] = None,
) -> Result:
    """Learns ``session`` with ``method`` (``A``, ``A-paper``, ``B``, ``C``, ``D``,
    ``A-no-images``, ``A-no-lm-update``, ``A+``) and ``particles`` particles, the
    learner's streams seeded by ``seed`` (the session's if ``None``), the SLAM filter's
    parameters read from the TOML file ``slam_params`` if given (as ``--slam-params``,
    e.g. ``params/no-loop-closure.toml``; ``particles`` overrides its own), and scores it
    as ``spcoslam learn`` does."""
    return Result(**_learn(session, method, particles, seed, slam_params))
