#!/usr/bin/env bash
# Runs tests of this checkout against the tool of another revision: shows that a test fails
# on an earlier release (every test of a fixed defect must). Builds REV's command-line tool in a
# worktree beside this checkout (../driftflow-REV), then runs the ctest tests matching REGEX from
# this checkout's build with DRIFTFLOW_TEST_CLI set to that tool. Tests that link the library
# itself (the C API's, the classes') still test this checkout: only the tool is swapped.
#
#   bash scripts/test-against.sh REV [REGEX]
#   bash scripts/test-against.sh a2315d3 'output fault|input fault|serial|usability|docs'
#
# Prints ctest's summary; a test that passes there did not need this checkout's fix.
set -euo pipefail
cd "$(dirname "$0")/.."
rev=${1:?usage: test-against.sh REV [REGEX]}
regex=${2:-.}
# shellcheck source=scripts/tool-at.sh
source scripts/tool-at.sh
tool_at "$rev"
[ -x build/tests/driftflow_tests ] || bash scripts/build.sh
DRIFTFLOW_TEST_CLI=$old_tool ctest --test-dir build -R "$regex" -j "$(nproc)" --timeout 120 || true
