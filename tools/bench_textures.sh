#!/usr/bin/env bash
# Benchmark: shading cost per micropolygon (ns) for a matte and a textured metallic-roughness
# teapot under three lights, at 1920×1080, 4×4 pixel samples, shading rate 1.
#
# Usage: tools/bench_textures.sh          Environment: RUNS (default 3), RES (default 1920x1080)
#
# The scenes are scenes/teapot.json with every material replaced (matte; or metallic-roughness
# with 1024² base colour, metallic-roughness and normal maps, generated here as PNG files) and a
# third light (a spot) added. The figure is the renderer's own shade time (displacement and
# surface shading, summed over threads, from the statistics `reyes render --stats-json` writes)
# divided by the micropolygons shaded; the best of RUNS runs is kept. Needs python3 (standard
# library only).
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
# shellcheck source=tools/bench_common.sh
source "$root/tools/bench_common.sh"

release_binary

tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT

python3 - "$root/scenes/teapot.json" "$tmp" <<'PY'
import json, math, os, struct, sys, zlib

src, out = sys.argv[1], sys.argv[2]

def png(path, size, texel):
    rows = b"".join(b"\0" + bytes(c for x in range(size) for c in texel(x, y)) for y in range(size))
    chunk = lambda kind, data: (struct.pack(">I", len(data)) + kind + data
                                + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF))
    with open(path, "wb") as f:
        f.write(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", size, size, 8, 2, 0, 0, 0))
                + chunk(b"IDAT", zlib.compress(rows, 6)) + chunk(b"IEND", b""))

n = 1024
png(os.path.join(out, "albedo.png"), n, lambda x, y: (200, 60, 40) if (x // 64 + y // 64) % 2 else (230, 220, 200))
png(os.path.join(out, "mr.png"), n, lambda x, y: (0, 64 + (x * 191) // n, 255 * ((y // 128) % 2)))
png(os.path.join(out, "normal.png"), n,
    lambda x, y: (128 + int(60 * math.sin(x / 8.0)), 128, 230))

scene = json.load(open(src))
# Paths inside the scene are relative to it: make them absolute.
for o in scene["objects"]:
    p = o.get("primitive", {})
    if "path" in p:
        p["path"] = os.path.join(os.path.dirname(src), p["path"])
scene["lights"].append({"type": "spot", "position": [4, 6, -3], "direction": [-4, -5, 3],
                        "power_w": 3000, "outer_deg": 40})
names = [m["name"] for m in scene["materials"]]
variants = {
    "matte": {"type": "matte", "color": [0.8, 0.8, 0.8]},
    "textured-pbr": {"type": "metallic_roughness", "base_color": [1, 1, 1], "metallic": 1,
                     "roughness": 1,
                     "base_color_texture": {"path": os.path.join(out, "albedo.png"), "scale": [4, 4]},
                     "metallic_roughness_texture": {"path": os.path.join(out, "mr.png"), "scale": [4, 4]},
                     "normal_texture": {"path": os.path.join(out, "normal.png"), "scale": [4, 4]}},
}
for variant, material in variants.items():
    scene["materials"] = [dict(material, name=name) for name in names]
    json.dump(scene, open(os.path.join(out, variant + ".json"), "w"))
PY

echo
echo "| material     | micropolygons | shade ms (thread time) | ns per micropolygon |"
echo "| ------------ | ------------- | ---------------------- | ------------------- |"
for variant in matte textured-pbr; do
    best=""
    for run in $(seq 1 "$runs"); do
        json="$tmp/$variant.$run.stats.json"
        "$bin" render "$tmp/$variant.json" -o "$tmp/$variant.png" --res "$res" \
            --pixel-samples 4 --shading-rate 1 -q --stats-json "$json"
        mp="$(stat_json "$json" micropolygons)"
        shade="$(stat_json "$json" shade_time_s 1e-3 .1f)"
        ns="$(awk -v s="$shade" -v m="$mp" 'BEGIN { printf "%.1f", s * 1e6 / m }')"
        echo "$variant run $run: $ns ns per micropolygon" >&2
        if [ -z "$best" ] || awk -v a="$ns" -v b="$best" 'BEGIN { exit !(a < b) }'; then
            best="$ns"
            row="$(printf "| %-12s | %13s | %22s | %19s |" "$variant" "$mp" "$shade" "$ns")"
        fi
    done
    echo "$row"
done
echo
echo "reyes render --res $res --pixel-samples 4 --shading-rate 1, teapot, three lights" \
     "(point, distant, spot; no shadows yet), $(nproc) cores, best of $runs runs."
