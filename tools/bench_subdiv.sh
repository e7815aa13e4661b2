#!/usr/bin/env bash
# Benchmark of subdivision surfaces: renders OpenSubdiv's car and bishop control cages
# (../shared/assets/obj/opensubdiv/control_cages, their `t` tags applied) at 1920×1080, 4×4
# pixel samples, shading rate 1, and prints per cage: OpenSubdiv patch-table build time, patches,
# micropolygons, wall time (whole process) and peak resident memory.
#
# Usage: tools/bench_subdiv.sh [CAGE.obj ...]
# Environment: RES (default 1920x1080), PIXEL_SAMPLES (4), SHADING_RATE (1), THREADS (all
# cores), CARGO_TARGET_DIR (as cargo uses it). Figures come from the statistics `reyes render
# --stats-json` writes (src/stats.rs; read with python3). Nothing is installed.
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
# shellcheck source=tools/bench_common.sh
source "$root/tools/bench_common.sh"
cages_dir=../shared/assets/obj/opensubdiv/control_cages
if [ "$#" -gt 0 ]; then
    cages=("$@")
else
    cages=("$cages_dir/catmark_car.obj" "$cages_dir/catmark_bishop.obj")
fi

release_binary
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT
threads=()
[ -n "${THREADS:-}" ] && threads=(--threads "$THREADS")

printf '%-22s %12s %10s %14s %10s %10s\n' cage "patch table" patches micropolygons wall "peak RSS"
for cage in "${cages[@]}"; do
    name="$(basename "$cage" .obj)"
    start=$(date +%s.%N)
    json="$out/$name.stats.json"
    "$bin" render "$cage" --res "$res" --pixel-samples "$pixel_samples" \
        --shading-rate "$shading_rate" "${threads[@]}" -o "$out/$name.png" -q \
        --stats-json "$json" 2>/dev/null
    end=$(date +%s.%N)
    table_ms="$(stat_json "$json" patch_table_time_s 1e-3 .1f)"
    patches="$(stat_json "$json" subdivision_patches)"
    mp="$(stat_json "$json" micropolygons)"
    rss="$(stat_json "$json" peak_rss_bytes 1048576 .1f)"
    rss="${rss:+$rss MiB}"
    wall="$(awk -v a="$start" -v b="$end" 'BEGIN {printf "%.2f s", b - a}')"
    printf '%-22s %9s ms %10s %14s %10s %10s\n' "$name" "$table_ms" "$patches" "$mp" "$wall" "$rss"
done
