# SPDX-License-Identifier: GPL-3.0-or-later
"""Retargeting in numpy: identity on the canonical skeleton, exact directions on other rest poses,
feet on the floor, the inverse for anchors, and the bone-map checks."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from pcdance_addon.errors import SettingError
from pcdance_addon.motion.skeleton import FEET, JOINT_INDEX, JOINT_NAMES, OFFSETS, PARENTS, REST_PELVIS_HEIGHT
from pcdance_addon.rig.retarget import TargetRig, bind, detect_bone_map, pose_to_canonical, retarget
from pcdance_addon.rig.rig_pose import BLENDER_AXES
from pcdance_addon.synthesis.compose import compose


@pytest.fixture(scope="module")
def motion(default_db):
    db = default_db
    return compose(db, [3, 120, 250]).motion


def _canonical_rig(rest_rots=None, scale=1.0, names=JOINT_NAMES, arm_drop_deg=0.0):
    """The canonical skeleton as a rig (z up), optionally scaled, with arms dropped into an A-pose."""
    offsets = OFFSETS * scale
    heads = np.zeros((22, 3))
    heads[0] = [0.0, REST_PELVIS_HEIGHT * scale, 0.0]
    drop = {  # rotate each arm chain about the forward axis (z, y up) at the shoulder
        JOINT_INDEX["l_shoulder"]: Rotation.from_euler("z", -arm_drop_deg, degrees=True).as_matrix(),
        JOINT_INDEX["r_shoulder"]: Rotation.from_euler("z", arm_drop_deg, degrees=True).as_matrix(),
    }
    turn = {}
    for j in range(1, 22):
        p = PARENTS[j]
        rot = turn.get(p, np.eye(3))
        heads[j] = heads[p] + rot @ offsets[j]
        turn[j] = drop.get(j, rot) if j in drop else rot
    if rest_rots is None:
        rest_rots = Rotation.random(22, random_state=5).as_matrix()
    return TargetRig("rig", list(names), list(PARENTS), heads @ BLENDER_AXES.T, rest_rots)


def _positions_y_up(out):
    return out.positions @ BLENDER_AXES  # rows: BLENDER_AXES^T p


def test_round_trip_on_the_canonical_skeleton_is_the_identity(motion):
    binding = bind(_canonical_rig(), {n: n for n in JOINT_NAMES})
    assert binding.family == "pcdance" and binding.scale == pytest.approx(1.0)
    out = retarget(binding, motion.local_rot, motion.root_pos)
    assert np.abs(_positions_y_up(out) - motion.positions()).max() < 1e-9
    assert out.foot_lift_cm < 1e-6
    for t in (0, 77, 179):
        pose = {b: out.quats[t, k] for k, b in enumerate(out.bones)}
        assert np.abs(pose_to_canonical(binding, pose) - motion.local_rot[t]).max() < 1e-5


def _directions(pos, pairs):
    d = np.stack([pos[:, k] - pos[:, j] for j, k in pairs], axis=1)
    return d / np.linalg.norm(d, axis=-1, keepdims=True)


def test_an_a_pose_rig_of_another_size_follows_the_bone_directions_with_feet_on_the_floor(motion):
    rig = _canonical_rig(scale=1.2, arm_drop_deg=45.0)
    binding = bind(rig, {n: n for n in JOINT_NAMES})
    assert binding.scale == pytest.approx(1.2)
    out = retarget(binding, motion.local_rot, motion.root_pos)
    pairs = [(j, k) for j, k in binding.chain_child.items()]
    got = _directions(_positions_y_up(out), pairs)
    want = _directions(motion.positions(), pairs)
    angle = np.degrees(np.arccos(np.clip(np.sum(got * want, axis=-1), -1, 1)))
    assert angle.max() < 1e-5
    feet = list(FEET)
    low_rig = _positions_y_up(out)[:, feet, 1].min(axis=1)
    assert np.abs(low_rig - 1.2 * motion.positions()[:, feet, 1].min(axis=1)).max() < 1e-9
    # Anchors come back through the A-pose.
    pose = {b: out.quats[50, k] for k, b in enumerate(out.bones)}
    assert np.abs(pose_to_canonical(binding, pose) - motion.local_rot[50]).max() < 1e-5


def test_a_rig_without_a_third_spine_joint_is_swung_onto_the_observed_direction(motion):
    mapping = {n: n for n in JOINT_NAMES if n != "spine2"}
    binding = bind(_canonical_rig(), mapping)
    out = retarget(binding, motion.local_rot, motion.root_pos)
    pos = _positions_y_up(out)
    s1, s3 = JOINT_INDEX["spine1"], JOINT_INDEX["spine3"]
    got, want = _directions(pos, [(s1, s3)]), _directions(motion.positions(), [(s1, s3)])
    assert np.degrees(np.arccos(np.clip(np.sum(got * want, -1), -1, 1))).max() < 1e-5


def test_bad_bone_maps_are_named():
    rig = _canonical_rig()
    full = {n: n for n in JOINT_NAMES}
    with pytest.raises(SettingError, match="no bone 'tail'"):
        bind(rig, {**full, "head": "tail"})
    with pytest.raises(SettingError, match="'l_knee' is mapped to both|mapped to both"):
        bind(rig, {**full, "r_knee": "l_knee"})
    with pytest.raises(SettingError, match="essential joints not mapped: l_wrist"):
        bind(rig, {k: v for k, v in full.items() if k != "l_wrist"})
    with pytest.raises(SettingError, match="'elbow' is not a canonical joint"):
        bind(rig, {**full, "elbow": "l_elbow"})
    crossed = TargetRig(rig.name, rig.bone_names, list(rig.parents), rig.rest_heads, rig.rest_rots)
    crossed.parents[JOINT_INDEX["l_knee"]] = 0  # the knee hangs from the pelvis, not the thigh
    with pytest.raises(SettingError, match="'l_knee' .* is not below 'l_hip'.*parent chain differs"):
        bind(crossed, full)
    nameless = TargetRig("blob", [f"Bone.{k:03d}" for k in range(22)], list(PARENTS), rig.rest_heads, rig.rest_rots)
    with pytest.raises(SettingError, match="armature 'blob': no joint names this add-on knows"):
        detect_bone_map(nameless)


def _rig_with_root_bone():
    """The canonical rig with its pelvis parented to a bone 'root' on the floor, turned at rest, listed
    last (as an armature lists a root bone added under an existing rig)."""
    rig = _canonical_rig()
    names = [*rig.bone_names, "root"]
    parents = [22 if j == 0 else p for j, p in enumerate(rig.parents)] + [-1]
    heads = np.vstack([rig.rest_heads, [0.05, -0.02, 0.0]])
    rots = np.concatenate([rig.rest_rots, Rotation.from_euler("xz", [90, 30], degrees=True).as_matrix()[None]])
    return TargetRig("rig", names, parents, heads, rots)


def test_the_root_bone_carries_the_travel_so_every_bone_ends_where_the_travelling_dance_has_it(motion):
    """The pelvis in place under the root bone's pose (its location and rotation in its rest frame)
    puts every bone where retargeting the travelling dance does; the root bone moves and turns."""
    from pcdance_addon.motion.root_motion import in_place
    from pcdance_addon.rig.rig_pose import matrix_from_wxyz
    from pcdance_addon.rig.root_bone import root_bone_travel

    rig = _rig_with_root_bone()
    binding = bind(rig, {n: n for n in JOINT_NAMES})
    travelling = retarget(binding, motion.local_rot, motion.root_pos)
    still_motion = in_place(motion)
    still = retarget(binding, still_motion.local_rot, still_motion.root_pos)
    top, location, turn = root_bone_travel(binding, motion, still.positions[0, rig.index("pelvis")])
    assert rig.bone_names[top] == "root"
    below = [b for b in range(len(rig.bone_names)) if b != top]  # (the root bone: at rest in both)
    rest, head = rig.rest_rots[top], rig.rest_heads[top]
    for t in (0, 50, 120, 179):
        # The root bone's pose in armature space is rest (basis) and its head moves by rest @ location;
        # every bone below it turns and moves with it.
        world_turn = rest @ matrix_from_wxyz(turn[t]) @ rest.T
        moved = (still.positions[t, below] - head) @ world_turn.T + head + rest @ location[t]
        assert np.abs(moved - travelling.positions[t, below]).max() < 1e-9, t
    assert np.linalg.norm(location[-1] - location[0]) > 0.1


def test_root_bone_on_a_rig_without_one_is_refused_by_name():
    from pcdance_addon.rig.root_bone import root_bone

    with pytest.raises(SettingError, match="no bone above its pelvis bone 'pelvis'"):
        root_bone(bind(_canonical_rig(), {n: n for n in JOINT_NAMES}))


def test_a_rig_listing_a_parent_after_its_child_is_put_parents_first():
    """The root bone listed last: the rig puts it first and the rest in their order, every parent
    before its children (forward kinematics read the root's position before computing it: the root
    bone test was 2.6 cm off in one run and exact in the next); parents in a cycle are refused."""
    last = _rig_with_root_bone()
    assert last.bone_names[0] == "root" and last.bone_names[1:] == list(JOINT_NAMES)
    assert last.parents[last.index("pelvis")] == 0 and all(p < b for b, p in enumerate(last.parents))
    with pytest.raises(ValueError, match="cycle"):
        TargetRig("loop", ["a", "b"], [1, 0], np.zeros((2, 3)), np.tile(np.eye(3), (2, 1, 1)))
