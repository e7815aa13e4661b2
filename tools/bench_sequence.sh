#!/usr/bin/env bash
# Sequence overhead: a turntable of the Duck rendered as one `reyes turntable` process against
# one process per frame (`--frame-range K`), in one run. Prints the wall time of each, the
# time the frames' renders themselves took (buckets and shadow BVH, from --stats-json), and
# the overhead per frame beyond the render as a share of the frame time. One process reads the
# file, decodes the textures and builds the thread pool once; separate processes pay for them
# every frame.
#
# Environment: FRAMES (default 48), RES (640x360), PIXEL_SAMPLES (4), ASSET (the Khronos Duck
# in ../shared/assets).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
source tools/bench_common.sh
frames="${FRAMES:-48}"
res="${RES:-640x360}"
asset="${ASSET:-$root/../shared/assets/gltf/khronos/Duck/glTF-Binary/Duck.glb}"
[ -f "$asset" ] || { echo "no asset at $asset (set ASSET)" >&2; exit 1; }
release_binary
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
flags=(--frames "$frames" --res "$res" --pixel-samples "$pixel_samples" -q)

# Sums the render itself over the per-frame statistics files given: the buckets
# (render_time_s) and the frame's shadow BVH (bvh_build_time_s: tessellated from the frame's
# camera, so built per frame). Everything else a frame takes is overhead: reading and posing
# the file, building the scene (decoding textures, patch tables), writing the images, and for
# separate processes starting one.
render_seconds() {
    python3 -c 'import json,sys
print(sum(json.load(open(f))["render_time_s"] + json.load(open(f))["bvh_build_time_s"]
          for f in sys.argv[1:]))' "$@"
}

mkdir "$work/one" "$work/many"
start=$(date +%s.%N)
"$bin" turntable "$asset" "${flags[@]}" -o "$work/one/tt.####.png" \
    --stats-json "$work/one/stats.####.json"
one_wall=$(echo "$(date +%s.%N) - $start" | bc)
start=$(date +%s.%N)
for k in $(seq 1 "$frames"); do
    "$bin" turntable "$asset" "${flags[@]}" --frame-range "$k" -o "$work/many/tt.####.png" \
        --stats-json "$work/many/stats.####.json"
done
many_wall=$(echo "$(date +%s.%N) - $start" | bc)
one_render=$(render_seconds "$work/one"/stats.*.json)
many_render=$(render_seconds "$work/many"/stats.*.json)
for k in $(seq 1 "$frames"); do
    cmp -s "$work/one/tt.$(printf %04d "$k").png" "$work/many/tt.$(printf %04d "$k").png" \
        || { echo "frame $k differs between the two runs" >&2; exit 1; }
done
python3 - "$frames" "$one_wall" "$one_render" "$many_wall" "$many_render" <<'PY'
import sys
n, one_wall, one_render, many_wall, many_render = int(sys.argv[1]), *map(float, sys.argv[2:])
print(f"{n}-frame turntable, every frame identical in both runs")
print(f"{'':22} {'wall s':>8} {'renders s':>10} {'overhead/frame ms':>18} {'overhead %':>10}")
for name, wall, render in (("one process", one_wall, one_render), (f"{n} processes", many_wall, many_render)):
    over = (wall - render) / n
    print(f"{name:22} {wall:8.2f} {render:10.2f} {over * 1000:18.1f} {100 * over / (render / n):10.1f}")
PY
