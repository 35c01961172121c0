#!/usr/bin/env bash
# Writes OUT: the sweep plan PLAN with its base (../../launch/local.yaml) set
# to the absolute BASE and every `[x, y, z]  # ORACLE_POSITION` set to the best
# position of the airs_oracle result ORACLE_YAML. Fails if the base line is
# missing, or if PLAN marks an Oracle position that could not be set.
#
#   bash scripts/derive_plan.sh PLAN BASE ORACLE_YAML OUT
set -euo pipefail
[ $# -eq 4 ] || { echo "usage: $0 PLAN BASE ORACLE_YAML OUT" >&2; exit 2; }
plan=$1 base=$2 oracle=$3 out=$4
pos=$(python3 -c "import sys, yaml; p = yaml.safe_load(open(sys.argv[1]))['best_position_m']; print('[%s]' % ', '.join('%g' % v for v in p))" "$oracle")
trap 'rm -f "$out.part"' EXIT   # no partial copy left on a failure
sed -e "s|^base: \.\./\.\./launch/local.yaml|base: $base|" \
    -e "s|\[[^]]*\]\( *# ORACLE_POSITION\)|$pos\1|" "$plan" > "$out.part"
grep -q "^base: $base" "$out.part" || { echo "derive_plan: could not set the base of $plan" >&2; exit 1; }
if grep -q "# ORACLE_POSITION" "$plan" && ! grep -q "$pos *# ORACLE_POSITION" "$out.part"; then
  echo "derive_plan: could not set the Oracle position in $plan" >&2; exit 1
fi
mv "$out.part" "$out"
