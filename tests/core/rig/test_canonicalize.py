# SPDX-License-Identifier: GPL-3.0-or-later
import numpy as np
import pytest

from pcdance_addon.errors import InputFileError, SettingError
from pcdance_addon.formats.asf_amc import load_amc
from pcdance_addon.formats.bvh import load_bvh
from pcdance_addon.motion.skeleton import JOINT_INDEX, PARENTS, children, forward_kinematics
from pcdance_addon.rig.canonicalize import canonicalize
from pcdance_addon.rig.joint_maps import RIG_TABLES, detect_mapping, normalise_name


def _round_trip(clip):
    pos = forward_kinematics(clip.local_rot, clip.root_pos_source, clip.clip_offsets, PARENTS)
    return np.linalg.norm(pos - clip.source_positions, axis=-1)


def test_bvh_round_trip_is_exact(salsa_bvh):
    clip = canonicalize(load_bvh(salsa_bvh))
    assert clip.rig == "cmu_bvh"
    assert _round_trip(clip).max() < 1e-4  # metres, the file's unit
    # And the source positions are the BVH's own joints.
    src = load_bvh(salsa_bvh)
    pos, _ = src.world()
    assert np.allclose(clip.source_positions[:, JOINT_INDEX["l_elbow"]], pos[:, src.index("lForeArm")])


def test_asf_round_trip_is_close(ballet_amc):
    clip = canonicalize(load_amc(*ballet_amc))
    assert clip.rig == "cmu_asf"
    err_m = _round_trip(clip) * clip.unit_to_metres
    # Only the head moves off: CMU's 'upperneck' rotates between the canonical neck and head.
    assert err_m.max() < 0.01
    others = np.delete(err_m, JOINT_INDEX["head"], axis=1)
    assert others.max() < 1e-6


def test_canonical_motion_keeps_bone_directions(salsa_bvh):
    clip = canonicalize(load_bvh(salsa_bvh))
    pos_c = clip.motion.positions()
    for j in range(1, 22):
        p = PARENTS[j]
        if len(children(p)) != 1:
            continue  # branches (pelvis to hips, chest to collars) keep the canonical rig's own shape
        a, b = pos_c[:, j] - pos_c[:, p], clip.source_positions[:, j] - clip.source_positions[:, p]
        cos = np.sum(a * b, -1) / np.linalg.norm(a, axis=-1) / np.linalg.norm(b, axis=-1)
        assert np.degrees(np.arccos(np.clip(cos, -1, 1))).max() < 0.01


def test_feet_on_floor_and_scaled_to_canonical_size(salsa_bvh):
    clip = canonicalize(load_bvh(salsa_bvh))
    pos = clip.motion.positions()
    lowest = pos[:, [7, 8, 10, 11], 1].min(axis=1)
    assert abs(np.percentile(lowest, 5)) < 1e-9
    assert lowest.min() > -0.05  # nothing sinks far below the floor
    # The salsa dancers are small (legs 0.64 m): scaled up to the canonical 0.78 m legs.
    assert clip.scale_to_canonical == pytest.approx(0.78 / 0.6406, rel=0.02)


def test_missing_spine_joint_is_placed_between_neighbours(salsa_bvh):
    clip = canonicalize(load_bvh(salsa_bvh))
    rest = clip.source_positions[0]
    spine2, spine3, neck = (rest[JOINT_INDEX[n]] for n in ("spine2", "spine3", "neck"))
    # spine3 lies on the chest-neck segment
    t = np.dot(spine3 - spine2, neck - spine2) / np.dot(neck - spine2, neck - spine2)
    assert 0.0 < t < 1.0
    assert np.linalg.norm(spine2 + t * (neck - spine2) - spine3) < 1e-6


def test_name_normalisation_and_tables():
    assert normalise_name("mixamorig:LeftUpLeg") == "leftupleg"
    assert normalise_name("Armature|Left_Arm") == "leftarm"
    mix = [f"mixamorig:{n}" for n in RIG_TABLES["mixamo"].values()]
    rig, mapping = detect_mapping(mix)
    assert rig == "mixamo" and mapping["l_knee"] == "mixamorig:LeftLeg"


# Bones each family brings besides the mapped ones (roots, twist and IK helpers, the spine and neck
# bones the canonical joints skip), so detection meets them as in a real rig.
_EXTRAS = {
    "ue5_mannequin": ["root", "spine_02", "spine_04", "neck_02", "upperarm_twist_01_l", "ik_foot_root", "ik_foot_l"],
    "ue4_mannequin": ["root", "upperarm_twist_01_l", "calf_twist_01_r", "ik_hand_gun"],
    "auto_rig_pro": ["c_traj", "arm_twist.l", "thigh_twist.r", "c_foot_ik.l", "c_root_master.x"],
    "vrm": ["leftThumbProximal", "jaw", "leftEye"],
    "vroid": ["Root", "J_Bip_L_Index1", "J_Adj_L_FaceEye", "J_Sec_Hair1_01"],
}


@pytest.mark.parametrize("family", ["ue5_mannequin", "ue4_mannequin", "auto_rig_pro", "vrm", "vroid"])
def test_each_new_rig_family_is_detected_from_its_own_names(family):
    names = list(RIG_TABLES[family].values()) + _EXTRAS[family]
    rig, mapping = detect_mapping(names)
    assert rig == family
    assert mapping == RIG_TABLES[family]


def test_unmappable_and_bad_mappings(salsa_bvh):
    src = load_bvh(salsa_bvh)
    renamed = load_bvh(salsa_bvh)
    renamed.names = [f"bone{i}" for i in range(len(renamed.names))]
    with pytest.raises(InputFileError, match="no joint names this add-on knows"):
        canonicalize(renamed)
    partial = load_bvh(salsa_bvh)
    partial.names = [n if n != "lShin" else "knee_thing" for n in partial.names]
    with pytest.raises(InputFileError, match="lacks essential joints l_knee"):
        canonicalize(partial)
    rig, mapping = detect_mapping(src.names)
    with pytest.raises(InputFileError, match="does not have"):
        canonicalize(src, {**mapping, "l_knee": "no_such_bone"})
    with pytest.raises(SettingError, match="mapped to both"):
        canonicalize(src, {**mapping, "r_knee": mapping["l_knee"]})
    with pytest.raises(SettingError, match="not a canonical joint"):
        canonicalize(src, {**mapping, "tail": "hip"})
    short = dict(mapping)
    del short["l_wrist"]
    with pytest.raises(SettingError, match="essential joints not mapped: l_wrist"):
        canonicalize(src, short)


def test_explicit_mapping_gives_the_same_result(salsa_bvh):
    src = load_bvh(salsa_bvh)
    auto = canonicalize(src)
    explicit = canonicalize(src, auto.mapping)
    assert np.allclose(auto.local_rot, explicit.local_rot)
