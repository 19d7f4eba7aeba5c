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
import re
import struct
import urllib.parse
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from app.limits import (
    MAX_GLTF_BYTES,
    MAX_GLTF_ELEMENTS,
    MAX_GLTF_ELEMENTS_PER_BYTE,
    MAX_INT_DIGITS,
    MAX_JSON_DEPTH,
)
from app.messages import QUOTE_CHARS, quoted
from app.safe_io import UnsafePathError, read_regular_file, resolve_inside
from app.strict_json import JsonRefused, nesting_depth, refuse_constant, unique_keys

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


# Control characters (a newline in a node name or URI) are shown escaped, so
# a message always stays on one line.
_CONTROL = re.compile(r"[\x00-\x1f\x7f]")


class GltfError(ValueError):
    """A glTF file that cannot be read; the message names the file and the JSON path."""

    def __init__(self, source: str, path: str, reason: str):
        self.source, self.path, self.reason = source, path, reason
        message = f"{source}: {path}: {reason}" if path else f"{source}: {reason}"
        super().__init__(_CONTROL.sub(lambda m: repr(m.group())[1:-1], message))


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

#: A buffer's bytes may exceed its ``byteLength`` by this much: the padding to
#: 4 bytes that GLB chunks (and some writers of ``.bin`` files) add.
BUFFER_PADDING = 3

# RFC 3986: a URI with a scheme starts with a letter, then letters, digits, + - .
_SCHEME = re.compile(r"[A-Za-z][A-Za-z0-9+.\-]*:")


@dataclass
class GltfAsset:
    """A parsed glTF asset: its JSON, the bytes of each buffer, the name used in messages.

    ``total_bytes`` (the file plus the buffer files it names) sets how many values
    its accessors may yield in all (:data:`app.limits.MAX_GLTF_ELEMENTS_PER_BYTE`);
    ``values_read`` counts them as :func:`read_accessor` decodes.
    """

    gltf: dict
    buffers: list[bytes | memoryview]
    source: str
    base_dir: Path
    total_bytes: int = 0
    buffer_bytes: int = 0
    values_read: int = 0

    def error(self, path: str, reason: str) -> GltfError:
        return GltfError(self.source, path, reason)


def read_gltf(path: str | Path) -> GltfAsset:
    """Read a ``.gltf`` or ``.glb`` file and load every buffer it refers to.

    The file itself is read only if it is a regular file of at most
    :data:`app.limits.MAX_GLTF_BYTES`; buffers only from base64 ``data:`` URIs,
    the GLB binary chunk, or regular files inside the glTF's own folder, each no
    larger than its declared ``byteLength`` (see :func:`_load_buffer`).

    Raises
    ------
    GltfError
        For unreadable files, bad or hostile JSON, a bad GLB header or chunk, a
        missing, refused or short buffer, or a glTF version other than 2.x.
    """
    source = str(path)  # messages name the file as the user gave it
    path = Path(path)
    try:
        data = read_regular_file(path, MAX_GLTF_BYTES, "glTF file")
    except UnsafePathError as exc:
        raise GltfError(source, "", str(exc)) from None
    except OSError as exc:
        raise GltfError(source, "", f"cannot read file: {exc.strerror or exc}") from None
    bin_chunk: memoryview | None = None
    if data[:4] == b"glTF":
        text, bin_chunk = _split_glb(data, source)
    else:
        text = data
    gltf = parse_json(text, source)
    if not isinstance(gltf, dict):
        raise GltfError(source, "", "the top level must be a JSON object")
    asset = gltf.get("asset")
    version = asset.get("version") if isinstance(asset, dict) else None
    if not isinstance(version, str) or not version.startswith("2."):
        raise GltfError(source, "asset.version", "missing or not a glTF 2.x version")
    reader = GltfAsset(gltf, [], source, path.parent, total_bytes=len(data))
    for i, buf in enumerate(_array(reader, gltf, "buffers")):
        reader.buffers.append(_load_buffer(reader, buf, f"buffers[{i}]", bin_chunk, i))
    return reader


