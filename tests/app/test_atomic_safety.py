"""The atomic writer's safety rules: no writes through links or onto devices, stdout, leftovers."""

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from app.atomic import (
    UnsafeDestinationError,
    atomic_write_bytes,
    atomic_write_text,
    remove_stale_temporaries,
)

ROOT = Path(__file__).resolve().parents[2]


def test_a_symlink_destination_is_refused_and_its_target_untouched(tmp_path):
    secret = tmp_path / "secret"
    secret.write_bytes(b"keep me")
    link = tmp_path / "out.png"
    link.symlink_to(secret)
    with pytest.raises(UnsafeDestinationError, match="symbolic link"):
        atomic_write_bytes(link, b"new")
    assert secret.read_bytes() == b"keep me" and link.is_symlink()


def test_a_dangling_symlink_is_refused_too(tmp_path):
    link = tmp_path / "out.json"
    link.symlink_to(tmp_path / "does-not-exist-yet")
    with pytest.raises(UnsafeDestinationError):
        atomic_write_text(link, "{}")
    assert not (tmp_path / "does-not-exist-yet").exists()


def test_a_character_device_is_never_replaced(tmp_path):
    before = os.stat("/dev/null")
    with pytest.raises(UnsafeDestinationError, match="not a regular file.*use - for standard"):
        atomic_write_bytes("/dev/null", b"x")
    after = os.stat("/dev/null")
    assert (after.st_ino, after.st_mode) == (before.st_ino, before.st_mode)


def test_a_fifo_or_directory_is_refused(tmp_path):
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    with pytest.raises(UnsafeDestinationError):
        atomic_write_bytes(fifo, b"x")
    with pytest.raises(UnsafeDestinationError):
        atomic_write_bytes(tmp_path, b"x")


def test_dash_means_standard_output(capfdbinary):
    atomic_write_bytes("-", b"to stdout\n")
    assert capfdbinary.readouterr().out == b"to stdout\n"


def test_text_that_cannot_be_encoded_leaves_the_file_intact(tmp_path):
    path = tmp_path / "doc.json"
    path.write_text("old")
    with pytest.raises(UnicodeEncodeError):
        atomic_write_text(path, "name \ud800")
    assert path.read_text() == "old" and os.listdir(tmp_path) == ["doc.json"]


def test_stale_temporaries_of_dead_writers_are_removed_live_ones_kept(tmp_path):
    target = tmp_path / "doc.json"
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    stale = tmp_path / f".doc.json.{dead.pid}-abc123.tmp"
    live = tmp_path / f".doc.json.{os.getppid()}-def456.tmp"
    legacy_old = tmp_path / ".doc.json.k2j3h4g5.tmp"
    legacy_new = tmp_path / ".doc.json.zz99yy88.tmp"
    other = tmp_path / ".other.json.1-abc.tmp"
    for path in (stale, live, legacy_old, legacy_new, other):
        path.write_bytes(b"partial")
    old = time.time() - 3600
    os.utime(legacy_old, (old, old))
    atomic_write_text(target, "{}")
    left = sorted(p.name for p in tmp_path.iterdir())
    assert left == sorted(["doc.json", live.name, legacy_new.name, other.name])
    assert remove_stale_temporaries(target) == 0


def test_a_writer_killed_mid_save_leaves_nothing_after_the_next_save(tmp_path):
    target = tmp_path / "big.json"
    target.write_text("original")
    # The child writes a large file slowly through the atomic writer and is killed
    # with SIGKILL while its temporary file exists.
    script = textwrap.dedent(f"""
        import os, sys
        sys.path.insert(0, {str(ROOT)!r})
        import app.atomic as atomic
        real_fdopen = os.fdopen
        class Slow:
            def __init__(self, f): self.f = f
            def __enter__(self): return self
            def __exit__(self, *a): return self.f.__exit__(*a)
            def write(self, data):
                self.f.write(data[:1000]); self.f.flush()
                print("writing", flush=True)
                import time; time.sleep(60)
            def __getattr__(self, name): return getattr(self.f, name)
        atomic.os.fdopen = lambda fd, mode: Slow(real_fdopen(fd, mode))
        atomic.atomic_write_bytes({str(target)!r}, b"x" * 10_000_000)
    """)
    child = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, text=True)
    assert child.stdout.readline().strip() == "writing"
    leftovers = [p for p in tmp_path.iterdir() if p.name.endswith(".tmp")]
    assert len(leftovers) == 1
    child.send_signal(signal.SIGKILL)
    child.wait()
    assert target.read_text() == "original"
    atomic_write_text(target, "saved again")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["big.json"]
    assert target.read_text() == "saved again"
