"""glTF 2.0 containers: read and write ``.gltf`` (data URI or separate ``.bin``) and ``.glb``.

This module knows bytes, buffers, buffer views and accessors, nothing about
Inbetween documents. Writing goes through :class:`GltfBuilder`, which packs
every accessor into one binary buffer with the alignment rules of the
specification (each buffer view starts on a 4-byte boundary, accessors are
tightly packed so no ``byteStride`` is needed). Reading goes through
:func:`read_gltf` and :func:`read_accessor`, which check every offset and
count against the data actually present and raise :class:`GltfError` naming
the file and the JSON path of the faulty entry.
"""

from __future__ import annotations

import base64
import json
import math
import struct
import urllib.parse
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

# ----------------------------------------------------------------------------
# Constants of the specification
# ----------------------------------------------------------------------------

BYTE, UNSIGNED_BYTE, SHORT, UNSIGNED_SHORT, UNSIGNED_INT, FLOAT = (
    5120, 5121, 5122, 5123, 5125, 5126,
)
ARRAY_BUFFER, ELEMENT_ARRAY_BUFFER = 34962, 34963

COMPONENT_DTYPES: dict[int, np.dtype] = {
    BYTE: np.dtype("<i1"),
    UNSIGNED_BYTE: np.dtype("<u1"),
    SHORT: np.dtype("<i2"),
    UNSIGNED_SHORT: np.dtype("<u2"),
    UNSIGNED_INT: np.dtype("<u4"),
    FLOAT: np.dtype("<f4"),
}
TYPE_SIZES: dict[str, int] = {
    "SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT2": 4, "MAT3": 9, "MAT4": 16,
}

GLB_MAGIC = 0x46546C67  # "glTF"
GLB_CHUNK_JSON = 0x4E4F534A  # "JSON"
GLB_CHUNK_BIN = 0x004E4942  # "BIN\0"


class GltfError(ValueError):
    """A glTF file that cannot be read; the message names the file and the JSON path."""

    def __init__(self, source: str, path: str, reason: str):
        self.source, self.path, self.reason = source, path, reason
        super().__init__(f"{source}: {path}: {reason}" if path else f"{source}: {reason}")


# ----------------------------------------------------------------------------
# Writing
# ----------------------------------------------------------------------------


def _pad4(n: int) -> int:
    return (n + 3) & ~3


@dataclass
class GltfBuilder:
    """Collects glTF JSON entities and one binary buffer while an asset is written.

    Examples
    --------
    >>> b = GltfBuilder()
    >>> i = b.add_accessor(np.zeros((3, 3)), FLOAT, "VEC3", target=ARRAY_BUFFER, bounds=True)
    >>> b.append("meshes", {"primitives": [{"attributes": {"POSITION": i}}]})
    0
    """

    generator: str = "Inbetween"
    gltf: dict = field(default_factory=dict)
    blob: bytearray = field(default_factory=bytearray)

    def __post_init__(self) -> None:
        self.gltf.setdefault("asset", {"version": "2.0", "generator": self.generator})

    def append(self, key: str, entity: dict) -> int:
        """Append ``entity`` to the top-level array ``key``; return its index."""
        items = self.gltf.setdefault(key, [])
        items.append(entity)
        return len(items) - 1

    def add_view(self, data: bytes, target: int | None = None) -> int:
        """Store ``data`` as a new buffer view starting on a 4-byte boundary."""
        self.blob.extend(b"\0" * (_pad4(len(self.blob)) - len(self.blob)))
        view = {"buffer": 0, "byteOffset": len(self.blob), "byteLength": len(data)}
        if target is not None:
            view["target"] = target
        self.blob.extend(data)
        return self.append("bufferViews", view)

    def add_accessor(
        self,
        values: np.ndarray,
        component_type: int,
        accessor_type: str,
        *,
        target: int | None = None,
        normalized: bool = False,
        bounds: bool = False,
    ) -> int:
        """Pack ``values`` (shape ``(count, n_components)`` or ``(count,)``) as an accessor.

        ``bounds`` writes ``min``/``max``, computed from the values exactly as
        stored (after the float32 cast), as the validator compares them bit for bit.
        """
        n_comp = TYPE_SIZES[accessor_type]
        dtype = COMPONENT_DTYPES[component_type]
        stored = np.ascontiguousarray(np.asarray(values).reshape(-1, n_comp)).astype(dtype)
        if accessor_type.startswith("MAT") and dtype.itemsize < 4:
            raise ValueError("matrix accessors with 1- or 2-byte components need column padding")
        view = self.add_view(stored.tobytes(), target)
        accessor = {
            "bufferView": view,
            "componentType": component_type,
            "count": int(stored.shape[0]),
            "type": accessor_type,
        }
        if normalized:
            accessor["normalized"] = True
        if bounds:
            cast = float if dtype.kind == "f" else int
            accessor["min"] = [cast(v) for v in stored.min(axis=0)]
            accessor["max"] = [cast(v) for v in stored.max(axis=0)]
        return self.append("accessors", accessor)

    def add_image(self, data: bytes, mime_type: str) -> int:
        """Store an encoded PNG/JPEG image in the buffer and add an ``images`` entry."""
        return self.append("images", {"bufferView": self.add_view(data), "mimeType": mime_type})

    def padded_blob(self) -> bytes:
        """The binary buffer padded with zeros to a multiple of 4 bytes."""
        return bytes(self.blob) + b"\0" * (_pad4(len(self.blob)) - len(self.blob))


