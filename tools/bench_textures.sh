#!/usr/bin/env bash
# Benchmark, before and after in one run: texture lookups, this checkout's renderer against a
# baseline revision's (default `main`, built in a temporary worktree as tools/bench.sh does).
#
# Usage: tools/bench_textures.sh [BASELINE_REV]     (default: $BASELINE_REV, else main)
# Environment: RUNS (renders per measurement, best kept; default 3), RES (default 1920x1080),
# BASELINE_TARGET_DIR (where the baseline is built; default a temporary folder), CARGO_TARGET_DIR.
#
# Speed: the teapot with every material matte, then metallic-roughness with 1024² base colour,
# metallic-roughness and normal maps (generated here as PNG files), under three lights; the
# textured Duck (`duck-key-light`) and BoxTextured (`boxtextured`) reference cases; all at RES,
# 4×4 pixel samples, shading rate 1. Per scene and binary (runs interleaved, the fastest shade
# time kept) it prints micropolygons shaded, the shade time (displacement and surface shading,
# summed over threads), nanoseconds per micropolygon, texture lookups and trilinear probes per
# lookup, and lookups and probes per second of one thread's shade time. A baseline that does
# not count lookups gets this checkout's count when both shaded the same micropolygons (the
# lookups are one per vertex and texture) and no probe figures.
#
# Quality: a 40 × 40 m floor with a fine checker seen from 1 m up towards the horizon (the
# grazing floor of tests/textures.rs), 160×120, box filter, at 8×8 and 16×16 pixel samples;
# prints each binary's RMS error against the exact picture (each pixel the checker's mean over
# 16 × 16 rays, computed here, not rendered) and the two binaries' RMS difference.
#
# Scenes from ../shared are skipped with a note when it is absent. Needs python3 (standard
# library only).
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
# shellcheck source=tools/bench_common.sh
source "$root/tools/bench_common.sh"

baseline_rev="${1:-${BASELINE_REV:-main}}"
shared="${REYES_SHARED_DIR:-$root/../shared}"

with_temporary_folder

