#!/usr/bin/env bash
# Benchmark, before and after in one run: this checkout's renderer against a baseline revision's
# (default `main`), on the bundled teapot and Cornell box at 4×4 and 8×8 pixel samples (the box
# also at shading rate 4), the Utah
# teapot OBJ and the textured Duck at 4×4, and the subdivided Suzanne at shading rates 1 and 4,
# all at 1920×1080. Prints one table row per scene and binary: render time (best of RUNS),
# micropolygons shaded and diced per covered pixel, shaded micropolygons per second per thread,
# sample tests per second per thread, peak RSS and thread scaling from 1 to 2 threads.
#
# Usage: tools/bench.sh [BASELINE_REV]     (default: $BASELINE_REV, else main)
# Environment: RUNS (renders per measurement, best kept; default 3), RES (default 1920x1080),
# SCALING (0 skips the one-thread renders; default 1), BASELINE_TARGET_DIR (where the baseline
# is built; default a temporary folder removed at the end, give one to keep the build for the
# next run), BASELINE_BIN (a reyes binary already built from BASELINE_REV, used instead of
# building it), CARGO_TARGET_DIR (as cargo uses it).
#
# The baseline is built in a temporary `git worktree` with its own target folder, as
# tools/bench_pattern.sh does. Figures come from the statistics `reyes render --stats-json`
# writes (src/stats.rs): render s is the bucket phase; shade Mµp/s/t is micropolygons shaded per
# second of one thread's dice + shade time; tests M/s/t is sample tests per second of one
# thread's hide time; a baseline without diced-but-unshaded counts diced what it shaded. Scenes
# from ../shared are skipped with a note when it is absent. Needs python3 (standard library).
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
# shellcheck source=tools/bench_common.sh
source "$root/tools/bench_common.sh"

baseline_rev="${1:-${BASELINE_REV:-main}}"
scaling="${SCALING:-1}"
shared="${REYES_SHARED_DIR:-$root/../shared}"

with_temporary_folder

new_and_baseline_binaries "$baseline_rev"

# name | needs ../shared | reyes render arguments
jobs=(
    "teapot 4x4|0|scenes/teapot.json --pixel-samples 4"
    "teapot 8x8|0|scenes/teapot.json --pixel-samples 8"
    "cornell 4x4|0|scenes/cornell-box.json --pixel-samples 4"
    "cornell 8x8|0|scenes/cornell-box.json --pixel-samples 8"
    "cornell sr 4|0|scenes/cornell-box.json --pixel-samples 4 --shading-rate 4"
    "teapot OBJ 4x4|1|$shared/assets/obj/utah-teapot/teapot.obj --pixel-samples 4"
    "Duck 4x4|1|--case $shared/cases/duck-key-light.json --pixel-samples 4"
    "suzanne subdiv sr 1|1|--case $shared/cases/suzanne-subdiv.json --pixel-samples 4"
    "suzanne subdiv sr 4|1|--case $shared/cases/suzanne-subdiv.json --pixel-samples 4 --shading-rate 4"
)

# Renders job arguments $3.. with binary $1 into stats file $2.
render() {
    local binary="$1" json="$2"
    shift 2
    # shellcheck disable=SC2068
    "$binary" render $@ --res "$res" -o "$tmp/out.exr" -q --stats-json "$json"
}

rows="$tmp/rows.tsv"
: >"$rows"
i=0
for job in "${jobs[@]}"; do
    IFS='|' read -r name needs_shared args <<<"$job"
    i=$((i + 1))
    if [ "$needs_shared" = 1 ] && [ ! -d "$shared/assets" ]; then
        echo "skipped: $name (../shared/assets not found)" >&2
        continue
    fi
    case "$args" in *--shading-rate*) ;; *) args="$args --shading-rate $shading_rate" ;; esac
    for which in base new; do
        best="$tmp/$i.$which.best.json"
        for run in $(seq 1 "$runs"); do
            json="$tmp/$i.$which.$run.json"
            render "$tmp/reyes-$which" "$json" "$args"
            t="$(stat_json "$json" render_time_s)"
            echo "$name, $which run $run: render $t s" >&2
            if [ ! -f "$best" ] || awk -v a="$t" -v b="$(stat_json "$best" render_time_s)" 'BEGIN { exit !(a < b) }'; then
                cp "$json" "$best"
            fi
        done
        one=""
        if [ "$scaling" != 0 ]; then
            one="$tmp/$i.$which.one.json"
            render "$tmp/reyes-$which" "$one" "$args --threads 1"
        fi
        printf '%s\t%s\t%s\t%s\n' "$name" "$which" "$best" "$one" >>"$rows"
    done
done

echo
echo "reyes render --res $res, shading rate $shading_rate unless given; $(nproc) cores" \
     "($(uname -m)); best of $runs runs; base = $baseline_rev ($base_commit), new = $new_commit"
echo
python3 - "$rows" <<'PY'
import json, sys

print("| scene | rev | render s | µpolys/covered px (shaded / diced) | shade Mµp/s/thread "
      "| sample tests M/s/thread | peak RSS MiB | scaling 1→2 threads |")
print("| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: |")
for line in open(sys.argv[1]):
    name, which, best, one = line.rstrip("\n").split("\t")
    s = json.load(open(best))
    covered = max(s["covered_pixels"], 1.0)
    shaded = s["micropolygons"] / covered
    diced = (s["micropolygons"] + s.get("micropolygons_unshaded", 0)) / covered
    tests = s["sample_tests"] / max(s["hide_time_s"], 1e-9) / 1e6
    rss = s["peak_rss_bytes"]
    rss = f"{rss / 2**20:.0f}" if rss is not None else "n/a"
    scale = "n/a"
    if one:
        scale = f"{json.load(open(one))['render_time_s'] / max(s['render_time_s'], 1e-9):.2f}×"
    print(f"| {name} | {which} | {s['render_time_s']:.3f} | {shaded:.2f} / {diced:.2f} "
          f"| {s['shading_rate_per_thread'] / 1e6:.2f} | {tests:.0f} | {rss} | {scale} |")
PY
