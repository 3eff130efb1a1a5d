"""Type stubs of the compiled module ``spcoslam._native`` (see ``python/src``)."""

from os import PathLike
from typing import Any, Callable, Dict, List, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str

class SpcoslamError(Exception):
    """An input spcoslam refuses, with the message the command-line tool prints."""

class Collision(SpcoslamError):
    """A move of the stepping simulator into a wall or box: the frame does not advance."""

Lattice = Dict[str, Any]
"""``nodes``; arcs as arrays ``source``, ``target`` (uint64), ``log_prob`` (float64) and
the list ``syllable`` (romaji); ``fst``: the OpenFst text (``cost = -ln p``)."""

Observation = Dict[str, Any]
"""``frame``, ``time``, ``odometry`` (``[x, y, θ]``), ``ranges`` (float32, m) and, at a
teaching event, ``teaching`` (``step``, ``image``, ``lattice``)."""

class Session:
    """A teaching session: what the learner observes, and the truth beside it."""

    @staticmethod
    def load(dir: Union[str, PathLike[str]]) -> Session: ...
    def save(
        self, dir: Union[str, PathLike[str]], force: bool = False, carmen: bool = False
    ) -> str: ...
    @property
    def meta(self) -> Dict[str, Any]: ...
    @property
    def times(self) -> npt.NDArray[np.float64]: ...
    @property
    def odometry(self) -> npt.NDArray[np.float64]:
        """``(frames, 3)``: x, y, θ."""
    @property
    def scans(self) -> npt.NDArray[np.float32]:
        """``(frames, beams)`` ranges (m)."""
    @property
    def teaching_frames(self) -> npt.NDArray[np.uint64]: ...
    @property
    def images(self) -> npt.NDArray[np.uint32]:
        """``(events, dimensions)`` image-feature counts."""
    @property
    def lattices(self) -> List[Lattice]: ...
    @property
    def queries(self) -> List[Lattice]: ...
    @property
    def truth(self) -> Dict[str, Any]:
        """``poses`` ``(frames, 3)``, ``events``, ``utterances``, ``queries`` and ``map``
        (``occupied`` ``(height, width)`` bool, row 0 the bottom row; ``origin``;
        ``resolution``)."""
    @property
    def sources(self) -> Dict[str, str]: ...
    def __len__(self) -> int: ...

class Sim:
    """The stepping simulator: one frame per ``step(v, w)``."""

    def __init__(
        self, scenario: Optional[Union[str, PathLike[str]]] = None, seed: Optional[int] = None
    ) -> None: ...
    def step(self, v: float, w: float) -> Observation: ...
    def stay(self) -> Observation: ...
    def observe(self) -> Observation: ...
    def teach(self, place: int) -> Dict[str, Any]: ...
    def navigate(
        self,
        goal: Sequence[float],
        poses: Optional[npt.NDArray[np.float64]] = None,
        frames: Optional[Sequence[int]] = None,
        seconds: float = 120.0,
    ) -> Dict[str, Any]: ...
    def true_pose(self) -> npt.NDArray[np.float64]: ...
    @property
    def frame(self) -> int: ...
    @property
    def frame_period(self) -> float: ...
    @property
    def places(self) -> List[Dict[str, Any]]: ...
    @property
    def lidar(self) -> Dict[str, Any]: ...

def simulate(
    scenario: Optional[Union[str, PathLike[str]]] = None,
    seed: Optional[int] = None,
    on_frame: Optional[Callable[[Observation], Any]] = None,
) -> Session: ...
def learn(
    session: Session,
    method: str = "A",
    particles: int = 30,
    seed: Optional[int] = None,
    slam_params: Optional[Union[str, PathLike[str]]] = None,
) -> Dict[str, Any]: ...
def truth(session: Session, seed: Optional[int] = None) -> Dict[str, Any]: ...
def score(
    session: Session, labels: Union[Dict[str, Any], str, PathLike[str]]
) -> Dict[str, Any]: ...
def ate(estimate: npt.NDArray[np.float64], truth: npt.NDArray[np.float64]) -> float: ...
def relations_error(
    trajectory: npt.NDArray[np.float64], relations: Union[str, PathLike[str]]
) -> Dict[str, Any]: ...
def segment(
    lattices: Union[str, PathLike[str]],
    encoding: Optional[str] = None,
    weights: str = "cost",
    chains: int = 16,
    seed: int = 1,
) -> Dict[str, Any]: ...
def set_max_memory(size: Union[int, str]) -> None: ...
def max_memory() -> int: ...
