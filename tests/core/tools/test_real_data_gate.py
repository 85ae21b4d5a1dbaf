# SPDX-License-Identifier: GPL-3.0-or-later
"""The real-data tier's gate: without ../shared it skips on a workstation and fails in CI."""

import pytest

from tests import conftest


@pytest.mark.parametrize("ci, outcome", [("", pytest.skip.Exception), ("true", pytest.fail.Exception)])
def test_missing_shared_data_skips_locally_and_fails_in_ci(monkeypatch, ci, outcome):
    import tools.data.shared_data

    monkeypatch.setattr(tools.data.shared_data, "shared_dir", lambda: None)
    monkeypatch.setenv("CI", ci)
    with pytest.raises(outcome, match="../shared/data is not beside the repository"):
        conftest.shared_data_set("cmu-salsa")
