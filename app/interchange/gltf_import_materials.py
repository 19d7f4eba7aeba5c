"""glTF materials as a document mesh's look: colour, opacity and a texture file.

* ``baseColorFactor`` (linear) becomes the object's sRGB ``color`` and its alpha the
  ``opacity``;
* ``baseColorTexture`` becomes the mesh's ``texture``: the image (embedded in a buffer
  view, a base64 ``data:`` URI, or a file beside the glTF, resolved only inside the
  glTF's folder) is read with the size limits of :mod:`app.images`, decoded, and
  encoded again as a PNG that the command writes beside the document: only decoded
  pixels ever leave, never the bytes of whatever the file pointed at. Its
  ``TEXCOORD_n`` become the mesh's ``uvs`` with v flipped (glTF puts v = 0 at the
  top of the image, documents at the bottom).

What a mesh cannot hold is a loss: vertex colours, texture transforms, primitives
whose looks differ (a document object has one), a texture when the document goes to
standard output (there is no folder to write it into), and an image that cannot be
used (outside the glTF's folder, missing, broken, over the limits): the mesh is drawn
without it, and nothing of the file it named is read past the check.
"""

from __future__ import annotations

import base64
import re
import urllib.parse
from dataclasses import dataclass

from app.interchange.gltf_io import GltfError, entity, is_finite_number, shown
from app.limits import MAX_TEXTURE_BYTES
from app.safe_io import UnsafePathError, read_regular_file, resolve_inside

_SAFE_NAME = re.compile(r"[^A-Za-z0-9_.-]+")
_SCHEME = re.compile(r"^[A-Za-z][A-Za-z0-9+.-]*:")


@dataclass(frozen=True)
class Look:
    color: tuple[float, float, float, float]  # linear RGBA
    texture: str | None  # the PNG file's name beside the document
    texcoord: int  # which TEXCOORD_n set the texture reads


def view_bytes(asset, index, path: str) -> bytes:
    """The bytes of buffer view ``index``, checked to lie inside its buffer."""
    view = entity(asset, "bufferViews", index, path)
    vpath = f"bufferViews[{index}]"
    b = view.get("buffer")
    if not isinstance(b, int) or isinstance(b, bool) or not 0 <= b < len(asset.buffers):
        raise asset.error(vpath + ".buffer", f"buffer {shown(b)} does not exist")
    offset, length = view.get("byteOffset", 0), view.get("byteLength")
    for key, value in (("byteOffset", offset), ("byteLength", length)):
        if not isinstance(value, int) or isinstance(value, bool) or value < 0:
            raise asset.error(f"{vpath}.{key}", "must be a non-negative integer")
    if offset + length > len(asset.buffers[b]):
        raise asset.error(vpath, f"bytes {offset}..{offset + length} lie outside buffer {b}")
    return bytes(asset.buffers[b][offset:offset + length])


