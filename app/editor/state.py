"""The editor's model: the document plus everything the panels share.

Panels are immediate-mode functions that read an :class:`EditorState` and
change the document only inside ``state.edit(label)`` (one discrete edit) or
between ``state.begin_drag(label)`` / ``state.end_drag()`` (a continuous edit
such as dragging a key). After mutating the document they call
``state.touch(tracks)`` so derived data (handles, coefficients, the scene
evaluator) follows. Undo is snapshot-based on the canonical document text,
see :mod:`app.editor.history`.
"""

from __future__ import annotations

import copy
import math
import time
import weakref
from collections.abc import Callable, Iterable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from app.editor.history import History
from app.vocabulary import DOCUMENT_OVERLAYS as OVERLAY_NAMES

# A status-bar message is shown this long (seconds), or until the next recorded edit:
# long enough to read, never so long that it describes an older document ("Undo: Move
# keys" after several more edits).
STATUS_SECONDS = 4.0
MESSAGE_LOG_SIZE = 20


@dataclass
class Selection:
    """What is selected, by stable references into the document.

    ``keys`` are ``(track index, key index)``; ``handles`` are
    ``(track index, key index, "left" | "right")``; bones are
    ``(armature name, bone name)``.
    """

    objects: set[str] = field(default_factory=set)
    bones: set[tuple[str, str]] = field(default_factory=set)
    keys: set[tuple[int, int]] = field(default_factory=set)
    handles: set[tuple[int, int, str]] = field(default_factory=set)
    paths: set[tuple[str, int]] = field(default_factory=set)  # (path name, point index)
    # channels picked in a channel list: where pasted and inserted keys go
    channels: set[str] = field(default_factory=set)
    active_track: int | None = None
    active_object: str | None = None
    active_bone: tuple[str, str] | None = None

    def clear(self) -> None:
        self.clear_scene()
        self.clear_keys()
        self.channels.clear()
        self.active_track = None

    def clear_scene(self) -> None:
        """Forget object, bone and path-point selection (keys stay)."""
        self.objects.clear()
        self.bones.clear()
        self.paths.clear()
        self.active_object = None
        self.active_bone = None

    def clear_keys(self) -> None:
        self.keys.clear()
        self.handles.clear()

    def select_object(self, name: str | None, extend: bool = False) -> None:
        if not extend:
            self.clear_scene()
        if name is None:
            return
        if extend and name in self.objects:
            self.objects.discard(name)
            self.active_object = next(iter(self.objects), None)
            return
        self.objects.add(name)
        self.active_object = name

    def select_bone(self, armature: str, bone: str, extend: bool = False) -> None:
        if not extend:
            self.clear_scene()
        ref = (armature, bone)
        self.bones.add(ref)
        self.objects.add(armature)
        self.active_object = armature
        self.active_bone = ref

    @property
    def active_key(self) -> tuple[int, int] | None:
        """The selected key shown in Properties: the single one, else the lowest."""
        if not self.keys:
            return None
        return min(self.keys)


@dataclass
class CopiedKey:
    """A key on the clipboard: where it came from and a detached copy of it."""

    track: int
    target: str
    key: Any  # spline.fcurve.Key


def track_fcurve(track: Any) -> Any:
    """The :class:`spline.fcurve.FCurve` of a document track (or the track itself)."""
    return getattr(track, "fcurve", track)


