#!/usr/bin/env bash
# Installs everything the project needs to build, test and plot on Debian 12.
# Idempotent: when every package is already present it prints nothing and exits 0.
set -euo pipefail

packages=(
  build-essential cmake pkg-config git
  libeigen3-dev
  libfastrtps-dev libfastcdr-dev fastddsgen fastdds-tools
  libtorch-dev libopenblas0-pthread
  libspdlog-dev libyaml-cpp-dev libcli11-dev nlohmann-json3-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  libsqlite3-dev zlib1g-dev
  gnuplot-nox
  python3-numpy python3-yaml
  openssl iproute2
  gdb                  # the launcher saves a hung node's thread stacks before killing it
)
# A one-node Slurm for the Slurm executor's system test (tests/system/slurm).
packages+=(slurmctld slurmd munge slurm-client)
# Eclipse Cyclone DDS (the C library and idlc): the interop test's outside peer (tests/interop).
packages+=(cyclonedds-dev cyclonedds-tools)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done
[ ${#missing[@]} -eq 0 ] && exit 0

echo "install_deps: installing ${missing[*]}"
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -q >/dev/null
$SUDO apt-get install -y -q --no-install-recommends "${missing[@]}" >/tmp/airs_install_deps.log 2>&1 || {
  echo "install_deps: apt-get failed; see /tmp/airs_install_deps.log" >&2
  tail -20 /tmp/airs_install_deps.log >&2
  exit 1
}
echo "install_deps: done"
