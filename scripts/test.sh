#!/usr/bin/env bash
# Sets everything up and runs the whole test suite (slow tests included).
# Extra arguments go to pytest, e.g. scripts/test.sh -m "not slow".
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
export CI=${CI:-1}  # keeps the rerun CLI from printing its analytics notice
# Two test processes (pytest-xdist) by default, one per core of these machines; each test
# file runs whole in one of them (--dist loadfile), so a module's fixtures solve once.
# Measured in docs/benchmarks.md ("Test suite"). SKIJUMP_TEST_WORKERS=0 runs one process.
workers=${SKIJUMP_TEST_WORKERS:-2}
xdist=()
if [ "$workers" != 0 ]; then
  xdist=(-n "$workers" --dist loadfile)
fi
exec .venv/bin/python -m pytest "${xdist[@]}" "$@"
