"""Fixtures of the io tests: the shared CARMEN logs, located beside the repository."""

from __future__ import annotations

from pathlib import Path

import pytest

# In CI a copy of shared/ sits beside the clone; in a worktree it sits two levels up.
_CANDIDATES = (
    Path(__file__).resolve().parents[2] / ".." / "shared" / "data",
    Path(__file__).resolve().parents[2] / ".." / ".." / "shared" / "data",
)


def shared_data() -> Path:
    """Return the shared data folder, or fail (never skip) when it is missing."""
    for candidate in _CANDIDATES:
        if (candidate / "carmen").is_dir():
            return candidate.resolve()
    tried = ", ".join(str(c.resolve()) for c in _CANDIDATES)
    pytest.fail(f"the shared data folder is missing (tried {tried})")


@pytest.fixture(scope="session")
def intel_log() -> Path:
    return shared_data() / "carmen" / "intel-corrected.log.gz"


@pytest.fixture(scope="session")
def freiburg_log() -> Path:
    return shared_data() / "carmen" / "freiburg-079-corrected.log.gz"
