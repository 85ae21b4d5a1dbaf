# SPDX-License-Identifier: GPL-3.0-or-later
"""A chosen song's analysis, shown in the Song panel.

Choosing a song in the UI analyses it on a worker thread (``pcdance_addon.jobs``): control comes
back at once, the panel says "Analysing..." with its progress, and a ``bpy.app.timers`` poll fills
the panel when the worker is done. In background mode (batch, scripts) there is no event loop to
run the poll, so the song is analysed at once.
"""

import bpy

from .tracker_choice import beat_tracker

POLL_SECONDS = 0.1

# The one song analysis running on a worker: the job, the song's absolute path and the scene
# (by name: a scene may be freed by a file load while the worker runs).
_analysis = {"job": None, "path": None, "scene": None}

# Where a chosen song is analysed: None follows Blender (a worker in the UI, at once in background
# mode, which runs no timers); True or False forces it (the tests drive the worker path this way).
ANALYSE_ON_WORKER = None


def analyse_on_worker() -> bool:
    """True when a chosen song is analysed on a worker thread (the UI), False when at once (background)."""
    return (not bpy.app.background) if ANALYSE_ON_WORKER is None else bool(ANALYSE_ON_WORKER)


def _clear_song_info(settings) -> None:
    settings.song_duration, settings.song_tempo, settings.song_beats, settings.song_beats_per_bar = 0.0, 0.0, 0, 0
    settings.song_tracker, settings.song_error, settings.song_style = "", "", ""


def _song_style(analysis) -> str:
    """The panel's style line: the core's song style with its confidence, or why there is none (a
    missing classifier file does not stop the song from being used)."""
    from ..pcdance_addon.errors import PCDanceError
    from ..pcdance_addon.synthesis.song_style import UNKNOWN, analysis_style

    try:
        found = analysis_style(analysis)
    except PCDanceError as exc:
        return f"Style not available: {exc}"
    if found.style == UNKNOWN:
        return f"Style unknown: {found.reason}"
    return f"Style: {found.short()}"


def _fill_song_info(settings, analysis, style: str) -> None:
    settings.song_duration = analysis.duration
    settings.song_tempo = analysis.tempo_bpm
    settings.song_beats = len(analysis.beats)
    settings.song_beats_per_bar = analysis.beats_per_bar
    settings.song_tracker = analysis.tracker
    settings.song_style = style


def refresh_song_info(settings) -> bool:
    """Analyse ``settings.song`` now and fill the song fields; a problem goes to ``song_error``. True on success."""
    from ..pcdance_addon.errors import PCDanceError
    from ..pcdance_addon.music.analysis import analyze_cached

    _clear_song_info(settings)
    if not settings.song:
        return False
    try:
        analysis = analyze_cached(bpy.path.abspath(settings.song), beat_tracker())
    except PCDanceError as exc:
        settings.song_error = str(exc)
        return False
    _fill_song_info(settings, analysis, _song_style(analysis))
    return True


def _analysis_job(path, tracker, progress=None, cancel=None):
    """The worker's function: the core's cached analysis and the song's style line, stopping with
    Cancelled when asked."""
    from ..pcdance_addon.jobs import cancellable
    from ..pcdance_addon.music.analysis import analyze_cached

    analysis = analyze_cached(path, tracker, progress=cancellable(progress, cancel))
    return analysis, _song_style(analysis)


def start_song_analysis(scene) -> None:
    """Analyse the scene's song on a worker; the panel shows progress until :func:`poll_song_analysis` ends it.

    A song chosen while another is analysed cancels the older job: only the newest choice is shown.
    """
    from ..pcdance_addon.jobs import BackgroundJob

    settings = scene.pcdance
    _clear_song_info(settings)
    stop_song_analysis()
    if not settings.song:
        return
    path = bpy.path.abspath(settings.song)
    _analysis.update(job=BackgroundJob(_analysis_job, path, beat_tracker()).start(), path=path, scene=scene.name)
    settings.song_analysing, settings.song_progress = True, 0.0
    if not bpy.app.timers.is_registered(poll_song_analysis):
        bpy.app.timers.register(poll_song_analysis, first_interval=POLL_SECONDS)


def stop_song_analysis() -> None:
    """Cancel a running analysis (a new song chosen, a file loaded); its result is never shown."""
    job = _analysis["job"]
    if job is not None:
        job.cancel()
    _analysis.update(job=None, path=None, scene=None)


def song_analysis_running() -> bool:
    return _analysis["job"] is not None


def poll_song_analysis():
    """The timer: progress into the panel and status bar while the worker runs, the result when it ends.

    Returns the seconds to the next poll, or None when the analysis is over (Blender drops the timer).
    """
    from ..pcdance_addon.errors import Cancelled, PCDanceError

    job = _analysis["job"]
    scene = bpy.data.scenes.get(_analysis["scene"] or "")
    if job is None or scene is None:
        stop_song_analysis()
        _status(None)
        return None
    settings = scene.pcdance
    if not job.done:
        settings.song_progress = 100.0 * job.fraction
        _status(f"PC-Dance: analysing the song ({job.stage}) {settings.song_progress:.0f}%")
        _redraw()
        return POLL_SECONDS
    _analysis.update(job=None, path=None, scene=None)
    settings.song_analysing = False
    if isinstance(job.error, PCDanceError):
        settings.song_error = str(job.error)
    elif job.error is not None and not isinstance(job.error, Cancelled):
        settings.song_error = f"Song analysis failed: {type(job.error).__name__}: {job.error}"
    elif job.result is not None:
        _fill_song_info(settings, *job.result)
    _status(None)
    _redraw()
    return None


def _status(text) -> None:
    workspace = getattr(bpy.context, "workspace", None)
    if workspace is not None:
        workspace.status_text_set(text)


def _redraw() -> None:
    wm = getattr(bpy.context, "window_manager", None)
    for window in wm.windows if wm else ():
        for area in window.screen.areas:
            if area.type == "VIEW_3D":
                area.tag_redraw()


def analysis_step(settings, event_type: str):
    """Analyse Song's modal step on one event: None while the worker runs (``poll_song_analysis``
    fills the panel), else (report level, message). Esc stops the worker and says so in the panel."""
    if event_type == "ESC":
        stop_song_analysis()
        settings.song_analysing, settings.song_error = False, "Song analysis cancelled: choose Analyse Song again"
        return "WARNING", "Song analysis cancelled"
    if event_type != "TIMER" or song_analysis_running():
        return None
    if settings.song_error:
        return "ERROR", settings.song_error
    return "INFO", f"{settings.song_duration:.1f} s, {settings.song_tempo:.0f} bpm, {settings.song_beats} beats"
