#!/usr/bin/env bash
# Benchmark of the sample pattern: how fast the error falls with pixel samples on a
# motion-blurred edge, a defocused edge and both, for this checkout's renderer and a baseline
# revision's, measured in one run.
#
# Builds the release binary and the baseline's (in a temporary `git worktree` with its own
# CARGO_TARGET_DIR), renders three small generated scenes (a white square, turned 20° so its
# edges are not aligned with the pixels, on black: moving 12 px sideways over the shutter;
# 2.4 px out of focus; both) at 4×4, 8×8 and 16×16 pixel samples with several seeds, and
# prints per scene and sample count the RMSE of each binary's images against a 32×32-sample
# (1024 spp) render of this checkout under other seeds, and how much each count divides the
# previous one's error by.
#
# Usage: tools/bench_pattern.sh [BASELINE_REV]     (default: $BASELINE_REV, else f821788)
# Environment: SEEDS (renders averaged per count, default 4), REF_SEEDS (reference renders
# averaged, default 2), SIZE (image edge in pixels, default 96), BASELINE_TARGET_DIR (where
# the baseline is built; default a temporary folder removed at the end, give one to keep the
# build for the next run), PYTHON (a Python 3 with numpy; default .venv-usd/bin/python, else
# python3), CARGO_TARGET_DIR (as cargo uses it).
#
# RMSE is over the red channel of every pixel (the square is a `constant` white, so red is
# the filtered coverage); the EXR files are read with zlib and numpy. Nothing is installed.
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
# shellcheck source=tools/bench_common.sh
source "$root/tools/bench_common.sh"

baseline_rev="${1:-${BASELINE_REV:-f821788}}"
seeds="${SEEDS:-4}"
ref_seeds="${REF_SEEDS:-2}"
size="${SIZE:-96}"

python="${PYTHON:-}"
if [ -z "$python" ]; then
    for p in "$root/.venv-usd/bin/python" python3; do
        if "$p" -c "import numpy" >/dev/null 2>&1; then
            python="$p"
            break
        fi
    done
fi
[ -n "$python" ] || { echo "no Python with numpy (set PYTHON)" >&2; exit 1; }

with_temporary_folder

release_binary
new="$tmp/reyes-new"
cp "$bin" "$new"

baseline_binary "$baseline_rev"

# The scenes, one file per scene and seed: SCENE-SEED.json.
mkdir -p "$tmp/scenes" "$tmp/out"
"$python" - "$tmp/scenes" "$size" "$seeds" "$ref_seeds" <<'EOF'
import json, sys
out, size, seeds, ref_seeds = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), int(sys.argv[4])
h = 0.5  # half the square's side, metres
square = {"type": "bilinear_patches",
          "points": [[-h, -h, 0], [h, -h, 0], [-h, h, 0], [h, h, 0]]}
turn = {"axis": [0, 0, 1], "angle": 20}

def scene(motion, defocus, seed):
    # Orthographic without a lens: 96 px over 2 m, the square 48 px wide, moving 12 px.
    # With a lens: a 50 mm lens at f/1.4 focused at 1 m, the square 3 m away (44 px wide,
    # moving 12 px), its circle of confusion 2.4 px in radius.
    if defocus:
        camera = {"type": "perspective", "focal_length_mm": 50, "film_back_mm": [24, 24],
                  "fstop": 1.4, "focus_distance": 1.0}
        z, travel, scale = -3.0, 0.25 * 3.0 * 12 / 50, 0.66
    else:
        camera = {"type": "orthographic", "ymag": 1.0}
        z, travel, scale = -1.0, 0.25, 1.0
    camera.update({"near": 0.1, "far": 100, "shutter": [0, 1 if motion else 0]})
    obj = {"name": "square", "material": "white", "primitive": square}
    if motion:
        obj["transform_samples"] = [
            {"time": t, "translation": [(t - 0.5) * travel, 0, z], "rotate_deg": turn,
             "scale": [scale, scale, 1]} for t in (0, 1)]
    else:
        obj["transform"] = {"translation": [0, 0, z], "rotate_deg": turn,
                            "scale": [scale, scale, 1]}
    return {"format": "reyes-scene/1",
            "options": {"resolution": [size, size], "seed": seed},
            "camera": camera,
            "materials": [{"name": "white", "type": "constant", "color": [1, 1, 1]}],
            "objects": [obj]}

for name, motion, defocus in [("motion", True, False), ("defocus", False, True),
                              ("both", True, True)]:
    for seed in list(range(1, seeds + 1)) + list(range(1001, 1001 + ref_seeds)):
        with open(f"{out}/{name}-{seed}.json", "w") as f:
            json.dump(scene(motion, defocus, seed), f)
EOF

