#!/usr/bin/env bash
# Re-runs the commands whose results README.md and docs/ quote, stores each
# result under docs/results/ (the command, the file it wrote, and that
# file's content), then rewrites every generated block from them. The
# suite's docs test checks the blocks against these files, so a number
# edited by hand, or a result refreshed without its blocks, fails it.
#
#   scripts/refresh-docs.sh    # a few minutes on 2 CPU cores, the build aside
#
# Needs python3 (to wrap each result) and a release build.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --quiet
export XDG_RUNTIME_DIR="${XDG_RUNTIME_DIR:-/tmp/skysail-xdg}"
mkdir -p "$XDG_RUNTIME_DIR" && chmod 700 "$XDG_RUNTIME_DIR"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

# store NAME COMMAND FILE PATH: keeps the JSON at PATH, the FILE the
# command wrote, as docs/results/NAME.json.
store() {
    python3 - "$1" "$3" "$4" "$2" <<'PY'
import json, sys
name, file, path, command = sys.argv[1:]
with open(path) as f:
    result = json.load(f)
with open(f"docs/results/{name}.json", "w") as f:
    json.dump({"command": command, "file": file, "result": result}, f, indent=1)
    f.write("\n")
PY
    echo "docs/results/$1.json: $2 ($3)"
}

# result NAME FILE COMMAND...: runs `skysail COMMAND... --out $work/NAME`
# and keeps FILE of its folder as docs/results/NAME.json.
declare -A commands
result() {
    local name=$1 file=$2
    shift 2
    flown "$name" "$@"
    store "$name" "skysail $*" "$file" "$work/$name/$file"
}

# flown NAME COMMAND...: runs `skysail COMMAND... --out $work/NAME` for
# `kept` to take files from.
flown() {
    local name=$1
    shift
    ./target/release/skysail "$@" --quiet --out "$work/$name" >/dev/null
    commands[$name]="skysail $*"
}

# kept NAME FROM FILE: keeps FILE of the folder `result FROM` wrote (a study
# case's summary) as docs/results/NAME.json.
kept() {
    store "$1" "${commands[$2]}" "$3" "$work/$2/$3"
}

# printed NAME COMMAND...: keeps the JSON that `skysail COMMAND...` prints.
printed() {
    local name=$1
    shift
    ./target/release/skysail "$@" >"$work/$name.json"
    store "$name" "skysail $*" "stdout" "$work/$name.json"
}

mkdir -p docs/results
result default-run summary.json run scenarios/crop-survey.toml --backend cpu --no-report
result until summary.json run scenarios/crop-survey.toml --backend cpu --no-report \
    --trajectories 250 --until 'success.ci95.half <= 1 %'
result tethered-sweep summary.json run scenarios/tethered-sweep.toml --backend cpu --no-report \
    --trajectories 200
result towed-survey summary.json run scenarios/towed-survey.toml --backend cpu --no-report \
    --trajectories 200
result sail-size study.json sweep scenarios/studies/sail-size.toml --backend cpu
result compare-sail-size compare.json compare \
    "$work/sail-size/cases/c04-sail_scale=1.0-climate=moderate" \
    "$work/sail-size/cases/c06-sail_scale=1.5-climate=moderate"
result q-tradeoff study.json sweep scenarios/studies/q-tradeoff.toml --backend cpu
result free-vs-tethered study.json sweep scenarios/studies/free-vs-tethered.toml --backend cpu
result buoyancy-law study.json sweep scenarios/studies/buoyancy-law.toml --backend cpu
for study in tethered-modes towed-modes; do
    flown $study sweep scenarios/studies/$study.toml --backend cpu
    for mode in combined sail engines; do
        kept $study-$mode $study "$(cd "$work/$study" && ls -d cases/*-mode=$mode)/summary.json"
    done
done
result vertical-balance study.json sweep scenarios/studies/vertical-balance.toml --backend cpu
kept vertical-balance-passive vertical-balance \
    "$(cd "$work/vertical-balance" && ls -d cases/*-altitude=passive-*)/summary.json"
result abandon-window study.json sweep scenarios/studies/abandon-window.toml --backend cpu
printed calm bench --calm --json scenarios/crop-survey.toml
printed coverage bench --coverage 200 --batch 400,1000 --backend cpu --json scenarios/crop-survey.toml
result climates study.json sweep scenarios/studies/climates.toml --backend cpu
for climate in measured fitted; do
    case=$(cd "$work/climates/cases" && ls -d *-climate=$climate)
    result climate-$climate summary.json run "$work/climates/cases/$case/scenario.toml" \
        --backend cpu --no-report --trajectories 2000
done

for opt in optimise-sails optimise-tether; do
    result $opt summary.json optimize scenarios/studies/$opt.toml --backend cpu
    sed -i "s|$work/$opt|reports/optimize/$opt|g" docs/results/$opt.json
    for fig in "$work/$opt"/convergence.svg "$work/$opt"/pareto.svg "$work/$opt"/slice-*.svg; do
        cp "$fig" "docs/figures/$opt-$(basename "$fig")"
    done
done

# The compare command names the case folders where the study writes them.
sed -i "s|$work/sail-size|reports/studies/sail-size|g" docs/results/compare-sail-size.json
sed -i "s|$work/climates|reports/studies/climates|g" docs/results/climate-*.json

SKYSAIL_REFRESH_DOCS=1 cargo test --release --quiet docs:: >/dev/null
echo "generated blocks rewritten; review with: git diff README.md docs/"
