# SPDX-License-Identifier: GPL-3.0-or-later
"""The evaluation's independent style judge: which ballroom style a dance is, from its joints alone.

Logistic regression (scikit-learn) on the AIST++ kinetic and geometric features
(``tools/eval/eval_metrics.py``) of 4-s windows of real training dances, each window labelled with its
dance's style. It shares nothing with the encoders PC-Dance optimises: no weights, no embedding,
no feature of theirs. Its input is joint positions; the encoders read 6-D rotations and music.
Its accuracy on the real test dances is the ceiling of the evaluation's style column.
"""

import numpy as np

from tools.eval.eval_metrics import geometric_features, kinetic_features

WINDOW_FRAMES = 120  # 4 s at 30 fps, the evaluation's FID windows
FPS = 30.0


def window_features(positions: np.ndarray) -> np.ndarray:
    """[W, F] kinetic and geometric features of every whole 4-s window of ``positions`` [T, 22, 3],
    each window relative to its first root position (as the FID features are)."""
    rows = []
    for start in range(0, len(positions) - WINDOW_FRAMES + 1, WINDOW_FRAMES):
        w = positions[start : start + WINDOW_FRAMES]
        w = w - w[:1, :1]
        rows.append(np.concatenate([kinetic_features(w, FPS), geometric_features(w, FPS)]))
    return np.array(rows) if rows else np.zeros((0, 0))


class StyleJudge:
    """Fit on real dances' windows, then name the style of any dance's windows."""

    def __init__(self, seed: int = 0):
        from sklearn.linear_model import LogisticRegression
        from sklearn.pipeline import make_pipeline
        from sklearn.preprocessing import StandardScaler

        # Balanced class weights: the training dances are mostly waltzes.
        self.model = make_pipeline(
            StandardScaler(), LogisticRegression(max_iter=5000, class_weight="balanced", random_state=seed)
        )

    def fit(self, dances: list[np.ndarray], styles: list[str]) -> "StyleJudge":
        """``dances``: position arrays [T, 22, 3] at 30 fps; ``styles``: one letter per dance."""
        feats = [window_features(d) for d in dances]
        if not any(len(f) for f in feats):
            raise ValueError(f"no dance is {WINDOW_FRAMES / FPS:.0f} s long: nothing to learn styles from")
        x = np.concatenate([f for f in feats if len(f)])
        y = np.concatenate([[s] * len(f) for f, s in zip(feats, styles, strict=True) if len(f)])
        self.model.fit(x, y)
        return self

    def predict(self, positions: np.ndarray) -> np.ndarray:
        """The style letter of each 4-s window of ``positions`` (empty when shorter than one window)."""
        x = window_features(positions)
        return self.model.predict(x) if len(x) else np.zeros(0, dtype=str)
