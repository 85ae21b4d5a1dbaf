# SPDX-License-Identifier: GPL-3.0-or-later
"""The tempo weight's selection rule (tools/train/choose_tempo_weight.py), on figures made up to sit on
either side of each of its bounds; the run itself needs ../shared and takes minutes."""

import pytest

from tools.train.choose_tempo_weight import admissible, choose, main

# metric -> (value, 5th, 95th percentile)
BASELINE = {
    "FID_k": (10.0, 8.0, 12.0),
    "FID_g": (5.0, 4.0, 6.0),
    "BAS": (0.20, 0.15, 0.25),
    "Style acc": (0.50, 0.40, 0.60),
    "Skating (cm/s)": (3.0, 2.5, 3.5),
}


def _row(**changes):
    row = dict(BASELINE)
    for metric, value in changes.items():
        row[metric.replace("_", " ") if metric == "Style_acc" else metric] = (value, value, value)
    return row


def test_a_weight_is_admissible_up_to_the_upper_end_of_the_baseline_interval():
    assert admissible(_row(FID_k=12.0, FID_g=6.0), BASELINE)
    assert not admissible(_row(FID_k=12.01), BASELINE)
    assert not admissible(_row(FID_g=6.01), BASELINE)
    assert not admissible({**BASELINE, "Skating (cm/s)": (3.6, 3.6, 3.6)}, BASELINE)


def test_style_accuracy_may_drop_by_at_most_two_points():
    assert admissible(_row(Style_acc=0.48), BASELINE)
    assert not admissible(_row(Style_acc=0.479), BASELINE)


def test_the_admissible_weight_with_the_highest_bas_is_chosen():
    results = {
        "beat sync off": BASELINE,
        "tempo 3": _row(BAS=0.30),
        "tempo 30": _row(BAS=0.40),
        "tempo 100": _row(BAS=0.50, FID_k=20.0),  # the highest BAS, but its FID_k is out
    }
    assert choose(results) == "tempo 30"
    assert choose({"beat sync off": BASELINE, "tempo 100": results["tempo 100"]}) is None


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
