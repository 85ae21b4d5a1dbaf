# SPDX-License-Identifier: GPL-3.0-or-later
import numpy as np

from pcdance_addon import DEFAULT_DATABASE
from pcdance_addon.formats.database import load_database
from pcdance_addon.motion.root_motion import in_place
from pcdance_addon.motion.rotation import yaw_matrix, yaw_of
from pcdance_addon.synthesis.compose import compose


def test_in_place_keeps_the_pelvis_on_its_spot_facing_one_way_and_the_body_as_it_danced():
    db = load_database(DEFAULT_DATABASE)
    danced = compose(db, [3, 100, 250, 400]).motion
    still = in_place(danced)
    travel = np.linalg.norm(danced.root_pos[:, [0, 2]] - danced.root_pos[0, [0, 2]], axis=1)
    turn = np.abs(np.angle(np.exp(1j * (yaw_of(danced.local_rot[:, 0]) - yaw_of(danced.local_rot[0, 0])))))
    assert travel.max() > 0.2 and turn.max() > 0.3  # the dance did travel and turn
    assert np.abs(still.root_pos[:, [0, 2]] - danced.root_pos[0, [0, 2]]).max() < 1e-12
    assert np.abs(yaw_of(still.local_rot[:, 0]) - yaw_of(danced.local_rot[0, 0])).max() < 1e-9
    assert np.array_equal(still.root_pos[:, 1], danced.root_pos[:, 1])
    assert np.array_equal(still.local_rot[:, 1:], danced.local_rot[:, 1:])

    # Every joint about the pelvis, turned to face the first frame's way, is where it was.
    def body(motion):
        pos = motion.positions()
        rel = pos - pos[:, :1]
        face = yaw_matrix(yaw_of(danced.local_rot[0, 0]) - yaw_of(motion.local_rot[:, 0]))
        return np.einsum("tab,tjb->tja", face, rel)

    assert np.abs(body(still) - body(danced)).max() < 1e-9
    assert still.source["root_motion"] == "in place"
