"""The command line against hostile arguments and output folders (issue 8).

One group per defect: outputs never written through a planted symlink or onto a
device, and atomic (a full disk keeps the good frames); frame counts, frame
magnitudes, digit counts and input sizes refused before anything is allocated;
strict JSON from ``pose`` and ``sample``; one-line errors from :func:`app.cli.main`
for the ways Python gives up on hostile input. Cases that could hang or eat
memory if they regressed run in a subprocess with a timeout and an address-space
limit; the others run :func:`app.cli.main` in-process.
"""

from __future__ import annotations

import io
import json
import os
import resource
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from app import cli
from app.commands.sample import frame_list, frame_range
from app.document import dumps, loads, new_document
from app.limits import MAX_FRAMES_PER_COMMAND, MAX_MAGNITUDE
from spline.fcurve import FCurve

ROOT = Path(__file__).resolve().parents[2]
HUGE = "1" + "0" * 5000  # past Python's 4,300-digit int conversion limit
ADDRESS_SPACE = 2 * 1024**3
SECRET = b"do not overwrite me\n"

DOC = {
    "format": "inbetween", "version": 1, "fps": 12, "frame_start": 1, "frame_end": 4,
    "background": [0.1, 0.1, 0.12],
    "objects": [
        {"name": "p", "kind": "rectangle", "width": 2, "height": 1, "scale.x": 10,
         "color": [0.3, 0.6, 0.9]},
        {"name": "ball", "kind": "circle", "parent": "p", "radius": 0.1,
         "color": [0.95, 0.45, 0.3]},
    ],
    "tracks": [{"target": "ball/location.x", "extrapolation": "linear",
                "keys": [{"frame": 1, "value": -0.5, "interpolation": "linear"},
                         {"frame": 4, "value": 0.5, "interpolation": "linear"}]}],
}


def run_cli(capsys, *argv) -> tuple[int, str, str]:
    status = cli.main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return status, out, err


def assert_one_line_error(status: int, err: str, *fragments: str) -> None:
    assert status == 2, err
    assert err.startswith("inbetween: error: ") and err.count("\n") == 1, err
    assert len(err) < 400, err  # a 5000-digit value is quoted shortened
    for fragment in fragments:
        assert fragment in err, err


def strict_json(text: str):
    """``json.loads`` that refuses NaN, Infinity and -Infinity."""
    def refuse(name):
        raise ValueError(f"non-standard JSON constant {name}")

    return json.loads(text, parse_constant=refuse)


def run_limited(argv, stdin=subprocess.DEVNULL, timeout=60, fsize=None):
    """``inbetween ARGV`` in a fresh interpreter under a 2 GiB address-space limit
    (and, with ``fsize``, a file-size limit that makes every larger write fail as on
    a full disk)."""
    def limit():
        resource.setrlimit(resource.RLIMIT_AS, (ADDRESS_SPACE, ADDRESS_SPACE))
        if fsize is not None:
            signal.signal(signal.SIGXFSZ, signal.SIG_IGN)  # EFBIG instead of a kill
            resource.setrlimit(resource.RLIMIT_FSIZE, (fsize, fsize))

    env = dict(os.environ, OPENBLAS_NUM_THREADS="1", MESA_SHADER_CACHE_DISABLE="true")
    start = time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "app.cli", *map(str, argv)], cwd=ROOT,
                          stdin=stdin, capture_output=True, text=True, timeout=timeout,
                          preexec_fn=limit, env=env, check=False)
    return proc, time.perf_counter() - start


@pytest.fixture
def doc_file(tmp_path) -> Path:
    path = tmp_path / "shot.json"
    path.write_text(json.dumps(DOC))
    return path


@pytest.fixture
def gl(gl_ctx):
    """render makes and releases its own context: make the shared one current again."""
    from app.gl.context import make_current

    yield
    make_current(gl_ctx)


# -- 1. outputs: no symlink followed, no device replaced, atomic, "-" is stdout ----------


@pytest.mark.parametrize("planted", ["frame_0002.png", "shot.gif"])
def test_render_refuses_a_planted_symlink_and_leaves_its_target(gl, capsys, doc_file, tmp_path,
                                                                planted):
    secret = tmp_path / "bashrc"
    secret.write_bytes(SECRET)
    out = tmp_path / "out"
    out.mkdir()
    (out / planted).symlink_to(secret)
    status, _, err = run_cli(capsys, "render", doc_file, "--out", out, "--frames", "1-3",
                             "--size", "16x16", "--gif", out / "shot.gif")
    assert_one_line_error(status, err, f"{out / planted}: is a symbolic link")
    assert secret.read_bytes() == SECRET
    assert os.readlink(out / planted) == str(secret)
    assert sorted(p.name for p in out.iterdir()) == [planted]  # refused before any frame


