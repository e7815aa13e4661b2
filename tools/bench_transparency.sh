#!/usr/bin/env bash
# Benchmark of the A-buffer (issue 14): ten planes covering the whole frame, one behind the
# other, at 1920×1080 and 8×8 pixel samples, rendered semi-transparent (each 25% opaque, so every
# sample keeps all ten points: 0.75¹⁰ is far above 1 − othreshold) and the same frame opaque (the
# nearest plane hides the rest), in one run so the machine's noise hits both alike. Prints the
# best render time of RUNS runs, its ratio to the opaque frame, visible points per sample (mean
# and most), the visible-point lists' peak per bucket and the process's peak RSS.
#
# Usage: tools/bench_transparency.sh
# Environment: RUNS (default 3), RES (default 1920x1080), PIXEL_SAMPLES (default 8 here),
# SHADING_RATE (1), LAYERS (10), OPACITY (0.25), CARGO_TARGET_DIR (as cargo uses it).
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
PIXEL_SAMPLES="${PIXEL_SAMPLES:-8}"
# shellcheck source=tools/bench_common.sh
source "$root/tools/bench_common.sh"
layers="${LAYERS:-10}"
opacity="${OPACITY:-0.25}"

release_binary

tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT

# The scene: LAYERS squares of 40 m at 3 m, 4 m, ... from a camera with a 40° field of view
# (each covers the frame), constant grey, opacity OPACITY blended or opaque.
write_scene() {
    python3 - "$1" "$2" "$layers" "$opacity" <<'EOF'
import json, sys
path, mode, layers, opacity = sys.argv[1], sys.argv[2], int(sys.argv[3]), float(sys.argv[4])
h = 20.0
scene = {
    "format": "reyes-scene/1",
    "camera": {"yfov_deg": 40, "look_at": {"eye": [0, 0, 0], "target": [0, 0, -1]}},
    "lights": [],
    "materials": [{"name": "layer", "type": "constant", "color": [0.8, 0.6, 0.4],
                   "opacity": opacity if mode == "blend" else 1.0, "alpha_mode": mode}],
    "objects": [
        {"name": "layer%d" % k, "material": "layer",
         "primitive": {"type": "bilinear_patches",
                       "points": [[-h, -h, -z], [h, -h, -z], [-h, h, -z], [h, h, -z]]}}
        for k, z in enumerate(3.0 + k for k in range(layers))
    ],
}
json.dump(scene, open(path, "w"))
EOF
}

rows=()
opaque_s=""
for mode in opaque blend; do
    scene="$tmp/$mode.json"
    write_scene "$scene" "$mode"
    best_json="$tmp/best-$mode.json"
    best_render "$best_json" "$mode" "$scene" -o "$tmp/out.exr" --res "$res" \
        --pixel-samples "$pixel_samples" --shading-rate "$shading_rate"
    best="$(stat_json "$best_json" render_time_s 1 .3f)"
    [ -z "$opaque_s" ] && opaque_s="$best"
    mean="$(stat_json "$best_json" visible_points_per_sample 1 .2f)"
    most="$(stat_json "$best_json" max_visible_points)"
    lists="$(stat_json "$best_json" peak_list_bytes 1048576 .1f)"
    hide="$(stat_json "$best_json" hide_time_s 1 .2f)"
    occluded="$(stat_json "$best_json" grids_occluded)"
    rss="$(stat_json "$best_json" peak_rss_bytes 1048576 .0f)"
    name="$layers layers, $mode"
    [ "$mode" = blend ] && name="$layers layers, $opacity opaque"
    rows+=("$(awk -v n="$name" -v s="$best" -v o="$opaque_s" -v m="$mean" -v x="$most" \
        -v l="$lists" -v h="$hide" -v c="$occluded" -v rss="${rss:-?}" 'BEGIN {
        printf "| %-22s | %8.2f | %6.2f× | %6s | %4s | %9s | %7s | %13s | %7s |", n, s, s / o, m, x, l, h, c, rss
    }')")
done

echo
echo "reyes render --res $res --pixel-samples $pixel_samples --shading-rate $shading_rate," \
     "$(nproc) cores ($(uname -m)), best of $runs runs"
echo
echo "| frame                  | render s | ×opaque | points | most | lists MiB | hide s  | grids skipped | RSS MiB |"
echo "| ---------------------- | -------- | ------- | ------ | ---- | --------- | ------- | ------------- | ------- |"
for row in "${rows[@]}"; do
    echo "$row"
done
echo
echo "render s: the bucket phase (render_time_s); points: visible points per sample (mean, and"
echo "most); lists MiB: the most visible-point list storage one bucket held; hide s: thread time"
echo "in the hider; grids skipped: bucket visits skipped as hidden behind what was sampled."
