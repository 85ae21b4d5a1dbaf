# SPDX-License-Identifier: GPL-3.0-or-later
"""The energy term: units' motion intensity (database schema 4), songs' loudness ranks, and the
search giving loud passages lively material."""

import numpy as np
import pytest

from pcdance_addon.errors import InputFileError, SettingError
from pcdance_addon.formats.database import build_database, load_database, save_database
from pcdance_addon.motion.canonical import CanonicalMotion
from pcdance_addon.motion.features import intensity
from pcdance_addon.motion.rotation import yaw_matrix
from pcdance_addon.music.features import fractional_ranks, unit_intensity
from pcdance_addon.synthesis.costs import energy
from pcdance_addon.synthesis.settings import CostWeights, SearchWeights, SynthesisSettings
from pcdance_addon.synthesis.synthesize import synthesize

FPS = 30.0


def swinging_arms(seconds: float, swing_rad: float) -> CanonicalMotion:
    """A T-pose whose shoulders swing back and forth by ``swing_rad`` once a second."""
    frames = int(seconds * FPS)
    rot = np.tile(np.eye(3), (frames, 22, 1, 1))
    angle = swing_rad * np.sin(2 * np.pi * np.arange(frames) / FPS)
    rot[:, 16] = yaw_matrix(angle)
    rot[:, 17] = yaw_matrix(-angle)
    return CanonicalMotion(rot, np.zeros((frames, 3)), FPS, {"name": f"swing {swing_rad}"})


def test_intensity_is_how_much_the_body_moves_not_how_far_it_travels():
    still = swinging_arms(2.0, 0.0)
    walking = CanonicalMotion(still.local_rot, np.outer(np.arange(60) / FPS, [1.5, 0.0, 0.0]), FPS, {})
    assert intensity(still.positions(), FPS) == 0.0
    assert intensity(walking.positions(), FPS) == pytest.approx(0.0, abs=1e-9)
    assert intensity(swinging_arms(2.0, 1.0).positions(), FPS) > intensity(swinging_arms(2.0, 0.3).positions(), FPS)


def test_every_unit_carries_its_intensity_and_a_schema_3_database_is_sent_to_rebuild(tmp_path):
    db = build_database([swinging_arms(4.0, 0.2), swinging_arms(4.0, 1.2)])
    calm, lively = db.intensity[db.source_index == 0], db.intensity[db.source_index == 1]
    assert calm.shape == lively.shape == (2,) and lively.min() > 3 * calm.max() > 0
    path = save_database(db, tmp_path / "db.npz")
    assert np.array_equal(load_database(path).intensity, db.intensity)
    with np.load(path) as data:
        content = {k: data[k] for k in data.files if k != "intensity"}
    content["schema_version"] = np.array(3)
    np.savez(tmp_path / "v3.npz", **content)
    with pytest.raises(InputFileError, match="schema version 3 was built before units carried their motion intensity"):
        load_database(tmp_path / "v3.npz")


def test_a_songs_loudness_ranks_do_not_depend_on_its_level():
    rng = np.random.default_rng(0)
    rhythm = rng.uniform(0, 1, (12, 2, 200))
    rhythm[3] += 1.0  # the loudest unit: more onsets and a higher level
    rhythm[7] -= 1.0  # the quietest
    ranks = unit_intensity(rhythm)
    assert ranks.min() == 0.0 and ranks.max() == 1.0
    assert ranks.argmax() == 3 and ranks.argmin() == 7
    quieter_master = rhythm.copy()
    quieter_master[:, 1] -= 0.5  # the RMS level row, all 6 dB lower
    assert np.array_equal(unit_intensity(quieter_master), ranks)
    assert np.array_equal(fractional_ranks([5.0]), [0.5])
    with pytest.raises(ValueError, match="rhythm features have shape"):
        unit_intensity(rhythm[:, :1])


def test_the_energy_term_prices_a_mismatch_of_ranks():
    cost = energy(np.array([0.0, 1.0]), np.array([0.1, 0.5, 2.0]))
    # Motion ranks 0, 0.5, 1: the quiet unit is cheapest on the calmest, the loud one on the liveliest.
    assert cost[0].argmin() == 0 and cost[1].argmin() == 2
    assert cost[0, 0] == cost[1, 2] == 0.0 and cost[0, 2] == cost[1, 0] > cost[0, 1]
    with pytest.raises(SettingError, match="music intensity"):
        energy(np.array([1.5]), np.array([0.1, 0.2]))
    with pytest.raises(SettingError, match="motion intensity"):
        energy(np.array([0.5]), np.array([np.nan, 0.2]))


@pytest.fixture(scope="module")
def shipped(default_db, default_graph):
    db = default_db
    return db, default_graph


def test_loud_passages_get_livelier_units_than_quiet_ones_all_else_equal(shipped):
    """One embedding for every song unit (so consistency, stretch and repetition see no difference
    between them), loudness alternating quiet, loud every 4 units: with the energy term the loud
    units' material moves faster than the quiet units'; without it they are alike."""
    db, graph = shipped
    rng = np.random.default_rng(0)
    dance = db.rhythm.reshape(db.n_units, -1) @ rng.normal(size=(5 * 60, 32))
    music = np.tile(dance[rng.choice(db.n_units)], (40, 1))
    loud = (np.arange(40) // 4) % 2 == 1
    ranks = np.where(loud, 1.0, 0.0)

    def speeds(weight):
        settings = SynthesisSettings(beat_sync=False, theta=0.5, cost=CostWeights(energy=weight))
        path = synthesize(db, graph, music, music, dance, dance, settings=settings, music_intensity=ranks).path
        return db.intensity[path[loud]].mean(), db.intensity[path[~loud]].mean()

    loud_speed, quiet_speed = speeds(10.0)
    assert loud_speed > 1.5 * quiet_speed  # 0.86 against 0.48 m/s when written
    off_loud, off_quiet = speeds(0.0)
    assert abs(off_loud - off_quiet) < 0.25 * (loud_speed - quiet_speed)  # 0.66 against 0.61


def test_bad_music_intensities_are_named(shipped):
    db, graph = shipped
    dance = np.random.default_rng(1).normal(size=(db.n_units, 32))
    music = dance[:6]
    with pytest.raises(SettingError, match="music intensity.*has 4 units for a song of 6"):
        synthesize(db, graph, music, music, dance, dance, music_intensity=np.full(4, 0.5))
    with pytest.raises(SettingError, match="energy"):
        synthesize(db, graph, music, music, dance, dance, settings=SynthesisSettings(cost=CostWeights(energy=-1)))
    with pytest.raises(SettingError, match="song_repeat"):
        SynthesisSettings(search=SearchWeights(song_repeat=float("nan"))).check()
    with pytest.raises(SettingError, match="mirror_repeat.*0 to 1"):
        SynthesisSettings(search=SearchWeights(mirror_repeat=1.5)).check()
