#!/usr/bin/env bash
# Runs every cargo-fuzz target of fuzz/ (as `cargo fuzz list` names them, so new targets are
# included without editing this script) for N seconds each (default 60).
# Usage: scripts/fuzz.sh [SECONDS]   (needs a nightly toolchain; installs cargo-fuzz if missing)
# SANITIZER=address scripts/fuzz.sh 600   builds with ASan (default: none — generated code is not
# instrumented anyway, and without ASan the targets run several times more executions/s).
set -euo pipefail
secs="${1:-60}"
san="${SANITIZER:-none}"
# One rayon worker per fuzz job: batches compile on the fuzzing thread's core, and parallelism
# comes from libFuzzer's -j jobs (rates in fuzz/README.md are per core).
export RAYON_NUM_THREADS="${RAYON_NUM_THREADS:-1}"
cd "$(dirname "$0")/../fuzz"
if ! cargo +nightly fuzz --version >/dev/null 2>&1; then
    cargo install --locked cargo-fuzz
fi
for target in $(cargo +nightly fuzz list); do
    echo "== fuzzing $target for ${secs}s"
    mkdir -p "corpus/$target"
    cargo +nightly fuzz run -s "$san" "$target" "corpus/$target" -- -max_total_time="$secs" -max_len=4096 -len_control=0 -rss_limit_mb=4096
done
