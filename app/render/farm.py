"""Rendering a frame range on a Dask distributed cluster, with resume.

``inbetween render FILE --out DIR --scheduler ADDRESS`` splits the frames into
chunks and submits one task per chunk. Each worker thread keeps one headless
OpenGL context for all the chunks it is given (creating an EGL context costs
more than a frame), and writes its PNGs straight into ``DIR`` through
:func:`app.render.frames.render_frames`, the very function a local render
uses, so the files are byte-identical to a local render's. The folder must
therefore be shared by the workers and this machine (as on every farm).

Workers get the document as canonical text, not as a path, so every chunk
draws the same document even if the file changes while the job runs; textures
are read from the document's folder (``base_dir``), which must also be shared.

``DIR/.inbetween-render.json`` is the manifest: the SHA-256 of the document
text and the render settings, and the frames written so far (updated
atomically as chunks finish). ``--resume`` skips the frames the manifest lists
whose PNG is still there, provided document and settings are unchanged; a
manifest for another document or other settings is ignored (and replaced).

Failures: an unreachable scheduler, a chunk that fails on its retry (a worker
without EGL, a full disk) raise :class:`FarmFailed` with one line; the frames
already written stay, and the manifest lists them, so ``--resume`` goes on.
"""

from __future__ import annotations

import hashlib
import json
import threading
from collections.abc import Callable, Sequence
from pathlib import Path

from app.atomic import atomic_write_text
from app.messages import first_line
from app.render.output import Progress

MANIFEST_NAME = ".inbetween-render.json"
#: Frames per task: small enough to spread a short shot over a few workers,
#: large enough that a task's overhead (a round trip, decoding the document)
#: stays small next to its frames.
DEFAULT_CHUNK = 8
#: A failed chunk is submitted once more before the render gives up.
RETRIES = 1
#: Seconds to wait for the scheduler before calling it unreachable.
CONNECT_TIMEOUT = 10.0
#: Largest manifest read (bytes): a million frame numbers are about 8 MB of JSON.
MAX_MANIFEST_BYTES = 64 * 1024 * 1024


class FarmFailed(Exception):
    """A cluster render that could not be finished, said in one line."""


def settings_key(doc_text: str, size: Sequence[int], overlays: Sequence[str]) -> dict:
    """What a frame depends on: the document's hash and the render settings."""
    return {"document_sha256": hashlib.sha256(doc_text.encode("utf-8")).hexdigest(),
            "size": [int(size[0]), int(size[1])], "overlays": sorted(overlays)}


def frames_to_render(out: Path, frames: Sequence[int], key: dict, resume: bool) -> list[int]:
    """``frames`` less those a matching manifest in ``out`` lists (and whose PNG exists)."""
    if not resume:
        return list(frames)
    from app.render.output import frame_file_name

    done = set(_read_manifest(out, key))
    return [f for f in frames if not (f in done and (out / frame_file_name(f)).is_file())]


def chunks(frames: Sequence[int], size: int) -> list[list[int]]:
    """``frames`` cut into consecutive runs of at most ``size``."""
    if size < 1:
        raise ValueError(f"a chunk must hold at least one frame (got {size})")
    return [list(frames[i:i + size]) for i in range(0, len(frames), size)]


def render_on_cluster(scheduler: str, doc_text: str, base_dir: Path, out: Path,
                      frames: Sequence[int], size: tuple[int, int], overlays: Sequence[str],
                      *, resume: bool = False, chunk: int = DEFAULT_CHUNK,
                      source: str = "<document>", progress_stream=None,
                      client_factory: Callable | None = None) -> int:
    """Render ``frames`` on the cluster at ``scheduler`` into ``out``; returns frames rendered.

    ``client_factory(address)`` makes the :class:`distributed.Client` (the
    tests pass one bound to a local cluster); by default a client connects to
    ``scheduler`` with :data:`CONNECT_TIMEOUT`.
    """
    key = settings_key(doc_text, size, overlays)
    todo = frames_to_render(out, frames, key, resume)
    done = sorted(set(frames) - set(todo)) if resume else []
    write_manifest(out, key, done)
    if not todo:
        Progress(0, label="farm", stream=progress_stream).finish("nothing left to render")
        return 0
    client = _connect(scheduler, client_factory)
    try:
        return _run(client, doc_text, base_dir, out, todo, done, key, size, overlays, chunk,
                    source, progress_stream)
    finally:
        client.close()


