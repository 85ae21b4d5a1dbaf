# SPDX-License-Identifier: GPL-3.0-or-later
"""tools.checks.check_feet: its measures on motions whose answer is known, its limits, its bad inputs."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from pcdance_addon.motion.skeleton import JOINT_INDEX, REST_PELVIS_HEIGHT, forward_kinematics
from tests.conftest import FIXTURES


def _rest(frames: int) -> tuple[np.ndarray, np.ndarray]:
    local = np.broadcast_to(np.eye(3), (frames, 22, 3, 3)).copy()
    root = np.tile([0.0, REST_PELVIS_HEIGHT, 0.0], (frames, 1))
    return local, root


def test_a_knee_bent_back_is_past_its_rest_and_one_bent_forward_is_not():
    from tools.checks.check_feet import knee_bends

    local, root = _rest(3)
    knee = JOINT_INDEX["l_knee"]
    local[1, knee] = Rotation.from_euler("x", 30, degrees=True).as_matrix()
    local[2, knee] = Rotation.from_euler("x", -30, degrees=True).as_matrix()
    bends = knee_bends(local, forward_kinematics(local, root))
    assert bends[0] == pytest.approx([0.0, 0.0], abs=1e-9)  # the rest pose's straight legs
    assert abs(bends[1, 0]) == pytest.approx(30.0) and abs(bends[2, 0]) == pytest.approx(30.0)
    assert np.sign(bends[1, 0]) == -np.sign(bends[2, 0]) and bends[1:, 1] == pytest.approx(0.0, abs=1e-9)


def test_ankle_speed_and_contact_edges():
    from tools.checks.check_feet import ankle_speeds, contact_edges

    local, root = _rest(30)
    root[:, 0] = np.linspace(0.0, 0.29, 30)  # 0.3 m/s sideways at 30 fps (0.01 m a frame)
    speeds = ankle_speeds(forward_kinematics(local, root), 30.0)
    assert speeds == pytest.approx(np.full((30, 2), 30.0))
    planted = np.zeros((30, 2), dtype=bool)
    planted[5:12, 0], planted[8:30, 1] = True, True
    assert contact_edges(planted).tolist() == [5, 8, 12]


def test_the_limits_are_the_issues():
    from tools.checks.check_feet import verdicts

    row = {
        "contact_speed_on": 1.9,
        "knee_min_on": 0.0,
        "bas_on": 0.40,
        "bas_off": 0.41,
        "jerk_contacts_on": 300,
        "jerk_cuts": 300,
    }
    assert all(verdicts(row).values())
    assert not verdicts(row | {"contact_speed_on": 2.0})["contact speed < 2 cm/s"]
    assert not verdicts(row | {"knee_min_on": -0.011})["no knee past rest"]
    assert verdicts(row | {"knee_min_on": -0.009})["no knee past rest"]  # within the printed 0.01 degrees
    assert not verdicts(row | {"bas_on": 0.42})["BAS within 0.01"]
    assert verdicts(row | {"bas_on": None})["BAS within 0.01"] is None
    assert not verdicts(row | {"jerk_contacts_on": 301})["jerk at contacts <= at cuts"]


@pytest.mark.parametrize(
    "args, message",
    [(["--seed", "-1"], "--seed -1: must be 0"), (["--songs", "nowhere.ogg"], "--songs: not a file: nowhere.ogg")],
)
def test_bad_inputs_are_refused_with_a_message(capsys, args, message):
    from tools.checks.check_feet import main

    with pytest.raises(SystemExit) as stop:
        main(["--songs", str(FIXTURES / "xmoto_madeirastew_trim.ogg"), *args])
    assert stop.value.code == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err