scenes=(motion defocus both)
counts=(4 8 16)
render() { # BINARY SCENE SEED N OUTPUT
    "$1" render "$tmp/scenes/$2-$3.json" -q --pixel-samples "$4" -o "$5"
}
for scene in "${scenes[@]}"; do
    echo "rendering $scene" >&2
    for seed in $(seq 1001 $((1000 + ref_seeds))); do
        render "$new" "$scene" "$seed" 32 "$tmp/out/$scene-ref-$seed.exr"
    done
    for n in "${counts[@]}"; do
        for seed in $(seq 1 "$seeds"); do
            render "$base" "$scene" "$seed" "$n" "$tmp/out/$scene-base-$n-$seed.exr"
            render "$new" "$scene" "$seed" "$n" "$tmp/out/$scene-new-$n-$seed.exr"
        done
    done
done

echo
echo "RMSE against 32×32 samples (1024 spp, this checkout, $ref_seeds seeds averaged) at" \
     "${size}×${size}, averaged over $seeds seeds; baseline $baseline_rev ($base_commit)," \
     "new $(git -C "$root" rev-parse --short HEAD)$(git -C "$root" diff --quiet HEAD -- src || echo '+changes')"
echo
"$python" - "$tmp/out" "$seeds" "$ref_seeds" "${counts[*]}" "${scenes[*]}" <<'EOF'
import struct, sys, zlib
import numpy as np

out, seeds, ref_seeds = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
counts, scenes = [int(n) for n in sys.argv[4].split()], sys.argv[5].split()

def read_red(path):
    """The R channel of a scanline EXR as reyes writes it (FLOAT or HALF channels, no or ZIP
    compression), top row first."""
    data = open(path, "rb").read()
    assert data[:4] == b"\x76\x2f\x31\x01", f"{path}: not an EXR"
    pos, attrs = 8, {}
    while data[pos] != 0:
        end = data.index(b"\0", pos)
        name = data[pos:end].decode()
        end2 = data.index(b"\0", end + 1)
        size, = struct.unpack_from("<i", data, end2 + 1)
        attrs[name] = data[end2 + 5:end2 + 5 + size]
        pos = end2 + 5 + size
    pos += 1
    channels, p, raw = [], 0, attrs["channels"]
    while raw[p] != 0:
        end = raw.index(b"\0", p)
        kind, = struct.unpack_from("<i", raw, end + 1)
        channels.append((raw[p:end].decode(), kind))
        p = end + 17
    x0, y0, x1, y1 = struct.unpack("<4i", attrs["dataWindow"])
    width, height = x1 - x0 + 1, y1 - y0 + 1
    compression = attrs["compression"][0]
    lines = {0: 1, 2: 1, 3: 16}[compression]
    nbytes = {1: 2, 2: 4}
    chunks = (height + lines - 1) // lines
    offsets = struct.unpack_from(f"<{chunks}Q", data, pos)
    red = np.zeros((height, width), np.float32)
    for off in offsets:
        y, size = struct.unpack_from("<ii", data, off)
        block = data[off + 8:off + 8 + size]
        n = min(lines, y1 + 1 - y)
        expected = n * width * sum(nbytes[k] for _, k in channels)
        if compression and size < expected:
            t = np.frombuffer(zlib.decompress(block), np.uint8).astype(np.int32)
            t = (np.cumsum(np.concatenate([t[:1], t[1:] - 128])) & 255).astype(np.uint8)
            half = (len(t) + 1) // 2
            block = np.empty(len(t), np.uint8)
            block[0::2], block[1::2] = t[:half], t[half:]
            block = block.tobytes()
        p = 0
        for row in range(n):
            for name, kind in channels:
                k = nbytes[kind]
                if name == "R":
                    dtype = "<f4" if kind == 2 else "<f2"
                    red[y - y0 + row] = np.frombuffer(block, dtype, width, p)
                p += k * width
    return red

print("| scene | spp | baseline RMSE | ratio | new RMSE | ratio | new / baseline |")
print("| --- | --- | --- | --- | --- | --- | --- |")
for scene in scenes:
    ref = np.mean([read_red(f"{out}/{scene}-ref-{s}.exr") for s in range(1001, 1001 + ref_seeds)], 0)
    prev = None
    for n in counts:
        rmse = {}
        for b in ("base", "new"):
            mse = [np.mean((read_red(f"{out}/{scene}-{b}-{n}-{s}.exr") - ref) ** 2)
                   for s in range(1, seeds + 1)]
            rmse[b] = float(np.sqrt(np.mean(mse)))
        ratio = {b: f"{prev[b] / rmse[b]:.2f}×" if prev else "" for b in rmse}
        print(f"| {scene} | {n * n} | {rmse['base']:.5f} | {ratio['base']} | {rmse['new']:.5f} "
              f"| {ratio['new']} | {rmse['new'] / rmse['base']:.2f} |")
        prev = rmse
EOF
echo
echo "ratio: the previous count's RMSE over this one's (4× the samples); RMSE includes the"
echo "reference's own error, so the last ratios are slightly understated."
