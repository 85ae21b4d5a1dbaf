# SPDX-License-Identifier: GPL-3.0-or-later
"""The tempo weight's selection rule (tools/train/choose_tempo_weight.py), on bootstrap draws made up to
sit on either side of its bounds; the run itself needs ../shared and takes minutes."""

import numpy as np
import pytest

from tools.train.choose_tempo_weight import BASELINE, TABLE, choose, judge, main, why_not

BASE = {"FID_k": 10.0, "FID_g": 5.0, "BAS rule": 0.20, "BAS": 0.20, "Style acc": 0.50, "Skating (cm/s)": 3.0}
N_DRAWS = 200


def _draws(estimate: dict, noise: float, seed: int) -> list[dict]:
    """Draws around ``estimate``: the baseline's own song noise (shared by every row: paired) plus
    ``noise`` of the row's own, relative to each figure."""
    shared = np.random.default_rng(0).normal(0, 0.05, N_DRAWS)
    own = np.random.default_rng(seed).normal(0, noise, N_DRAWS)
    return [{m: estimate[m] * (1 + shared[d] + own[d]) for m in TABLE} for d in range(N_DRAWS)]


def _rows(**rows):
    """{name: (changes to the baseline's figures, own noise)} -> estimates and draws, baseline included."""
    estimates, draws = {BASELINE: BASE}, {BASELINE: _draws(BASE, 0.0, 1)}
    for seed, (name, (changes, noise)) in enumerate(rows.items(), start=2):
        estimates[name] = BASE | changes
        draws[name] = _draws(estimates[name], noise, seed)
    return estimates, draws


def test_a_weight_within_the_margin_on_every_draw_is_admissible():
    judged = judge(*_rows(tempo_3=({"FID_k": 10.5, "Skating (cm/s)": 3.1, "BAS rule": 0.3}, 0.0)))
    assert judged["tempo_3"]["admissible"], judged["tempo_3"]["against"]


@pytest.mark.parametrize(
    "metric, value", [("FID_k", 12.0), ("FID_g", 6.0), ("Skating (cm/s)", 3.6), ("Style acc", 0.4)]
)
def test_a_weight_worse_by_more_than_the_margin_is_out_and_says_where(metric, value):
    judged = judge(*_rows(tempo_100=({metric: value}, 0.0)))["tempo_100"]
    assert not judged["admissible"] and why_not(judged) == metric


def test_a_tie_with_a_wide_paired_interval_is_not_enough():
    """Planted defect: the rule of 2026-12-15 compared a weight's point figure with the upper end of the
    baseline's own interval, so a weight tied with beat sync off passed however noisy its difference
    was. On the paired difference, a tie whose worse end reaches past 10 % is not shown no worse."""
    judged = judge(*_rows(tempo_30=({}, 0.3)))["tempo_30"]
    assert not judged["admissible"]
    assert judged["against"]["FID_k"]["difference"] == pytest.approx(0.0)
    assert judged["against"]["FID_k"]["verdict"].startswith("not shown")


def test_the_admissible_weight_with_the_highest_rule_bas_is_chosen():
    estimates, draws = _rows(
        tempo_3=({"BAS rule": 0.30}, 0.0),
        tempo_30=({"BAS rule": 0.40, "BAS": 0.25}, 0.0),
        tempo_100=({"BAS rule": 0.50, "FID_k": 20.0}, 0.0),  # the highest BAS, but its FID_k is out
    )
    assert choose(judge(estimates, draws)) == "tempo_30"
    only = {k: v for k, v in estimates.items() if k in (BASELINE, "tempo_100")}
    assert choose(judge(only, {k: draws[k] for k in only})) is None


@pytest.mark.parametrize("args", [["--weights", "-1"], ["--weights", "nan"], ["--resamples", "0"], ["--seeds", "0"]])
def test_bad_arguments_exit_with_a_message_before_any_work(args, capsys):
    with pytest.raises(SystemExit) as stop:
        main(args)
    assert stop.value.code == 2 and "--weights must be finite" in capsys.readouterr().err


@pytest.mark.parametrize("tool", ["train.choose_tempo_weight", "train.choose_preset", "checks.check_rate_limit"])
def test_the_validation_tools_without_the_shared_data_say_so_without_a_traceback(tool, tmp_path, monkeypatch, capsys):
    import importlib

    from tools.data import shared_data

    monkeypatch.setattr(shared_data, "shared_dir", lambda: None)
    monkeypatch.setattr(shared_data, "cache_dir", lambda: tmp_path)
    assert importlib.import_module(f"tools.{tool}").main([]) == 2
    assert "data set 'dance-with-melody' needs ../shared/data" in capsys.readouterr().err


def test_the_on_the_beat_preset_says_what_the_tools_last_run_chose():
    """The preset's Tempo Fit is this tool's choice only while its record (make figures) names it; a run
    that chose none, or another weight, must show in the preset. Planted defect it catches: the label
    still saying "validated" after the paired rule admitted no weight."""
    from pcdance_addon.synthesis.presets import PRESETS
    from tools.figures.measurements import MEASURED, read_measurement

    chosen = read_measurement(MEASURED / "tempo-weight.json")["data"]["chosen"]
    preset = PRESETS["on-the-beat"]
    if chosen is None:
        assert "not validated" in preset["label"]
    else:
        assert chosen == f"tempo {preset['cost']['tempo']:g}" and "not validated" not in preset["label"]
