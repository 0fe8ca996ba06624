"""Perception in a thread of its own, so that a slow frame never holds a control tick back.

The loop (``runtime/loop.py``) hands each frame that is ready (its IMU window and pose built in
the control thread) to :meth:`PerceptionWorker.submit` and takes, at each tick, the newest result
the thread has finished (:meth:`PerceptionWorker.take`), or nothing. One frame is in the
thread's hands at a time and one waits: a newer frame replaces the waiting one (counted as
``frames_skipped`` by the loop's owner through ``on_skip``). The patch (decode, ground projection)
and the network run in the thread; torch and OpenCV release the GIL while they compute.
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from typing import Any

__all__ = ["PerceptionWorker"]


class PerceptionWorker:
    """``run(job)`` in a daemon thread; ``submit`` never blocks, ``take`` never waits."""

    def __init__(self, run: Callable[[Any], tuple], on_skip: Callable[[], None] | None = None):
        self._run, self._on_skip = run, on_skip
        self._cv = threading.Condition()
        self._job: Any = None
        self._done: tuple | None = None
        self._closed = False
        self.busy = False
        self.error: BaseException | None = None
        self._thread = threading.Thread(target=self._loop, name="perception", daemon=True)
        self._thread.start()

    def submit(self, job: Any) -> None:
        """Hand a frame job over; a job still waiting (not started) is replaced."""
        with self._cv:
            if self._job is not None and self._on_skip is not None:
                self._on_skip()
            self._job = job
            self._cv.notify()

    def take(self) -> tuple | None:
        """The newest finished result (once), or None; an exception the job raised is raised
        here, in the control thread, as it would be without the thread."""
        with self._cv:
            done, self._done = self._done, None
            err, self.error = self.error, None
        if err is not None:
            raise err
        return done

    def idle(self) -> bool:
        """Nothing waiting, nothing running, nothing finished untaken."""
        with self._cv:
            return self._job is None and not self.busy and self._done is None

    def close(self, timeout_s: float = 5.0) -> None:
        """Stop the thread (after the job it runs)."""
        with self._cv:
            self._closed = True
            self._cv.notify()
        self._thread.join(timeout_s)

    def _loop(self) -> None:
        while True:
            with self._cv:
                while self._job is None and not self._closed:
                    self._cv.wait()
                if self._closed:
                    return
                job, self._job = self._job, None
                self.busy = True
            try:
                res = self._run(job)
            except Exception as exc:  # raised to the owner by take()
                err, res = exc, None
            else:
                err = None
            with self._cv:
                self.busy = False
                self.error = self.error or err
                if res is not None:
                    self._done = res
