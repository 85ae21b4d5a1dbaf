# SPDX-License-Identifier: GPL-3.0-or-later
"""The foot lock: planted feet stay put, knees stay in their limits, and nothing but the legs moves."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from pcdance_addon.motion.canonical import CanonicalMotion
from pcdance_addon.motion.features import foot_skating
from pcdance_addon.motion.foot_lock import (
    LEGS,
    REACH,
    contacts,
    knee_bend,
    lock_feet,
    lock_offsets,
    two_bone_ik,
)
from pcdance_addon.motion.skeleton import JOINT_INDEX, OFFSETS, joint_positions, world_rotations
from pcdance_addon.synthesis.compose import compose
from pcdance_addon.synthesis.settings import SynthesisSettings
from pcdance_addon.synthesis.synthesize import synthesize

FPS = 30.0
LEG_JOINTS = [JOINT_INDEX[name] for leg in LEGS for name in leg[:3]]
LEG_LENGTH = float(np.linalg.norm(OFFSETS[JOINT_INDEX["l_knee"]]) + np.linalg.norm(OFFSETS[JOINT_INDEX["l_ankle"]]))


def knee_angles(positions: np.ndarray) -> np.ndarray:
    """Interior angle (rad) at each knee, [T, 2]: pi is a straight leg."""
    out = []
    for hip, knee, ankle, _ in LEGS:
        a, b, c = (positions[:, JOINT_INDEX[n]] for n in (hip, knee, ankle))
        u, v = a - b, c - b
        cos = np.sum(u * v, -1) / (np.linalg.norm(u, axis=-1) * np.linalg.norm(v, axis=-1))
        out.append(np.arccos(np.clip(cos, -1, 1)))
    return np.stack(out, 1)


def sliding_stance(seconds: float = 2.0, slide_m_s: float = 0.1) -> CanonicalMotion:
    """Knees a little bent, feet on the floor, the whole body gliding forward: both feet slide at
    ``slide_m_s`` while they should be planted."""
    frames = int(seconds * FPS)
    rot = np.tile(np.eye(3), (frames, 22, 1, 1))
    bend = Rotation.from_rotvec([0.3, 0.0, 0.0]).as_matrix()  # the thigh forward ...
    for hip, knee, ankle in ((1, 4, 7), (2, 5, 8)):
        rot[:, hip] = np.linalg.inv(bend)
        rot[:, knee] = bend @ bend  # ... the shin back, the foot level again
        rot[:, ankle] = np.linalg.inv(bend)
    root = np.zeros((frames, 3))
    root[:, 2] = slide_m_s * np.arange(frames) / FPS
    motion = CanonicalMotion(rot, root, FPS, {})
    lowest = motion.positions()[:, [10, 11], 1].min()
    root[:, 1] -= lowest  # the toes on the floor
    return CanonicalMotion(rot, root, FPS, {})


def test_a_sliding_stance_is_planted_and_held_still():
    motion = sliding_stance()
    before = motion.positions()
    assert contacts(before, FPS).all()
    locked, summary = lock_feet(motion)
    after = locked.positions()
    for _, _, ankle, _ in LEGS:
        speed = np.linalg.norm(np.diff(after[:, JOINT_INDEX[ankle]], axis=0), axis=-1) * FPS
        assert speed.max() < 1e-6  # held at one place for the whole contact
    assert foot_skating(after, FPS).mean() < 0.01 * foot_skating(before, FPS).mean()
    assert summary["planted"] == [1.0, 1.0] and summary["largest_move_cm"] == pytest.approx(10.0, abs=0.5)
    # The knees still bend the way they did (never straight, never backwards) and the rest is untouched.
    assert (knee_angles(after) < np.pi - 0.05).all() and (knee_angles(after) > 1.0).all()
    others = [j for j in range(22) if j not in LEG_JOINTS]
    assert np.array_equal(locked.local_rot[:, others], motion.local_rot[:, others])
    assert np.array_equal(locked.root_pos, motion.root_pos) and locked.n_frames == motion.n_frames


def test_a_foot_in_the_air_is_left_alone():
    motion = sliding_stance()
    lifted = CanonicalMotion(motion.local_rot, motion.root_pos + [0.0, 0.3, 0.0], FPS, {})
    assert not contacts(lifted.positions(), FPS).any()
    locked, summary = lock_feet(lifted)
    assert np.array_equal(locked.local_rot, lifted.local_rot) and summary["largest_move_cm"] == 0.0


def test_two_bone_ik_reaches_what_it_can_and_never_straightens_the_knee(default_db):
    db = default_db
    motion = compose(db, np.arange(200, 210)).motion
    world = world_rotations(motion.local_rot)
    pos = joint_positions(world, motion.root_pos)
    ankle, hip = JOINT_INDEX["l_ankle"], JOINT_INDEX["l_hip"]
    rng = np.random.default_rng(0)
    near = pos[:, ankle] + rng.normal(0.0, 0.03, (len(pos), 3))
    w, p = world.copy(), pos.copy()
    two_bone_ik(w, p, LEGS[0], near)
    reachable = np.linalg.norm(near - pos[:, hip], axis=-1) < 0.95 * LEG_LENGTH
    assert np.linalg.norm(p[reachable, ankle] - near[reachable], axis=-1).max() < 1e-9
    assert np.allclose(joint_positions(w, motion.root_pos), p)  # the rotations say what the positions do
    far = pos[:, hip] + np.array([0.0, -2.0, 0.0])  # far below the floor: out of reach
    w, p = world.copy(), pos.copy()
    two_bone_ik(w, p, LEGS[0], np.broadcast_to(far, pos[:, hip].shape))
    reach = np.linalg.norm(p[:, ankle] - p[:, hip], axis=-1)
    assert np.isfinite(p).all() and (reach <= REACH * LEG_LENGTH + 1e-9).all()
    assert (knee_angles(p)[:, 0] < np.pi).all()


def test_a_hold_fades_in_and_out_around_its_contact_and_two_fades_in_one_gap_add_up():
    ankle = np.zeros((30, 3))
    ankle[:, 0] = np.arange(30) * 0.01  # gliding 1 cm a frame
    planted = np.zeros(30, dtype=bool)
    planted[8:12] = True
    offsets = lock_offsets(ankle, planted, blend=3)[:, 0]
    assert np.allclose(offsets[8:12] + ankle[8:12, 0], 0.095)  # held at the run's mean
    assert offsets[4] == 0 and offsets[15] == 0 and (offsets[5:8] > 0).all()
    # The foot slows into the hold and speeds out of it: its step next to the hold is under a third of
    # the free ankle's 1 cm (a fade of the edge's offset started it at the ankle's full step).
    foot = ankle[:, 0] + offsets
    steps = np.diff(foot)
    assert (steps[4:7] > 0).all() and steps[7] < 0.0034 and steps[11] < 0.0034
    # Two runs 2 frames apart, held 14 cm apart: the foot goes from one hold to the next without a jump.
    planted[14:20] = True
    offsets = lock_offsets(ankle, planted, blend=3)[:, 0]
    foot = ankle[:, 0] + offsets
    assert np.allclose(foot[8:12], 0.095) and np.allclose(foot[14:20], 0.165)
    assert np.abs(np.diff(foot[10:16])).max() < 0.05  # 7 cm in 3 frames, no single frame with most of it


def test_the_lock_on_a_generated_dance_cuts_sliding_and_keeps_the_path(default_db, default_graph):
    db = default_db
    graph = default_graph
    rng = np.random.default_rng(0)
    dance = db.rhythm.reshape(db.n_units, -1) @ rng.normal(size=(5 * 60, 32))
    music = dance[rng.choice(db.n_units, 15)]
    beats = np.arange(0.3, 30.0, 0.52)
    free = synthesize(
        db, graph, music, music, dance, dance, settings=SynthesisSettings(foot_lock=False), music_beats=beats
    )
    held = synthesize(db, graph, music, music, dance, dance, music_beats=beats)
    assert np.array_equal(free.path, held.path) and np.array_equal(free.cuts, held.cuts)
    assert not free.feet and held.feet["largest_move_cm"] > 0
    slide_free = foot_skating(free.motion.positions(), FPS).mean()
    slide_held = foot_skating(held.motion.positions(), FPS).mean()
    assert slide_held < 0.5 * slide_free
    assert (knee_angles(held.motion.positions()) < np.pi - 1e-3).all()


def test_the_lock_in_chunks_is_the_lock_in_one_piece(default_db, monkeypatch):
    """An hour's dance is locked 5 minutes at a time: chunks of 37 frames give the very same legs."""
    from pcdance_addon.motion import foot_lock

    db = default_db
    motion = compose(db, np.arange(300, 306)).motion
    whole, summary = lock_feet(motion)
    monkeypatch.setattr(foot_lock, "CHUNK_FRAMES", 37)
    pieces, again = lock_feet(motion)
    assert np.array_equal(pieces.local_rot, whole.local_rot) and summary == again
    assert summary["largest_move_cm"] > 0