def _connect(scheduler: str, client_factory):
    try:
        if client_factory is not None:
            return client_factory(scheduler)
        from distributed import Client

        return Client(scheduler, timeout=CONNECT_TIMEOUT)
    except ImportError as err:
        raise FarmFailed("--scheduler needs the optional 'farm' extra: "
                         "pip install 'inbetween-studio[farm]' (dask.distributed)") from err
    except (OSError, TimeoutError, ValueError) as err:
        raise FarmFailed(f"cannot reach the scheduler at {scheduler}: "
                         f"{first_line(err, type(err).__name__)}") from err


def _run(client, doc_text, base_dir, out, todo, done, key, size, overlays, chunk, source,
         progress_stream) -> int:
    from distributed import as_completed

    futures = [client.submit(render_chunk, doc_text, str(base_dir), str(out), part,
                             tuple(size), tuple(overlays), source, retries=RETRIES,
                             pure=False, key=f"inbetween-frames-{part[0]}-{part[-1]}-{id(out)}")
               for part in chunks(todo, chunk)]
    progress = Progress(len(todo), label="farm", stream=progress_stream)
    failure = None
    for future in as_completed(futures):
        try:
            written = future.result()
        except Exception as exc:  # the task's own exception, re-raised here
            if failure is None:
                failure = _chunk_failure(exc)
            continue
        done.extend(written)
        write_manifest(out, key, sorted(done))
        progress.step(len(written))
    if failure is not None:
        raise FarmFailed(f"{failure}; {len(done)} frames written are kept "
                         "(run again with --resume to render the rest)")
    progress.finish(f"-> {out}")
    return len(todo)


def _chunk_failure(exc: BaseException) -> str:
    return f"a chunk failed twice: {first_line(exc, type(exc).__name__)}"


# --- on the worker ------------------------------------------------------------------

_worker = threading.local()


def render_chunk(doc_text: str, base_dir: str, out: str, frames: list[int],
                 size: tuple[int, int], overlays: tuple[str, ...], source: str) -> list[int]:
    """Render ``frames`` into ``out`` on this worker; returns the frames written.

    Runs on a Dask worker. The OpenGL context is made once per worker thread
    and kept for later chunks (a context is bound to the thread that made it).
    """
    from app.document import loads
    from app.render.frames import RenderFailed, render_frames

    ctx = getattr(_worker, "ctx", None)
    if ctx is None:
        from app.gl.context import GLUnavailable, create_headless_context

        try:
            ctx = create_headless_context()
        except GLUnavailable as err:
            raise RuntimeError(f"worker has no OpenGL: {err}") from None
        _worker.ctx = ctx
    doc = loads(doc_text, source)
    try:
        render_frames(ctx, doc, Path(base_dir), frames, size, overlays, out=out,
                      progress_stream=_Silent(), source=source)
    except RenderFailed as err:
        raise RuntimeError(str(err)) from None
    return list(frames)


class _Silent:
    """A progress stream that drops everything (a worker's bar would go nowhere)."""

    def write(self, _text: str) -> None:
        pass

    def flush(self) -> None:
        pass


# --- the manifest ---------------------------------------------------------------------


def _read_manifest(out: Path, key: dict) -> list[int]:
    """The frames a manifest for ``key`` lists; none for a missing, foreign or bad one."""
    from app.safe_io import UnsafePathError, read_regular_file

    path = out / MANIFEST_NAME
    try:
        data = json.loads(read_regular_file(path, MAX_MANIFEST_BYTES, "manifest"))
    except (OSError, UnsafePathError, ValueError):
        return []
    if not isinstance(data, dict) or {k: data.get(k) for k in key} != key:
        return []
    frames = data.get("frames")
    if not isinstance(frames, list):
        return []
    return [f for f in frames if isinstance(f, int) and not isinstance(f, bool)]


def write_manifest(out: Path, key: dict, frames: list[int]) -> None:
    out.mkdir(parents=True, exist_ok=True)
    atomic_write_text(out / MANIFEST_NAME, json.dumps({**key, "frames": frames}) + "\n")
