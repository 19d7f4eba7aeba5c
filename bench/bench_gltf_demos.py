"""glTF export of the bundled demos in both sampler modes: keys, worst error and time.

For each demo and each ``--interpolation`` mode (``auto``: exact where possible,
within 1e-5 of the camera height; ``linear``: LINEAR / STEP only, slerp and
nlerp within 1e-4 of it) prints the channels, keys, the worst measured channel
error relative to its tolerance, and the export's CPU time (the best of
``--repeat`` runs; CPU time is the steadier figure on a shared machine).

Run: ``.venv/bin/python bench/bench_gltf_demos.py [--repeat 3]``.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from app.document import load  # noqa: E402
from app.interchange.gltf_export import export_gltf  # noqa: E402

ASSETS = Path(__file__).resolve().parents[1] / "assets"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    print(f"{'demo':9} {'mode':7} {'channels':>8} {'keys':>6} {'worst/tol':>9} {'CPU s':>7}")
    with tempfile.TemporaryDirectory() as folder:
        for name in ("ball", "lamp", "pendulum", "tail"):
            doc = load(ASSETS / f"{name}.json")
            for mode in ("auto", "linear"):
                best = float("inf")
                for _ in range(args.repeat):
                    start = time.process_time()
                    export_gltf(doc, Path(folder) / "out.glb", base_dir=ASSETS,
                                interpolation=mode)
                    best = min(best, time.process_time() - start)
                result = export_gltf(doc, Path(folder) / "out.glb", base_dir=ASSETS,
                                     interpolation=mode, measure=True)
                ratio = max((c.worst / c.tolerance for c in result.channels
                             if not c.exact and c.tolerance > 0), default=0.0)
                keys = sum(c.keys for c in result.channels)
                print(f"{name:9} {mode:7} {len(result.channels):8d} {keys:6d} {ratio:9.2f} "
                      f"{best:7.2f}")


if __name__ == "__main__":
    main()
