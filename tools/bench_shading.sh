#!/usr/bin/env bash
# Benchmark: shading cost per micropolygon, with and without ray-traced shadows. Renders the
# teapot (scenes/teapot.json, on a ground square so shadows have somewhere to fall) at
# 1920×1080 with a matte material under three lights — a point key, a spot and a distant fill —
# first without shadows, then with them, then with the key as a sphere light of radius 0.25
# (`light_samples` 16), best of RUNS each, and prints nanoseconds of shading per micropolygon
# (summed thread time of displacement + shading over shaded micropolygons), shadow rays per
# micropolygon, nanoseconds per shadow ray (the extra shading time over the rays), and the BVH.
#
# Usage: tools/bench_shading.sh          Environment: RUNS (3), RES (1920x1080), THREADS.
# Needs python3 (to write the scene variants). Nothing is installed.
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
# shellcheck source=tools/bench_common.sh
source "$root/tools/bench_common.sh"
threads_args=()
if [ -n "${THREADS:-}" ]; then
    threads_args=(--threads "$THREADS")
fi

release_binary
tmp="$(mktemp -d "$root/scenes/.bench.XXXXXX")"
trap 'rm -rf "$tmp"' EXIT

# Scene variants next to scenes/ so the teapot's relative patch path still resolves.
python3 - "$tmp" <<'PY'
import json, sys, os
out = sys.argv[1]
base = json.load(open("scenes/teapot.json"))
base["materials"] = [{"name": "red-plastic", "type": "matte", "color": [0.8, 0.12, 0.08]},
                     {"name": "ground", "type": "matte", "color": [0.7, 0.7, 0.7]}]
for o in base["objects"]:
    if o["primitive"].get("type") == "patch_file":
        o["primitive"]["path"] = os.path.join("..", o["primitive"]["path"])
base["objects"].append({"name": "ground", "material": "ground", "primitive": {
    "type": "bilinear_patches",
    "points": [[-6, 0, -6], [6, 0, -6], [-6, 0, 6], [6, 0, 6]]}})
lights = [
    {"type": "point", "position": [-3.0, 8.0, 7.0], "power_w": 4000},
    {"type": "spot", "position": [6.0, 7.0, -2.0], "direction": [-0.6, -0.7, 0.25],
     "power_w": 3000, "outer_deg": 35},
    {"type": "distant", "direction": [-1.0, -0.6, -0.2], "irradiance": 0.5},
]
def variant(name, shadows, key_radius):
    d = json.loads(json.dumps(base))
    d["lights"] = json.loads(json.dumps(lights))
    for l in d["lights"]:
        l["shadows"] = shadows
    if key_radius:
        d["lights"][0]["radius"] = key_radius
    json.dump(d, open(os.path.join(out, name + ".json"), "w"), indent=1)
variant("no-shadows", False, 0)
variant("shadows", True, 0)
variant("sphere-key", True, 0.25)
PY

rows=()
base_ns=""
for name in no-shadows shadows sphere-key; do
    best=""; best_json=""
    for run in $(seq 1 "$runs"); do
        json="$tmp/$name.$run.stats.json"
        "$bin" render "$tmp/$name.json" -o "$tmp/$name.png" --res "$res" -q --stats-json "$json" \
            ${threads_args[@]+"${threads_args[@]}"}
        shade_ms="$(stat_json "$json" shade_time_s 1e-3 .1f)"
        echo "$name run $run: shade ${shade_ms} ms (thread time)" >&2
        if [ -z "$best" ] || awk -v a="$shade_ms" -v b="$best" 'BEGIN { exit !(a < b) }'; then
            best="$shade_ms"; best_json="$json"
        fi
    done
    cp "$tmp/$name.png" "/tmp/reyes-bench-$name.png" 2>/dev/null || true
    mp="$(stat_json "$best_json" micropolygons)"
    rays="$(stat_json "$best_json" shadow_rays)"
    tris="$(stat_json "$best_json" bvh_triangles)"
    build="$(stat_json "$best_json" bvh_build_time_s 1e-3 .1f)"
    ns="$(awk -v ms="$best" -v mp="$mp" 'BEGIN { printf "%.0f", ms * 1e6 / mp }')"
    [ -z "$base_ns" ] && base_ns="$ns"
    rows+=("$(awk -v n="$name" -v mp="$mp" -v ns="$ns" -v base="$base_ns" -v rays="${rays:-0}" \
        -v tris="${tris:-0}" -v build="${build:-0}" 'BEGIN {
        per = rays / mp
        ray_ns = rays > 0 ? (ns - base) * mp / rays : 0
        printf "| %-10s | %13d | %9d | %9.2f | %8.0f | %9d | %8.1f |", n, mp, ns, per, ray_ns, tris, build
    }')")
done

echo
echo "teapot on a ground square, matte, 3 lights (point, spot, distant), $res, $(nproc) cores, best of $runs"
echo
echo "| lights     | micropolygons | ns/µpoly  | rays/µpoly | ns/ray   | BVH tris  | build ms |"
echo "| ---------- | ------------- | --------- | ---------- | -------- | --------- | -------- |"
for row in "${rows[@]}"; do echo "$row"; done
echo
echo "ns/µpoly: displacement + shading thread time per shaded micropolygon; ns/ray: extra shading"
echo "time over the no-shadows run per shadow ray; build ms: tessellating the scene and building"
echo "the BVH, once per frame before the buckets."
