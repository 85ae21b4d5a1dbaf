# SPDX-License-Identifier: GPL-3.0-or-later
"""`make figures`: every marked figure in the README is what its tool's record renders to, and the
check finds a hand-edited figure, a record measured again without the text being written, and
markers that do not pair up."""

import json
import re
import shutil
import sys

import pytest

from tools.data.shared_data import REPO
from tools.figures.markers import MarkerError, marked_blocks, replace_block
from tools.figures.measurements import MEASURED, read_measurement
from tools.figures.registry import FIGURES, Figure, figure_named
from tools.figures.write_figures import measure, stale_figures, write_all


def test_every_marked_figure_is_what_its_record_renders_to():
    assert stale_figures() == []


def _copy_documents(tmp_path):
    for document in {f.document for f in FIGURES}:
        (tmp_path / document).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy(REPO / document, tmp_path / document)
    return tmp_path


@pytest.mark.parametrize("name", [f.name for f in FIGURES])
def test_a_hand_edited_figure_is_found_and_written_back(tmp_path, name):
    # The planted defect: one digit of the figure changed by hand, as a stale edit would.
    root = _copy_documents(tmp_path)
    document = root / figure_named(name).document
    text = document.read_text()
    body = marked_blocks(text)[name]
    digit = re.search(r"\d", body.split("\n", 3)[-1])  # past the provenance line
    edited = body[: digit.start()] + str((int(digit.group()) + 1) % 10) + body[digit.end() :]
    document.write_text(replace_block(text, name, edited))
    problems = stale_figures(root)
    assert len(problems) == 1 and f"'{name}'" in problems[0] and "edited by hand" in problems[0]
    assert write_all(root) == [figure_named(name).document]
    assert stale_figures(root) == [] and document.read_text() == text


def test_a_record_measured_again_without_writing_the_text_is_found(tmp_path):
    # The planted defect: the bench measured again (a new time) and the README left as it was.
    records = tmp_path / "measured"
    shutil.copytree(MEASURED, records)
    record = read_measurement(records / "bench-search.json")
    record["data"]["grid"][0]["best"] *= 2
    (records / "bench-search.json").write_text(json.dumps(record))
    problems = stale_figures(records=records)
    assert [p for p in problems if "'bench-search'" in p] and not [p for p in problems if "'variety'" in p]


def test_markers_that_do_not_pair_up_are_named():
    with pytest.raises(MarkerError, match="'a' is opened but never closed"):
        marked_blocks("<!-- figure: a -->\ntext", "X.md")
    with pytest.raises(MarkerError, match="'a' is closed but never opened"):
        marked_blocks("text <!-- /figure: a -->", "X.md")
    with pytest.raises(MarkerError, match="'a' is marked twice"):
        marked_blocks("<!-- figure: a --><!-- /figure: a --><!-- figure: a --><!-- /figure: a -->", "X.md")
    with pytest.raises(MarkerError, match="figure 'b' has no markers"):
        replace_block("<!-- figure: a --><!-- /figure: a -->", "b", "x", "X.md")
    assert marked_blocks("x <!-- figure: a -->\n1\n<!-- /figure: a --> y") == {"a": "\n1\n"}


def test_a_marker_no_tool_writes_and_a_figure_without_markers_are_found(tmp_path):
    root = _copy_documents(tmp_path)
    readme = root / "README.md"
    text = readme.read_text().replace("<!-- figure: variety -->", "<!-- figure: varieties -->")
    readme.write_text(text.replace("<!-- /figure: variety -->", "<!-- /figure: varieties -->"))
    problems = stale_figures(root)
    assert any("'varieties' is marked but no tool writes it" in p for p in problems)
    assert any("'variety' has no markers" in p for p in problems)


def test_measure_keeps_the_tools_record_with_its_command_and_date(tmp_path):
    tool = "import json, sys; json.dump({'edges': 7}, open(sys.argv[sys.argv.index('--record') + 1], 'w'))"
    figure = Figure("probe", "README.md", ("python", "-c", tool), lambda r: "", "nothing")
    record = measure(figure, tmp_path, sys.executable)
    assert record["data"] == {"edges": 7} and record["command"].startswith("python -c")
    assert read_measurement(tmp_path / "probe.json") == record and re.fullmatch(r"\d{4}-\d\d-\d\d", record["date"])
    failing = Figure("broken", "README.md", ("python", "-c", "raise SystemExit(3)"), lambda r: "", "nothing")
    with pytest.raises(RuntimeError, match="broken: .* failed \\(exit 3\\)"):
        measure(failing, tmp_path, sys.executable)
    assert not (tmp_path / "broken.json").exists()


def test_an_unknown_figure_is_refused_by_name(capsys):
    from tools.figures.write_figures import main

    assert main(["--run", "varieties"]) == 2
    err = capsys.readouterr().err
    assert "no figure named 'varieties'" in err and "variety" in err and "Traceback" not in err


def test_a_record_path_that_cannot_be_written_is_refused_before_measuring(tmp_path):
    import argparse

    from tools.figures.measurements import record_argument

    with pytest.raises(argparse.ArgumentTypeError, match="is a folder"):
        record_argument(str(tmp_path))
    with pytest.raises(argparse.ArgumentTypeError, match="does not exist"):
        record_argument(str(tmp_path / "missing" / "r.json"))
    assert record_argument(str(tmp_path / "r.json")) == tmp_path / "r.json"
