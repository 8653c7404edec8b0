#!/usr/bin/env bash
# The suite's property tests (tests/suite/fuzz.rs) with ten times their
# cases (SKYSAIL_FUZZ_SCALE, default 10 here): mutated scenarios, studies,
# tables, records, campaigns, tethers, gates, shards, optimisation files,
# job-array steps, compare inputs and run folders with files added. Prints
# each test's counts; docs/safety.md quotes them.
set -euo pipefail
cd "$(dirname "$0")/.."
export SKYSAIL_FUZZ_SCALE="${SKYSAIL_FUZZ_SCALE:-10}"
export XDG_RUNTIME_DIR="${XDG_RUNTIME_DIR:-/tmp/skysail-xdg}"
mkdir -p "$XDG_RUNTIME_DIR" && chmod 700 "$XDG_RUNTIME_DIR"
time cargo test --release --test suite fuzz:: -- --nocapture --test-threads 1 2>&1 |
    grep -E "generated cases|ran, .* refused|^test |test result"