def test_a_knee_bent_past_its_rest_comes_out_of_the_ik_bent_the_normal_way():
    """A knee the material bends backwards (the shin forward of straight): moving the ankle closer to
    the hip bends it the way a knee bends, never further back (batcave's dance had one locked from
    3.6 to 14 degrees past its rest)."""
    frames = 5
    rot = np.tile(np.eye(3), (frames, 22, 1, 1))
    knee, ankle, hip = JOINT_INDEX["l_knee"], JOINT_INDEX["l_ankle"], JOINT_INDEX["l_hip"]
    rot[:, knee] = Rotation.from_rotvec([-0.1, 0.0, 0.0]).as_matrix()  # about +x, negative: shin forward
    world = world_rotations(rot)
    pos = joint_positions(world, np.tile([0.0, 1.0, 0.0], (frames, 1)))
    target = pos[:, hip] + 0.85 * (pos[:, ankle] - pos[:, hip])  # closer: the knee must bend more
    two_bone_ik(world, pos, LEGS[0], target)
    assert np.linalg.norm(pos[:, ankle] - target, axis=-1).max() < 1e-9
    thigh, shin = pos[:, knee] - pos[:, hip], pos[:, ankle] - pos[:, knee]
    bend = np.sum(np.cross(thigh, shin) * world[:, knee, :, 0], axis=-1)  # > 0: bent the normal way
    assert (bend > 0).all(), bend


