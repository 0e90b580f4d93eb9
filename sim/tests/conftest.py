"""Fixtures shared by the plant tests: the `pbd-ctrl` binary (built if missing or stale) and a
unique iceoryx2 service prefix per test."""

import os
import subprocess
import uuid

import pytest

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
CRATES = os.path.join(REPO, "crates")


def _binary_path() -> str:
    target = os.environ.get("CARGO_TARGET_DIR", os.path.join(REPO, "target"))
    return os.path.join(target, "release", "pbd-ctrl")


def _newest_source_mtime() -> float:
    """Newest source of any crate pbd-ctrl is built from (rt-ctrl and the crates it uses)."""
    newest = os.path.getmtime(os.path.join(REPO, "Cargo.lock"))
    for crate in os.listdir(CRATES):
        newest = max(newest, os.path.getmtime(os.path.join(CRATES, crate, "Cargo.toml")))
        for root, _, files in os.walk(os.path.join(CRATES, crate, "src")):
            for f in files:
                newest = max(newest, os.path.getmtime(os.path.join(root, f)))
    return newest


@pytest.fixture(scope="session")
def pbd_ctrl() -> str:
    """Path of the release `pbd-ctrl` binary; runs `cargo build --release -p pbd-rt-ctrl -p pbd-learn` when
    the binary is missing or older than the sources of any workspace crate."""
    path = _binary_path()
    if not os.path.exists(path) or os.path.getmtime(path) < _newest_source_mtime():
        subprocess.run(["cargo", "build", "--release", "-p", "pbd-rt-ctrl", "-p", "pbd-learn"], cwd=REPO, check=True)
    assert os.path.exists(path), path
    return path


@pytest.fixture
def prefix() -> str:
    """A service prefix no other test or parallel run uses."""
    return f"pbd-test/{os.getpid()}-{uuid.uuid4().hex[:8]}"
