#!/usr/bin/env bash
# Installs what is missing, builds, and runs every test (unit, learning,
# system), two at a time. A failing test fails the run: nothing is retried,
# except tests labelled `flaky` (none today), which run after the others and
# up to three times each. Every DDS test has a domain of its own
# (airs_test_domain in tests/CMakeLists.txt), so the parallel tests cannot
# hear each other. Arguments go to both ctest calls (e.g. -L unit, -R security).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install_deps.sh
bash scripts/build.sh
rc=0
ctest --test-dir build --output-on-failure -j2 -LE flaky "$@" || rc=$?
# A label no test carries selects nothing, which ctest reports as success.
ctest --test-dir build --output-on-failure -j2 -L flaky --repeat until-pass:3 "$@" || rc=$?
exit "$rc"
