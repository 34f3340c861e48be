#!/bin/sh
# fuzz/run.sh TARGET|all MINUTES [JOBS]: builds the libFuzzer binaries (clang, ASan + UBSan,
# in build-fuzz/ beside build/) when needed, then fuzzes each target for MINUTES minutes,
# JOBS targets at a time (default 1). The checked-in corpus fuzz/corpus/TARGET/ is read but
# not written: new entries go to a scratch folder, build-fuzz/work/TARGET/new/ (ignored by
# git, like every build folder), crashes to build-fuzz/work/TARGET/ (crash-*, leak-*,
# timeout-*, oom-*). At the end
# it prints per target: executions, coverage and features, new corpus entries, crashes.
# MINUTES 0 only builds. HOCT_FUZZ_TIMEOUT (seconds, default 10) is libFuzzer's -timeout: raise it
# when the fuzzers run at a low priority beside other work, which can starve one of CPU for
# longer than that (a "timeout" that replays in a fraction of a second alone).
# To keep what was found: fuzz/run.sh merge TARGET|all (minimises fuzz/corpus/TARGET/ together
# with the new entries and the seeds, -merge=1) and copy reproducers into
# fuzz/crashers/TARGET/ (fuzz/README.md). fuzz/run.sh seeds regenerates the seeds
# (make_seeds.py: tests/bad/ and small CLI-generated volumes) into build-fuzz/work/seeds/.
set -eu
here=$(cd "$(dirname "$0")" && pwd)
root=$(dirname "$here")
build=${HOCT_FUZZ_BUILD:-$root/build-fuzz}
work=${HOCT_FUZZ_WORK:-$build/work}
targets="nrrd nhdr nifti nifti_gz mha vtk raw hoct focus roundtrip scene"

usage() {
  echo "usage: $0 TARGET|all MINUTES [JOBS]  |  $0 merge TARGET|all  |  $0 seeds" >&2
  echo "targets: $targets" >&2
  exit 2
}
[ $# -ge 1 ] || usage
[ $# -ge 2 ] || [ "$1" = seeds ] || usage

build_fuzzers() {
  if [ ! -f "$build/CMakeCache.txt" ]; then
    cmake -S "$root" -B "$build" -DCMAKE_C_COMPILER=clang -DHOCT_DICOM=OFF \
      -DCMAKE_BUILD_TYPE=RelWithDebInfo \
      -DHOCT_SANITIZE=ON -DHOCT_FUZZ=ON >/dev/null
  fi
  set --
  for t in $targets; do set -- "$@" --target "fuzz_$t"; done
  cmake --build "$build" -j2 "$@" >"$work/build.log" 2>&1 || {
    tail -30 "$work/build.log" >&2
    exit 1
  }
}

mkdir -p "$work"
if [ "$1" = seeds ]; then
  cli=$root/build/hoct
  [ -x "$cli" ] || { echo "$0: build the CLI first ($cli)" >&2; exit 1; }
  rm -rf "$work/seeds"
  python3 "$here/make_seeds.py" "$cli" "$work/seeds"
  exit 0
fi
if [ "$1" = merge ]; then
  sel=$2
  [ "$sel" = all ] && sel=$targets
  build_fuzzers
  for t in $sel; do
    mkdir -p "$work/$t/new" "$work/$t/merged" "$here/corpus/$t"
    rm -f "$work/$t/merged"/* "$work/$t/merge.ctl"
    seeds=""
    [ -d "$work/seeds/$t" ] && seeds="$work/seeds/$t"
    # -merge=1 into a scratch folder (edges only, -use_counters=0), then at most
    # HOCT_FUZZ_CAP (default 20) inputs per target chosen greedily by the edges they add
    (cd "$work/$t" && "$build/fuzz/fuzz_$t" -merge=1 -use_counters=0 -timeout=10 \
      -rss_limit_mb=2048 -merge_control_file="$work/$t/merge.ctl" "$work/$t/merged" \
      "$here/corpus/$t" "$work/$t/new" $seeds >"$work/$t/merge.log" 2>&1) || {
      tail -20 "$work/$t/merge.log" >&2
      exit 1
    }
    rm -rf "$work/$t/capped"
    kept=$(python3 "$here/corpus_cap.py" "$work/$t/merge.ctl" "${HOCT_FUZZ_CAP:-20}" "$work/$t/capped")
    rm -f "$here/corpus/$t"/*
    cp "$work/$t/capped"/* "$here/corpus/$t/"
    echo "$t: $kept"
    echo "    $(ls "$here/corpus/$t" | wc -l) files, $(cat "$here/corpus/$t"/* | wc -c) bytes"
  done
  exit 0
fi

sel=$1
minutes=$2
jobs=${3:-1}
[ "$sel" = all ] && sel=$targets
for t in $sel; do
  case " $targets " in *" $t "*) ;; *) usage ;; esac
done
build_fuzzers
[ "$minutes" -gt 0 ] || exit 0
secs=$((minutes * 60))

run_one() {
  t=$1
  d="$work/$t"
  mkdir -p "$d/new" "$here/corpus/$t"
  date +%s >"$d/start"
  # new units go to the first folder (scratch); the checked-in corpus is only read
  (cd "$d" && ASAN_OPTIONS=detect_leaks=1:abort_on_error=0 UBSAN_OPTIONS=print_stacktrace=1 \
    "$build/fuzz/fuzz_$t" -max_total_time="$secs" -timeout="${HOCT_FUZZ_TIMEOUT:-10}" -rss_limit_mb=2048 \
    -print_final_stats=1 -artifact_prefix="$d/" "$d/new" "$here/corpus/$t" \
    >"$d/fuzz.log" 2>&1) || true
  date +%s >"$d/end"
}

report() {
  t=$1
  d="$work/$t"
  log="$d/fuzz.log"
  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
  [ -n "$execs" ] || execs=$(grep -o '#[0-9]*' "$log" | tail -1 | tr -d '#')
  cov=$(grep -oE 'cov: [0-9]+ ft: [0-9]+' "$log" | tail -1)
  newu=$(sed -n 's/^stat::new_units_added: *//p' "$log" | tail -1)
  arts=$(ls "$d" | grep -cE '^(crash|leak|timeout|oom|slow-unit)-' || true)
  secs_run=$(($(cat "$d/end") - $(cat "$d/start")))
  echo "$t: ${secs_run} s, ${execs:-?} execs, ${cov:-cov ?}, ${newu:-?} new units," \
    "$arts artifacts$( [ "$arts" -gt 0 ] && echo ": $(ls "$d" | grep -E '^(crash|leak|timeout|oom)-' | tr '\n' ' ')")"
  grep -m1 -E 'ERROR: (AddressSanitizer|LeakSanitizer|libFuzzer)|runtime error|deadly signal' \
    "$log" | sed 's/^/    /' || true
}

set -- $sel
while [ $# -gt 0 ]; do
  batch=""
  i=0
  while [ $# -gt 0 ] && [ $i -lt "$jobs" ]; do
    run_one "$1" &
    batch="$batch $1"
    shift
    i=$((i + 1))
  done
  wait
  for t in $batch; do report "$t"; done
done