class MaterialReader:
    """Looks of primitives, and the PNG files their textures become."""

    def __init__(self, asset, lose, texture_prefix: str | None):
        self.asset = asset
        self.lose = lose
        self.prefix = texture_prefix  # None: the document has no folder (standard output)
        self.images: dict[str, bytes] = {}  # file name → PNG bytes
        self.texture_files: dict[int, str | None] = {}  # texture index → file name

    def look(self, prim: dict, ppath: str) -> Look:
        if "COLOR_0" in prim.get("attributes", {}):
            self.lose(ppath + ".attributes.COLOR_0", "vertex colours: a document mesh has one "
                      "colour (the material's is kept)")
        if "material" not in prim:
            return Look((1.0, 1.0, 1.0, 1.0), None, 0)
        index = prim["material"]
        material = entity(self.asset, "materials", index, ppath + ".material")
        mpath = f"materials[{index}].pbrMetallicRoughness"
        pbr = material.get("pbrMetallicRoughness", {})
        if not isinstance(pbr, dict):
            raise self.asset.error(mpath, "must be an object")
        color = pbr.get("baseColorFactor", [1.0, 1.0, 1.0, 1.0])
        if not (isinstance(color, list) and len(color) == 4
                and all(is_finite_number(c) for c in color)):
            raise self.asset.error(mpath + ".baseColorFactor", "must be an array of 4 numbers")
        texture, texcoord = None, 0
        info = pbr.get("baseColorTexture")
        if info is not None:
            tpath = mpath + ".baseColorTexture"
            if not isinstance(info, dict):
                raise self.asset.error(tpath, "must be an object")
            texcoord = info.get("texCoord", 0)
            if not isinstance(texcoord, int) or isinstance(texcoord, bool) or texcoord < 0:
                raise self.asset.error(tpath + ".texCoord", "must be a non-negative integer")
            if "KHR_texture_transform" in (info.get("extensions") or {}):
                self.lose(tpath + ".extensions.KHR_texture_transform",
                          "a texture transform: the uvs are used as they are")
            texture = self.texture_file(info.get("index"), tpath + ".index")
        return Look(tuple(float(c) for c in color), texture, texcoord)

    def texture_file(self, index, path: str) -> str | None:
        texture = entity(self.asset, "textures", index, path)
        if index in self.texture_files:
            return self.texture_files[index]
        name = None
        tpath = f"textures[{index}]"
        if "source" not in texture:
            self.lose(tpath, "the texture has no PNG/JPEG source (an extension's image "
                      "format): the mesh is drawn without it")
        elif self.prefix is None:
            self.lose(tpath, "the document goes to standard output, so there is no folder to "
                      "write its texture into: the mesh is drawn without it")
        else:
            try:
                name = self.image_file(texture["source"], tpath + ".source")
            except GltfError as err:  # a missing, refused or broken image: drawn without it
                self.lose(err.path, f"{err.reason}: the mesh is drawn without its texture")
        self.texture_files[index] = name
        return name

    def image_file(self, index, path: str) -> str:
        from app.images import TextureError, decode_image_bytes, encode_png

        image = entity(self.asset, "images", index, path)
        ipath = f"images[{index}]"
        data = self.image_bytes(image, ipath)
        label = f"{self.asset.source}: {ipath}"
        try:
            png = encode_png(decode_image_bytes(data, label))
        except TextureError as err:
            raise self.asset.error(ipath, str(err).removeprefix(label + ": ")) from None
        raw = image.get("name") if isinstance(image.get("name"), str) else ""
        stem = _SAFE_NAME.sub("_", raw).strip("._")[:40] or f"image{index}"
        name = f"{self.prefix}.{stem}.png"
        k = 2
        while name in self.images:
            name, k = f"{self.prefix}.{stem}.{k}.png", k + 1
        self.images[name] = png
        return name

    def image_bytes(self, image: dict, ipath: str) -> bytes:
        if "bufferView" in image:
            data = view_bytes(self.asset, image["bufferView"], ipath + ".bufferView")
        else:
            uri = image.get("uri")
            if not isinstance(uri, str):
                raise self.asset.error(ipath, "needs a 'uri' or a 'bufferView'")
            if uri[:5].lower() == "data:":
                head, _, payload = uri.partition(",")
                if not head.lower().endswith(";base64"):
                    raise self.asset.error(ipath + ".uri", "only base64 data URIs are supported")
                if len(payload) // 4 * 3 - 2 > MAX_TEXTURE_BYTES:
                    raise self.asset.error(ipath + ".uri", "the image is larger than the limit "
                                           f"of {MAX_TEXTURE_BYTES:,} bytes for a texture")
                try:
                    data = base64.b64decode(payload, validate=True)
                except ValueError:
                    raise self.asset.error(ipath + ".uri", "invalid base64 data") from None
            elif _SCHEME.match(uri):
                raise self.asset.error(ipath + ".uri", f"{shown(uri)} is not a file beside the "
                                       "glTF (only relative file names and data: URIs)")
            else:
                data = self.image_file_bytes(uri, ipath + ".uri")
        if len(data) > MAX_TEXTURE_BYTES:
            raise self.asset.error(ipath, f"the image is {len(data):,} bytes, more than the "
                                   f"limit of {MAX_TEXTURE_BYTES:,} for a texture")
        return data

    def image_file_bytes(self, uri: str, upath: str) -> bytes:
        name = urllib.parse.unquote(uri)
        try:
            file = resolve_inside(self.asset.base_dir, name)
            return read_regular_file(file, MAX_TEXTURE_BYTES, "image file")
        except UnsafePathError as err:
            raise self.asset.error(upath, f"image file {shown(uri)}: {err}") from None
        except FileNotFoundError:
            raise self.asset.error(upath, f"image file {shown(uri)} not found") from None
        except OSError as err:
            raise self.asset.error(upath, f"cannot read image file {shown(uri)}: "
                                   f"{err.strerror or err}") from None