new_and_baseline_binaries "$baseline_rev"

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
# The grazing floor's checker: 16 × 16 checks of 4 texels.
png(os.path.join(out, "checker.png"), 64,
    lambda x, y: (255, 255, 255) if (x // 4 + y // 4) % 2 == 0 else (0, 0, 0))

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

# The floor, as tests/textures.rs builds it: camera 1 m up, tilted 0.12 rad down.
tilt = 0.12
floor = {
    "format": "reyes-scene/1",
    "options": {"resolution": [160, 120], "pixel_filter": {"type": "box", "width": 1}},
    "camera": {"yfov_deg": 40, "near": 0.05, "far": 100,
               "look_at": {"eye": [0, 1, 0], "target": [0, 1 - math.sin(tilt), -math.cos(tilt)],
                           "up": [0, 1, 0]}},
    "lights": [],
    # Unlit: no lights, the checker as emission (linear 0 and 1, as the test's constant white
    # times its base colour texture).
    "materials": [{"name": "checker", "type": "metallic_roughness", "emissive": [1, 1, 1],
                   "emissive_texture": {"path": os.path.join(out, "checker.png")}}],
    "objects": [{"name": "floor", "material": "checker", "primitive": {
        "type": "polygon_mesh",
        "points": [[-20, 0, 0], [20, 0, 0], [20, 0, -40], [-20, 0, -40]],
        "face_vertex_counts": [4], "face_vertex_indices": [0, 1, 2, 3],
        "st": [[0, 0], [40, 0], [40, 40], [0, 40]]}}],
}
json.dump(floor, open(os.path.join(out, "floor.json"), "w"))
PY

# name | needs ../shared | reyes render arguments
jobs=(
    "teapot matte|0|$tmp/matte.json"
    "teapot textured|0|$tmp/textured-pbr.json"
    "Duck|1|--case $shared/cases/duck-key-light.json"
    "BoxTextured|1|--case $shared/cases/boxtextured.json"
)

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
    for run in $(seq 1 "$runs"); do
        for which in base new; do
            json="$tmp/$i.$which.$run.json"
            best="$tmp/$i.$which.best.json"
            # shellcheck disable=SC2086
            "$tmp/reyes-$which" render $args --res "$res" --pixel-samples 4 --shading-rate 1 \
                -o "$tmp/out.exr" -q --stats-json "$json"
            t="$(stat_json "$json" shade_time_s)"
            echo "$name, $which run $run: shade $t s" >&2
            if [ ! -f "$best" ] || awk -v a="$t" -v b="$(stat_json "$best" shade_time_s)" 'BEGIN { exit !(a < b) }'; then
                cp "$json" "$best"
            fi
        done
    done
    printf '%s\t%s\t%s\n' "$name" "$tmp/$i.base.best.json" "$tmp/$i.new.best.json" >>"$rows"
done

for samples in 8 16; do
    for which in base new; do
        "$tmp/reyes-$which" render "$tmp/floor.json" --pixel-samples "$samples" \
            -o "$tmp/floor.$which.$samples.png" -q
    done
done

echo
echo "reyes render --res $res --pixel-samples 4 --shading-rate 1; $(nproc) cores ($(uname -m));" \
     "best of $runs runs by shade time; base = $baseline_rev ($base_commit), new = $new_commit"
echo
python3 - "$rows" "$tmp" <<'PY'
import json, math, struct, sys, zlib

rows, tmp = sys.argv[1], sys.argv[2]
print("| scene | rev | micropolygons | shade ms (thread time) | ns per µpoly | lookups "
      "| probes per lookup | M lookups/s/thread | M probes/s/thread |")
print("| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |")
for line in open(rows):
    name, base, new = line.rstrip("\n").split("\t")
    b, n = json.load(open(base)), json.load(open(new))
    for which, s in (("base", b), ("new", n)):
        mp, shade = s["micropolygons"], s["shade_time_s"]
        lookups, probes = s.get("texture_lookups"), s.get("texture_probes")
        note = ""
        if lookups is None and mp == n["micropolygons"]:
            lookups, note = n["texture_lookups"], " (new's count)"
        lk = "n/a" if lookups is None else f"{lookups:,}{note}"
        per = f"{probes / lookups:.2f}" if probes is not None and lookups else "n/a"
        lps = f"{lookups / shade / 1e6:.2f}" if lookups is not None else "n/a"
        pps = f"{probes / shade / 1e6:.2f}" if probes is not None else "n/a"
        print(f"| {name} | {which} | {mp:,} | {shade * 1e3:,.1f} | {shade * 1e9 / mp:,.0f} "
              f"| {lk} | {per} | {lps} | {pps} |")

def read_png(path):
    """Linear values of the red channel of an 8-bit RGBA PNG (the renderer writes those)."""
    data = open(path, "rb").read()
    pos, idat, width, height = 8, b"", 0, 0
    while pos < len(data):
        length, kind = struct.unpack(">I4s", data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + length]
        if kind == b"IHDR":
            width, height, depth, colour = struct.unpack(">IIBB", body[:10])
            assert (depth, colour) == (8, 6), "8-bit RGBA expected"
        elif kind == b"IDAT":
            idat += body
        pos += 12 + length
    raw, stride, bpp = zlib.decompress(idat), width * 4, 4
    prev, values = bytearray(stride), []
    for y in range(height):
        f, row = raw[y * (stride + 1)], bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
        for x in range(stride):
            a = row[x - bpp] if x >= bpp else 0
            b, c = prev[x], prev[x - bpp] if x >= bpp else 0
            if f == 1:
                row[x] = (row[x] + a) & 255
            elif f == 2:
                row[x] = (row[x] + b) & 255
            elif f == 3:
                row[x] = (row[x] + (a + b) // 2) & 255
            elif f == 4:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                row[x] = (row[x] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
        prev = row
        for x in range(width):
            v = row[4 * x] / 255.0
            values.append(v / 12.92 if v <= 0.04045 else ((v + 0.055) / 1.055) ** 2.4)
    return values

# The exact floor: each pixel the checker's mean over 16 × 16 rays (tests/textures.rs's).
w, h, n, tilt = 160, 120, 16, 0.12
tan = math.tan(math.radians(20.0))
cos, sin = math.cos(-tilt), math.sin(-tilt)
def checker(s, t):
    texel = lambda x: math.floor(x * 64.0) % 64
    return 1.0 if (texel(s) // 4 + texel(t) // 4) % 2 == 0 else 0.0
exact = []
for py in range(h):
    for px in range(w):
        total = 0.0
        for k in range(n * n):
            x = (px + ((k % n) + 0.5) / n) / w * 2 - 1
            y = 1 - (py + ((k // n) + 0.5) / n) / h * 2
            dx, dy, dz = x * tan * w / h, y * tan, -1.0
            # Camera to world: rotation about x by −tilt, eye 1 m up.
            dy, dz = cos * dy - sin * dz, sin * dy + cos * dz
            if dy >= 0:
                continue
            d = -1.0 / dy
            X, Z = dx * d, dz * d
            if abs(X) <= 20 and -40 <= Z <= 0:
                total += checker(X + 20, -Z)
        exact.append(total / (n * n))

rms = lambda a, b: math.sqrt(sum((x - y) ** 2 for x, y in zip(a, b)) / len(a))
print()
print("| grazing floor, 160×120, box filter | RMS error, base | RMS error, new | RMS base − new |")
print("| --- | ---: | ---: | ---: |")
for samples in (8, 16):
    b = read_png(f"{tmp}/floor.base.{samples}.png")
    n_ = read_png(f"{tmp}/floor.new.{samples}.png")
    print(f"| {samples}×{samples} samples | {rms(b, exact):.4f} | {rms(n_, exact):.4f} "
          f"| {rms(b, n_):.4f} |")
PY
