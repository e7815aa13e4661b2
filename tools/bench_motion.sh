#!/usr/bin/env bash
# Benchmark of motion blur (issue 12), before and after in one run: the teapot crossing the frame
# fast (scenes/teapot-motion.json, about half the frame's width in 1/48 s) rendered still
# (--no-motion-blur), blurred with time-interval bounds (the default), and blurred with the
# motion factor off (--motion-factor 0: diced at the shading rate however it blurs), by this
# checkout's renderer and a baseline revision's (default main), runs interleaved so the
# machine's noise hits both alike. Prints per variant and binary the best render time of RUNS
# runs, its ratio to the same binary's still frame, micropolygons, sample tests per
# micropolygon, shade and hide thread time and peak memory, and whether the two binaries wrote
# the same EXR (the hider's speed work should not change an image).
#
# Usage: tools/bench_motion.sh [BASELINE_REV [SCENE.json]]   (default: $BASELINE_REV, else
# main; scenes/teapot-motion.json)
# Environment: RUNS (default 3), RES (default 1920x1080), PIXEL_SAMPLES (default 8 here),
# SHADING_RATE (1), NO_INTERVALS=1 adds the blurred frame without interval bounds
# (--time-intervals 1, minutes at 1080p), BASELINE_TARGET_DIR (where the baseline is built;
# default a temporary folder; give one to keep the build for the next run), CARGO_TARGET_DIR
# (as cargo uses it), NEW_BINARY and BASE_BINARY (renderers already built, used instead of
# building this checkout's and the baseline's: two release builds take half an hour on a
# loaded 2-core machine; the baseline is then named by BASELINE_REV as given).
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
PIXEL_SAMPLES="${PIXEL_SAMPLES:-8}"
# shellcheck source=tools/bench_common.sh
source "$root/tools/bench_common.sh"

baseline_rev="${1:-${BASELINE_REV:-main}}"
scene="${2:-scenes/teapot-motion.json}"

with_temporary_folder
if [ -n "${NEW_BINARY:-}" ]; then
    cp "$NEW_BINARY" "$tmp/reyes-new"
else
    release_binary
    cp "$bin" "$tmp/reyes-new"
fi
if [ -n "${BASE_BINARY:-}" ]; then
    cp "$BASE_BINARY" "$tmp/reyes-base"
    base_commit="$(git -C "$root" rev-parse --short "$baseline_rev")"
else
    baseline_binary "$baseline_rev"
fi
new_commit="$(git -C "$root" rev-parse --short HEAD)"

# name|flags
variants=(
    "still|--no-motion-blur"
    "blurred|"
    "blurred, motion factor 0|--motion-factor 0"
)
if [ "${NO_INTERVALS:-0}" = 1 ]; then
    variants+=("blurred, no interval bounds|--time-intervals 1")
fi

rows=()
declare -A still_s
for variant in "${variants[@]}"; do
    name="${variant%%|*}"
    read -r -a flags <<<"${variant#*|}"
    declare -A best=() best_json=()
    for run in $(seq 1 "$runs"); do
        for which in base new; do
            json="$tmp/run.json"
            "$tmp/reyes-$which" render "$scene" -o "$tmp/$which.exr" -q --stats-json "$json" \
                --res "$res" --pixel-samples "$pixel_samples" --shading-rate "$shading_rate" \
                ${flags[@]+"${flags[@]}"}
            s="$(stat_json "$json" render_time_s 1 .3f)"
            echo "$name, $which run $run: $s s" >&2
            if [ -z "${best[$which]:-}" ] || awk -v a="$s" -v b="${best[$which]}" 'BEGIN { exit !(a < b) }'; then
                best[$which]="$s"
                best_json[$which]="$tmp/best-$which.json"
                cp "$json" "${best_json[$which]}"
            fi
        done
    done
    same="differ"
    cmp -s "$tmp/base.exr" "$tmp/new.exr" && same="same"
    for which in base new; do
        [ -z "${still_s[$which]:-}" ] && still_s[$which]="${best[$which]}"
        j="${best_json[$which]}"
        mpolys="$(stat_json "$j" micropolygons)"
        tests="$(stat_json "$j" sample_tests_per_micropolygon 1 .1f)"
        hide="$(stat_json "$j" hide_time_s 1 .2f)"
        shade="$(stat_json "$j" shade_time_s 1 .2f)"
        rss="$(stat_json "$j" peak_rss_bytes 1048576 .0f)"
        rows+=("$(awk -v n="$name" -v w="$which" -v s="${best[$which]}" -v still="${still_s[$which]}" \
            -v mp="$mpolys" -v t="$tests" -v h="$hide" -v sh="$shade" -v rss="${rss:-?}" \
            -v same="$same" 'BEGIN {
            printf "| %-26s | %-4s | %8.2f | %5.2f× | %13d | %8s | %7s | %7s | %7s | %-6s |", n, w, s, s / still, mp, t, sh, h, rss, same
        }')")
    done
done

echo
echo "$scene: reyes render --res $res --pixel-samples $pixel_samples --shading-rate $shading_rate," \
     "$(nproc) cores ($(uname -m)), best of $runs runs; base = $baseline_rev ($base_commit)," \
     "new = $new_commit"
echo
echo "| variant                    | rev  | render s | ×still | micropolygons | tests/µp | shade s | hide s  | RSS MiB | EXR    |"
echo "| -------------------------- | ---- | -------- | ------ | ------------- | -------- | ------- | ------- | ------- | ------ |"
for row in "${rows[@]}"; do
    echo "$row"
done
echo
echo "render s: the bucket phase (render_time_s); ×still: over the same binary's still frame;"
echo "shade s and hide s: thread time in shading and in the hider, summed over threads;"
echo "tests/µp: point-in-micropolygon tests per micropolygon; EXR: whether base and new wrote"
echo "the same file (last run)."