@pytest.mark.parametrize("argv", [
    ["render", "{doc}", "--gif", "/dev/null", "--size", "16x16"],
    ["new", "/dev/null", "--force"],
    ["new", "/dev/null"],
])
def test_a_device_is_never_an_output(gl, capsys, doc_file, argv):
    status, _, err = run_cli(capsys, *(a.format(doc=doc_file) for a in argv))
    assert_one_line_error(status, err, "/dev/null: is not a regular file",
                          "use - for standard output")


def test_new_refuses_a_symlink_even_with_force(capsys, tmp_path):
    secret = tmp_path / "bashrc"
    secret.write_bytes(SECRET)
    link = tmp_path / "shot.json"
    link.symlink_to(secret)
    status, _, err = run_cli(capsys, "new", link, "--force")
    assert_one_line_error(status, err, "is a symbolic link")
    assert secret.read_bytes() == SECRET and link.is_symlink()


def test_gif_and_new_document_to_standard_output(gl, capsysbinary, doc_file, tmp_path,
                                                 monkeypatch):
    from PIL import Image

    monkeypatch.chdir(tmp_path)
    assert cli.main(["render", str(doc_file), "--gif", "-", "--frames", "1-3",
                     "--size", "16x12"]) == 0
    out, err = capsysbinary.readouterr()
    with Image.open(io.BytesIO(out)) as gif:
        assert gif.format == "GIF" and gif.size == (16, 12) and gif.n_frames == 3
    assert b"3/3 frames" in err  # the progress line stays on stderr

    assert cli.main(["new", "-"]) == 0
    out, _ = capsysbinary.readouterr()
    assert out.decode() == dumps(new_document())
    assert not (tmp_path / "-").exists()


@pytest.mark.parametrize("argv, message", [
    (["--out", "-"], "--out -: a PNG sequence is many files"),
    (["--mp4", "-"], "--mp4 -: an MP4 cannot be streamed"),
])
def test_stdout_only_where_one_output_makes_sense(capsys, doc_file, argv, message):
    status, out, err = run_cli(capsys, "render", doc_file, *argv)
    assert_one_line_error(status, err, message)
    assert out == ""


def test_full_disk_during_a_rerender_keeps_the_good_frames(gl, capsys, doc_file, tmp_path):
    out = tmp_path / "out"
    gif = out / "shot.gif"
    assert run_cli(capsys, "render", doc_file, "--out", out, "--frames", "1-3",
                   "--size", "32x18", "--gif", gif)[0] == 0
    good = {p.name: p.read_bytes() for p in out.iterdir()}
    assert len(good) == 4
    # The re-render draws different pixels, and every file it writes is cut off
    # after 64 bytes, as on a disk that fills up: a frame written in place would
    # be left truncated.
    other = tmp_path / "other.json"
    other.write_text(json.dumps({**DOC, "background": [0.9, 0.2, 0.1]}))
    proc, _ = run_limited(["render", other, "--out", out, "--frames", "1-3", "--size", "32x18",
                           "--gif", gif], fsize=64)
    assert_one_line_error(proc.returncode, proc.stderr, "File too large")
    assert {p.name: p.read_bytes() for p in out.iterdir()} == good  # and no temporaries


# -- 2. resource limits -------------------------------------------------------------------


@pytest.mark.parametrize("argv, message", [
    (["sample", "{doc}", "--frames", "1:100000000"], "exceed the limit of 1,000,000"),
    (["sample", "{doc}", "--frames", "0:1:1e-9"], "exceed the limit of 1,000,000"),
    (["sample", "{doc}", "--frames", "0:1e9:5e-324"], "exceed the limit of 1,000,000"),
    (["sample", "{doc}", "--frames", "0:1e308"], "must be within ±1e+09"),
    (["render", "{doc}", "--out", "{tmp}/o", "--frames", "1-100000000"],
     "exceed the limit of 1,000,000"),
    (["render", "{doc}", "--out", "{tmp}/o", "--frames", "0-1" + "0" * 400],
     "frames must be within ±1e+09"),
    (["pose", "{doc}", "--frame", "1e308"], "must be within ±1e+09"),
    (["sample", "{doc}", "--at-file", "/dev/zero"], "--at-file /dev/zero: is not a regular file"),
])
def test_huge_ranges_are_refused_before_allocating(doc_file, tmp_path, argv, message):
    proc, seconds = run_limited([a.format(doc=doc_file, tmp=tmp_path) for a in argv])
    assert_one_line_error(proc.returncode, proc.stderr, message)
    assert proc.stdout == "" and seconds < 20
    assert not (tmp_path / "o").exists()


