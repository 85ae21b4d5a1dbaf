# SPDX-License-Identifier: GPL-3.0-or-later
import numpy as np
import pytest

from pcdance_addon.motion.beats import beat_alignment_score, motion_beats


def test_motion_beats_are_the_speed_minima():
    fps = 30.0
    t = np.arange(300) / fps
    # A joint swinging with speed |sin(pi t / 0.5)|: it stops every 0.5 s.
    x = np.cumsum(np.abs(np.sin(np.pi * t / 0.5))) / fps
    pos = np.zeros((300, 2, 3))
    pos[:, :, 0] = x[:, None]
    beats = motion_beats(pos, fps)
    inner = beats[(beats > 0.2) & (beats < 9.8)]
    assert np.allclose(inner, np.arange(0.5, 9.8, 0.5)[: len(inner)], atol=1.0 / fps)


def test_beat_alignment_score_known_cases():
    music = np.arange(0, 10, 0.5)
    assert beat_alignment_score(music, music) == pytest.approx(1.0)
    # 50 ms off everywhere: exp(-1/2)
    assert beat_alignment_score(music, music + 0.05) == pytest.approx(np.exp(-0.5))
    # Half a beat off: almost nothing
    assert beat_alignment_score(music, music + 0.25) < 1e-5
    assert beat_alignment_score(music, []) == 0.0
    assert beat_alignment_score(music, [0.0]) == pytest.approx(1 / len(music))
