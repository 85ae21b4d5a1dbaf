# SPDX-License-Identifier: GPL-3.0-or-later
"""The worker-thread job: results, errors and cancellation come back to the caller."""

import threading

import pytest

from pcdance_addon.errors import Cancelled
from pcdance_addon.jobs import BackgroundJob
from pcdance_addon.synthesis.generate import generate
from tests.conftest import FIXTURES


def _counting(n, progress, cancel, gate=None):
    for k in range(n):
        if gate is not None:
            gate.wait()
        if cancel():
            raise Cancelled("counting")
        progress("counting", (k + 1) / n)
    return n


def test_job_returns_its_result_and_last_progress():
    job = BackgroundJob(_counting, 5).start()
    assert job.wait(10) and job.error is None
    assert job.result == 5 and job.stage == "counting" and job.fraction == 1.0


def test_cancel_stops_the_job_with_cancelled_and_no_result():
    gate = threading.Event()
    job = BackgroundJob(_counting, 1000, gate=gate).start()
    job.cancel()
    gate.set()
    assert job.wait(10)
    assert isinstance(job.error, Cancelled) and job.result is None and job.cancelled


def test_generate_cancelled_after_loading_stops_before_the_analysis():
    song = FIXTURES / "xmoto_madeirastew_trim.ogg"
    stages = []
    with pytest.raises(Cancelled, match="cancelled during"):
        generate(song, progress=lambda stage, fraction: stages.append(stage), cancel=lambda: "load" in stages)
    assert stages == ["load"]


def test_run_here_gives_the_same_result_error_and_progress_in_this_thread():
    seen = []

    def work(x, progress=None, cancel=None):
        progress("half", 0.5)
        if x < 0:
            raise ValueError("negative")
        return x * 2, threading.current_thread()

    job = BackgroundJob(work, 21).run_here(lambda stage, f: seen.append((stage, f)))
    assert job.done and job.result == (42, threading.current_thread()) and seen == [("half", 0.5)]
    assert job.stage == "half" and job.fraction == 0.5
    failed = BackgroundJob(work, -1).run_here()
    assert isinstance(failed.error, ValueError) and failed.result is None
