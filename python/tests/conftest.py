"""Shared fixtures: the repository, the command-line tool built beside the package, and
a short session on the shipped office world."""

from pathlib import Path

import pytest

import spcoslam

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def repo() -> Path:
    return REPO


@pytest.fixture(scope="session")
def cli() -> Path:
    """The `spcoslam` binary of this checkout (`cargo build --release`, which
    `cargo test --release` does, makes it)."""
    exe = REPO / "target" / "release" / "spcoslam"
    if not exe.is_file():
        pytest.fail(f"{exe} is missing: run `cargo build --release` first")
    return exe


@pytest.fixture(scope="session")
def small_scenario(tmp_path_factory) -> Path:
    """Eight teaching steps in the office world."""
    path = tmp_path_factory.mktemp("scenario") / "small.toml"
    world = REPO / "worlds" / "office.toml"
    path.write_text(f'name = "small"\nworld = "{world}"\nseed = 11\nsteps = 8\n')
    return path


@pytest.fixture(scope="session")
def small_session(small_scenario) -> spcoslam.Session:
    return spcoslam.simulate(small_scenario)
