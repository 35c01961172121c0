#!/usr/bin/env bash
# Installs what is missing, builds, and runs every test (unit, learning,
# system). A test that fails is run up to twice more before it counts as
# failed: with DDS-Security on and an attacker's participants starting during
# discovery, the learner has been seen to stay unmatched past the 90 s start
# timeout (system.security.unauthenticated and .unauthorised, about one run in
# three on a 2-core machine; the retry then passed). The log keeps the output
# of every failed attempt.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install_deps.sh
bash scripts/build.sh
ctest --test-dir build --output-on-failure -j2 --repeat until-pass:3 "$@"
