# SPDX-License-Identifier: GPL-3.0-or-later
"""The UI's long work off the main thread: the song analysis on a worker, the modal Generate driven
through invoke's start, timer events, Esc and a file load, as Blender drives it.

The bpy module has no window, so Blender cannot run a modal handler here; the operator's modal()
is called with the events Blender would send, and its work (GenerationRun) is the operator's own.
"""

import importlib
import time
import types
import wave

import bpy
import numpy as np
import pytest

from tests.conftest import FIXTURES

SONG = FIXTURES / "xmoto_madeirastew_trim.ogg"
TIMER, ESC = types.SimpleNamespace(type="TIMER"), types.SimpleNamespace(type="ESC")


def _drum_track(path, seconds: float = 180.0, bpm: float = 120.0, rate: int = 22050):
    """A song of ``seconds``: a decaying kick on every beat and noise hats between, as 16-bit WAV."""
    t = np.arange(int(seconds * rate)) / rate
    since_beat = np.mod(t, 60.0 / bpm)
    kick = np.sin(2 * np.pi * 60 * since_beat) * np.exp(-since_beat * 18)
    hats = np.random.default_rng(1).normal(0, 0.05, len(t)) * np.exp(-np.mod(t + 30 / bpm, 60 / bpm) * 60)
    audio = 0.6 * kick + hats
    with wave.open(str(path), "wb") as handle:
        handle.setnchannels(1)
        handle.setsampwidth(2)
        handle.setframerate(rate)
        handle.writeframes((np.clip(audio, -1, 1) * 32767).astype("<i2").tobytes())
    return path


@pytest.fixture
def on_worker(installed):
    """Songs chosen in this test are analysed on a worker, as in the UI."""
    song_ops = importlib.import_module(f"{installed}.scene.song_analysis")
    song_ops.ANALYSE_ON_WORKER = True
    yield song_ops
    song_ops.stop_song_analysis()
    song_ops.ANALYSE_ON_WORKER = None
    # Blender runs no timers in background mode: this test called the poll itself, so the timer
    # is still registered (a live timer at exit hangs the bpy module of 4.5).
    if bpy.app.timers.is_registered(song_ops.poll_song_analysis):
        bpy.app.timers.unregister(song_ops.poll_song_analysis)


def _poll_until_done(song_ops, seconds=300.0):
    """Call the analysis timer as Blender would, until it stops; the progress values it showed."""
    settings, seen, end = bpy.context.scene.pcdance, [], time.perf_counter() + seconds
    while song_ops.poll_song_analysis() is not None:
        seen.append(settings.song_progress)
        assert time.perf_counter() < end, "the analysis did not finish"
        time.sleep(0.05)
    return seen


def test_choosing_a_three_minute_song_returns_at_once_and_the_worker_fills_the_panel(fresh_scene, on_worker, tmp_path):
    song = _drum_track(tmp_path / "three_minutes.wav")
    settings = bpy.context.scene.pcdance
    started = time.perf_counter()
    settings.song = str(song)
    returned = time.perf_counter() - started
    assert returned < 0.5, f"choosing the song took {returned:.2f} s on the UI thread"
    assert settings.song_analysing and settings.song_duration == 0.0
    assert not bpy.ops.pcdance.analyse_song.poll()  # no second analysis while one runs
    seen = _poll_until_done(on_worker)
    assert not settings.song_analysing and settings.song_error == ""
    assert abs(settings.song_duration - 180.0) < 0.05
    assert abs(settings.song_tempo - 120.0) < 2.0 and 330 <= settings.song_beats <= 362
    assert settings.song_style.startswith("Style: ")  # the worker finds the style too
    assert len({round(p) for p in seen if 0 < p < 100}) >= 3, seen  # progress moved while the worker ran


def test_generate_waits_for_the_running_analysis_instead_of_starting_a_second(
    fresh_scene, on_worker, installed, tmp_path, monkeypatch
):
    analysis = importlib.import_module(f"{installed}.pcdance_addon.music.analysis")
    calls = []
    real = analysis.analyze
    monkeypatch.setattr(analysis, "analyze", lambda *a, **k: calls.append(a[0]) or real(*a, **k))
    song = tmp_path / "copy.ogg"  # a path not yet analysed in this process
    song.write_bytes(SONG.read_bytes())
    assert bpy.ops.pcdance.create_dancer() == {"FINISHED"}
    bpy.context.scene.pcdance.song = str(song)
    assert bpy.context.scene.pcdance.song_analysing
    assert bpy.ops.pcdance.generate() == {"FINISHED"}  # runs while the worker analyses
    _poll_until_done(on_worker)
    assert calls == [str(song)]  # one analysis, shared
    assert bpy.context.scene.pcdance.song_beats > 0


def test_a_new_song_chosen_mid_analysis_cancels_the_old_one(fresh_scene, on_worker, tmp_path):
    long_song = _drum_track(tmp_path / "long.wav", seconds=120.0)
    settings = bpy.context.scene.pcdance
    settings.song = str(long_song)
    first = on_worker._analysis["job"]
    settings.song = str(SONG)
    assert first.cancelled and first.wait(5.0)
    _poll_until_done(on_worker)
    assert abs(settings.song_duration - 12.0) < 0.05  # the newest choice is what the panel shows


