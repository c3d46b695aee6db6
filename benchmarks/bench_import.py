"""Start-up cost of a process that learns: wall and CPU time of importing JAX and the learner stack, fresh.

Every job of a plan, every ``motorsynergy train`` and every test process that trains pays this once. Usage::

    python benchmarks/bench_import.py [--repeats 7] [--out FILE.json]

To compare two versions of a dependency, run it once per environment (or with the other version's folder first
on ``PYTHONPATH``). Reported per statement: the median and the minimum wall time over the repeats, the median
CPU time (user + system of the child), and the versions that were imported.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time

STATEMENTS = {
    "python": "pass",
    "ml_dtypes": "import ml_dtypes",
    "jax": "import jax; jax.numpy.zeros(1).block_until_ready()",
    "learner stack": "import jax, flax.linen, optax; import motorsynergy.rl.sac.update",
}
_VERSIONS = "import jax, ml_dtypes, numpy; print(jax.__version__, ml_dtypes.__version__, numpy.__version__)"


def measure(statement: str, repeats: int) -> dict[str, float]:
    walls, cpus = [], []
    for _ in range(repeats):
        before = os.times()
        started = time.perf_counter()
        subprocess.run([sys.executable, "-c", statement], check=True, capture_output=True)
        walls.append(time.perf_counter() - started)
        after = os.times()
        cpus.append(after.children_user - before.children_user + after.children_system - before.children_system)
    return {"wall_median_s": statistics.median(walls), "wall_min_s": min(walls),
            "cpu_median_s": statistics.median(cpus)}


def main() -> int:
    p = argparse.ArgumentParser()
    p.add_argument("--repeats", type=int, default=7)
    p.add_argument("--out")
    args = p.parse_args()
    versions = subprocess.run([sys.executable, "-c", _VERSIONS], check=True, capture_output=True, text=True)
    jax_version, ml_dtypes_version, numpy_version = versions.stdout.split()
    out = {"jax": jax_version, "ml_dtypes": ml_dtypes_version, "numpy": numpy_version, "rows": {}}
    for name, statement in STATEMENTS.items():
        out["rows"][name] = measure(statement, args.repeats)
        row = out["rows"][name]
        print(f"{name:14s} wall {row['wall_median_s']:.2f} s (min {row['wall_min_s']:.2f}), "
              f"CPU {row['cpu_median_s']:.2f} s", flush=True)
    print(f"jax {jax_version}, ml_dtypes {ml_dtypes_version}, numpy {numpy_version}")
    if args.out:
        with open(args.out, "w") as f:
            json.dump(out, f, indent=1)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
