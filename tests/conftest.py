# SPDX-License-Identifier: GPL-3.0-or-later
"""Shared pytest fixtures: paths of the committed fixtures and of the real data sets."""

import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent
FIXTURES = Path(__file__).resolve().parent / "fixtures"
if str(REPO) not in sys.path:
    sys.path.insert(0, str(REPO))


@pytest.fixture
def salsa_bvh() -> Path:
    return FIXTURES / "cmu_60_01_trim.bvh"


@pytest.fixture
def ballet_amc() -> tuple[Path, Path]:
    return FIXTURES / "cmu_05.asf", FIXTURES / "cmu_05_02_trim.amc"


def shared_data_set(name: str) -> Path:
    """The unpacked real data set, or skip when ../shared is not beside the repository. In CI
    (``CI=true``), where ``.ci/run`` puts it there, a missing ../shared fails instead: a real-data
    tier that skipped would let ``make test`` pass without testing anything real."""
    import os

    from tools.data.shared_data import data_set, shared_dir

    if shared_dir() is None:
        if os.environ.get("CI", "").lower() in ("1", "true", "yes"):
            pytest.fail("../shared/data is not beside the repository, and CI must run the real-data tier")
        pytest.skip("../shared/data is not beside the repository")
    return data_set(name)
