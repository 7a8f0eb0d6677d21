#!/usr/bin/env bash
# Runs every fuzz target for SECONDS seconds (default 60) and fails on any crash, printing the
# executions per target. Usage: fuzz/run.sh [SECONDS]
# Needs the nightly toolchain (cargo-fuzz builds with sanitizers); installs cargo-fuzz if missing.
# A crash leaves its input in fuzz/artifacts/TARGET/; reproduce with
#   cargo +nightly fuzz run TARGET fuzz/artifacts/TARGET/crash-...
set -euo pipefail
cd "$(dirname "$0")"
secs="${1:-60}"
if ! rustup toolchain list | grep -q '^nightly'; then
  echo "fuzz/run.sh: the nightly toolchain is missing (rustup toolchain install nightly)" >&2
  exit 1
fi
if ! cargo fuzz --version >/dev/null 2>&1; then
  echo "fuzz/run.sh: installing cargo-fuzz"
  cargo install cargo-fuzz --locked
fi
cargo +nightly fuzz build
summary=""
for t in clip raster frame; do
  mkdir -p "corpus/$t"
  log=$(mktemp)
  if ! cargo +nightly fuzz run "$t" -- -max_total_time="$secs" -print_final_stats=1 >"$log" 2>&1; then
    tail -60 "$log"
    echo "fuzz/run.sh: target $t crashed; the input is in fuzz/artifacts/$t/" >&2
    exit 1
  fi
  runs=$(grep -Eo 'Done [0-9]+ runs' "$log" | grep -Eo '[0-9]+' || true)
  if [ -z "$runs" ]; then
    tail -30 "$log"
    echo "fuzz/run.sh: target $t did not report its runs" >&2
    exit 1
  fi
  summary+="$t: $runs executions in ${secs}s"$'\n'
  rm -f "$log"
done
printf '%s' "$summary"
echo "fuzz/run.sh: no crash"
