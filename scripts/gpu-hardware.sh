#!/usr/bin/env bash
# The measurements docs/performance.md ("Data-centre GPU") asks for on a
# machine with a hardware GPU: the adapters, the WGSL engine's rate on the
# 60 s survey at 1e5, 1e6 and 1e7 trajectories, its two exact table paths
# side by side, the lane CPU engine on the same machine, and the GPU suite
# (agreement with the CPU, dispatch and work-queue invariance). Each step
# has its own time limit, so one that hangs still leaves the others' logs.
#
#   scripts/gpu-hardware.sh [OUT]   # logs and JSON into OUT (default reports/gpu-hardware)
#
# About 5 minutes after the build on an H100; CI never runs it.
set -uo pipefail
cd "$(dirname "$0")/.."
out="${1:-${OUT:-reports/gpu-hardware}}"
mkdir -p "$out"
export XDG_RUNTIME_DIR="${XDG_RUNTIME_DIR:-/tmp/skysail-xdg}"
mkdir -p "$XDG_RUNTIME_DIR" && chmod 700 "$XDG_RUNTIME_DIR"
bin=./target/release/skysail
bench=scenarios/bench/crop-survey-60s.toml

step() {
    local name=$1 limit=$2
    shift 2
    echo "== $name: $*" | tee -a "$out/steps.log"
    local t0=$SECONDS
    timeout "$limit" "$@" > "$out/$name.out" 2> "$out/$name.err"
    echo "   exit $?, $((SECONDS - t0)) s" | tee -a "$out/steps.log"
}

step build 900 cargo build --release
nvidia-smi > "$out/nvidia-smi.txt" 2>&1
step devices 60 "$bin" devices
for n in 100000 1000000 10000000; do
    step "gpu-$n" 300 "$bin" bench "$bench" --backend gpu --trajectories "$n" --json
done
step tables 300 "$bin" bench "$bench" --compare gpu,gpu:storage --rounds 3 --trajectories 1000000
step cpu-100000 300 "$bin" bench "$bench" --backend cpu --trajectories 100000 --json
step default-survey 300 "$bin" bench scenarios/crop-survey.toml --compare cpu,gpu --rounds 3 --trajectories 100000
SKYSAIL_REQUIRE_GPU=1 step gpu-suite 900 cargo test --release gpu:: -- --nocapture
tail -n 2 "$out"/*.out