def _parse_int(literal: str) -> int:
    digits = len(literal) - literal.startswith("-")
    if digits > MAX_INT_DIGITS:
        raise JsonRefused(f"an integer has {digits:,} digits, more than the limit of "
                          f"{MAX_INT_DIGITS}")
    return int(literal)


def _parse_float(literal: str) -> float:
    value = float(literal)
    if not math.isfinite(value):  # 1e999 reads as infinity
        raise JsonRefused(f"the number {quoted(literal)} is too large for a double")
    return value


def parse_json(text: bytes, source: str):
    """Parse glTF JSON strictly: UTF-8, no NaN / Infinity, no integer longer than
    :data:`app.limits.MAX_INT_DIGITS`, no duplicate keys, nesting at most
    :data:`app.limits.MAX_JSON_DEPTH` deep. Raises :class:`GltfError`."""
    try:
        decoded = text.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise GltfError(source, "", f"not UTF-8 JSON (byte {exc.start})") from None
    too_deep = GltfError(source, "", f"invalid JSON: nested deeper than {MAX_JSON_DEPTH} levels")
    if nesting_depth(text) > MAX_JSON_DEPTH:
        raise too_deep
    try:
        value = json.loads(decoded, parse_int=_parse_int, parse_float=_parse_float,
                           parse_constant=refuse_constant, object_pairs_hook=unique_keys)
    except json.JSONDecodeError as exc:
        raise GltfError(
            source, "", f"invalid JSON: {exc.msg} (line {exc.lineno}, column {exc.colno})"
        ) from None
    except JsonRefused as exc:
        raise GltfError(source, "", f"invalid JSON: {exc}") from None
    except RecursionError:  # pragma: no cover - the depth check comes first
        raise too_deep from None
    return value


def _split_glb(data: bytes, source: str) -> tuple[bytes, memoryview | None]:
    """The JSON chunk and the BIN chunk (or None) of a GLB file; later chunks are
    ignored, as the specification says, and never walked (a file of empty chunks
    would cost a loop turn per 8 bytes). The BIN chunk is a view, not a copy."""
    if len(data) < 20:
        raise GltfError(source, "", "GLB file shorter than its 12-byte header and first chunk")
    _magic, version, length = struct.unpack_from("<III", data, 0)
    if version != 2:
        raise GltfError(source, "", f"GLB container version {version}, expected 2")
    if length != len(data):
        raise GltfError(source, "", f"GLB header says {length} bytes, the file has {len(data)}")
    whole = memoryview(data)

    def chunk(offset: int) -> tuple[int, memoryview, int]:
        if offset + 8 > len(data):
            raise GltfError(source, "", f"truncated GLB chunk header at byte {offset}")
        size, kind = struct.unpack_from("<II", data, offset)
        if offset + 8 + size > len(data):
            raise GltfError(source, "", f"GLB chunk at byte {offset} runs past the end of file")
        return kind, whole[offset + 8 : offset + 8 + size], offset + 8 + _pad4(size)

    kind, text, offset = chunk(12)
    if kind != GLB_CHUNK_JSON:
        raise GltfError(source, "", "GLB file does not start with a JSON chunk")
    bin_chunk = None
    if offset < len(data):
        kind, body, _ = chunk(offset)
        bin_chunk = body if kind == GLB_CHUNK_BIN else None
    return bytes(text), bin_chunk


def _array(asset: GltfAsset, obj: dict, key: str, prefix: str = "") -> list:
    value = obj.get(key, [])
    if not isinstance(value, list):
        raise asset.error(prefix + key, "must be an array")
    return value