def test_frames_from_an_endless_standard_input_are_refused(doc_file):
    with open("/dev/zero", "rb") as zero:
        proc, seconds = run_limited(["sample", doc_file, "--at-file", "-"], stdin=zero)
    assert_one_line_error(proc.returncode, proc.stderr, "longer than the limit of")
    assert seconds < 20


def test_the_frame_limit_is_the_shared_one():
    assert len(frame_range(f"1:{MAX_FRAMES_PER_COMMAND}")) == MAX_FRAMES_PER_COMMAND
    with pytest.raises(ValueError, match="exceed the limit"):
        frame_range(f"0:{MAX_FRAMES_PER_COMMAND}")
    assert len(frame_list("7 " * MAX_FRAMES_PER_COMMAND, "--at")) == MAX_FRAMES_PER_COMMAND
    with pytest.raises(ValueError, match="more than the limit of 1,000,000"):
        frame_list("7 " * (MAX_FRAMES_PER_COMMAND + 1), "--at")


@pytest.mark.parametrize("argv, message", [
    (["pose", "{doc}", "--frame", HUGE], "argument --frame: must be within ±1e+09"),
    (["sample", "{doc}", "--at", f"1,{HUGE}"], "--at: must be within ±1e+09"),
    (["sample", "{doc}", "--frames", f"1:{HUGE}"], "--frames STOP: must be within ±1e+09"),
    (["sample", "{doc}", "--frames", f"1:2:0.{HUGE[::-1]}"],  # underflows to 0
     "step must be a finite number > 0"),
    (["render", "{doc}", "--out", "o", "--frames", f"1-{HUGE}"], "argument --frames"),
    (["render", "{doc}", "--out", "o", "--size", f"{HUGE}x10"], "argument --size"),
    (["import", "x.glb", "-o", "y.json", "--animation", HUGE], "more than 64 digits"),
])
def test_5000_digit_numbers_are_one_line(capsys, doc_file, argv, message):
    status, out, err = run_cli(capsys, *(a.format(doc=doc_file) for a in argv))
    assert_one_line_error(status, err, message)
    assert out == ""


def test_frames_up_to_the_magnitude_limit_are_accepted(capsys, doc_file):
    status, out, _ = run_cli(capsys, "pose", doc_file, "--frame", f"{-MAX_MAGNITUDE:.0f}")
    assert status == 0
    # linear extrapolation: x = -0.5 + (frame - 1) / 3, times the parent's scale of 10
    expected = 10 * (-0.5 + (-MAX_MAGNITUDE - 1) / 3)
    assert strict_json(out)["objects"]["ball"]["location"][0] == pytest.approx(expected, rel=1e-6)
    status, _, err = run_cli(capsys, "pose", doc_file, "--frame", "1000000000.5")
    assert_one_line_error(status, err, "must be within ±1e+09")


# -- 3. strict JSON: a non-finite result is refused, never printed -------------------------


def test_pose_refuses_a_pose_that_overflows(capsys, doc_file, monkeypatch):
    import app.document

    doc = loads(json.dumps(DOC))
    doc.objects[0].props["scale.y"] = 10.0
    doc.objects[1].props["location.y"] = 1e308  # times the parent's scale: infinite
    monkeypatch.setattr(app.document, "load", lambda path: doc)
    status, out, err = run_cli(capsys, "pose", doc_file, "--frame", "2")
    assert_one_line_error(status, err, f"{doc_file}: frame 2.0: objects.ball.",
                          "non-finite")
    assert out == ""


def test_sample_refuses_a_track_that_overflows(capsys, doc_file, monkeypatch):
    import app.document

    doc = loads(json.dumps(DOC))
    with np.errstate(over="ignore"):  # the float32 engine rounds 1e300 to infinity
        doc.tracks[0].fcurve = FCurve.from_dict({
            "extrapolation": "linear",
            "keys": [{"frame": 1, "value": 0, "interpolation": "linear"},
                     {"frame": 2, "value": 1e300, "interpolation": "linear"}]})
    monkeypatch.setattr(app.document, "load", lambda path: doc)
    status, out, err = run_cli(capsys, "sample", doc_file, "--at", "1.5,5", "--format", "csv")
    assert_one_line_error(status, err, "track 'ball/location.x' at frame", "non-finite")
    assert out == ""


