"""Long work as a modal operator: a timer, a progress bar, status text, Esc to cancel.

Called from a script (``execute``) the same work runs to completion synchronously; from the button
(``invoke``) it runs in steps on a timer so the UI stays alive. Nothing is written to the file until
the work is finished, so cancelling leaves the file exactly as it was.
"""
from __future__ import annotations

import time

from ..facedrive_addon.workflow import StepError

STEP_SECONDS = 0.08


class ModalJobMixin:
    """Subclasses implement ``make_job(context)`` (a job with ``advance(n)``, ``done``, ``total``,
    ``close()``) and ``finish(context, job)`` (writes the result, returns a message)."""

    _timer = None
    _job = None
    _label = "FaceDrive"

    def execute(self, context):
        job = None
        try:
            job = self.make_job(context)
            job.advance()
            msg = self.finish(context, job)
        except StepError as exc:
            self.report({"ERROR"}, str(exc))
            return {"CANCELLED"}
        finally:
            if job is not None:
                job.close()
        self.report({"INFO"}, msg)
        return {"FINISHED"}

    def invoke(self, context, event):
        try:
            self._job = self.make_job(context)
        except StepError as exc:
            self.report({"ERROR"}, str(exc))
            return {"CANCELLED"}
        wm = context.window_manager
        wm.progress_begin(0, max(self._job.total, 1))
        self._timer = wm.event_timer_add(0.01, window=context.window)
        wm.modal_handler_add(self)
        self._status(context)
        return {"RUNNING_MODAL"}

    def _status(self, context, text=None):
        if context.workspace is not None:
            context.workspace.status_text_set(text if text is not None else
                                              f"{self._label}: frame {self._job.done} of {self._job.total}"
                                              " — Esc to cancel")

    def _end(self, context):
        if self._job is not None:
            self._job.close()
        wm = context.window_manager
        if self._timer is not None:
            wm.event_timer_remove(self._timer)
            self._timer = None
        wm.progress_end()
        if context.workspace is not None:
            context.workspace.status_text_set(None)

    def modal(self, context, event):
        if event.type == "ESC":
            self._end(context)
            self.report({"WARNING"}, f"{self._label} cancelled; nothing was changed")
            return {"CANCELLED"}
        if event.type != "TIMER":
            return {"PASS_THROUGH"}
        t0 = time.perf_counter()
        try:
            finished = False
            while time.perf_counter() - t0 < STEP_SECONDS and not finished:
                finished = self._job.advance(4)
            context.window_manager.progress_update(self._job.done)
            self._status(context)
            if not finished:
                return {"RUNNING_MODAL"}
            self._end(context)
            msg = self.finish(context, self._job)
        except StepError as exc:
            self._end(context)
            self.report({"ERROR"}, str(exc))
            return {"CANCELLED"}
        self.report({"INFO"}, msg)
        return {"FINISHED"}

    def cancel(self, context):
        self._end(context)
