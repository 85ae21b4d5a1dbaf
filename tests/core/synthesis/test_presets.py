# SPDX-License-Identifier: GPL-3.0-or-later
"""Weight presets: each says where it comes from, sets what it names, and changes the dance."""

from dataclasses import replace

import numpy as np
import pytest

from pcdance_addon.errors import SettingError
from pcdance_addon.synthesis.generate import generate
from pcdance_addon.synthesis.presets import PRESETS, preset_settings
from pcdance_addon.synthesis.settings import CostWeights, SearchWeights, SynthesisSettings
from tests.conftest import FIXTURES


def test_the_default_preset_is_the_papers_weights():
    s = preset_settings("default")
    assert s.cost == CostWeights() and s.search == SearchWeights()
    # Section 5.1: alpha, beta, lambda1..lambda9 = 100, 100, 1, 10, 1, 2, 1, 10, 1, 10, 100.
    c, w = s.cost, s.search
    paper = (
        w.alpha,
        c.beta,
        c.lambda1,
        c.lambda2,
        w.lambda3,
        w.lambda4,
        c.lambda5,
        w.lambda6,
        w.lambda7,
        c.lambda8,
        c.lambda9,
    )
    assert paper == (100, 100, 1, 10, 1, 2, 1, 10, 1, 10, 100)
    assert all(p["about"] for p in PRESETS.values())


def test_a_preset_keeps_the_other_settings_and_changes_the_dance():
    base = SynthesisSettings(seed=3, beat_sync=True)
    tuned = preset_settings("on-the-beat", base)
    assert tuned.cost.tempo == 100.0 and tuned.seed == 3 and base.cost.tempo == 10.0
    song = FIXTURES / "xmoto_madeirastew_trim.ogg"
    a, _ = generate(song, settings=SynthesisSettings())
    b, _ = generate(song, settings=preset_settings("on-the-beat"))
    assert not np.array_equal(a.result.path, b.result.path)


def test_an_unknown_preset_is_named():
    with pytest.raises(SettingError, match="'loud' is not a preset"):
        preset_settings("loud")


def test_the_varied_preset_plays_no_unit_or_mirror_image_twice_in_a_song_that_repeats(default_db, default_graph):
    """A 2-minute song whose 4 sections come back again and again (stand-in embeddings, the shipped
    database, theta 0.5 so that most units stay in the graph): the paper's term alone comes back to
    the same units (a loop longer than its window of 8 costs nothing, and a mirror image is a
    different unit); the default's song-wide count and the varied preset play 60 different ones."""
    from pcdance_addon.formats.database import mirror_twins
    from pcdance_addon.synthesis.synthesize import synthesize

    db = default_db
    graph = default_graph
    rng = np.random.default_rng(0)
    dance = db.rhythm.reshape(db.n_units, -1) @ rng.normal(size=(5 * 60, 32))
    sections = dance[rng.choice(db.n_units, 4)]
    music = np.tile(sections, (15, 1)) + rng.normal(scale=0.05, size=(60, 32))
    settings = SynthesisSettings(beat_sync=False, theta=0.5)
    twins = mirror_twins(db)

    def material_repeats(path):
        material = np.minimum(path, np.where(twins[path] >= 0, twins[path], path))  # a clip and its mirror: one
        return len(path) - len(np.unique(material))

    paper = replace(settings, search=replace(settings.search, song_repeat=0.0, mirror_repeat=0.0))
    plain = synthesize(db, graph, music, music, dance, dance, settings=paper)
    shipped = synthesize(db, graph, music, music, dance, dance, settings=settings)
    varied = synthesize(db, graph, music, music, dance, dance, settings=preset_settings("varied", settings))
    assert material_repeats(plain.path) > 10
    assert material_repeats(shipped.path) == 0 and material_repeats(varied.path) == 0
    assert preset_settings("varied", SynthesisSettings(seed=2)).seed == 2


@pytest.mark.parametrize(
    "search, message",
    [
        (SearchWeights(mirror_repeat=2.0), "mirror_repeat.*0 to 1 of a repeat"),
        (SearchWeights(mirror_repeat=-0.5), "mirror_repeat"),
        (SearchWeights(window=-1), "window.*whole number of units"),
        (SearchWeights(window=2.5), "window.*whole number of units"),
    ],
)
def test_repetition_settings_out_of_range_are_named(search, message):
    with pytest.raises(SettingError, match=message):
        SynthesisSettings(search=search).check()


def test_the_papers_terms_only_preset_switches_pcdance_s_own_search_terms_off_and_loops_again():
    """On the fixture clip: with the paper's terms alone the dance plays some units twice or more;
    the default, with the song-wide count and mirror images as repeats, none."""
    from pcdance_addon.formats.database import mirror_twins

    paper = preset_settings("paper")
    assert paper.cost.energy == 0.0 and paper.search.song_repeat == 0.0 and paper.search.mirror_repeat == 0.0
    assert paper.cost.lambda1 == CostWeights().lambda1 and paper.search.window == SearchWeights().window
    song = FIXTURES / "xmoto_madeirastew_trim.ogg"
    shipped, db = generate(song, settings=SynthesisSettings(leave_out=()))
    looped, _ = generate(song, settings=preset_settings("paper", SynthesisSettings(leave_out=())))
    twins = mirror_twins(db)

    def repeats(path):
        material = np.minimum(path, np.where(twins[path] >= 0, twins[path], path))
        return len(path) - len(np.unique(material))

    assert repeats(looped.result.path) > 0 and repeats(shipped.result.path) == 0
