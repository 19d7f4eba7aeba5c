"""Textures named by hostile documents: nothing outside the document's folder is
read, no image costs gigabytes, a broken image is refused, and the renderer and
the glTF exporter say the same thing about each (issue 8).

Every image is made at test time in ``tmp_path``: the document lives in
``tmp_path/doc/`` and ``tmp_path/secret.png`` beside that folder is a private
file whose bytes (and whose pixels) must never reach a ``.glb``.
"""

from __future__ import annotations

import io
import json
import os
import struct
import time
import warnings
import zlib
from pathlib import Path

import numpy as np
import pytest
from PIL import Image, PngImagePlugin

from app import cli
from app.images import TextureError, decode_image, encode_png, load_texture
from app.limits import MAX_BONES, MAX_IMAGE_SIDE, MAX_TEXTURE_PIXELS

SECRET_TOKEN = b"private-token-0f3c9a"
SECRET_PIXEL = (7, 250, 13, 255)  # a colour nothing else in these tests uses


# -- files ---------------------------------------------------------------------------


def png_chunk(kind: bytes, data: bytes) -> bytes:
    return (struct.pack(">I", len(data)) + kind + data
            + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF))


def bomb_png(width: int, height: int) -> bytes:
    """A one-colour 1-bit greyscale PNG of ``width`` x ``height``, compressed row by
    row so that the test never holds the decoded image: a few hundred KB that
    decode to width·height RGBA pixels."""
    row = b"\0" + b"\0" * ((width + 7) // 8)  # filter byte, then all-black pixels
    packer = zlib.compressobj(9)
    data = b"".join(packer.compress(row) for _ in range(height)) + packer.flush()
    header = struct.pack(">IIBBBBB", width, height, 1, 0, 0, 0, 0)
    return (b"\x89PNG\r\n\x1a\n" + png_chunk(b"IHDR", header) + png_chunk(b"IDAT", data)
            + png_chunk(b"IEND", b""))


def bomb_bmp(width: int, height: int) -> bytes:
    """A BMP header that claims ``width`` x ``height`` pixels at 1 bit and holds none:
    not a PNG, so only Pillow's header parsing and our check stand in the way."""
    row = ((width + 31) // 32) * 4
    info = struct.pack("<IiiHHIIiiII", 40, width, height, 1, 1, 0, row * height, 2835, 2835,
                       2, 0)
    palette = b"\0\0\0\0\xff\xff\xff\0"
    offset = 14 + len(info) + len(palette)
    return b"BM" + struct.pack("<IHHI", offset + row * height, 0, 0, offset) + info + palette


def noise_png(path: Path, size=(64, 64), seed=1, text: bytes | None = None) -> np.ndarray:
    """A PNG of random RGBA pixels (incompressible, so a cut lands inside the data);
    ``text`` goes into a tEXt chunk as well. Returns the pixels."""
    pixels = np.random.default_rng(seed).integers(0, 256, (*size[::-1], 4), dtype=np.uint8)
    pixels[..., 3] = 255
    info = PngImagePlugin.PngInfo()
    if text is not None:
        info.add_text("comment", text.decode())
    Image.fromarray(pixels).save(path, pnginfo=info)
    return pixels


def card(texture: str) -> dict:
    return {"name": "card", "kind": "mesh", "color": [1, 1, 1],
            "vertices": [[-4, -4], [4, -4], [4, 4], [-4, 4]],
            "triangles": [[0, 1, 2], [0, 2, 3]], "uvs": [[0, 0], [1, 0], [1, 1], [0, 1]],
            "texture": texture}


def write_doc(folder: Path, texture: str) -> Path:
    folder.mkdir(exist_ok=True)
    path = folder / "shot.json"
    path.write_text(json.dumps({"format": "inbetween", "version": 1, "fps": 24,
                                "frame_start": 1, "frame_end": 2, "background": [0, 0, 0],
                                "camera": {"center": [0, 0], "height": 10},
                                "objects": [card(texture)]}))
    return path


@pytest.fixture
def secret(tmp_path) -> Path:
    """A private image beside the document folder, with a token in its metadata."""
    path = tmp_path / "secret.png"
    Image.new("RGBA", (8, 8), SECRET_PIXEL).save(
        path, pnginfo=_text_info(SECRET_TOKEN))
    assert SECRET_TOKEN in path.read_bytes()
    return path


def _text_info(text: bytes) -> PngImagePlugin.PngInfo:
    info = PngImagePlugin.PngInfo()
    info.add_text("comment", text.decode())
    return info


def run(capsys, *argv) -> tuple[int, str, str]:
    status = cli.main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return status, out, err


def one_line_error(status: int, err: str) -> str:
    assert status == 2, err
    assert err.startswith("inbetween: error: ") and err.count("\n") == 1, err
    return err


def export_error(capsys, doc: Path, out: Path) -> str:
    err = one_line_error(*run(capsys, "export", doc, "--gltf", out)[::2])
    assert not out.exists() or SECRET_TOKEN not in out.read_bytes()
    return err


def render_error(capsys, doc: Path, out: Path) -> str:
    return one_line_error(*run(capsys, "render", doc, "--out", out, "--frames", "1",
                               "--size", "32x18")[::2])


def glb_images(path: Path) -> list[bytes]:
    """The encoded images embedded in a .glb (read with the format's own layout)."""
    data = path.read_bytes()
    json_len = struct.unpack_from("<I", data, 12)[0]
    gltf = json.loads(data[20:20 + json_len])
    blob = data[20 + json_len + 8:]
    images = []
    for image in gltf.get("images", []):
        view = gltf["bufferViews"][image["bufferView"]]
        start = view.get("byteOffset", 0)
        images.append(blob[start:start + view["byteLength"]])
    return images


# -- 1. nothing outside the document's folder ----------------------------------------------


@pytest.mark.parametrize("how", ["symlink", "dotdot", "absolute"])
def test_a_texture_outside_the_folder_never_reaches_the_glb(capsys, tmp_path, secret, how):
    folder = tmp_path / "doc"
    folder.mkdir()
    if how == "symlink":
        os.symlink(secret, folder / "innocent.png")  # planted inside, pointing out
        name = "innocent.png"
    else:
        name = "../secret.png" if how == "dotdot" else str(secret)
    doc = write_doc(folder, name)
    glb = tmp_path / "out.glb"
    err = export_error(capsys, doc, glb)
    assert "object 'card'" in err and f"texture {name!r} refused" in err
    assert ("absolute path" if how == "absolute" else "leads outside the folder") in err
    assert not glb.exists()
    # A glb is never written, and no file anywhere under tmp_path but the secret
    # itself holds its bytes.
    for path in tmp_path.rglob("*"):
        if path.is_file() and not path.is_symlink() and path != secret:
            assert SECRET_TOKEN not in path.read_bytes(), path


@pytest.mark.parametrize("how", ["symlink", "dotdot", "absolute"])
def test_the_renderer_refuses_the_same_names_with_the_same_reason(capsys, tmp_path, secret, how):
    folder = tmp_path / "doc"
    folder.mkdir()
    if how == "symlink":
        os.symlink(secret, folder / "innocent.png")
        name = "innocent.png"
    else:
        name = "../secret.png" if how == "dotdot" else str(secret)
    doc = write_doc(folder, name)
    rendered = render_error(capsys, doc, tmp_path / "frames")
    exported = export_error(capsys, doc, tmp_path / "out.glb")
    assert rendered == exported
    assert not any((tmp_path / "frames").glob("*.png"))


def test_a_symlink_within_the_folder_is_followed(capsys, tmp_path):
    folder = tmp_path / "doc"
    (folder / "textures").mkdir(parents=True)
    pixels = noise_png(folder / "textures" / "real.png", (4, 4))
    os.symlink(folder / "textures" / "real.png", folder / "alias.png")
    doc = write_doc(folder, "alias.png")
    status, _, err = run(capsys, "export", doc, "--gltf", tmp_path / "out.glb")
    assert status == 0, err
    [image] = glb_images(tmp_path / "out.glb")
    np.testing.assert_array_equal(np.asarray(Image.open(io.BytesIO(image)).convert("RGBA")),
                                  pixels)


def test_the_exported_png_is_a_re_encoding_of_the_decoded_pixels(capsys, tmp_path):
    folder = tmp_path / "doc"
    folder.mkdir()
    # A palette image with metadata: the bytes on disk and the bytes in the glb must
    # differ (nothing copied), the pixels must not.
    source = Image.new("P", (5, 3))
    source.putpalette([0, 0, 0, 255, 0, 0, 0, 255, 0] + [0] * (256 * 3 - 9))
    source.putdata([0, 1, 2, 1, 0] * 3)
    source.save(folder / "pal.png", pnginfo=_text_info(SECRET_TOKEN))
    doc = write_doc(folder, "pal.png")
    assert run(capsys, "export", doc, "--gltf", tmp_path / "out.glb")[0] == 0
    [image] = glb_images(tmp_path / "out.glb")
    assert image != (folder / "pal.png").read_bytes()
    assert SECRET_TOKEN not in (tmp_path / "out.glb").read_bytes()
    decoded = Image.open(io.BytesIO(image))
    assert decoded.format == "PNG" and decoded.mode == "RGBA"
    want = np.asarray(Image.open(folder / "pal.png").convert("RGBA"))
    np.testing.assert_array_equal(np.asarray(decoded), want)
    assert tuple(want[0, 1]) == (255, 0, 0, 255)  # the palette really was applied


def test_a_jpeg_is_embedded_as_png_of_its_decoded_pixels(tmp_path):
    Image.new("RGB", (6, 4), (200, 40, 90)).save(tmp_path / "photo.jpg", quality=95)
    path, rgba = load_texture("photo.jpg", tmp_path, "card")
    assert path == (tmp_path / "photo.jpg").resolve()
    again = np.asarray(Image.open(io.BytesIO(encode_png(rgba))))
    np.testing.assert_array_equal(again, rgba)
    np.testing.assert_array_equal(rgba, np.asarray(Image.open(tmp_path / "photo.jpg")
                                                   .convert("RGBA")))


def test_a_fifo_as_a_texture_does_not_hang(tmp_path):
    os.mkfifo(tmp_path / "pipe.png")  # nobody ever writes to it
    start = time.perf_counter()
    with pytest.raises(TextureError, match="'pipe.png': .*pipe.png is not a regular file"):
        load_texture("pipe.png", tmp_path, "card")
    assert time.perf_counter() - start < 2


def test_a_missing_texture_says_where_it_was_looked_for(tmp_path):
    with pytest.raises(TextureError, match=r"texture 'nowhere\.png' not found \(looked in "):
        load_texture("nowhere.png", tmp_path, "card")


# -- 2. decompression bombs -----------------------------------------------------------------


def test_a_png_bomb_is_refused_from_its_header_in_both_commands(capsys, tmp_path):
    folder = tmp_path / "doc"
    folder.mkdir()
    (folder / "bomb.png").write_bytes(bomb_png(30000, 30000))  # 3.6 GB of RGBA
    assert (folder / "bomb.png").stat().st_size < 200_000
    doc = write_doc(folder, "bomb.png")
    for command in (export_error, render_error):
        start = time.perf_counter()
        err = command(capsys, doc, tmp_path / ("out.glb" if command is export_error else "f"))
        assert time.perf_counter() - start < 2, command
        assert (f"object 'card': texture 'bomb.png': 30000x30000 pixels: a side exceeds the "
                f"limit of {MAX_IMAGE_SIDE:,}") in err


@pytest.mark.parametrize("make, size", [(bomb_png, (9000, 9000)), (bomb_bmp, (9000, 9000)),
                                        (bomb_bmp, (16000, 16000))])
def test_too_many_pixels_are_refused_whatever_pillow_is_set_to(tmp_path, monkeypatch, make,
                                                               size):
    # Our limit does not lean on Pillow's global one, nor on the caller's warning filters.
    monkeypatch.setattr(Image, "MAX_IMAGE_PIXELS", None)
    warnings.simplefilter("ignore")
    (tmp_path / "big").write_bytes(make(*size))
    start = time.perf_counter()
    with pytest.raises(TextureError) as caught:
        decode_image(tmp_path / "big", "object 'card': texture 'big'")
    assert time.perf_counter() - start < 2
    assert str(caught.value) == (f"object 'card': texture 'big': {size[0]}x{size[1]} pixels "
                                 f"exceed the limit of {MAX_TEXTURE_PIXELS:,}")


def test_pillows_own_bomb_check_is_an_error_not_a_warning(tmp_path, monkeypatch):
    # With Pillow's limit below ours, its warning (between 1x and 2x its limit) must
    # stop the decode rather than be printed and ignored.
    monkeypatch.setattr(Image, "MAX_IMAGE_PIXELS", 1000)
    warnings.simplefilter("ignore")
    (tmp_path / "bmp").write_bytes(bomb_bmp(40, 40))  # 1,600 pixels: a warning only
    with pytest.raises(TextureError, match="more pixels than the limit"):
        decode_image(tmp_path / "bmp", "t")


def test_an_image_at_the_limits_decodes(tmp_path):
    (tmp_path / "wide.png").write_bytes(bomb_png(MAX_IMAGE_SIDE, 2))
    rgba = decode_image(tmp_path / "wide.png", "t")
    assert rgba.shape == (2, MAX_IMAGE_SIDE, 4) and rgba.dtype == np.uint8
    assert (rgba[..., :3] == 0).all() and (rgba[..., 3] == 255).all()


# -- 3. broken images -----------------------------------------------------------------------


def test_a_truncated_png_is_refused_by_render_and_export_alike(capsys, tmp_path):
    folder = tmp_path / "doc"
    folder.mkdir()
    noise_png(folder / "whole.png")
    data = (folder / "whole.png").read_bytes()
    (folder / "cut.png").write_bytes(data[: len(data) // 2])  # the IDAT is cut in half
    doc = write_doc(folder, "cut.png")
    exported = export_error(capsys, doc, tmp_path / "out.glb")
    rendered = render_error(capsys, doc, tmp_path / "frames")
    assert exported == rendered
    assert "object 'card': texture 'cut.png': broken image: " in exported
    assert not (tmp_path / "out.glb").exists()


@pytest.mark.parametrize("content", [b"", b"not an image at all",
                                     b"\x89PNG\r\n\x1a\n" + b"\0" * 40])
def test_garbage_is_refused_in_one_line(tmp_path, content):
    (tmp_path / "bad.png").write_bytes(content)
    with pytest.raises(TextureError) as caught:
        load_texture("bad.png", tmp_path, "card")
    message = str(caught.value)
    assert message.startswith("object 'card': texture 'bad.png': ") and "\n" not in message


# -- 4. the renderer's use of the decoder ---------------------------------------------------


@pytest.fixture
def gl(gl_ctx):
    from app.gl.context import make_current

    make_current(gl_ctx)
    return gl_ctx


def test_the_renderer_draws_the_decoded_pixels(gl, tmp_path):
    from test_renderer import document, render

    Image.new("RGBA", (4, 4), (30, 160, 220, 255)).save(tmp_path / "flat.png")
    image = render(gl, document([card("flat.png")]), 1, (90, 90), base_dir=tmp_path, samples=1)
    assert tuple(image[45, 45]) == (30, 160, 220)


def test_a_renderer_texture_error_is_a_render_error(gl, tmp_path):
    from test_renderer import document, render

    from app.render import RenderError

    (tmp_path / "bomb.png").write_bytes(bomb_png(9000, 9000))
    with pytest.raises(RenderError, match="'bomb.png': 9000x9000 pixels exceed the limit"):
        render(gl, document([card("bomb.png")]), base_dir=tmp_path)


# -- 5. skinned meshes: the shader holds every armature validation accepts -----------------


def _rig(n_bones: int) -> dict:
    bones = [{"name": f"b{i}", "parent": f"b{i - 1}" if i else None,
              "head": [0.0, 0.0] if i == 0 else [0.01, 0.0], "length": 0.01}
             for i in range(n_bones)]
    last = n_bones - 1
    skin = {"armature": "rig", "joints": [[last, 0, 0, 0]] * 4,
            "weights": [[1.0, 0.0, 0.0, 0.0]] * 4}
    return {"objects": [
        {"name": "rig", "kind": "armature", "bones": bones},
        {"name": "skin", "kind": "mesh", "color": [1, 1, 1],
         "vertices": [[-4, -4], [4, -4], [4, 4], [-4, 4]],
         "triangles": [[0, 1, 2], [0, 2, 3]], "skin": skin},
    ], "tracks": [{"target": f"rig/b{last}/location.x",
                   "keys": [{"frame": 1, "value": 3.0}]}]}


def test_an_armature_of_the_most_bones_validation_allows_renders(gl):
    from test_renderer import document, render

    rig = _rig(MAX_BONES)
    doc = document(rig["objects"], tracks=rig["tracks"])
    image = render(gl, doc, 1, (180, 180), samples=1)
    # Only the last bone moves (3 to the right), so the square [-4, 4] is drawn over
    # [-1, 7]: 18 pixels a unit, centre at pixel 90. Reading any other bone's matrix
    # (a shader array too short) would leave it where it was.
    assert tuple(image[90, 60]) == (0, 0, 0)        # x = -1.67, uncovered once moved
    assert tuple(image[90, 80]) == (255, 255, 255)  # x = -0.56
    assert tuple(image[90, 170]) == (255, 255, 255)  # x = 4.44, covered once moved


def test_more_bones_than_the_shader_holds_is_a_clear_render_error(gl):
    from test_renderer import document, render

    from app.document import Bone
    from app.render import RenderError

    rig = _rig(MAX_BONES)
    doc = document(rig["objects"], tracks=rig["tracks"])
    armature = doc.object("rig")
    # Past validation, as a document built in code can be.
    armature.bones.append(Bone(name="extra", parent=f"b{MAX_BONES - 1}", length=0.01))
    with pytest.raises(RenderError, match=rf"'skin'.*{MAX_BONES + 1} bones, more than the "
                                          rf"limit of {MAX_BONES}"):
        render(gl, doc, samples=1)
