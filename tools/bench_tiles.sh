#!/usr/bin/env bash
# What cutting one frame into tiles costs: the frame rendered whole against its C×R tiles
# (`--crop`, as `reyes submit --tiles` runs them) and their `reyes merge`, each render on one
# thread, in one run. Prints the CPU time of each part and the split's overhead, and checks
# the merged EXR is the whole frame's file byte for byte. With a Slurm answering here, also
# submits the same frame with `reyes submit --tiles --wait` and prints its wall time.
#
# Environment: SCENE (default scenes/teapot.json), RES (1920x1080), PIXEL_SAMPLES (8 here),
# TILES (2x2), REYES_BIN (a built reyes instead of building the release binary).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
PIXEL_SAMPLES="${PIXEL_SAMPLES:-8}"
source tools/bench_common.sh
scene="${SCENE:-$root/scenes/teapot.json}"
tiles="${TILES:-2x2}"
if [ -n "${REYES_BIN:-}" ]; then bin=$REYES_BIN; else release_binary; fi
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
flags=(--res "$res" --pixel-samples "$pixel_samples" --threads 1 -q)
cpu() { awk '{print $1 + $2}' "$1"; }

/usr/bin/time -f "%U %S" -o "$work/whole.t" "$bin" render "$scene" "${flags[@]}" -o "$work/whole.exr"
read -r columns rows <<<"${tiles/x/ }"
width="${res%x*}"; height="${res#*x}"
list=()
tile_cpu=0
for r in $(seq 0 $((rows - 1))); do
    for c in $(seq 0 $((columns - 1))); do
        crop=($((width * c / columns)) $((height * r / rows)) \
              $((width * (c + 1) / columns)) $((height * (r + 1) / rows)))
        out="$work/tile-$r-$c.exr"
        /usr/bin/time -f "%U %S" -o "$work/t" "$bin" render "$scene" "${flags[@]}" -o "$out" \
            --crop "${crop[@]}"
        tile_cpu=$(echo "$tile_cpu + $(cpu "$work/t")" | bc)
        list+=("$out")
    done
done
/usr/bin/time -f "%U %S" -o "$work/merge.t" "$bin" merge "${list[@]}" -o "$work/merged.exr" >/dev/null
cmp -s "$work/whole.exr" "$work/merged.exr" || { echo "the merged tiles differ from the frame" >&2; exit 1; }
whole=$(cpu "$work/whole.t")
merge=$(cpu "$work/merge.t")
python3 - "$whole" "$tile_cpu" "$merge" "$tiles" "$res" "$pixel_samples" <<'PY'
import sys
whole, tiles, merge = map(float, sys.argv[1:4])
print(f"{sys.argv[5]}, {sys.argv[6]}x{sys.argv[6]} samples, {sys.argv[4]} tiles, 1 thread; merged EXR identical")
print(f"whole frame      {whole:7.2f} s CPU")
print(f"tiles            {tiles:7.2f} s CPU  (+{100 * (tiles / whole - 1):.1f} %)")
print(f"tiles + merge    {tiles + merge:7.2f} s CPU  (+{100 * ((tiles + merge) / whole - 1):.1f} %)")
PY
if timeout 10 sinfo -h >/dev/null 2>&1; then
    start=$(date +%s.%N)
    (cd "$work" && "$bin" submit --tiles "$tiles" --wait render "$scene" "${flags[@]}" \
        -o "$work/farm.exr" >/dev/null)
    wall=$(echo "$(date +%s.%N) - $start" | bc)
    cmp -s "$work/whole.exr" "$work/farm.exr" || { echo "the farm's frame differs" >&2; exit 1; }
    printf "through Slurm    %7.2f s wall (reyes submit --tiles %s --wait), frame identical\n" "$wall" "$tiles"
fi
