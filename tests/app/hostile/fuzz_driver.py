"""Fuzz the command line with hostile documents and glTF files, under resource limits.

Run as a separate process by ``test_fuzz.py`` (``python -m tests.app.hostile.fuzz_driver
WORKDIR EXAMPLES SEED``) so that the address-space limit and the per-case alarm apply
to the commands alone. Each case mutates a demo document or an exported glTF file
with hostile values (huge and non-finite numbers, long integers, paths that lead
out of the folder, symlinks, lone surrogates, deep nesting, wrong types) and runs
the commands that read it. It asserts what the safety policy promises:

- every command exits 0 or 2 and never lets an exception out;
- an exit of 2 prints exactly one line on stderr (``validate``: one line per problem);
- ``pose`` / ``sample`` output is strict JSON (no NaN / Infinity);
- the bytes of a secret file planted beside the working folder never appear in any
  output, and a symlink planted in the output folder still points at the untouched
  secret;
- no case takes longer than ``CASE_SECONDS``.

Failures are printed as one JSON object per line on stdout; the exit status is the
number of failing cases (capped at 100).
"""

from __future__ import annotations

import contextlib
import copy
import io
import json
import os
import resource
import signal
import sys
import time
import traceback
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

ROOT = Path(__file__).resolve().parents[3]
ADDRESS_SPACE = 3 * 1024**3  # bytes: a small file must not cost gigabytes
CASE_SECONDS = 30
TOKEN = b"SECRET-9f3c1e7a-do-not-leak"
# Starts like a PNG, so a byte-copying exporter would have embedded it.
SECRET_BYTES = b"\x89PNG\r\n\x1a\n" + TOKEN * 64

HOSTILE_NUMBERS = [1e308, -1e308, 1e200, 3.5e38, 1e10, -1e10, 5e-324, 0, -0.0, 1e9, 2**63,
                   "<HUGE INT>", 10**30]
# json.dumps cannot write a 5000-digit integer (Python's conversion limit): the
# marker string is replaced by the digits in the file's text.
HUGE_INT_MARKER = '"<HUGE INT>"'
HUGE_INT_TEXT = "9" * 5000
HOSTILE_STRINGS = ["../secret.txt", "../../secret.txt", "/etc/passwd", "/proc/self/environ",
                   "/dev/zero", "link.png", "\ud800", "", "a" * 10000, "x/../../secret.txt",
                   "C:\\secret.txt", "data:application/octet-stream;base64,AAAA",
                   "file:///etc/passwd", "fifo"]


class CaseTimeout(Exception):
    pass


def _alarm(_signum, _frame):
    raise CaseTimeout(f"case ran longer than {CASE_SECONDS} s")


def hostile_value():
    deep = st.integers(1, 3).map(lambda n: [[[]]] * n)
    return st.one_of(
        st.sampled_from(HOSTILE_NUMBERS),
        st.sampled_from(HOSTILE_STRINGS),
        st.none(), st.booleans(), deep,
        st.just({"deep": json.loads("[" * 60 + "]" * 60)}),
        st.lists(st.sampled_from(HOSTILE_NUMBERS[:6]), max_size=4),
        st.dictionaries(st.sampled_from(["after", "before", "mode", "x"]),
                        st.sampled_from(HOSTILE_STRINGS + ["repeat", "none"]), max_size=2),
    )


def _paths(value, prefix=()):
    """Every (path, value) pair in a JSON tree, the root excluded."""
    if isinstance(value, dict):
        items = value.items()
    elif isinstance(value, list):
        items = enumerate(value)
    else:
        return
    for key, child in items:
        yield (*prefix, key)
        yield from _paths(child, (*prefix, key))


def mutate(tree, choices: list[tuple[int, object, str]]):
    """Apply ``(path index, value, how)`` mutations; ``how`` is replace / delete / grow."""
    tree = copy.deepcopy(tree)
    for index, value, how in choices:
        paths = list(_paths(tree))
        if not paths:
            break
        path = paths[index % len(paths)]
        parent = tree
        for key in path[:-1]:
            parent = parent[key]
        key = path[-1]
        if how == "delete":
            del parent[key]
        elif how == "grow" and isinstance(parent[key], list) and parent[key]:
            parent[key] = parent[key] * 50
        else:
            # a copy: st.just() hands out one shared object, which inserted twice
            # could end up inside itself
            parent[key] = copy.deepcopy(value)
    return tree


MUTATIONS = st.lists(
    st.tuples(st.integers(0, 10**6), hostile_value(),
              st.sampled_from(["replace", "replace", "replace", "delete", "grow"])),
    min_size=1, max_size=4,
)


def _file_text(text: str) -> bytes:
    return text.replace(HUGE_INT_MARKER, HUGE_INT_TEXT).encode("utf-8", "surrogatepass")


def run_cli(argv: list[str]) -> tuple[int, bytes, str]:
    """``inbetween ARGV`` in this process: (status, stdout bytes, stderr text)."""
    from app.cli import main

    out_bytes = io.BytesIO()
    stdout = io.TextIOWrapper(out_bytes, encoding="utf-8", write_through=True)
    stderr = io.StringIO()
    with contextlib.redirect_stdout(stdout), contextlib.redirect_stderr(stderr):
        status = main(argv)
        stdout.flush()
    return status, out_bytes.getvalue(), stderr.getvalue()


def strict_json(data: bytes):
    def refuse(name):
        raise ValueError(f"{name} in output")

    return json.loads(data.decode("utf-8"), parse_constant=refuse)


