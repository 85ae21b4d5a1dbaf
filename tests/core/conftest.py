# SPDX-License-Identifier: GPL-3.0-or-later
"""The core tier's shared fixtures: the default database (29 MB) and its motion graph, loaded once
per session for every test that only reads them."""

from dataclasses import fields

import numpy as np
import pytest

from pcdance_addon import DEFAULT_DATABASE
from pcdance_addon.formats.database import load_database
from pcdance_addon.synthesis.search.graph import build_graph


def _read_only(thing):
    """``thing`` with every array field made read-only, so a test that changed the shared copy in place
    fails there instead of changing what later tests read."""
    for f in fields(thing):
        value = getattr(thing, f.name)
        if isinstance(value, np.ndarray):
            value.flags.writeable = False
    return thing


@pytest.fixture(scope="session")
def default_db():
    """The shipped motion database, read once. Its arrays are read-only: a test that needs another
    database builds one (dataclasses.replace keeps the arrays and changes what it is given)."""
    return _read_only(load_database(DEFAULT_DATABASE))


@pytest.fixture(scope="session")
def default_graph(default_db):
    """The default database's motion graph at the default delta, built once."""
    return _read_only(build_graph(default_db))
