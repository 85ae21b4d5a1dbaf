# SPDX-License-Identifier: GPL-3.0-or-later
"""The evaluation's style judge: it tells styles apart from joint positions alone, and needs nothing
of the encoders PC-Dance optimises."""

import numpy as np
import pytest

from tools.eval.style_judge import WINDOW_FRAMES, StyleJudge, window_features

_BASE = {}


def _base_poses() -> np.ndarray:
    """A minute of real motion capture (the default database's first clip), positions at 30 fps."""
    if "poses" not in _BASE:
        from pcdance_addon import DEFAULT_DATABASE
        from pcdance_addon.formats.database import load_database

        db = load_database(DEFAULT_DATABASE)
        _BASE["poses"] = db.positions[db.source_index == 0].reshape(-1, 22, 3)
    return _BASE["poses"]


def _dance(seconds: float, bounce_hz: float, sway_cm: float, seed: int) -> np.ndarray:
    """Real poses replayed with a bounce and a sway of the given rate and size."""
    rng = np.random.default_rng(seed)
    base = _base_poses()
    n = int(seconds * 30)
    t = np.arange(n) / 30.0
    poses = base[(np.arange(n) + int(rng.integers(len(base)))) % len(base)].copy()
    poses[..., 1] += 0.05 * np.sin(2 * np.pi * bounce_hz * t + rng.uniform(0, 6))[:, None]
    poses[..., 0] += sway_cm / 100 * np.sin(2 * np.pi * 0.5 * t)[:, None]
    return poses + rng.normal(0, 0.003, poses.shape)


def test_the_judge_tells_two_movement_styles_apart():
    train = [_dance(16, 1.0, 2, s) for s in range(3)] + [_dance(16, 2.5, 20, s) for s in range(3, 6)]
    judge = StyleJudge().fit(train, ["W"] * 3 + ["C"] * 3)
    slow, quick = judge.predict(_dance(12, 1.0, 2, 10)), judge.predict(_dance(12, 2.5, 20, 11))
    assert len(slow) == len(quick) == 3
    assert (slow == "W").mean() >= 2 / 3 and (quick == "C").mean() >= 2 / 3


def test_the_judge_shares_no_weights_or_features_with_the_encoders(monkeypatch):
    """With the encoders' code and every ONNX session made to fail, the judge still fits and
    predicts: it reads joint positions only (no rotation, no music, no embedding)."""
    import onnxruntime

    from pcdance_addon.synthesis import encoders

    def refuse(*args, **kwargs):
        raise AssertionError("the style judge used an encoder")

    monkeypatch.setattr(onnxruntime, "InferenceSession", refuse)
    for name in ("embed_dance", "embed_music"):
        monkeypatch.setattr(encoders, name, refuse)
    train = [_dance(8, 1.0, 2, 0), _dance(8, 2.5, 20, 1)]
    judge = StyleJudge().fit(train, ["W", "C"])
    assert len(judge.predict(_dance(8, 1.0, 2, 2))) == 2
    # Its features are a function of positions alone: the same positions, the same features.
    p = _dance(8, 1.0, 2, 3)
    assert np.array_equal(window_features(p), window_features(p.copy()))
    assert window_features(p).shape[0] == len(p) // WINDOW_FRAMES


def test_a_dance_shorter_than_one_window_gets_no_verdict():
    judge = StyleJudge().fit([_dance(8, 1.0, 2, 0), _dance(8, 2.5, 20, 1)], ["W", "C"])
    assert judge.predict(_dance(3, 1.0, 2, 4)).shape == (0,)
    with pytest.raises(ValueError):
        StyleJudge().fit([_dance(3, 1.0, 2, 0)], ["W"])