def _signed_knee_bend(motion: CanonicalMotion) -> np.ndarray:
    """The left knee's bend (rad) from the rest pose's (``knee_bend``): below 0 straighter, or backwards."""
    world = world_rotations(motion.local_rot)
    return knee_bend(world, joint_positions(world, motion.root_pos), LEGS[0])


# Straighter than the rest pose; bent backwards; straighter about the hinge but bent sideways (about
# z), so the leg is shorter than at rest, as DANCE_R_4's dance had one (-1.1 degrees by the hinge).
@pytest.mark.parametrize("turn", [[-0.01, 0, 0], [-0.1, 0, 0], [-0.03, 0, 0.15]])
def test_no_knee_is_left_straighter_than_the_rest_pose_or_bent_backwards(turn):
    frames = 6
    rot = np.tile(np.eye(3), (frames, 22, 1, 1))
    rot[:, JOINT_INDEX["l_knee"]] = Rotation.from_rotvec(turn).as_matrix()
    motion = CanonicalMotion(rot, np.tile([0.0, 1.3, 0.0], (frames, 1)), FPS, {})  # in the air: no contact
    assert not contacts(motion.positions(), FPS).any() and (_signed_knee_bend(motion) < -1e-3).all()
    limited, _summary = lock_feet(motion)
    assert (_signed_knee_bend(limited) > -1e-6).all()
    ankle = JOINT_INDEX["l_ankle"]
    assert np.linalg.norm(limited.positions()[:, ankle] - motion.positions()[:, ankle], axis=-1).max() < 1e-4
    # The right leg, at its rest pose, is not touched.
    right = [JOINT_INDEX[n] for n in LEGS[1][:3]]
    assert np.array_equal(limited.local_rot[:, right], motion.local_rot[:, right])


def test_a_hold_out_of_reach_lowers_the_pelvis_so_the_foot_stays(monkeypatch):
    """Straight legs gliding 40 cm over a 2-s contact: the hold (its middle) is out of the legs' reach
    at both ends. The pelvis eases down there, the feet stay held, and without the drop they slide."""
    from pcdance_addon.motion import foot_lock

    motion = sliding_stance(slide_m_s=0.2)
    straight = motion.local_rot.copy()
    straight[:, [1, 2, 4, 5, 7, 8]] = np.eye(3)  # the rest pose's legs: 1.4 degrees short of straight
    lowest = CanonicalMotion(straight, motion.root_pos, FPS, {}).positions()[:, [10, 11], 1].min()
    motion = CanonicalMotion(straight, motion.root_pos - [0.0, lowest, 0.0], FPS, {})
    assert contacts(motion.positions(), FPS).all()
    locked, summary = lock_feet(motion)
    drop = motion.root_pos[:, 1] - locked.root_pos[:, 1]
    assert summary["largest_drop_cm"] / 100 == pytest.approx(drop.max())
    assert 0.005 < drop.max() <= foot_lock.MAX_DROP
    # Most at the ends; in the middle only what keeps the knees off straight (REACH of the leg).
    middle = drop[len(drop) // 2]
    assert drop[0] > 2 * middle and drop[-1] > 2 * middle and middle < 0.01
    assert np.abs(np.diff(drop, 2)).max() < 0.2 * drop.max()  # eased, not stepped
    ankle = JOINT_INDEX["l_ankle"]
    held = np.linalg.norm(np.diff(locked.positions()[:, ankle], axis=0), axis=-1) * FPS
    monkeypatch.setattr(foot_lock, "MAX_DROP", 0.0)
    slid, _ = lock_feet(motion)
    sliding = np.linalg.norm(np.diff(slid.positions()[:, ankle], axis=0), axis=-1) * FPS
    assert held.max() < 1e-6 and sliding.max() > 0.05
