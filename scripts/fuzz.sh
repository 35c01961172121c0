#!/usr/bin/env bash
# Builds the libFuzzer targets of fuzz/ in build-fuzz/ (clang, the whole tree
# with coverage, AddressSanitizer and UndefinedBehaviorSanitizer) and runs each
# from its seed corpus for an equal share of TOTAL inputs. Not part of CI.
#
#   bash scripts/fuzz.sh                 # 1,000,000 inputs over all targets
#   bash scripts/fuzz.sh 200000          # fewer
#   FUZZ_TARGETS="step_outcome dense_net" bash scripts/fuzz.sh 100000
#
# Prints, per target, the inputs executed, the corpus size and any crash (the
# reproducer is saved under build-fuzz/fuzz/artifacts/<target>/; rerun it with
# build-fuzz/fuzz/fuzz_<target> <file>). Exit status 1 if any target crashed.
# The committed seeds (fuzz/corpus/) are never modified: each run works on a
# copy in build-fuzz/fuzz/corpus/.
set -euo pipefail
total=${1:-1000000}
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build=$root/build-fuzz
targets=${FUZZ_TARGETS:-"short_state short_action step_outcome long_state long_action long_outcome policy_weights run_control heartbeat dense_net telemetry_row"}
jobs=${JOBS:-2}

bash "$root/scripts/install_deps.sh"
if ! command -v clang++ >/dev/null && ! command -v clang++-14 >/dev/null; then
  echo "fuzz.sh: installing clang (libFuzzer)"
  SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -q clang >/dev/null
fi
for cc in clang++ clang++-14; do
  if command -v "$cc" >/dev/null; then CXX_BIN=$(command -v "$cc"); break; fi
done
if [[ -z "${CXX_BIN:-}" ]]; then echo "fuzz.sh: clang++ not found" >&2; exit 2; fi

mkdir -p "$build"
san="-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer"
cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER="$CXX_BIN" \
  -DAIRS_BUILD_FUZZ=ON -DAIRS_BUILD_TESTS=OFF -DAIRS_BUILD_BENCH=OFF \
  -DCMAKE_CXX_FLAGS="-fsanitize=fuzzer-no-link $san" \
  -DCMAKE_EXE_LINKER_FLAGS="$san" -DCMAKE_SHARED_LINKER_FLAGS="$san" >"$build/configure.log" 2>&1 \
  || { tail -30 "$build/configure.log"; exit 2; }
nice -n 10 cmake --build "$build" -j"$jobs" --target airs_fuzz_all >"$build/build.log" 2>&1 \
  || { grep -E "error|Error" "$build/build.log" | head -30; exit 2; }

n=$(wc -w <<<"$targets")
per=$(( total / n ))
out=$build/fuzz
crashed=0
printf '%-16s %12s %8s %8s  %s\n' target inputs corpus exec/s result
for t in $targets; do
  work=$out/corpus/$t
  art=$out/artifacts/$t
  mkdir -p "$work" "$art"
  cp -n "$root/fuzz/corpus/$t/"* "$work/" 2>/dev/null || true
  log=$out/logs/$t.log
  mkdir -p "$(dirname "$log")"
  set +e
  ASAN_OPTIONS=allocator_may_return_null=0:detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1 \
    "$out/fuzz_$t" -runs="$per" -print_final_stats=1 -artifact_prefix="$art/" "$work" >"$log" 2>&1
  rc=$?
  set -e
  execs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' || true)
  speed=$(grep -o 'stat::average_exec_per_sec: *[0-9]*' "$log" | grep -o '[0-9]*$' || true)
  corpus=$(find "$work" -type f | wc -l)
  if [[ $rc -eq 0 ]]; then
    result=ok
  else
    crashed=1
    result="CRASH (rc $rc): $(grep -m1 -E 'ERROR: (AddressSanitizer|libFuzzer|UndefinedBehaviorSanitizer)|runtime error|==ERROR' "$log" | cut -c1-120) -> $(ls -t "$art" | head -1)"
  fi
  printf '%-16s %12s %8s %8s  %s\n' "$t" "${execs:-?}" "$corpus" "${speed:-?}" "$result"
  grep -m1 AIRS_FUZZ_DESERIALIZE_THROWS "$log" | sed 's/^/                 note: /' || true
done
echo "logs: $out/logs/"
exit $crashed
