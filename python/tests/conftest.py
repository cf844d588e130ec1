"""Shared fixtures: the repository root (scenario files name their gaits relative to it, as
the command line does when run from there) and the `walker` binary the reports are compared
with (`WALKER_BIN`, or the release build `scripts/test` makes)."""

import os
import pathlib
import shutil

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]


@pytest.fixture(autouse=True)
def at_repository_root(monkeypatch):
    monkeypatch.chdir(ROOT)


@pytest.fixture(scope="session")
def walker_bin() -> str:
    path = os.environ.get("WALKER_BIN") or str(ROOT / "target" / "release" / "walker")
    if not os.path.exists(path):
        path = shutil.which("walker") or path
    assert os.path.exists(path), f"no walker binary at {path}: run cargo build --release first"
    return path
