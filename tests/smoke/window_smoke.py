"""Smoke test of the real editor window on a virtual X screen (Xvfb).

Opens ``assets/ball.json`` in a real glfw window, presses Space to play, takes
two screenshots of the screen a moment apart (the animation must have moved),
presses Ctrl+Q and checks the editor quit cleanly (exit status 0, window size
remembered in its config file). Not a pytest module: run it directly::

    python tests/smoke/window_smoke.py [--keep DIR]

Needs Xvfb, xdotool and ImageMagick's ``import`` (Debian: ``apt-get install -y
xvfb xdotool imagemagick``); when they are missing and we are root, they are
installed with apt-get. Exit status 0 = passed, 1 = failed, 2 = cannot run.
"""

from __future__ import annotations

import argparse
import json
import os
import random
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from PIL import Image

ROOT = Path(__file__).resolve().parents[2]
TOOLS = {"Xvfb": "xvfb", "xdotool": "xdotool", "import": "imagemagick"}
SCREEN = (1280, 800)


def ensure_tools() -> None:
    missing = [pkg for tool, pkg in TOOLS.items() if shutil.which(tool) is None]
    if not missing:
        return
    if os.geteuid() != 0 or shutil.which("apt-get") is None:
        sys.exit(f"window smoke: missing {', '.join(missing)} (apt-get install -y "
                 f"{' '.join(missing)})")
    print(f"window smoke: installing {' '.join(missing)}", flush=True)
    subprocess.run(["apt-get", "install", "-y", *missing], check=False,
                   stdout=subprocess.DEVNULL)
    if any(shutil.which(tool) is None for tool in TOOLS):
        subprocess.run(["apt-get", "update"], check=False, stdout=subprocess.DEVNULL)
        subprocess.run(["apt-get", "install", "-y", *missing], check=True,
                       stdout=subprocess.DEVNULL)


def wait_for(predicate, timeout: float, what: str):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        value = predicate()
        if value:
            return value
        time.sleep(0.1)
    raise TimeoutError(f"timed out waiting for {what}")


def screenshot(env: dict, path: Path) -> np.ndarray:
    subprocess.run(["import", "-window", "root", str(path)], env=env, check=True)
    return np.asarray(Image.open(path).convert("RGB")).astype(int)


def run(keep: Path | None) -> int:
    ensure_tools()
    work = Path(tempfile.mkdtemp(prefix="inbetween-smoke-"))
    display = f":{random.randint(200, 899)}"
    xvfb = subprocess.Popen(["Xvfb", display, "-screen", "0", f"{SCREEN[0]}x{SCREEN[1]}x24",
                             "-nolisten", "tcp"], stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    env = dict(os.environ, DISPLAY=display, XDG_CONFIG_HOME=str(work / "config"),
               XDG_CACHE_HOME=str(work / "cache"))
    editor = None
    try:
        wait_for(lambda: subprocess.run(["xdotool", "getmouselocation"], env=env,
                                        capture_output=True).returncode == 0, 10, "Xvfb")
        editor = subprocess.Popen(
            [sys.executable, "-c", "import sys; from app.cli import main; sys.exit(main())",
             "edit", str(ROOT / "assets" / "ball.json"), "--size", "1200x760"],
            cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)

        def window_id():
            out = subprocess.run(["xdotool", "search", "--name", "Inbetween"], env=env,
                                 capture_output=True, text=True).stdout.split()
            return out[0] if out else None

        win = wait_for(window_id, 30, "the editor window")
        time.sleep(1.5)  # first frames: fonts, layout
        subprocess.run(["xdotool", "windowfocus", "--sync", win], env=env, check=False)
        subprocess.run(["xdotool", "mousemove", "600", "500"], env=env, check=True)
        subprocess.run(["xdotool", "key", "space"], env=env, check=True)    # play
        time.sleep(0.8)
        first = screenshot(env, work / "playing_1.png")
        time.sleep(0.8)
        second = screenshot(env, work / "playing_2.png")
        subprocess.run(["xdotool", "key", "ctrl+q"], env=env, check=True)  # quit
        status = editor.wait(timeout=30)
        out, err = editor.communicate()
        failures = []
        if status != 0:
            failures.append(f"editor exited with status {status}: {err.strip()[-400:]}")
        # A real UI was drawn: the dark theme plus the document's background colour.
        background = np.round(np.array([0.12, 0.12, 0.14]) * 255)
        doc_bg = np.all(np.abs(first - background) <= 4, axis=2).mean()
        if doc_bg < 0.02:
            failures.append(f"no scene background in the screenshot ({doc_bg:.3f})")
        if first.std() < 10:
            failures.append("the screenshot is nearly uniform")
        changed = np.any(np.abs(first - second) > 30, axis=2).mean()
        if changed < 0.0005:
            failures.append(f"nothing moved while playing ({changed:.5f} of the screen)")
        config = work / "config" / "inbetween" / "editor.json"
        try:
            size = json.loads(config.read_text())["window"]["size"]
            if size != [1200, 760]:
                failures.append(f"window size remembered as {size}")
        except (OSError, ValueError, KeyError) as exc:
            failures.append(f"config not written on quit: {exc}")
        if keep is not None:
            keep.mkdir(parents=True, exist_ok=True)
            for png in work.glob("*.png"):
                shutil.copy(png, keep / png.name)
        if failures:
            print("window smoke: FAILED\n  " + "\n  ".join(failures))
            return 1
        print(f"window smoke: ok (played: {changed:.4f} of the screen changed, quit cleanly)")
        return 0
    except TimeoutError as exc:
        err = ""
        if editor is not None and editor.poll() is not None:
            err = editor.stderr.read()[-600:]
        print(f"window smoke: FAILED: {exc} {err}")
        return 1
    finally:
        if editor is not None and editor.poll() is None:
            editor.kill()
            editor.wait()
        xvfb.terminate()
        xvfb.wait()
        shutil.rmtree(work, ignore_errors=True)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--keep", type=Path, help="copy the screenshots to this folder")
    return run(parser.parse_args().keep)


if __name__ == "__main__":
    sys.exit(main())