def _load_buffer(
    asset: GltfAsset, buf, path: str, bin_chunk: memoryview | None, index: int
) -> bytes | memoryview:
    """The ``byteLength`` bytes of one buffer, from the GLB chunk, a base64 data URI or
    a file beside the glTF. Nothing else is followed: other URI schemes are refused,
    and a file must resolve inside the glTF's folder, be a regular file and be at
    most ``byteLength`` (+ padding) long, which is checked before it is read."""
    if not isinstance(buf, dict):
        raise asset.error(path, "must be an object")
    length = buf.get("byteLength")
    if not isinstance(length, int) or isinstance(length, bool) or length < 1:
        raise asset.error(path + ".byteLength", "must be a positive integer")
    if asset.buffer_bytes + length > MAX_GLTF_BYTES:
        raise asset.error(path + ".byteLength", f"{length:,} bytes would bring the buffers to "
                          f"more than the limit of {MAX_GLTF_BYTES:,} bytes for one glTF file")
    uri = buf.get("uri")
    upath = path + ".uri"
    if uri is None:
        if index != 0 or bin_chunk is None:
            raise asset.error(path, "has no uri and there is no GLB binary chunk for it")
        data = bin_chunk
    elif not isinstance(uri, str):
        raise asset.error(upath, "must be a string")
    elif uri[:5].lower() == "data:":
        data = _decode_data_uri(asset, uri, upath, length)
    elif _SCHEME.match(uri):
        raise asset.error(upath, f"{quoted(uri)} is not a file beside the glTF (only relative "
                          "file names and base64 data: URIs are read)")
    else:
        data = _read_buffer_file(asset, uri, upath, length)
        asset.total_bytes += len(data)
    if len(data) < length:
        raise asset.error(path, f"byteLength is {length} but only {len(data)} bytes are present")
    asset.buffer_bytes += length
    return data[:length]


def _decode_data_uri(asset: GltfAsset, uri: str, upath: str, length: int) -> bytes:
    head, _, payload = uri.partition(",")
    if not head.lower().endswith(";base64"):
        raise asset.error(upath, "only base64 data URIs are supported")
    # Four base64 characters hold three bytes, less up to two for "=" padding:
    # the decoded size is known before anything is decoded.
    at_least = len(payload) // 4 * 3 - 2
    if at_least > length + BUFFER_PADDING:
        raise asset.error(upath, f"holds at least {at_least:,} bytes but byteLength is "
                          f"{length:,}")
    try:
        return base64.b64decode(payload, validate=True)
    except ValueError:
        raise asset.error(upath, "invalid base64 data") from None


def _read_buffer_file(asset: GltfAsset, uri: str, upath: str, length: int) -> bytes:
    shown_uri = quoted(uri)
    name = urllib.parse.unquote(uri)
    try:
        file = resolve_inside(asset.base_dir, name)
    except UnsafePathError as exc:
        # Its reason quotes the name whole; the message quotes the URI, shortened.
        reason = str(exc).removeprefix(f"'{name}' ")
        raise asset.error(upath, f"buffer file {shown_uri} {reason}") from None
    try:
        # A regular file only, its size checked before reading: a far larger file
        # (or a device, a FIFO, /proc) is refused, not read whole.
        return read_regular_file(file, length + BUFFER_PADDING, "file")
    except UnsafePathError as exc:
        raise asset.error(upath, f"buffer file {shown_uri} (byteLength {length:,}) "
                          f"{exc}") from None
    except FileNotFoundError:
        raise asset.error(upath, f"buffer file {shown_uri} not found") from None
    except OSError as exc:
        raise asset.error(upath, f"cannot read buffer file {shown_uri}: "
                          f"{exc.strerror or exc}") from None


def shown(value) -> str:
    """``repr(value)`` for a message, shortened in the middle when long (a hostile
    index may be a list of a million numbers)."""
    text = repr(value)
    if len(text) <= QUOTE_CHARS:
        return text
    half = QUOTE_CHARS // 2
    return f"{text[:half]}…{text[-half:]} ({len(text):,} characters)"


def _get_int(asset: GltfAsset, obj: dict, key: str, path: str, default=None) -> int:
    value = obj.get(key, default)
    if not isinstance(value, int) or isinstance(value, bool) or value < 0:
        raise asset.error(f"{path}.{key}", "must be a non-negative integer")
    return value


