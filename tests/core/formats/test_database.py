# SPDX-License-Identifier: GPL-3.0-or-later
import json

import numpy as np
import pytest

from pcdance_addon import DEFAULT_DATABASE
from pcdance_addon.errors import InputFileError
from pcdance_addon.formats.database import (
    UNIT_ARRAYS,
    build_database,
    content_hash,
    load_database,
    save_database,
)
from pcdance_addon.motion.mirror import REFLECT, TWIN
from pcdance_addon.motion.rotation import sixd_to_matrix
from pcdance_addon.motion.skeleton import forward_kinematics
from pcdance_addon.motion.units import cut_units
from pcdance_addon.rig.motion_files import load_clip
from pcdance_addon.timing import UNIT_FRAMES


@pytest.fixture
def two_clips(salsa_bvh, ballet_amc):
    salsa = load_clip(salsa_bvh, source_info={"name": "salsa", "style": "salsa", "license": "CMU"}).motion
    ballet = load_clip(ballet_amc[1], skeleton=ballet_amc[0], source_info={"name": "ballet", "style": "ballet"}).motion
    return [salsa, ballet]


def test_units_are_two_seconds_at_30_fps(two_clips):
    units = cut_units(two_clips[0])
    # 300 frames at 120 fps = 2.49 s -> 75 frames at 30 fps -> one unit of 60.
    assert units.rot6d.shape == (1, 6, 22, UNIT_FRAMES)
    assert units.frame_start.tolist() == [0] and units.frame_end.tolist() == [240]  # source frames
    overlapping = cut_units(two_clips[0], hop=10)
    assert len(overlapping.liveness) == 2


def test_stored_positions_are_fk_of_stored_rotations(two_clips):
    db = build_database(two_clips)
    rot = sixd_to_matrix(np.transpose(db.rot6d, (0, 3, 2, 1)))  # [N, 60, 22, 3, 3]
    for n in range(db.n_units):
        pos = forward_kinematics(rot[n], db.root_pos[n])
        assert np.abs(pos - db.positions[n]).max() < 1e-4  # float32 storage


def test_features_are_sane(two_clips):
    db = build_database(two_clips)
    assert db.rhythm.shape == (db.n_units, 5, 60)
    assert (db.rhythm[:, 0] >= 0).all()  # speeds
    assert ((db.rhythm[:, 3:] >= 0) & (db.rhythm[:, 3:] <= 1)).all()  # contacts
    assert db.rhythm[:, 3:].max() > 0.5  # a dancer touches the floor
    assert ((db.liveness > 0.3) & (db.liveness < 1.5)).all()  # metres from the pelvis
    # first/last poses: pelvis above the origin, facing +z
    assert np.allclose(db.first_pose[:, 0, [0, 2]], 0, atol=1e-6)
    hips = db.first_pose[:, 1] - db.first_pose[:, 2]  # left hip minus right hip points to +x
    assert (hips[:, 0] > 0).all()


def test_save_load_round_trip(tmp_path, two_clips):
    db = build_database(two_clips)
    path = save_database(db, tmp_path / "db.npz")
    back = load_database(path)
    assert back.n_units == db.n_units
    for name in UNIT_ARRAYS:
        assert np.array_equal(getattr(back, name), getattr(db, name)), name
    assert back.sources == db.sources
    assert back.sources[0]["license"] == "CMU" and back.sources[1]["style"] == "ballet"
    assert back.summary()["units"] == db.n_units
    assert not list(tmp_path.glob("*.partial"))


def _rewrite(src, dst, **changes):
    with np.load(src) as data:
        content = {k: data[k] for k in data.files}
    content.update(changes)
    for key in [k for k, v in changes.items() if v is None]:
        del content[key]
    np.savez(dst, **content)


def test_the_content_hash_is_stored_at_build_time_and_follows_the_units(tmp_path, two_clips):
    db = build_database(two_clips)
    path = save_database(db, tmp_path / "db.npz")
    with np.load(path) as data:
        stored = str(data["content_sha256"])
    assert stored == content_hash(db) and len(stored) == 64
    assert load_database(path).content_sha256 == stored  # read, not recomputed
    _rewrite(path, tmp_path / "older.npz", content_sha256=None)  # a file from before the hash
    assert load_database(tmp_path / "older.npz").content_sha256 == stored
    db.root_pos[0, 0, 0] += 0.01  # one unit moved: another graph, another key
    assert content_hash(db) != stored


def test_bad_database_files(tmp_path, two_clips):
    good = save_database(build_database(two_clips), tmp_path / "good.npz")
    with pytest.raises(InputFileError, match="not found"):
        load_database(tmp_path / "none.npz")
    (tmp_path / "text.npz").write_text("hello")
    with pytest.raises(InputFileError, match="not a PC-Dance motion database"):
        load_database(tmp_path / "text.npz")
    truncated = tmp_path / "cut.npz"
    truncated.write_bytes(good.read_bytes()[:5000])
    with pytest.raises(InputFileError, match="not a PC-Dance motion database"):
        load_database(truncated)
    _rewrite(good, tmp_path / "v99.npz", schema_version=np.array(99))
    with pytest.raises(InputFileError, match="schema version 99") as info:
        load_database(tmp_path / "v99.npz")
    assert "v99.npz" in str(info.value)
    _rewrite(good, tmp_path / "shape.npz", rhythm=np.zeros((2, 4, 60), np.float32))
    with pytest.raises(InputFileError, match="'rhythm' has shape"):
        load_database(tmp_path / "shape.npz")
    _rewrite(good, tmp_path / "lack.npz", liveness=None)
    with pytest.raises(InputFileError, match="lacks the arrays liveness"):
        load_database(tmp_path / "lack.npz")
    with np.load(good) as data:
        rot = data["rot6d"].copy()
    rot[0, 0, 0, 0] = np.nan
    _rewrite(good, tmp_path / "nan.npz", rot6d=rot)
    with pytest.raises(InputFileError, match="NaN"):
        load_database(tmp_path / "nan.npz")


