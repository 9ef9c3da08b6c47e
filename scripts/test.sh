#!/usr/bin/env bash
# Installs what is needed, builds driftflow with its tests, and runs every test.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
bash scripts/build.sh
# A test that hangs fails after 15 minutes instead of holding the run (the slowest takes about
# one minute here).
ctest --test-dir build --output-on-failure --timeout 900 -j "$(nproc)"
