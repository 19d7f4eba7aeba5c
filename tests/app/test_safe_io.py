"""Names inside files resolve only inside their folder; reads are regular files of bounded size."""

import os
import threading

import pytest

from app.safe_io import UnsafePathError, read_regular_file, resolve_inside


@pytest.fixture()
def folder(tmp_path):
    (tmp_path / "secret.txt").write_text("secret")
    inside = tmp_path / "shot"
    (inside / "sub").mkdir(parents=True)
    (inside / "sub" / "tex.png").write_bytes(b"png")
    (inside / "out").symlink_to(tmp_path / "secret.txt")
    (inside / "ok").symlink_to(inside / "sub" / "tex.png")
    return inside


def test_relative_names_inside_resolve(folder):
    assert resolve_inside(folder, "sub/tex.png") == (folder / "sub" / "tex.png").resolve()
    assert resolve_inside(folder, "sub/../sub/tex.png").read_bytes() == b"png"
    assert resolve_inside(folder, "ok").read_bytes() == b"png"  # a link that stays inside


@pytest.mark.parametrize("name", [
    "../secret.txt", "sub/../../secret.txt", "/etc/passwd", "/proc/self/environ",
    "C:\\Windows\\win.ini", "\\\\host\\share\\x", "out", "", "a\0b",
])
def test_names_that_lead_out_are_refused(folder, name):
    with pytest.raises(UnsafePathError):
        resolve_inside(folder, name)


def test_reading_a_regular_file_within_the_limit(tmp_path):
    path = tmp_path / "f"
    path.write_bytes(b"12345")
    assert read_regular_file(path, 5) == b"12345"
    with pytest.raises(UnsafePathError, match="more than the limit of 4"):
        read_regular_file(path, 4)


@pytest.mark.parametrize("device", ["/dev/zero", "/dev/urandom", "/proc/self/environ"])
def test_devices_and_proc_files_are_refused(device):
    with pytest.raises(UnsafePathError):
        read_regular_file(device, 1 << 20)


def test_a_fifo_is_refused_without_blocking(tmp_path):
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    result = []
    reader = threading.Thread(target=lambda: result.append(_refusal(fifo)), daemon=True)
    reader.start()
    reader.join(timeout=5)
    assert result == ["is not a regular file"]


def test_a_directory_is_refused(tmp_path):
    with pytest.raises((UnsafePathError, IsADirectoryError)):
        read_regular_file(tmp_path, 100)


def _refusal(path):
    try:
        read_regular_file(path, 100)
    except UnsafePathError as err:
        return str(err)
    return "read"