def test_a_database_from_before_motion_beats_says_how_to_rebuild(tmp_path, two_clips):
    good = save_database(build_database(two_clips), tmp_path / "good.npz")
    _rewrite(good, tmp_path / "v2.npz", schema_version=np.array(2), beat_times=None, beat_confidence=None)
    with pytest.raises(
        InputFileError, match="schema version 2 was built before units carried their motion beats"
    ) as info:
        load_database(tmp_path / "v2.npz")
    assert "v2.npz" in str(info.value) and "build-db" in str(info.value) and "Build from BVH Files" in str(info.value)
    with np.load(good) as data:
        beats = data["beat_times"].copy()
    beats[0, 0] = np.inf
    _rewrite(good, tmp_path / "inf.npz", beat_times=beats)
    with pytest.raises(InputFileError, match="'beat_times' holds NaN or infinity"):
        load_database(tmp_path / "inf.npz")


def test_mirrored_units_are_the_mirror_image(two_clips):
    plain, both = build_database(two_clips), build_database(two_clips, mirror=True)
    assert both.n_units == 2 * plain.n_units
    names = [s["name"] for s in both.sources]
    assert names == ["salsa", "salsa (mirrored)", "ballet", "ballet (mirrored)"]
    assert both.sources[1]["mirrored"] is True and both.sources[1]["style"] == "salsa"
    for src in (0, 2):
        original = both.positions[both.source_index == src]
        image = both.positions[both.source_index == src + 1]
        # Left for right and x for -x: every joint sits where its twin's mirror image was.
        assert np.abs(image - original[:, :, TWIN] @ REFLECT).max() < 1e-6
        # The clips are not symmetric themselves, so the mirror is a new motion.
        assert np.abs(image - original).max() > 0.05
    # A mirrored clip's units follow each other as the original's do, and are their own clip.
    assert len(set(both.clip_index.tolist())) == 4


def test_units_carry_their_motion_beats(two_clips):
    db = build_database(two_clips)
    valid = db.beat_times >= 0
    assert valid.any(axis=1).all()  # every dance unit has a beat
    assert (db.beat_times[valid] < 2.0).all() and ((db.beat_confidence >= 0) & (db.beat_confidence <= 1)).all()
    assert (db.beat_confidence[~valid] == 0).all()
    # Beats are sorted within a unit, and dancers keep a pulse of about 0.3 to 2 s.
    for row, ok in zip(db.beat_times, valid, strict=True):
        assert np.all(np.diff(row[ok]) > 0)
    pulse = db.beat_interval[db.beat_interval > 0]
    assert len(pulse) and ((pulse > 0.3) & (pulse < 2.0)).all()


def test_failed_save_leaves_old_file_and_no_partial(tmp_path, two_clips, monkeypatch):
    db = build_database(two_clips)
    target = save_database(db, tmp_path / "db.npz")
    before = target.read_bytes()

    def explode(*args, **kwargs):
        raise OSError("disk full")

    monkeypatch.setattr(np, "savez_compressed", explode)
    with pytest.raises(OSError):
        save_database(db, target)
    assert target.read_bytes() == before
    assert not list(tmp_path.glob("*.partial"))


def test_short_clip_is_refused(tmp_path, salsa_bvh):
    text = salsa_bvh.read_text().splitlines()
    m = text.index("MOTION")
    short = text[:m] + ["MOTION", "Frames: 200", text[m + 2]] + text[m + 3 : m + 203]
    path = tmp_path / "short.bvh"
    path.write_text("\n".join(short) + "\n")
    motion = load_clip(path).motion
    with pytest.raises(InputFileError, match="shorter than one 2-s unit") as info:
        build_database([motion])
    assert "short.bvh" in str(info.value)


def test_shipped_default_database():
    db = load_database(DEFAULT_DATABASE)
    assert db.n_units > 300
    # Only sets that may ship: CMU, never Dance with Melody.
    assert all(s["license"].startswith("CMU Graphics Lab") for s in db.sources)
    assert not any("melody" in json.dumps(s).lower() for s in db.sources)
    styles = {s["style"] for s in db.sources}
    assert {"salsa", "ballet/modern"} <= styles
    # It ships with every clip mirrored too (beat sync: twice the material).
    mirrored = [s for s in db.sources if s.get("mirrored")]
    assert len(mirrored) == len(db.sources) // 2
    # Consecutive units of one clip follow each other in the source.
    same = db.clip_index[1:] == db.clip_index[:-1]
    assert (db.frame_start[1:][same] == db.frame_end[:-1][same]).all()
