# SPDX-License-Identifier: GPL-3.0-or-later
"""Sources the user chooses: the default database's tags, a filter that changes the sources a dance
uses, and filters that cannot work."""

import numpy as np
import pytest

from pcdance_addon.errors import SettingError
from pcdance_addon.formats.source_tags import excluded_sources, source_tags
from pcdance_addon.synthesis.generate import generate
from pcdance_addon.synthesis.settings import SynthesisSettings
from tests.conftest import FIXTURES

SONG = FIXTURES / "xmoto_madeirastew_trim.ogg"


@pytest.fixture(scope="module")
def db(default_db):
    return default_db


def test_every_source_of_the_default_database_has_a_tag_from_cmus_descriptions(db):
    tags = {s["name"]: source_tags(s) for s in db.sources}
    assert tags["cmu_143_35"] == ("novelty",) and tags["cmu_18_15 (mirrored)"] == ("novelty",)
    assert tags["cmu_60_01_scaled"] == ("salsa",) and tags["cmu_05_02"] == ("ballet", "modern")
    assert {t for ts in tags.values() for t in ts} == {"salsa", "ballet", "modern", "folk", "animal", "novelty"}
    assert source_tags({"name": "mine", "tags": ["Hip-Hop"]}) == ("hip-hop",)
    assert source_tags({"name": "mine"}) == ("untagged",)


def _sources_used(dance, db):
    return {tag for u in dance.result.path for tag in source_tags(db.sources[db.source_index[u]])}


def test_leaving_out_novelty_changes_the_sources_the_dance_uses(db):
    plain, _ = generate(SONG, settings=SynthesisSettings(leave_out=()))
    assert "novelty" in _sources_used(plain, db)  # the clip's dance leans on the Macarena
    assert SynthesisSettings().leave_out == ("novelty",)  # the default leaves it out
    chosen, _ = generate(SONG, settings=SynthesisSettings())
    assert "novelty" not in _sources_used(chosen, db) and not np.array_equal(plain.result.path, chosen.result.path)
    by_name, _ = generate(SONG, settings=SynthesisSettings(leave_out=("cmu_143_35", "cmu_18_15")))
    assert np.array_equal(by_name.result.path, chosen.result.path)  # the two novelty clips, by name


def test_a_filter_that_matches_nothing_or_leaves_nothing_is_named(db):
    with pytest.raises(SettingError, match="'hiphop' matches no source .*the tags here: animal, ballet"):
        excluded_sources(db.sources, ["hiphop"])
    every = ["salsa", "ballet", "modern", "folk", "animal", "novelty"]
    with pytest.raises(SettingError, match="leaves no source to dance from"):
        excluded_sources(db.sources, every)
    assert excluded_sources(db.sources, [" ", ""]) == [False] * len(db.sources)
    # A kind of dance the database has none of leaves nothing out (the default on another database).
    others = [s for s in db.sources if "novelty" not in source_tags(s)]
    assert excluded_sources(others, ["novelty"]) == [False] * len(others)
    with pytest.raises(SettingError, match="leave out sources"):
        generate(SONG, settings=SynthesisSettings(leave_out=("hiphop",)))
