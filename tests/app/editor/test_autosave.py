"""Autosave to a recovery file and recovery after a crash (including kill -9)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
from pathlib import Path

from app.editor import edits
from app.editor.autosave import Autosave, recovery_path
from app.editor.state import EditorState


def test_recovery_file_names(tmp_path):
    assert recovery_path(tmp_path / "shot.json") == tmp_path / "shot.recovery.json"
    assert recovery_path(None, tmp_path) == tmp_path / "untitled.recovery.json"


def test_autosave_writes_only_when_dirty_and_due(scene_file, scene_doc):
    state = EditorState(scene_doc, scene_file)
    auto = Autosave(state, interval=1.0)
    assert not auto.tick(5.0)                       # clean: nothing to protect
    edits.insert_key(state, "box/rotation", frame=3, value=20.0)
    assert not auto.tick(0.6)
    assert auto.tick(0.6)                           # 1.2 s of dirty time
    assert auto.path.read_text() == state.text()
    assert not auto.tick(5.0)                       # unchanged since: no rewrite
    # No temporary files are left beside the document.
    assert sorted(p.name for p in scene_file.parent.iterdir()) == \
        ["scene.json", "scene.recovery.json"]


def test_untitled_documents_autosave_to_the_cache(tmp_path, scene_doc):
    state = EditorState(scene_doc, None)
    auto = Autosave(state, interval=0.5, cache_directory=tmp_path / "cache")
    edits.rename_object(state, "box", "crate")
    assert auto.tick(1.0)
    assert "crate" in (tmp_path / "cache" / "untitled.recovery.json").read_text()


def test_a_recovery_file_older_than_the_document_is_not_offered(scene_file, scene_doc):
    state = EditorState(scene_doc, scene_file)
    auto = Autosave(state, interval=1.0)
    rec = auto.path
    rec.write_text(state.text())
    doc_time = scene_file.stat().st_mtime
    os.utime(rec, (doc_time - 100, doc_time - 100))
    assert auto.pending_recovery() is None
    os.utime(rec, (doc_time + 100, doc_time + 100))
    assert auto.pending_recovery() == rec


def test_saving_deletes_the_recovery_file(open_editor, scene_file):
    ui = open_editor(scene_file, autosave_seconds=0.05)
    ui.click("outliner:object:box")
    ui.click("properties:key:box/rotation")
    ui.frames(4)
    rec = scene_file.with_name("scene.recovery.json")
    assert rec.exists()
    ui.key("s", mods=("ctrl",))
    assert not rec.exists()


def test_declining_recovery_deletes_it(open_editor, scene_file):
    rec = scene_file.with_name("scene.recovery.json")
    rec.write_text(scene_file.read_text().replace('"box"', '"crate"'))
    ui = open_editor(scene_file)
    assert ui.app.dialogs.current.title == "Recover unsaved work"
    ui.click("button:Discard")
    assert not rec.exists()
    assert "box" in [o.name for o in ui.state.doc.objects]


EDIT_SCRIPT = """
import os
import sys
from pathlib import Path
from app.editor import edits

# Three edits: one through the UI, two through the same edits the panels use.
ui.click("outliner:object:box")
ui.click("properties:key:box/rotation")
edits.insert_key(state, "box/rotation", frame=10, value=90.0)
edits.rename_object(state, "dot", "pebble")
writes = app.autosave.writes
while app.autosave.writes == writes:
    ui.frames(1)
Path(os.environ["EXPECTED_TEXT"]).write_text(state.text())
print("AUTOSAVED", flush=True)
sys.stdin.readline()        # hang here until killed
"""


def test_sigkill_after_an_autosave_recovers_every_autosaved_edit(open_editor, scene_file,
                                                                 tmp_path):
    script = tmp_path / "edits.py"
    script.write_text(textwrap.dedent(EDIT_SCRIPT))
    expected_file = tmp_path / "expected.json"
    original = scene_file.read_text()
    env = dict(os.environ, EXPECTED_TEXT=str(expected_file))
    proc = subprocess.Popen(
        [sys.executable, "-c", "import sys; from app.cli import main; sys.exit(main())",
         "edit", str(scene_file), "--headless", "--autosave", "0.05", "--python", str(script)],
        stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env,
        text=True)
    try:
        line = proc.stdout.readline()
        assert line.strip() == "AUTOSAVED", proc.stderr.read() if proc.poll() else line
    finally:
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait()
        proc.stdout.close()
        proc.stderr.close()
        proc.stdin.close()
    assert proc.returncode == -signal.SIGKILL
    assert scene_file.read_text() == original        # the document itself was never saved
    expected = expected_file.read_text()

    ui = open_editor(scene_file)                      # relaunch: recovery is offered
    assert ui.app.dialogs.current.title == "Recover unsaved work"
    ui.click("button:Recover")
    assert ui.state.text() == expected
    names = [o.name for o in ui.state.doc.objects]
    assert "pebble" in names and "dot" not in names
    rot = ui.state.fcurve(ui.state.track_index("box/rotation"))
    assert [(k.frame, k.value) for k in rot.keys] == [(1.0, 0.0), (10.0, 90.0)]
    assert ui.state.dirty and ui.state.title.startswith("*")
    ui.key("s", mods=("ctrl",))
    assert not Path(scene_file.with_name("scene.recovery.json")).exists()
    assert scene_file.read_text() == expected