@pytest.mark.parametrize("frame", [-MAX_MAGNITUDE, 0.5, MAX_MAGNITUDE])
def test_pose_and_sample_print_strict_json(capsys, doc_file, frame):
    status, out, _ = run_cli(capsys, "pose", doc_file, "--frame", repr(frame), "--vertices")
    assert status == 0
    values = strict_json(out)["objects"]["ball"]["matrix"]
    assert np.isfinite(values).all()
    status, out, _ = run_cli(capsys, "sample", doc_file, "--at", repr(frame), "--with-handles")
    assert status == 0
    [[f, x]] = strict_json(out)["tracks"]["ball/location.x"]["samples"]
    assert f == frame and x == pytest.approx(-0.5 + (frame - 1) / 3, rel=1e-6, abs=1e-6)


# -- 4. the shell: one line for the ways Python gives up, tracebacks for bugs ---------------


def _raising(exc):
    def run(args):
        raise exc
    return run


@pytest.mark.parametrize("exc, message", [
    (RecursionError("maximum recursion depth exceeded"), "x.json: nested too deeply"),
    (MemoryError(), "x.json: out of memory"),
    (OverflowError("int too large to convert to float"), "x.json: a number is too large"),
    (ValueError("Exceeds the limit (4300 digits) for integer string conversion"),
     "x.json: an integer has more than 4,300 digits"),
])
def test_python_giving_up_is_one_line(capsys, monkeypatch, exc, message):
    from app.commands import validate

    monkeypatch.setattr(validate, "run", _raising(exc))
    assert_one_line_error(*run_cli(capsys, "validate", "x.json")[::2], message)


def test_refusals_of_the_safety_policy_are_one_line(capsys, monkeypatch):
    from app.atomic import UnsafeDestinationError
    from app.commands import validate
    from app.limits import LimitError
    from app.safe_io import UnsafePathError

    for exc, message in ((LimitError("frames: too many"), "error: frames: too many"),
                         (UnsafePathError("is not a regular file"),
                          "error: x.json: is not a regular file"),
                         (UnsafeDestinationError("o.png: is a symbolic link"),
                          "error: o.png: is a symbolic link")):
        monkeypatch.setattr(validate, "run", _raising(exc))
        assert_one_line_error(*run_cli(capsys, "validate", "x.json")[::2], message)


@pytest.mark.parametrize("exc", [TypeError("a bug"), ValueError("a bug")])
def test_a_genuine_bug_keeps_its_traceback(monkeypatch, exc):
    from app.commands import validate

    monkeypatch.setattr(validate, "run", _raising(exc))
    with pytest.raises(type(exc), match="a bug"):
        cli.main(["validate", "x.json"])


def test_numpy_warnings_do_not_break_the_one_line_rule():
    # In a fresh interpreter: pytest records warnings instead of printing them.
    code = (
        "import sys, warnings\n"
        "import numpy as np\n"
        "from app import cli\n"
        "from app.commands import validate\n"
        "def run(args):\n"
        "    np.array([1e308]) * 10\n"  # overflow: numpy warns on stderr
        "    return cli.error('the only line')\n"
        "validate.run = run\n"
        "status = cli.main(['validate', 'x.json'])\n"
        "with warnings.catch_warnings(record=True) as caught:\n"
        "    warnings.simplefilter('always')\n"
        "    np.array([1e308]) * 10\n"  # main's filter is gone once it returns
        "sys.exit(status + 10 * len(caught))\n"
    )
    proc = subprocess.run([sys.executable, "-W", "default", "-c", code], cwd=ROOT,
                          capture_output=True, text=True, check=False)
    assert proc.returncode == 12, proc.stderr
    assert proc.stderr == "inbetween: error: the only line\n"


def test_usage_errors_are_one_line(capsys, doc_file):
    status, _, err = run_cli(capsys, "render", doc_file, "--size", "big")
    assert_one_line_error(status, err, "argument --size: expected WxH",
                          "(see 'inbetween render --help')")


def test_cli_does_not_import_numpy_to_start():
    code = "import sys, app.cli; print('numpy' in sys.modules)"
    proc = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True,
                          text=True, check=True)
    assert proc.stdout == "False\n"