def write_gltf(builder: GltfBuilder, out: str | Path, *, separate_bin: bool = False) -> list[Path]:
    """Write the asset to ``out``: ``.glb`` binary, or ``.gltf`` JSON.

    A ``.gltf`` embeds its buffer as a base64 data URI unless ``separate_bin``
    is true, in which case the buffer goes to ``<stem>.bin`` beside it.
    Returns the paths written.
    """
    out = Path(out)
    gltf = json.loads(json.dumps(builder.gltf))  # a copy, so writing twice is harmless
    blob = builder.padded_blob()
    if blob:
        gltf["buffers"] = [{"byteLength": len(blob)}]
    else:
        gltf.pop("buffers", None)
    from app.atomic import atomic_write_bytes

    written = [out]
    if out.suffix.lower() == ".glb":
        atomic_write_bytes(out, _glb_bytes(gltf, blob))
        return written
    if blob:
        if separate_bin:
            bin_path = out.with_suffix(".bin")
            atomic_write_bytes(bin_path, blob)  # before the .gltf that refers to it
            gltf["buffers"][0]["uri"] = urllib.parse.quote(bin_path.name)
            written.append(bin_path)
        else:
            encoded = base64.b64encode(blob).decode("ascii")
            gltf["buffers"][0]["uri"] = "data:application/octet-stream;base64," + encoded
    text = json.dumps(gltf, indent=1, allow_nan=False) + "\n"
    atomic_write_bytes(out, text.encode("utf-8"))
    return written


def _glb_bytes(gltf: dict, blob: bytes) -> bytes:
    text = json.dumps(gltf, separators=(",", ":"), allow_nan=False).encode("utf-8")
    text += b" " * (_pad4(len(text)) - len(text))  # the JSON chunk is padded with spaces
    chunks = struct.pack("<II", len(text), GLB_CHUNK_JSON) + text
    if blob:
        chunks += struct.pack("<II", len(blob), GLB_CHUNK_BIN) + blob
    return struct.pack("<III", GLB_MAGIC, 2, 12 + len(chunks)) + chunks


# ----------------------------------------------------------------------------
# Reading
# ----------------------------------------------------------------------------


@dataclass
class GltfAsset:
    """A parsed glTF asset: its JSON, the bytes of each buffer, the name used in messages."""

    gltf: dict
    buffers: list[bytes]
    source: str
    base_dir: Path

    def error(self, path: str, reason: str) -> GltfError:
        return GltfError(self.source, path, reason)


