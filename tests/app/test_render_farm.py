"""``inbetween render --scheduler``: frame chunks on a Dask LocalCluster of two worker processes.

What is checked is what a user relies on: the frames equal a local render's
byte for byte, ``--resume`` renders only what is missing (and everything again
when the document or the settings changed), and every failure is one line with
exit 2 that keeps the frames already written.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

from app.cli import main
from app.render import farm

distributed = pytest.importorskip("distributed")

DEMO = Path(__file__).resolve().parents[2] / "assets" / "ball.json"
SIZE = "96x54"


@pytest.fixture(scope="module")
def cluster():
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=":0") as running:
        yield running


def _render(*args: str) -> int:
    return main(["render", str(DEMO), "--size", SIZE, *args])


def _pngs(folder: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(folder.glob("frame_*.png")) if p.is_file()}


def test_cluster_frames_equal_a_local_render(cluster, tmp_path):
    local, remote = tmp_path / "local", tmp_path / "farm"
    assert _render("--out", str(local), "--frames", "1-12") == 0
    assert _render("--out", str(remote), "--frames", "1-12", "--chunk", "5",
                   "--scheduler", cluster.scheduler_address) == 0
    assert _pngs(remote) == _pngs(local)
    assert len(_pngs(local)) == 12
    manifest = json.loads((remote / farm.MANIFEST_NAME).read_text())
    assert manifest["frames"] == list(range(1, 13))
    assert manifest["size"] == [96, 54]


def test_resume_renders_only_the_missing_frames(cluster, tmp_path):
    out = tmp_path / "farm"
    assert _render("--out", str(out), "--frames", "1-6",
                   "--scheduler", cluster.scheduler_address) == 0
    (out / "frame_0003.png").unlink()            # lost, so it must be made again
    before = {p.name: p.stat().st_mtime_ns for p in out.glob("frame_*.png")}
    from app.document import dumps, load

    canonical = dumps(load(DEMO))
    rendered = farm.render_on_cluster(cluster.scheduler_address, canonical, DEMO.parent, out,
                                      range(1, 11), (96, 54), (), resume=True)
    assert rendered == 5                          # frames 3, 7, 8, 9, 10
    after = {p.name: p.stat().st_mtime_ns for p in out.glob("frame_*.png")}
    assert {n for n in before if after[n] != before[n]} == set()
    assert sorted(after) == [f"frame_{i:04d}.png" for i in range(1, 11)]


def test_resume_after_a_settings_change_renders_everything(tmp_path):
    from app.document import dumps, load

    out = tmp_path / "frames"
    assert _render("--out", str(out), "--frames", "1-3", "--resume") == 0
    assert json.loads((out / farm.MANIFEST_NAME).read_text())["frames"] == [1, 2, 3]
    doc_text = dumps(load(DEMO))
    same = farm.settings_key(doc_text, (96, 54), ())
    assert farm.frames_to_render(out, [1, 2, 3, 4], same, resume=True) == [4]
    # Another size, other overlays or another document is another picture: nothing is skipped.
    for changed in (farm.settings_key(doc_text, (48, 27), ()),
                    farm.settings_key(doc_text, (96, 54), ("grid",)),
                    farm.settings_key(doc_text.replace('"fps": 24', '"fps": 25'), (96, 54), ())):
        assert changed != same
        assert farm.frames_to_render(out, [1, 2, 3], changed, resume=True) == [1, 2, 3]
    before = (out / "frame_0002.png").read_bytes()
    assert main(["render", str(DEMO), "--size", "48x27", "--out", str(out), "--frames", "1-3",
                 "--resume"]) == 0
    assert (out / "frame_0002.png").read_bytes() != before


def test_unreachable_scheduler_is_one_line(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(farm, "CONNECT_TIMEOUT", 2.0)
    assert _render("--out", str(tmp_path / "f"), "--frames", "1-2",
                   "--scheduler", "tcp://127.0.0.1:9") == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1].startswith("inbetween: error: cannot reach the scheduler at tcp://127.0.0.1:9")


def test_a_chunk_that_fails_twice_keeps_the_other_frames(cluster, tmp_path, capsys):
    out = tmp_path / "farm"
    out.mkdir()
    (out / "frame_0007.png").mkdir()             # no file can be written there
    assert _render("--out", str(out), "--frames", "1-10", "--chunk", "5",
                   "--scheduler", cluster.scheduler_address) == 2
    err = capsys.readouterr().err.strip().splitlines()[-1]
    assert err.startswith("inbetween: error: a chunk failed twice: ")
    assert "frame_0007.png" in err and "--resume" in err
    assert sorted(_pngs(out)) == [f"frame_{i:04d}.png" for i in range(1, 6)]
    manifest = json.loads((out / farm.MANIFEST_NAME).read_text())
    assert manifest["frames"] == [1, 2, 3, 4, 5]
    shutil.rmtree(out / "frame_0007.png")
    assert _render("--out", str(out), "--frames", "1-10", "--resume",
                   "--scheduler", cluster.scheduler_address) == 0
    assert len(_pngs(out)) == 10


def test_a_worker_without_egl_is_one_line(tmp_path, capsys):
    broken = {"__EGL_VENDOR_LIBRARY_FILENAMES": "/nonexistent/egl.json"}
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True,
                                  dashboard_address=":0", env=broken) as no_gl:
        assert _render("--out", str(tmp_path / "f"), "--frames", "1-2",
                       "--scheduler", no_gl.scheduler_address) == 2
    err = capsys.readouterr().err.strip().splitlines()[-1]
    assert err.startswith("inbetween: error: a chunk failed twice: worker has no OpenGL")


@pytest.mark.parametrize("extra, reason", [
    (["--gif", "x.gif"], "--scheduler and --resume render a PNG sequence"),
    (["--chunk", "4"], "--chunk sets the frames per cluster task"),
])
def test_refused_combinations(tmp_path, capsys, extra, reason):
    args = ["--out", str(tmp_path / "f"), *extra]
    if "--gif" in extra:
        args += ["--scheduler", "tcp://127.0.0.1:9"]
    assert _render(*args) == 2
    assert reason in capsys.readouterr().err


def test_chunks_cut_in_order():
    assert farm.chunks([1, 2, 3, 4, 5], 2) == [[1, 2], [3, 4], [5]]
    with pytest.raises(ValueError):
        farm.chunks([1], 0)


def test_a_hostile_manifest_is_ignored_and_never_written_through(tmp_path, capsys):
    from app.document import dumps, load

    out = tmp_path / "frames"
    out.mkdir()
    key = farm.settings_key(dumps(load(DEMO)), (96, 54), ())
    manifest = out / farm.MANIFEST_NAME
    # garbage, a list, frames that are not whole numbers: nothing is skipped
    for text in ("{not json", "[1, 2]", json.dumps({**key, "frames": ["1", True, 2.5]})):
        manifest.write_text(text)
        assert farm.frames_to_render(out, [1, 2], key, resume=True) == [1, 2]
    # a FIFO in its place is not read (the render would hang on a blocking open)
    manifest.unlink()
    import os

    os.mkfifo(manifest)
    assert farm.frames_to_render(out, [1, 2], key, resume=True) == [1, 2]
    manifest.unlink()
    # a planted symlink is refused on write and its target left alone
    victim = tmp_path / "victim.txt"
    victim.write_text("keep me")
    manifest.symlink_to(victim)
    assert _render("--out", str(out), "--frames", "1-2", "--resume") == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"inbetween: error: {manifest}: is a symbolic link; refusing to write "
                   "through it"]
    assert victim.read_text() == "keep me"
    assert not list(out.glob("frame_*.png"))