def test_analyse_song_from_the_ui_runs_on_the_worker_and_esc_stops_it(fresh_scene, on_worker, tmp_path):
    """Analyse Song's modal steps (``analysis_step``, as its modal() takes Blender's events): timer
    events pass while the worker runs and end with the figures; Esc stops a long one at once, says so
    in the panel, and frees the button."""
    scene, settings = bpy.context.scene, bpy.context.scene.pcdance
    settings.song = str(SONG)
    _poll_until_done(on_worker)
    on_worker.start_song_analysis(scene)  # what invoke does
    assert on_worker.analysis_step(settings, "TIMER") is None and not bpy.ops.pcdance.analyse_song.poll()
    _poll_until_done(on_worker)
    level, message = on_worker.analysis_step(settings, "TIMER")
    assert level == "INFO" and "bpm" in message and bpy.ops.pcdance.analyse_song.poll()
    settings.song = str(_drum_track(tmp_path / "long.wav", seconds=150.0))
    job = on_worker._analysis["job"]
    assert on_worker.analysis_step(settings, "TIMER") is None
    assert on_worker.analysis_step(settings, "ESC") == ("WARNING", "Song analysis cancelled")
    assert job.cancelled and job.wait(5.0) and not settings.song_analysing
    assert "cancelled" in settings.song_error and bpy.ops.pcdance.analyse_song.poll()


def _modal(ops, run, event, reports):
    op = types.SimpleNamespace(_run=run, report=lambda level, message: reports.append((level, message)))
    return ops.PCDANCE_OT_generate.modal(op, bpy.context, event)


def test_the_modal_generate_runs_on_timer_events_and_esc_stops_it_within_half_a_second(
    fresh_scene, installed, tmp_path
):
    ops = importlib.import_module(f"{installed}.operators.generate_ops")
    assert bpy.ops.pcdance.create_dancer() == {"FINISHED"}
    obj, scene = bpy.context.active_object, bpy.context.scene
    scene.pcdance.song = str(SONG)
    run, reports = ops.GenerationRun(ops.gather(bpy.context)), []
    run.start(bpy.context)
    assert scene.pcdance.running and not bpy.ops.pcdance.generate.poll() and bpy.ops.pcdance.cancel_generation.poll()
    while (result := _modal(ops, run, TIMER, reports)) == {"PASS_THROUGH"}:
        time.sleep(0.05)
    assert result == {"FINISHED"} and reports[-1][0] == {"INFO"}
    first = obj.animation_data.action
    assert first is not None and bpy.ops.pcdance.generate.poll() and not scene.pcdance.running

    # Esc during a long analysis (a 3-minute song not analysed yet): consumed, and the worker stops.
    scene.pcdance.song = str(_drum_track(tmp_path / "long.wav"))
    run.request.song = scene.pcdance.song
    from importlib import import_module

    import_module(f"{installed}.pcdance_addon.music.analysis")._CACHE.clear()
    run = ops.GenerationRun(run.request)
    run.start(bpy.context)
    time.sleep(1.0)
    assert not run.job.done
    pressed = time.perf_counter()
    assert _modal(ops, run, ESC, reports) == {"RUNNING_MODAL"}  # Esc goes no further
    assert run.job.wait(5.0)
    stopped = time.perf_counter() - pressed
    assert stopped < 0.5, f"Esc took {stopped:.2f} s (stage {run.job.stage})"
    assert _modal(ops, run, TIMER, reports) == {"CANCELLED"} and "cancelled" in reports[-1][1]
    assert obj.animation_data.action == first and bpy.ops.pcdance.generate.poll()


def test_a_file_loaded_mid_generation_stops_the_worker_and_frees_generate(fresh_scene, installed, tmp_path):
    ops = importlib.import_module(f"{installed}.operators.generate_ops")
    analysis = importlib.import_module(f"{installed}.pcdance_addon.music.analysis")
    assert bpy.ops.pcdance.create_dancer() == {"FINISHED"}
    scene = bpy.context.scene
    scene.pcdance.song = str(SONG)
    request = ops.gather(bpy.context)
    request.song = str(_drum_track(tmp_path / "long.wav"))
    analysis._CACHE.clear()
    run = ops.GenerationRun(request)
    run.start(bpy.context)
    time.sleep(0.5)
    assert not run.job.done
    bpy.ops.wm.read_homefile(use_empty=True)  # load_pre: the add-on's handler stops the job
    assert run.job.cancelled and run.job.wait(5.0)
    assert ops._running["job"] is None and not bpy.ops.pcdance.cancel_generation.poll()
    # Blender then drops the modal handler through the operator's cancel(); nothing is written.
    run.cancel(bpy.context)
    level, message = ops.finish_generation(bpy.context, request, run.job, 0.0)
    assert level == "WARNING" and "nothing was changed" in message
    assert not any(o.type == "ARMATURE" for o in bpy.data.objects) and len(bpy.data.actions) == 0
