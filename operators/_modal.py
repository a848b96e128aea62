"""Long work as a modal operator: a timer, a progress bar, status text, Esc to cancel.

Called from a script (``execute``) the same work runs to completion synchronously; from the button
(``invoke``) it runs in steps on a timer so the UI stays alive. Nothing is written to the file until
the work is finished (then all or nothing), so cancelling leaves the file exactly as it was. Whatever
is raised, the job is ended (its reader thread stopped, the timer and progress bar removed) and the
user reads one sentence, never a traceback.
"""
from __future__ import annotations

import sys
import time

from ..facedrive_addon.errors import FaceDriveError

STEP_SECONDS = 0.08


def report_failure(op, exc: BaseException, what: str) -> set:
    """Report any exception as one sentence and cancel (a FaceDriveError's message is that sentence)."""
    if isinstance(exc, FaceDriveError):
        msg = str(exc)
    else:                                              # a bug: say so plainly, keep the detail in the console
        print(f"FaceDrive: {what} failed: {exc.__class__.__name__}: {exc}", file=sys.stderr)
        msg = f"{what} could not finish ({exc.__class__.__name__}: {exc}); nothing was changed"
    op.report({"ERROR"}, msg[:1].upper() + msg[1:])
    return {"CANCELLED"}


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
        except Exception as exc:
            self.discard(job)
            return report_failure(self, exc, self.bl_label)
        finally:
            if job is not None:
                job.close()
        self.report({"INFO"}, msg)
        return {"FINISHED"}

    def invoke(self, context, event):
        try:
            self._job = self.make_job(context)
        except Exception as exc:
            return report_failure(self, exc, self.bl_label)
        wm = context.window_manager
        wm.progress_begin(0, max(self._job.total, 1))
        self._timer = wm.event_timer_add(0.01, window=context.window)
        wm.modal_handler_add(self)
        wm.facedrive_progress = 0.0
        self._status(context)
        return {"RUNNING_MODAL"}

    def discard(self, job) -> None:
        """Drop what making the job loaded (a clip loaded for it); called when it fails or is cancelled."""

    def _status(self, context, text=None):
        if context.workspace is not None:
            doing = getattr(self._job, "doing", None)                       # e.g. "looking for the face"
            label = f"{self._label} ({doing})" if doing else self._label
            context.workspace.status_text_set(text if text is not None else
                                              f"{label}: frame {self._job.done} of {self._job.total}"
                                              " — Esc to cancel")

    def _end(self, context):
        wm = context.window_manager
        try:
            if self._job is not None:
                self._job.close()
        finally:
            if self._timer is not None:
                wm.event_timer_remove(self._timer)
                self._timer = None
            wm.progress_end()
            wm.facedrive_progress = -1.0
            wm.facedrive_doing = ""
            if context.workspace is not None:
                context.workspace.status_text_set(None)
            for area in context.screen.areas if context.screen is not None else ():
                area.tag_redraw()

    def modal(self, context, event):
        if event.type == "ESC":
            self._end(context)
            self.discard(self._job)
            self.report({"WARNING"}, f"{self._label} cancelled; nothing was changed")
            return {"CANCELLED"}
        if event.type != "TIMER":
            return {"PASS_THROUGH"}
        t0 = time.perf_counter()
        try:
            finished = False
            while time.perf_counter() - t0 < STEP_SECONDS and not finished:
                finished = self._job.advance(4)
            wm = context.window_manager
            wm.progress_update(self._job.done)
            wm.facedrive_progress = self._job.done / max(self._job.total, 1)
            wm.facedrive_doing = getattr(self._job, "doing", None) or ""
            self._status(context)
            for area in context.screen.areas if context.screen is not None else ():
                if area.type in {"VIEW_3D", "CLIP_EDITOR"}:
                    area.tag_redraw()
            if not finished:
                return {"RUNNING_MODAL"}
            self._end(context)
            msg = self.finish(context, self._job)
        except Exception as exc:
            self._end(context)
            self.discard(self._job)
            return report_failure(self, exc, self.bl_label)
        self.report({"INFO"}, msg)
        return {"FINISHED"}

    def cancel(self, context):
        self._end(context)
        self.discard(self._job)
