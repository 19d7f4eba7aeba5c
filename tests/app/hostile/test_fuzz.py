"""Hostile documents and glTF files through the whole command line (see fuzz_driver.py)."""

import json
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[3]


def test_fuzzed_documents_and_gltf_files_are_refused_cleanly(tmp_path):
    env = {**os.environ, "OPENBLAS_NUM_THREADS": "1", "PYTHONHASHSEED": "0"}
    result = subprocess.run(
        [sys.executable, "-m", "tests.app.hostile.fuzz_driver", str(tmp_path), "40", "8"],
        cwd=ROOT, env=env, capture_output=True, text=True, timeout=600,
    )
    failures = [json.loads(line) for line in result.stdout.splitlines() if line.startswith("{")]
    summary = "\n".join(f"{f['kind']} {f['argv']}: {f['reason']}\n{f['detail']}\n{f['case']}"
                        for f in failures[:5])
    assert result.returncode == 0 and not failures, summary or result.stderr[-3000:]