def read_gltf(path: str | Path) -> GltfAsset:
    """Read a ``.gltf`` or ``.glb`` file and load every buffer it refers to.

    Raises
    ------
    GltfError
        For unreadable files, bad JSON, a bad GLB header or chunk, a missing or
        short buffer, or a glTF version other than 2.x.
    """
    source = str(path)  # messages name the file as the user gave it
    path = Path(path)
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise GltfError(source, "", f"cannot read file: {exc.strerror or exc}") from None
    bin_chunk: bytes | None = None
    if data[:4] == b"glTF":
        text, bin_chunk = _split_glb(data, source)
    else:
        text = data
    try:
        gltf = json.loads(text.decode("utf-8"))
    except UnicodeDecodeError:
        raise GltfError(source, "", "not UTF-8 JSON") from None
    except json.JSONDecodeError as exc:
        raise GltfError(
            source, "", f"invalid JSON: {exc.msg} (line {exc.lineno}, column {exc.colno})"
        ) from None
    if not isinstance(gltf, dict):
        raise GltfError(source, "", "the top level must be a JSON object")
    asset = gltf.get("asset")
    if not isinstance(asset, dict) or not str(asset.get("version", "")).startswith("2."):
        raise GltfError(source, "asset.version", "missing or not a glTF 2.x version")
    reader = GltfAsset(gltf, [], source, path.parent)
    for i, buf in enumerate(_array(reader, gltf, "buffers")):
        reader.buffers.append(_load_buffer(reader, buf, f"buffers[{i}]", bin_chunk, i))
    return reader


def _split_glb(data: bytes, source: str) -> tuple[bytes, bytes | None]:
    if len(data) < 20:
        raise GltfError(source, "", "GLB file shorter than its 12-byte header and first chunk")
    _magic, version, length = struct.unpack_from("<III", data, 0)
    if version != 2:
        raise GltfError(source, "", f"GLB container version {version}, expected 2")
    if length != len(data):
        raise GltfError(source, "", f"GLB header says {length} bytes, the file has {len(data)}")
    chunks: list[tuple[int, bytes]] = []
    offset = 12
    while offset < len(data):
        if offset + 8 > len(data):
            raise GltfError(source, "", f"truncated GLB chunk header at byte {offset}")
        size, kind = struct.unpack_from("<II", data, offset)
        body = data[offset + 8 : offset + 8 + size]
        if len(body) != size:
            raise GltfError(source, "", f"GLB chunk at byte {offset} runs past the end of file")
        chunks.append((kind, body))
        offset += 8 + _pad4(size)
    if not chunks or chunks[0][0] != GLB_CHUNK_JSON:
        raise GltfError(source, "", "GLB file does not start with a JSON chunk")
    bin_chunk = chunks[1][1] if len(chunks) > 1 and chunks[1][0] == GLB_CHUNK_BIN else None
    return chunks[0][1], bin_chunk


def _array(asset: GltfAsset, obj: dict, key: str, prefix: str = "") -> list:
    value = obj.get(key, [])
    if not isinstance(value, list):
        raise asset.error(prefix + key, "must be an array")
    return value


def _load_buffer(
    asset: GltfAsset, buf, path: str, bin_chunk: bytes | None, index: int
) -> bytes:
    if not isinstance(buf, dict):
        raise asset.error(path, "must be an object")
    length = buf.get("byteLength")
    if not isinstance(length, int) or isinstance(length, bool) or length < 1:
        raise asset.error(path + ".byteLength", "must be a positive integer")
    uri = buf.get("uri")
    if uri is None:
        if index != 0 or bin_chunk is None:
            raise asset.error(path, "has no uri and there is no GLB binary chunk for it")
        data = bin_chunk
    elif not isinstance(uri, str):
        raise asset.error(path + ".uri", "must be a string")
    elif uri.startswith("data:"):
        head, _, payload = uri.partition(",")
        if not head.endswith(";base64"):
            raise asset.error(path + ".uri", "only base64 data URIs are supported")
        try:
            data = base64.b64decode(payload, validate=True)
        except ValueError:
            raise asset.error(path + ".uri", "invalid base64 data") from None
    else:
        file = asset.base_dir / urllib.parse.unquote(uri)
        try:
            data = file.read_bytes()
        except OSError:
            raise asset.error(path + ".uri", f"buffer file '{uri}' not found") from None
    if len(data) < length:
        raise asset.error(path, f"byteLength is {length} but only {len(data)} bytes are present")
    return data[:length]


def _get_int(asset: GltfAsset, obj: dict, key: str, path: str, default=None) -> int:
    value = obj.get(key, default)
    if not isinstance(value, int) or isinstance(value, bool) or value < 0:
        raise asset.error(f"{path}.{key}", "must be a non-negative integer")
    return value


