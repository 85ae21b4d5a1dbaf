# SPDX-License-Identifier: GPL-3.0-or-later
"""Rigify's IK controls from its FK pose (rig/rigify_ik.py): the IK end control rides with the FK end
bone, and the pole keeps its rest place in the limb's frame, on the knee's side."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from pcdance_addon.rig.rigify_ik import RIGIFY_IK_LIMBS, follow, missing_ik_bones, pole_positions


def _matrix(rot, loc):
    m = np.eye(4)
    m[:3, :3], m[:3, 3] = rot, loc
    return m


def test_an_ik_control_rides_with_its_fk_bone_as_at_rest():
    rng = np.random.default_rng(0)
    fk_rest = _matrix(Rotation.random(random_state=1).as_matrix(), [0.1, 0.0, 0.1])
    ik_rest = _matrix(Rotation.random(random_state=2).as_matrix(), [0.12, -0.05, 0.0])
    moves = [_matrix(Rotation.random(random_state=3 + k).as_matrix(), rng.normal(size=3)) for k in range(5)]
    fk_now = np.array([m @ fk_rest for m in moves])
    got = follow(fk_now, fk_rest, ik_rest)
    # The same rigid move carries both: the IK control stays where it sat against the FK bone.
    for m, g in zip(moves, got, strict=True):
        assert np.allclose(g, m @ ik_rest)
    assert np.allclose(follow(fk_rest[None], fk_rest, ik_rest)[0], ik_rest)


def _leg(hip, bend_deg, turn):
    """Hip, knee, ankle heads of a leg (0.45 m thigh and shin) bent forward by ``bend_deg`` at the knee,
    then turned by ``turn`` about the hip."""
    b = np.radians(bend_deg)
    knee = np.array([0.0, -0.45 * np.sin(b / 2), -0.45 * np.cos(b / 2)])
    ankle = np.array([0.0, 0.0, -0.9 * np.cos(b / 2)])
    return hip + np.array([np.zeros(3), knee, ankle]) @ turn.T


def test_the_pole_keeps_its_rest_place_in_the_limbs_frame_and_follows_the_knee():
    hip = np.array([0.1, 0.0, 1.0])
    rest = _leg(hip, 10.0, np.eye(3))
    pole_rest = rest[1] + np.array([0.0, -0.5, 0.0])  # in front of the knee, as Rigify puts it
    turns = Rotation.random(4, random_state=7).as_matrix()
    chains = np.array([_leg(hip, 60.0, t) for t in turns])
    got = pole_positions(chains, rest, turns, np.eye(3), pole_rest)
    for chain, pole in zip(chains, got, strict=True):
        # 0.5 m from the knee, in the plane of hip, knee and ankle, on the knee's side of the leg.
        assert np.linalg.norm(pole - chain[1]) == pytest.approx(0.5, abs=1e-9)
        normal = np.cross(chain[1] - chain[0], chain[2] - chain[0])
        assert abs(np.dot(pole - chain[0], normal / np.linalg.norm(normal))) < 1e-9
        along = (chain[2] - chain[0]) / np.linalg.norm(chain[2] - chain[0])
        side = chain[1] - chain[0] - np.dot(chain[1] - chain[0], along) * along
        assert np.dot(pole - chain[1], side) > 0
    # At rest it stays where it is.
    assert np.allclose(pole_positions(rest[None], rest, np.eye(3)[None], np.eye(3), pole_rest)[0], pole_rest)


def test_a_straight_leg_takes_the_poles_side_from_the_thighs_turn():
    hip = np.array([0.0, 0.0, 1.0])
    rest = _leg(hip, 10.0, np.eye(3))
    pole_rest = rest[1] + np.array([0.0, -0.5, 0.0])
    turn = Rotation.from_euler("z", 90, degrees=True).as_matrix()  # the leg turned to face +x
    straight = _leg(hip, 0.0, turn)[None]
    pole = pole_positions(straight, rest, turn[None], np.eye(3), pole_rest)[0]
    assert np.allclose((pole - straight[0, 1]) / 0.5, turn @ [0.0, -1.0, 0.0], atol=1e-6)
    with pytest.raises(ValueError, match="straight in its rest pose"):
        pole_positions(straight, _leg(hip, 0.0, np.eye(3)), turn[None], np.eye(3), pole_rest)


def test_the_bones_a_rig_lacks_for_ik_are_named():
    every = [b for limb in RIGIFY_IK_LIMBS for b in limb.bones()]
    assert missing_ik_bones(every) == []
    assert missing_ik_bones([b for b in every if b != "foot_ik.L"]) == ["foot_ik.L"]
    assert "thigh_ik_target.R" in missing_ik_bones(["torso", "thigh_fk.L"])
