# SPDX-License-Identifier: GPL-3.0-or-later
"""Tests of pcdance_addon/music/, one file per module, and what they share: the fixture clip and the F-measure."""

import numpy as np

from tests.conftest import FIXTURES

CLIP = FIXTURES / "xmoto_madeirastew_trim.ogg"


def f_measure(detected, reference, window=0.07):
    """Beat F-measure with a +-70 ms window (one-to-one greedy matching), and the matched errors."""
    used, errors = set(), []
    for r in reference:
        if len(detected) == 0:
            break
        k = int(np.argmin(np.abs(detected - r)))
        if abs(detected[k] - r) <= window and k not in used:
            used.add(k)
            errors.append(detected[k] - r)
    tp = len(used)
    precision, recall = tp / max(len(detected), 1), tp / max(len(reference), 1)
    f = 2 * precision * recall / max(precision + recall, 1e-9)
    return f, np.abs(errors) if errors else np.array([np.inf])
