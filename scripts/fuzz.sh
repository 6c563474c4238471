#!/usr/bin/env bash
# Builds the libFuzzer targets (clang, ASan + UBSan, in build-fuzz/) and fuzzes each reader of
# outside input for SECONDS (default 60) from the seed corpus in fuzz/corpus/<target>/.
#   bash scripts/fuzz.sh [SECONDS] [TARGET...]
#   bash scripts/fuzz.sh --ci      first every seed and every input that once crashed a reader
#                                  (fuzz/regressions/), under ASan + UBSan: any failure fails;
#                                  then a fixed number of new inputs per target from seed 1
#                                  (about 60 s each): a crash there is reported with its input
#                                  (build-fuzz/crashes/) but does not fail the run, since
#                                  libFuzzer's search differs from machine to machine (pointer
#                                  values reach its mutations) and a third-party reader's new
#                                  crash must not block unrelated work: it becomes a regression
# New inputs go to build-fuzz/corpus/<target>/ (the repository's seeds are not touched); a crash
# leaves its input in build-fuzz/crashes/<target>/ and the script fails. The totals are printed
# at the end and written to build-fuzz/fuzz_totals.txt.
set -euo pipefail
cd "$(dirname "$0")/.."
CI_MODE=0
if [ "${1:-}" = "--ci" ]; then
  CI_MODE=1
  shift
  SECONDS_PER_TARGET=150  # a cap only
else
  SECONDS_PER_TARGET="${1:-60}"
  shift || true
fi
# Inputs per target in --ci mode (measured: about 45-60 s each here).
declare -A CI_RUNS=([calibration_yaml]=250000 [calibration_txt]=250000 [pfm]=250000 [pcd]=250000
                    [gwm]=200000 [bt]=150000 [scene]=300000 [steps]=250000 [tum]=1000000 [urdf]=100000
                    [kitti_calib]=1000000 [euroc_sensor]=250000 [euroc_csv]=800000 [pose_file]=700000
                    [robot_config]=250000 [courses]=250000 [run_record]=400000)
bash scripts/deps.sh
SUDO=""
[ "$(id -u)" -ne 0 ] && SUDO=sudo
if ! command -v clang++ >/dev/null 2>&1 || ! dpkg-query -W -f='${Status}' libclang-rt-14-dev 2>/dev/null | grep -q "install ok installed"; then
  echo "gridwalk fuzz: installing clang and libFuzzer" >&2
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends clang libclang-rt-14-dev >&2
fi
B=build-fuzz
CC=clang CXX=clang++ cmake -S . -B "$B" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DGRIDWALK_FUZZ=ON \
  -DGRIDWALK_BUILD_TESTS=OFF -DGRIDWALK_BUILD_BENCHMARKS=OFF -DGRIDWALK_REPORT_VIEWER=OFF \
  -DGRIDWALK_WERROR=OFF >&2
cmake --build "$B" -j2 --target fuzz_all >&2
TARGETS=("$@")
if [ ${#TARGETS[@]} -eq 0 ]; then
  TARGETS=(calibration_yaml calibration_txt pfm pcd gwm bt scene steps tum urdf kitti_calib
           euroc_sensor euroc_csv pose_file robot_config courses run_record)
fi
export ASAN_OPTIONS="detect_leaks=1:abort_on_error=1:symbolize=1"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
export GRIDWALK_NO_STDERR_CAPTURE=1  # sanitizer reports go to stderr
: > "$B/fuzz_totals.txt"
failed=0
if [ "$CI_MODE" -eq 1 ]; then
  # Replay: deterministic, blocking.
  for t in "${TARGETS[@]}"; do
    inputs=("fuzz/corpus/$t")
    [ -d "fuzz/regressions/$t" ] && inputs+=("fuzz/regressions/$t")
    if ! "$B/fuzz/fuzz_$t" -runs=0 -timeout=20 -rss_limit_mb=4096 "${inputs[@]}" \
        >"$B/replay_$t.log" 2>&1; then
      echo "$t: a saved input fails (see $B/replay_$t.log)" | tee -a "$B/fuzz_totals.txt" >&2
      grep -a -m 8 -E "ERROR|SUMMARY|uncaught|terminate|what\(\)|runtime error|in gridwalk" "$B/replay_$t.log" >&2 || true
      failed=1
    fi
  done
  [ "$failed" -eq 0 ] && echo "replay: every seed and regression input read with a named error or none" | tee -a "$B/fuzz_totals.txt" >&2
fi
replay_failed=$failed
for t in "${TARGETS[@]}"; do
  mkdir -p "$B/corpus/$t" "$B/crashes/$t"
  log="$B/fuzz_$t.log"
  regressions=()  # the inputs that once crashed a reader seed its run too
  [ -d "fuzz/regressions/$t" ] && regressions=("fuzz/regressions/$t")
  mode=()
  if [ "$CI_MODE" -eq 1 ]; then
    rm -rf "${B:?}/corpus/$t" && mkdir -p "$B/corpus/$t"
    mode=(-seed=1 -runs="${CI_RUNS[$t]}")
  fi
  set +e
  "$B/fuzz/fuzz_$t" ${mode[@]+"${mode[@]}"} -max_total_time="$SECONDS_PER_TARGET" -timeout=20 -rss_limit_mb=4096 \
    -max_len=65536 -print_final_stats=1 -artifact_prefix="$B/crashes/$t/" \
    "$B/corpus/$t" "fuzz/corpus/$t" ${regressions[@]+"${regressions[@]}"} >"$log" 2>&1
  rc=$?
  set -e
  runs=$(grep -a -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' || echo 0)
  crashes=$(find "$B/crashes/$t" -type f | wc -l)
  secs=$(grep -a -o 'Done [0-9]* runs in [0-9]* second' "$log" | grep -o 'in [0-9]*' | grep -o '[0-9]*' || echo "$SECONDS_PER_TARGET")
  line="$t: ${runs:-0} executions in ${secs:-?} s, exit $rc, crash inputs $crashes"
  echo "$line" | tee -a "$B/fuzz_totals.txt" >&2
  if [ "$rc" -ne 0 ] || [ "$crashes" -ne 0 ]; then
    failed=1
    grep -a -m 8 -E "ERROR|SUMMARY|uncaught|terminate|what\(\)|runtime error|in gridwalk" "$log" >&2 || tail -20 "$log" >&2
  fi
done
if [ "$CI_MODE" -eq 1 ]; then
  if [ "$failed" -ne 0 ] && [ "$replay_failed" -eq 0 ]; then
    echo "NEW CRASH found by fuzzing (not failing CI; add the input to fuzz/regressions/ and fix):" >&2
    find "$B/crashes" -type f >&2
  fi
  exit "$replay_failed"
fi
exit $failed