def entity(asset: GltfAsset, key: str, index, path: str) -> dict:
    """``asset.gltf[key][index]`` checked to exist; ``path`` is where the index was read."""
    items = _array(asset, asset.gltf, key)
    if not isinstance(index, int) or isinstance(index, bool) or not 0 <= index < len(items):
        raise asset.error(path, f"{key} index {shown(index)} does not exist "
                          f"({len(items)} present)")
    item = items[index]
    if not isinstance(item, dict):
        raise asset.error(f"{key}[{index}]", "must be an object")
    return item


def _charge_values(asset: GltfAsset, apath: str, count: int, n_comp: int) -> None:
    """Count ``count × n_comp`` decoded values against the limits before decoding them.

    One accessor yields at most :data:`app.limits.MAX_GLTF_ELEMENTS` values, and
    all accessors read from one file together at most
    :data:`app.limits.MAX_GLTF_ELEMENTS_PER_BYTE` per byte of the file and its
    buffers: an accessor without a buffer view is zeros of any declared count,
    and many references to one large accessor would cost as much as many copies.
    """
    values = count * n_comp
    budget = MAX_GLTF_ELEMENTS_PER_BYTE * asset.total_bytes
    limit = min(MAX_GLTF_ELEMENTS, budget)
    if values > limit:
        raise asset.error(apath + ".count", f"{count:,} elements of {n_comp} values exceed the "
                          f"limit of {limit:,} values for one accessor of this file "
                          f"({MAX_GLTF_ELEMENTS_PER_BYTE} per byte of its "
                          f"{asset.total_bytes:,} bytes, at most {MAX_GLTF_ELEMENTS:,})")
    if asset.values_read + values > budget:
        raise asset.error(apath, f"reading it would bring the values read from this "
                          f"file to {asset.values_read + values:,}, more than the limit of "
                          f"{budget:,} ({MAX_GLTF_ELEMENTS_PER_BYTE} per byte of its "
                          f"{asset.total_bytes:,} bytes)")
    asset.values_read += values


def read_accessor(asset: GltfAsset, index, path: str) -> np.ndarray:
    """Decode accessor ``index`` into a float64 array of shape ``(count, n_components)``.

    Normalised integer components are mapped to 0..1 (or −1..1) as the
    specification says; ``path`` is the JSON path that referred to the accessor.
    The number of values is checked against the limits before decoding
    (:func:`_charge_values`).
    """
    acc = entity(asset, "accessors", index, path)
    apath = f"accessors[{index}]"
    ctype = acc.get("componentType")
    if not isinstance(ctype, int) or isinstance(ctype, bool) or ctype not in COMPONENT_DTYPES:
        raise asset.error(apath + ".componentType",
                          f"unknown component type {shown(ctype)}")
    atype = acc.get("type")
    if not isinstance(atype, str) or atype not in TYPE_SIZES:
        raise asset.error(apath + ".type", f"unknown accessor type {shown(atype)}")
    if "sparse" in acc:
        raise asset.error(apath + ".sparse", "sparse accessors are not supported")
    count = _get_int(asset, acc, "count", apath)
    if count < 1:
        raise asset.error(apath + ".count", "must be at least 1")
    normalized = acc.get("normalized", False)
    if not isinstance(normalized, bool):
        raise asset.error(apath + ".normalized", "must be true or false")
    dtype = COMPONENT_DTYPES[ctype]
    n_comp = TYPE_SIZES[atype]
    if atype.startswith("MAT") and dtype.itemsize < 4:
        raise asset.error(apath, "matrices with 1- or 2-byte components are not supported")
    _charge_values(asset, apath, count, n_comp)
    if "bufferView" not in acc:
        values = np.zeros((count, n_comp))  # the specification: all zeros
    else:
        values = _read_view_elements(asset, acc, apath, dtype, n_comp, count)
    if normalized:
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
    if (not isinstance(buffer_index, int) or isinstance(buffer_index, bool)
            or not 0 <= buffer_index < len(asset.buffers)):
        raise asset.error(vpath + ".buffer",
                          f"buffer {shown(buffer_index)} does not exist")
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
    if not isinstance(stride, int) or isinstance(stride, bool) or stride < elem:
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
