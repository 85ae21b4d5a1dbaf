# SPDX-License-Identifier: GPL-3.0-or-later
"""A long core job on a worker thread, so the Blender UI stays live and can cancel it.

The job's function gets ``progress(stage, fraction)`` and ``cancel()`` keyword arguments (as
:func:`generate.generate` takes them). It never touches bpy: the Blender side polls ``done`` from
a timer and writes the result on the main thread.
"""

import threading

from .errors import Cancelled


def cancellable(progress=None, cancel=None):
    """``report(stage, fraction)``: raises :class:`Cancelled` once ``cancel()`` is True, else passes to ``progress``."""

    def report(stage, fraction):
        if cancel is not None and cancel():
            raise Cancelled(stage)
        if progress:
            progress(stage, fraction)

    return report


class BackgroundJob:
    """Run ``fn(*args, progress=..., cancel=..., **kwargs)`` on a daemon thread."""

    def __init__(self, fn, *args, **kwargs):
        self.stage = "starting"
        self.fraction = 0.0
        self.result = None
        self.error: BaseException | None = None
        self._cancel = threading.Event()
        self._done = threading.Event()
        self._call = (fn, args, kwargs)
        self._thread = threading.Thread(target=self._run, args=self._call, daemon=True)

    def start(self) -> "BackgroundJob":
        self._thread.start()
        return self

    def _progress(self, stage: str, fraction: float) -> None:
        self.stage, self.fraction = stage, fraction

    def _run(self, fn, args, kwargs) -> None:
        try:
            self.result = fn(*args, progress=self._progress, cancel=self._cancel.is_set, **kwargs)
        except BaseException as exc:  # noqa: BLE001  (handed to the main thread, which reports it)
            self.error = exc
        finally:
            self._done.set()

    def run_here(self, on_progress=None) -> "BackgroundJob":
        """Run the job in this thread instead (scripts, batch mode): the same result and error
        handling, ``on_progress(stage, fraction)`` told of every report. Returns the ended job."""
        fn, args, kwargs = self._call
        if on_progress is not None:
            own = self._progress

            def both(stage, fraction):
                own(stage, fraction)
                on_progress(stage, fraction)

            self._progress = both
        self._run(fn, args, kwargs)
        return self

    def cancel(self) -> None:
        """Ask the job to stop at its next progress report."""
        self._cancel.set()

    @property
    def cancelled(self) -> bool:
        return self._cancel.is_set()

    @property
    def done(self) -> bool:
        return self._done.is_set()

    def wait(self, timeout: float | None = None) -> bool:
        """Block until the job ends (or ``timeout`` s pass); True when it has ended."""
        return self._done.wait(timeout)
