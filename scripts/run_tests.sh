#!/usr/bin/env bash
# Installs what is missing, builds, and runs every test (unit, learning,
# system). A test that fails is run once more before it counts as failed:
# with DDS-Security on and an attacker's participant flooding discovery, a
# secured participant's handshake has been seen to stall past the start
# timeout (system.security.unauthenticated, about one run in three on a
# loaded 2-core machine); the log keeps the output of every failed attempt.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install_deps.sh
bash scripts/build.sh
ctest --test-dir build --output-on-failure -j2 --repeat until-pass:2 "$@"