def entity(asset: GltfAsset, key: str, index, path: str) -> dict:
    """``asset.gltf[key][index]`` checked to exist; ``path`` is where the index was read."""
    items = _array(asset, asset.gltf, key)
    if not isinstance(index, int) or isinstance(index, bool) or not 0 <= index < len(items):
        raise asset.error(path, f"{key} index {index!r} does not exist ({len(items)} present)")
    item = items[index]
    if not isinstance(item, dict):
        raise asset.error(f"{key}[{index}]", "must be an object")
    return item


def read_accessor(asset: GltfAsset, index, path: str) -> np.ndarray:
    """Decode accessor ``index`` into a float64 array of shape ``(count, n_components)``.

    Normalised integer components are mapped to 0..1 (or −1..1) as the
    specification says; ``path`` is the JSON path that referred to the accessor.
    """
    acc = entity(asset, "accessors", index, path)
    apath = f"accessors[{index}]"
    ctype = acc.get("componentType")
    if ctype not in COMPONENT_DTYPES:
        raise asset.error(apath + ".componentType", f"unknown component type {ctype!r}")
    atype = acc.get("type")
    if atype not in TYPE_SIZES:
        raise asset.error(apath + ".type", f"unknown accessor type {atype!r}")
    if "sparse" in acc:
        raise asset.error(apath + ".sparse", "sparse accessors are not supported")
    count = _get_int(asset, acc, "count", apath)
    if count < 1:
        raise asset.error(apath + ".count", "must be at least 1")
    dtype = COMPONENT_DTYPES[ctype]
    n_comp = TYPE_SIZES[atype]
    if atype.startswith("MAT") and dtype.itemsize < 4:
        raise asset.error(apath, "matrices with 1- or 2-byte components are not supported")
    if "bufferView" not in acc:
        values = np.zeros((count, n_comp))  # the specification: all zeros
    else:
        values = _read_view_elements(asset, acc, apath, dtype, n_comp, count)
    if acc.get("normalized"):
        if dtype.kind == "f":
            raise asset.error(apath + ".normalized", "float accessors cannot be normalized")
        info = np.iinfo(dtype)
        values = values / info.max if dtype.kind == "u" else np.maximum(values / info.max, -1.0)
    if not np.all(np.isfinite(values)):
        raise asset.error(apath, "contains NaN or infinite values")
    return values


def _read_view_elements(
    asset: GltfAsset, acc: dict, apath: str, dtype: np.dtype, n_comp: int, count: int
) -> np.ndarray:
    view_index = acc["bufferView"]
    view = entity(asset, "bufferViews", view_index, apath + ".bufferView")
    vpath = f"bufferViews[{view_index}]"
    buffer_index = view.get("buffer")
    if not isinstance(buffer_index, int) or not 0 <= buffer_index < len(asset.buffers):
        raise asset.error(vpath + ".buffer", f"buffer {buffer_index!r} does not exist")
    buf = asset.buffers[buffer_index]
    v_off = _get_int(asset, view, "byteOffset", vpath, 0)
    v_len = _get_int(asset, view, "byteLength", vpath)
    if v_off + v_len > len(buf):
        raise asset.error(
            vpath, f"bytes {v_off}..{v_off + v_len} lie outside buffer {buffer_index} "
            f"({len(buf)} bytes)"
        )
    a_off = _get_int(asset, acc, "byteOffset", apath, 0)
    elem = dtype.itemsize * n_comp
    stride = view.get("byteStride", elem)
    if not isinstance(stride, int) or stride < elem:
        raise asset.error(vpath + ".byteStride", f"must be an integer ≥ the element size {elem}")
    needed = a_off + stride * (count - 1) + elem
    if needed > v_len:
        raise asset.error(
            apath, f"{count} elements need {needed} bytes but buffer view {view_index} "
            f"has {v_len}"
        )
    if a_off % dtype.itemsize or (v_off + a_off) % dtype.itemsize:
        raise asset.error(apath + ".byteOffset", "not aligned to the component size")
    raw = np.frombuffer(buf, dtype=np.uint8, count=needed, offset=v_off)
    rows = np.lib.stride_tricks.as_strided(
        raw[a_off:], shape=(count, elem), strides=(stride, 1), writeable=False
    )
    return np.ascontiguousarray(rows).view(dtype).reshape(count, n_comp).astype(np.float64)


def is_finite_number(value) -> bool:
    """True for an int or float (not bool) that is finite."""
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
