"""A Lottie animation packed as a dotLottie (``.lottie``) archive.

A dotLottie file is a zip archive holding ``manifest.json`` (what animations
it carries and how to play them), the animation JSON as
``animations/NAME.json`` and its images as files under ``images/`` (the
animation's image assets then point at them with ``u: "/images/"``,
``p: FILE``, ``e: 0`` instead of embedding data URLs). The players that read
it (dotlottie-web, dotlottie-android / -ios, LottieFiles) unpack it and play
the animation JSON as any Lottie player would.

The archive is built in memory with fixed entry dates (the same document
gives the same bytes) and written atomically through :mod:`app.atomic`.
"""

from __future__ import annotations

import base64
import io
import json
import re
import zipfile
from pathlib import Path

#: dotLottie manifest version written (the layout with ``animations/`` and ``images/``).
MANIFEST_VERSION = "1.0"
GENERATOR = "Inbetween"
IMAGE_FOLDER = "images"
PNG_DATA_URL = "data:image/png;base64,"
# Zip entry date: a fixed one keeps the archive reproducible (zip dates start in 1980).
ENTRY_DATE = (1980, 1, 1, 0, 0, 0)


def animation_id(out) -> str:
    """The animation's id from the output file name: letters, digits, ``_`` and ``-``."""
    stem = re.sub(r"[^A-Za-z0-9_-]+", "_", Path(out).stem).strip("_")
    return stem or "animation"


def unembedded(animation: dict) -> tuple[dict, dict[str, bytes]]:
    """The animation with every embedded PNG asset moved out: (animation, {file: bytes}).

    The input is not changed; assets that are not embedded PNGs stay as they are.
    """
    out = dict(animation)
    files: dict[str, bytes] = {}
    assets = []
    for asset in animation.get("assets", []):
        data = asset.get("p", "")
        if asset.get("e") == 1 and isinstance(data, str) and data.startswith(PNG_DATA_URL):
            name = f"{asset['id']}.png"
            files[name] = base64.b64decode(data[len(PNG_DATA_URL):])
            asset = {**asset, "u": f"/{IMAGE_FOLDER}/", "p": name, "e": 0}
        assets.append(asset)
    out["assets"] = assets
    return out, files


def manifest(ident: str) -> dict:
    return {"version": MANIFEST_VERSION, "revision": 1, "generator": GENERATOR,
            "author": "", "animations": [{"id": ident, "speed": 1, "direction": 1}],
            "activeAnimationId": ident}


def dotlottie_bytes(animation: dict, ident: str) -> bytes:
    """The ``.lottie`` archive of ``animation`` (raises ``ValueError`` on a non-finite number)."""
    moved, images = unembedded(animation)
    entries = [("manifest.json", json.dumps(manifest(ident), indent=2).encode("utf-8")),
               (f"animations/{ident}.json",
                json.dumps(moved, separators=(",", ":"), allow_nan=False).encode("utf-8"))]
    entries += [(f"{IMAGE_FOLDER}/{name}", data) for name, data in images.items()]
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w") as archive:
        for name, data in entries:
            info = zipfile.ZipInfo(name, date_time=ENTRY_DATE)
            # PNGs are compressed already: stored, the JSON deflated.
            info.compress_type = (zipfile.ZIP_STORED if name.endswith(".png")
                                  else zipfile.ZIP_DEFLATED)
            info.external_attr = 0o644 << 16
            archive.writestr(info, data)
    return buffer.getvalue()


def write_dotlottie(animation: dict, out) -> None:
    """Write ``animation`` to ``out`` (a ``.lottie`` path) atomically."""
    from app.atomic import atomic_write_bytes

    atomic_write_bytes(out, dotlottie_bytes(animation, animation_id(out)))