class Fuzzer:
    def __init__(self, workdir: Path):
        self.workdir = workdir
        self.failures: list[dict] = []
        (workdir / "secret.txt").write_bytes(SECRET_BYTES)
        self.doc_dir = workdir / "shot"
        self.out_dir = workdir / "out"
        self.doc_dir.mkdir()
        self.out_dir.mkdir()
        (self.doc_dir / "link.png").symlink_to(workdir / "secret.txt")
        os.mkfifo(self.doc_dir / "fifo")
        self.demos = {name: json.loads((ROOT / "assets" / name).read_text())
                      for name in ("ball.json", "lamp.json", "pendulum.json")}
        self.gltf = self._exported_gltf()

    def _exported_gltf(self) -> dict:
        status, _, err = run_cli(["export", str(ROOT / "assets" / "lamp.json"), "--gltf",
                                  str(self.workdir / "lamp.gltf")])
        assert status == 0, err
        return json.loads((self.workdir / "lamp.gltf").read_text())

    def plant_output_link(self) -> Path:
        link = self.out_dir / "frame.json"
        with contextlib.suppress(FileNotFoundError):
            link.unlink()
        link.symlink_to(self.workdir / "secret.txt")
        return link

    def check(self, kind: str, case, commands: list[list[str]]) -> None:
        signal.signal(signal.SIGALRM, _alarm)
        for argv in commands:
            started = time.monotonic()
            signal.alarm(CASE_SECONDS)
            try:
                status, out, err = run_cli(argv)
            except BaseException as exc:  # the property under test: nothing escapes
                signal.alarm(0)
                self.fail(kind, case, argv, f"{type(exc).__name__}: {exc}",
                          traceback.format_exc(limit=-6))
                continue
            signal.alarm(0)
            seconds = time.monotonic() - started
            self.check_result(kind, case, argv, status, out, err, seconds)
        self.check_secret(kind, case)

    def check_result(self, kind, case, argv, status, out, err, seconds) -> None:
        if status not in (0, 2):
            self.fail(kind, case, argv, f"exit status {status}", err)
        lines = err.strip().splitlines()
        # validate lists every problem, one line each; every other command stops at the first
        if status == 2 and (len(lines) != 1 if argv[0] != "validate" else
                            not all(line.startswith(argv[1]) for line in lines)):
            self.fail(kind, case, argv, "error output is not one line per problem", err)
        if TOKEN in out or TOKEN.decode() in err:
            self.fail(kind, case, argv, "secret leaked to the output", err)
        if status == 0 and argv[0] in ("pose", "sample"):
            try:
                strict_json(out)
            except ValueError as exc:
                self.fail(kind, case, argv, f"output is not strict JSON: {exc}", err)

    def check_secret(self, kind, case) -> None:
        if (self.workdir / "secret.txt").read_bytes() != SECRET_BYTES:
            self.fail(kind, case, [], "the secret file was written to", "")
            (self.workdir / "secret.txt").write_bytes(SECRET_BYTES)
        for path in self.out_dir.rglob("*"):
            if path.is_file() and not path.is_symlink() and TOKEN in path.read_bytes():
                self.fail(kind, case, [], f"secret leaked into {path.name}", "")
            if path.is_file() and not path.is_symlink():
                path.unlink()

    def fail(self, kind, case, argv, reason, detail) -> None:
        self.failures.append({"kind": kind, "argv": argv[:1], "reason": reason,
                              "detail": detail[-1500:], "case": repr(case)[:800]})

    # -- the two families of cases ---------------------------------------------

    def document_case(self, demo: str, choices) -> None:
        tree = mutate(self.demos[demo], choices)
        path = self.doc_dir / "doc.json"
        try:
            text = json.dumps(tree, indent=1, allow_nan=False)
        except ValueError:
            return
        path.write_bytes(_file_text(text))
        self.plant_output_link()
        self.check("document", choices, [
            ["validate", str(path)],
            ["sample", str(path), "--at", "0,7.5,1e6"],
            ["pose", str(path), "--frame", "12.5", "--vertices"],
            ["export", str(path), "--baked", str(self.out_dir / "frame.json"), "--frames", "1-4"],
            ["export", str(path), "--baked", str(self.out_dir / "baked.json"), "--frames", "1-4"],
            ["export", str(path), "--gltf", str(self.out_dir / "out.glb")],
            ["tracks", "decimate", str(path), "--error", "0.01",
             "-o", str(self.out_dir / "tracks.json")],
        ])

    def gltf_case(self, choices) -> None:
        tree = mutate(self.gltf, choices)
        path = self.doc_dir / "asset.gltf"
        try:
            text = json.dumps(tree, allow_nan=False)
        except ValueError:
            return
        path.write_bytes(_file_text(text))
        self.check("gltf", choices, [
            ["import", str(path), "-o", str(self.out_dir / "imported.json")],
        ])


def main() -> int:
    workdir, examples, seed = Path(sys.argv[1]), int(sys.argv[2]), int(sys.argv[3])
    resource.setrlimit(resource.RLIMIT_AS, (ADDRESS_SPACE, ADDRESS_SPACE))
    sys.path.insert(0, str(ROOT))
    fuzzer = Fuzzer(workdir)
    options = settings(max_examples=examples, deadline=None, database=None, derandomize=False,
                       suppress_health_check=list(HealthCheck))

    @options
    @given(st.sampled_from(sorted(fuzzer.demos)), MUTATIONS)
    def documents(demo, choices):
        fuzzer.document_case(demo, choices)

    @options
    @given(MUTATIONS)
    def gltf_files(choices):
        fuzzer.gltf_case(choices)

    import random

    random.seed(seed)
    documents()
    gltf_files()
    for failure in fuzzer.failures:
        print(json.dumps(failure))
    return min(len(fuzzer.failures), 100)


if __name__ == "__main__":
    sys.exit(main())