class EditorState:
    """Document, current frame, playback, selection, undo and view flags."""

    def __init__(self, doc: Any, path: Path | str | None = None) -> None:
        self.history = History()
        self.clipboard: list[CopiedKey] = []
        self.selection = Selection()
        self.channel_visible: dict[str, bool] = {}
        self.channel_locked: dict[str, bool] = {}
        self.overlays: dict[str, bool] = {name: True for name in OVERLAY_NAMES}
        self.overlays["onion"] = False
        self.auto_key = False
        # Messages for the status bar: (serial, time posted, text), the last
        # MESSAGE_LOG_SIZE; see ``messages`` for which are still shown.
        self._notes: list[tuple[int, float, str]] = []
        self._note_serial = 0
        self._notes_shown_from = 0  # serial of the oldest note not outdated by an edit
        self.clock: Callable[[], float] = time.monotonic  # seconds; tests may replace it
        # Screen rectangles (x0, y0, x1, y1) of panels and notable widgets, recorded while
        # drawing each frame: tests and scripts find what to click by name.
        self.ui_rects: dict[str, tuple[float, float, float, float]] = {}
        self.playing = False
        self.loop = True
        # The Viewport's modal tool (app.editor.viewport_tools: polygon, pen, G/R/S,
        # pivot, armature edit, weight paint) or None, and the 2-D cursor where new
        # objects go (world point; None: the camera centre).
        self.tool: Any = None
        self.cursor: tuple[float, float] | None = None
        self.revision = 0
        # The revision at which each curve last changed (see curve_revision).
        self._curve_changed: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()
        self.geometry_revision = 0
        self._edit_depth = 0
        self._edit_before: str | None = None
        self._drag_label: str | None = None
        self._drag_before: str | None = None
        self._play_accum = 0.0
        self._text_cache: tuple[int, str] | None = None
        self._pose_cache: tuple[int, float, Any] | None = None
        self._set_document(doc, path)

    # -- document lifetime --------------------------------------------------
    def _set_document(self, doc: Any, path: Path | str | None) -> None:
        from app.scene import SceneEvaluator

        self.doc = doc
        self.path = Path(path) if path is not None else None
        self.scene = SceneEvaluator(doc)
        self.frame = float(doc.frame_start)
        self.revision += 1
        self.geometry_revision = self.revision
        self._text_cache = None
        self._pose_cache = None
        self._saved_text = self.text()
        self.dirty = False

    def replace_document(self, doc: Any, path: Path | str | None, dirty: bool = False) -> None:
        """Start over with another document (New / Open / recover): history is cleared."""
        self.history.clear()
        self.selection.clear()
        self.clipboard.clear()
        self.channel_visible.clear()
        self.channel_locked.clear()
        self.playing = False
        self.tool = None
        self.cursor = None
        self._drag_label = self._drag_before = None
        self._edit_depth = 0
        self._set_document(doc, path)
        if dirty:
            # A recovered document is not what is on disk: saving is still needed.
            self._saved_text = ""
            self.dirty = True

    def mark_saved(self, path: Path | str | None = None) -> None:
        """Record that the current document text is what is on disk now."""
        if path is not None:
            self.path = Path(path)
        self._saved_text = self.text()
        self.dirty = False

    def text(self) -> str:
        """Canonical text of the document (cached per revision)."""
        from app.document import dumps

        if self._text_cache is None or self._text_cache[0] != self.revision:
            self._text_cache = (self.revision, dumps(self.doc))
        return self._text_cache[1]

    @property
    def title(self) -> str:
        name = self.path.name if self.path is not None else "untitled"
        return f"{'*' if self.dirty else ''}{name} - Inbetween"

    # -- edits --------------------------------------------------------------
    @contextmanager
    def edit(self, label: str) -> Iterator[None]:
        """One undoable edit; nested edits (and edits during a drag) merge.

        If the body raises, the document is restored to its state before the
        edit and the exception propagates.
        """
        outer = self._edit_depth == 0 and self._drag_label is None
        if outer:
            self._edit_before = self.text()
        self._edit_depth += 1
        try:
            yield
        except BaseException:
            self._edit_depth -= 1
            if outer and self._edit_before is not None:
                self._restore(self._edit_before)
                self._edit_before = None
            raise
        self._edit_depth -= 1
        if outer:
            before, self._edit_before = self._edit_before, None
            self._push(label, before)

    def begin_drag(self, label: str) -> None:
        """Start a continuous edit: everything until :meth:`end_drag` is one entry."""
        if self._drag_label is not None:
            return
        self._drag_label = label
        self._drag_before = self.text()

    @property
    def dragging(self) -> bool:
        return self._drag_label is not None

    def end_drag(self) -> None:
        if self._drag_label is None:
            return
        label, before = self._drag_label, self._drag_before
        self._drag_label = self._drag_before = None
        self._push(label, before)

    def _push(self, label: str, before: str) -> None:
        """Record an edit in the history; messages posted before it are outdated."""
        if self.history.push(label, before, self.text()):
            self._notes_shown_from = self._note_serial

    def cancel_drag(self) -> None:
        """Abandon a drag (Esc / right click): the document returns to its state before."""
        if self._drag_label is None:
            return
        before = self._drag_before
        self._drag_label = self._drag_before = None
        if before != self.text():
            self._restore(before)

    def touch(self, track_indices: Iterable[int] | None = None, geometry: bool = False) -> None:
        """Call after mutating the document.

        Re-runs ``fcurve.update()`` (sorting, handle recalculation,
        coefficients) on the given tracks, or all tracks when None, brings
        the scene evaluator up to date, marks the document dirty and bumps
        the revision. ``geometry=True`` says shapes, colours, names or the
        object list changed too (the viewport then rebuilds its GPU geometry;
        otherwise it only re-reads the animation).

        Given tracks, or an empty list (the convention for edits to objects,
        paths or the track list): the evaluator re-packs just those curves
        and re-reads static values, after checking itself that nothing else
        changed (else it rebuilds). None or ``geometry=True``: the evaluator
        is rebuilt.
        """
        tracks = self.doc.tracks
        indices = range(len(tracks)) if track_indices is None else track_indices
        touched = [i for i in indices if 0 <= i < len(tracks)]
        for i in touched:
            track_fcurve(tracks[i]).update()
        if track_indices is None or geometry:
            self.scene.rebuild()
        else:  # keys or static values: the evaluator rebuilds only if it must
            self.scene.sync(touched)
        self.revision += 1
        for i in touched:
            self._curve_changed[track_fcurve(tracks[i])] = self.revision
        if geometry:
            self.geometry_revision = self.revision
        self.dirty = True

    def curve_revision(self, fc: Any) -> int:
        """The revision at which the curve ``fc`` last changed (0: not since it was made).

        Caches of a curve's arrays made at a revision >= this are still right: a drag
        edits one curve per frame, and the hundred others keep theirs. Curves change
        only through :meth:`touch` with their track (or all tracks); an edit of objects,
        paths or the track list (``touch([])``) leaves them as they were.
        """
        return self._curve_changed.get(fc, 0)

    def _restore(self, text: str) -> None:
        """Make the document equal to ``text`` (undo, redo, cancel)."""
        from app.document import loads
        from app.scene import SceneEvaluator

        self.doc = loads(text)
        self.scene = SceneEvaluator(self.doc)
        self.revision += 1
        self.geometry_revision = self.revision
        self._text_cache = (self.revision, text)
        self.dirty = text != self._saved_text
        self._prune_selection()

    def _prune_selection(self) -> None:
        """Drop selected things the restored document no longer has."""
        sel = self.selection
        names = {o.name for o in self.doc.objects}
        sel.objects &= names
        bones = {(o.name, b.name) for o in self.doc.objects for b in o.bones}
        sel.bones &= bones  # an undone "Add bone" takes its bone with it
        n_tracks = len(self.doc.tracks)

        def key_ok(t: int, k: int) -> bool:
            return 0 <= t < n_tracks and 0 <= k < len(track_fcurve(self.doc.tracks[t]).keys)

        sel.keys = {(t, k) for t, k in sel.keys if key_ok(t, k)}
        sel.handles = {(t, k, s) for t, k, s in sel.handles if key_ok(t, k)}
        if sel.active_track is not None and not 0 <= sel.active_track < n_tracks:
            sel.active_track = None
        if sel.active_object not in names:
            sel.active_object = None
        if sel.active_bone is not None and sel.active_bone not in bones:
            sel.active_bone = None

    def undo(self) -> bool:
        if self._drag_label is not None:
            self.cancel_drag()
            return True
        entry = self.history.undo()
        if entry is None:
            return False
        self._restore(entry.before)
        self.notify(f"Undo: {entry.label}")
        return True

    def redo(self) -> bool:
        entry = self.history.redo()
        if entry is None:
            return False
        self._restore(entry.after)
        self.notify(f"Redo: {entry.label}")
        return True

    def jump_history(self, position: int) -> None:
        """Go to a point of the visible history list (0 = before the first edit)."""
        text = self.history.jump(position)
        if text is not None:
            self._restore(text)

    # -- frame and playback ---------------------------------------------------
    def set_frame(self, frame: float) -> None:
        self.frame = float(frame)

    def advance_playback(self, dt: float) -> bool:
        """Advance the frame clock by ``dt`` seconds of wall time while playing.

        Whole frames only, at the document's fps; when the UI is slower than
        the fps, frames are dropped (the clock jumps several frames) so the
        animation keeps its real speed. Returns True when the frame changed.
        """
        if not self.playing:
            self._play_accum = 0.0
            return False
        self._play_accum += max(dt, 0.0) * float(self.doc.fps)
        step = math.floor(self._play_accum)
        if step <= 0:
            return False
        self._play_accum -= step
        start, end = float(self.doc.frame_start), float(self.doc.frame_end)
        frame = math.floor(self.frame) + step
        if frame > end:
            if self.loop and end > start:
                frame = start + (frame - start) % (end - start + 1)
            else:
                frame = end
                self.playing = False
        self.frame = float(frame)
        return True

    def toggle_playback(self) -> None:
        self.playing = not self.playing
        self._play_accum = 0.0
        if self.playing and self.frame >= float(self.doc.frame_end) and not self.loop:
            self.frame = float(self.doc.frame_start)

    @property
    def pose(self) -> Any:
        """The scene evaluated at the current frame (cached per revision and frame)."""
        cache = self._pose_cache
        if cache is None or cache[0] != self.revision or cache[1] != self.frame:
            self._pose_cache = (self.revision, self.frame, self.scene.evaluate(self.frame))
        return self._pose_cache[2]

    # -- helpers shared by panels ----------------------------------------------
    def fcurve(self, track_index: int) -> Any:
        return track_fcurve(self.doc.tracks[track_index])

    def track_index(self, target: str) -> int | None:
        for i, track in enumerate(self.doc.tracks):
            if track.target == target:
                return i
        return None

    def is_visible(self, track_index: int) -> bool:
        return self.channel_visible.get(self.doc.tracks[track_index].target, True)

    def is_locked(self, track_index: int) -> bool:
        return self.channel_locked.get(self.doc.tracks[track_index].target, False)

    def copy_keys(self, keys: Iterable[tuple[int, int]] | None = None) -> int:
        """Put detached copies of keys (default: the selected ones) on the clipboard."""
        refs = sorted(self.selection.keys if keys is None else keys)
        self.clipboard = [
            CopiedKey(t, self.doc.tracks[t].target, copy.deepcopy(self.fcurve(t).keys[k]))
            for t, k in refs
        ]
        return len(self.clipboard)

    def record_rect(self, name: str, x0: float, y0: float, x1: float, y1: float) -> None:
        """Remember where ``name`` was drawn this frame (screen pixels, y down)."""
        self.ui_rects[name] = (float(x0), float(y0), float(x1), float(y1))

    def record_item(self, name: str) -> None:
        """Remember the rectangle of the last ImGui item under ``name``."""
        from imgui_bundle import imgui

        lo, hi = imgui.get_item_rect_min(), imgui.get_item_rect_max()
        self.record_rect(name, lo.x, lo.y, hi.x, hi.y)

    def notify(self, text: str) -> None:
        """A one-line message for the status bar."""
        self._notes.append((self._note_serial, self.clock(), text))
        self._note_serial += 1
        del self._notes[:-MESSAGE_LOG_SIZE]

    @property
    def messages(self) -> list[str]:
        """Messages still worth showing, newest last (the status bar shows the last).

        A message goes after ``STATUS_SECONDS`` or at the next recorded edit, whichever
        comes first; ``message_log`` keeps them all.
        """
        now = self.clock()
        return [text for serial, posted, text in self._notes
                if serial >= self._notes_shown_from and now - posted < STATUS_SECONDS]

    @property
    def message_log(self) -> list[str]:
        """The last ``MESSAGE_LOG_SIZE`` messages, shown or not, newest last."""
        return [text for _, _, text in self._notes]
