#!/usr/bin/env bash
# Writes DIR/local.yaml: launch/local.yaml on the calibrated scenario
# (scenario_from launch/paper_calibrated.yaml), with the files it names
# relative to itself (the DDS profiles) kept those of launch/.
#
#   bash scripts/calibrated_base.sh DIR
set -euo pipefail
cd "$(dirname "$0")/.."
root=$PWD
[ $# -eq 1 ] || { echo "usage: $0 DIR" >&2; exit 2; }
dir=$1
mkdir -p "$dir"
sed -e "s|^scenario_from: paper.yaml|scenario_from: $root/launch/paper_calibrated.yaml|" \
    -e "s|^launcher:\$|launcher:\n  profiles: $root/launch/dds_profiles.xml|" launch/local.yaml > "$dir/local.yaml.part"
grep -q "^scenario_from: $root/launch/paper_calibrated.yaml" "$dir/local.yaml.part" || { echo "calibrated_base: no scenario_from: paper.yaml line in launch/local.yaml" >&2; exit 1; }
grep -q "^  profiles: $root/launch/dds_profiles.xml" "$dir/local.yaml.part" || { echo "calibrated_base: no launcher: line in launch/local.yaml" >&2; exit 1; }
mv "$dir/local.yaml.part" "$dir/local.yaml"
