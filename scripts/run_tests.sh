#!/usr/bin/env bash
# Installs what is missing, builds, and runs every test (unit, learning,
# system), two at a time. A failing test fails the run: nothing is retried.
# Every DDS test has a domain of its own (airs_test_domain in
# tests/CMakeLists.txt), so the parallel tests cannot hear each other.
# Arguments go to ctest (e.g. -L unit, -R security).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install_deps.sh
bash scripts/build.sh
# --no-tests=error: a filter that selects nothing is a failure, not a pass.
exec ctest --test-dir build --output-on-failure -j2 --no-tests=error "$@"
