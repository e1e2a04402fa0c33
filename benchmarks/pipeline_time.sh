#!/usr/bin/env bash
# Time `make figures` on an empty cache and again on the full one, in one run.
# Usage: bash benchmarks/pipeline_time.sh   (uses a scratch cache; .cache is left alone)
set -euo pipefail
cd "$(dirname "$0")/.."
make setup >/dev/null
scratch=$(mktemp -d)
out=$(mktemp -d)
trap 'rm -rf "$scratch" "$out"' EXIT
run() { .venv/bin/python -m pipeline stage=all cache.dir="$scratch" figures.out_dir="$out" >/dev/null 2>&1; }
t0=$(date +%s.%N); run; t1=$(date +%s.%N); run; t2=$(date +%s.%N)
python3 - "$t0" "$t1" "$t2" <<'PY'
import sys
t0, t1, t2 = map(float, sys.argv[1:])
print(f"make figures, empty cache: {t1 - t0:7.1f} s")
print(f"make figures, full cache:  {t2 - t1:7.1f} s")
print(f"cold / warm:               {(t1 - t0) / (t2 - t1):7.1f}")
PY
