# SPDX-License-Identifier: GPL-3.0-or-later
"""The encoders' model card: figures over seeds with intervals over the test dances, and verdicts."""

import numpy as np

from tools.train.write_model_card import figures, unit_figures, verdict


def _report(seed, right_share):
    """A run's test units: 4 dances of 10 units, the first two waltz, then cha-cha and rumba."""
    rng = np.random.default_rng(seed)
    dance = np.repeat(np.arange(4), 10)
    truth = np.repeat([3, 3, 0, 1], 10)
    music = np.where(rng.random(40) < right_share, truth, (truth + 1) % 4)
    rank = rng.integers(1, 40, 40)
    songs = {
        str(d): {"truth": int(truth[d * 10]), "found": int(np.bincount(music[dance == d]).argmax())} for d in range(4)
    }
    per_class = {k: float(np.mean(music[truth == c] == c)) for k, c in (("C", 0), ("R", 1), ("W", 3))}
    units = {"dance": dance.tolist(), "truth": truth.tolist(), "music_pred": music.tolist(),
             "dance_pred": truth.tolist(), "rank": rank.tolist()}  # fmt: skip
    return {"seed": seed, "test": {"units": units, "songs": songs, "music_style_accuracy": {"per_class": per_class}}}


def test_unit_figures_are_balanced_over_the_styles_drawn():
    r = _report(0, 1.0)["test"]["units"]
    assert unit_figures(r, np.arange(4))["music_balanced"] == 1.0
    # A draw that repeats a dance counts its units twice; styles missing from a draw are left out.
    f = unit_figures(r, np.array([0, 0, 2]))
    assert f["music_balanced"] == 1.0 and f["dance_balanced"] == 1.0
    assert 1 <= f["median_rank"] <= 40 and 0.0 <= f["recall_at_10"] <= 1.0


def test_figures_average_seeds_and_the_interval_holds_the_mean():
    good = figures([_report(s, 0.9) for s in range(3)], resamples=300)
    poor = figures([_report(s, 0.3) for s in range(3)], resamples=300)
    for fig in (good, poor):
        mean, (lo, hi), values = fig["music_balanced"]
        assert len(values) == 3 and np.isclose(mean, np.mean(values)) and lo <= mean <= hi
        assert fig["music_C"][1] is None  # one dance of a style: its range over seeds, no interval
    assert verdict(good["music_balanced"], poor["music_balanced"]) == "holds"
    assert verdict(poor["music_balanced"], good["music_balanced"]) == "reversed"
    assert verdict(good["music_balanced"], good["music_balanced"]).startswith("not shown")


def test_the_epoch_count_is_the_lowest_mean_over_the_folds():
    from tools.train.train_seeds import chosen_epochs

    folds = [{"validation_loss": [5.0, 4.0, 3.0, 3.5]}, {"validation_loss": [5.0, 4.0, 3.2, 2.0]}]
    choice = chosen_epochs(folds)
    # Fold 1 alone would pick epoch 4 and fold 0 epoch 3; their mean is lowest at epoch 4 (2.75 < 3.1).
    assert choice["epochs"] == 4 and np.allclose(choice["mean_validation_loss"], [5.0, 4.0, 3.1, 2.75])
    folds[1]["validation_loss"][3] = 4.0
    assert chosen_epochs(folds)["epochs"] == 3


def test_units_without_dance_predictions_or_ranks_give_the_music_figures_only():
    units = dict(_report(0, 1.0)["test"]["units"])
    del units["dance_pred"], units["rank"]
    f = unit_figures(units, np.arange(4))
    assert set(f) == {"music_balanced", "music_overall"} and f["music_balanced"] == 1.0
