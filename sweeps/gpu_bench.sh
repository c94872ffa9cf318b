#!/usr/bin/env bash
# The benchmark on a GPU machine (issue 5 §1), as one prepared command for the device tool:
#     run: bash sweeps/gpu_bench.sh   (writes $OUT/bench_gpu.json and $OUT/bench_gpu.md)
# It needs a JAX with CUDA in .venv-gpu (carried, or installed where the machine can reach
# PyPI: pip install -e . "jax[cuda12]"); it refuses to run on a CPU-only JAX, so a CPU figure
# is never recorded as a GPU one.
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PY:-.venv-gpu/bin/python}
OUT=${OUT:-.}
"$PY" - <<'PYEOF'
import jax, sys
if jax.default_backend() != "gpu":
    sys.exit(f"no GPU backend in this JAX ({jax.default_backend()}): not benchmarking")
print("device:", jax.devices()[0].device_kind)
PYEOF
"$PY" -m jaxdem.cli.main bench --quick --all-cores --json "$OUT/bench_gpu.json" \
    --markdown "$OUT/bench_gpu.md"
