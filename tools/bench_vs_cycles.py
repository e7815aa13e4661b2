#!/usr/bin/env python3
"""Speed at equal error: reyes against Cycles on reference cases (not part of CI).

Run with the Blender venv of the README (it needs bpy, numpy, flip-evaluator and OpenEXR):

    .venv-blender/bin/pip install flip-evaluator OpenEXR
    cargo build --release
    .venv-blender/bin/python tools/bench_vs_cycles.py --res 1920x1080

For each case it renders a converged Cycles image (--reference-samples, default 1024; kept in
--out-dir and reused), then Cycles at 16, 64 and 256 samples and reyes at several pixel-sample
counts, and measures each image's error against the converged one over the pixels the subject
covers (reference alpha > 0.5; a whole-frame mean is dominated by empty background) as masked
mean FLIP (LDR, sRGB) and RMSE (linear, clamped to [0, 1]). It prints, for each Cycles sample
count, the cheapest reyes setting with the same or lower masked FLIP, both wall times and their
ratio. Wall times are whole-process times of a render (scene set-up included) on this machine.
"""

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import blender_reference  # noqa: E402

import bpy  # noqa: E402
import flip_evaluator  # noqa: E402
import OpenEXR  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
CASES = ["teapot-turntable-motion-blur", "duck-textured", "boxanimated-motion-blur"]
CYCLES_SAMPLES = [16, 64, 256]
REYES_PIXEL_SAMPLES = [2, 3, 4, 6, 8]


def read_exr(path):
    """Linear RGBA of an EXR, top row first, as float32 (height, width, 4). (OpenEXR, not
    bpy: Blender takes reyes' files, whose N.X/N.Y/N.Z channels name a layer, for multilayer
    images and gives no pixels.)"""
    with OpenEXR.File(str(path)) as f:
        return np.asarray(f.channels()["RGBA"].pixels, np.float32)


def srgb(linear):
    x = np.clip(linear, 0.0, 1.0)
    encoded = np.where(x <= 0.0031308, 12.92 * x, 1.055 * np.power(x, 1 / 2.4) - 0.055)
    return (np.round(encoded * 255) / 255).astype(np.float32)


def errors(reference, test):
    """(masked mean FLIP, masked RMSE) of test against reference."""
    mask = reference[..., 3] > 0.5
    flip_map, _, _ = flip_evaluator.evaluate(
        np.ascontiguousarray(srgb(reference[..., :3])), np.ascontiguousarray(srgb(test[..., :3])), "LDR", applyMagma=False
    )
    flip_map = np.asarray(flip_map).reshape(mask.shape)  # one value per pixel
    diff = np.clip(reference[..., :3], 0, 1) - np.clip(test[..., :3], 0, 1)
    return float(flip_map[mask].mean()), float(np.sqrt((diff[mask] ** 2).mean()))


def case_at(name, width, height, out_dir):
    """The case at the bench resolution, written into out_dir with its scene path made
    absolute."""
    src = ROOT / "tests/cases" / f"{name}.json"
    case = json.loads(src.read_text())
    case["resolution"] = [width, height]
    case["scene"] = str((src.parent / case["scene"]).resolve())
    case.pop("expect", None)
    path = Path(out_dir) / f"{name}-{width}x{height}.json"
    path.write_text(json.dumps(case))
    return path


def cycles(case_path, samples, out_dir, tag, seed=0):
    """Renders with Cycles; the converged reference takes another seed, or the low-sample
    images (prefixes of its sample sequence) would look closer to it than they are."""
    start = time.perf_counter()
    case, scene = blender_reference.build(case_path, samples)
    scene.cycles.seed = seed
    out = Path(out_dir) / f"{tag}.exr"
    settings = scene.render.image_settings
    settings.file_format = "OPEN_EXR"
    settings.color_mode = "RGBA"
    settings.color_depth = "32"
    scene.render.filepath = str(out)
    bpy.ops.render.render(write_still=True)
    return out, time.perf_counter() - start


def reyes(case_path, pixel_samples, out_dir, tag):
    out = Path(out_dir) / f"{tag}.exr"
    start = time.perf_counter()
    subprocess.run(
        [str(ROOT / "target/release/reyes"), "render", "--case", str(case_path), "--pixel-samples", str(pixel_samples), "-q", "-o", str(out)],
        check=True,
        stderr=subprocess.DEVNULL,
    )
    return out, time.perf_counter() - start


def main(argv):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--res", default="1920x1080")
    parser.add_argument("--reference-samples", type=int, default=1024)
    parser.add_argument("--out-dir", default=str(ROOT / "target/bench-vs-cycles"))
    parser.add_argument("--cases", nargs="*", default=CASES)
    args = parser.parse_args(argv)
    width, height = (int(v) for v in args.res.split("x"))
    out_dir = Path(args.out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    rows = []
    for name in args.cases:
        case_path = case_at(name, width, height, out_dir)
        ref_path = out_dir / f"{name}-{args.res}-ref{args.reference_samples}.exr"
        if not ref_path.exists():
            made, _ = cycles(case_path, args.reference_samples, out_dir, ref_path.stem, seed=1)
            made.rename(ref_path)
        reference = read_exr(ref_path)
        ours = []
        for n in REYES_PIXEL_SAMPLES:
            path, seconds = reyes(case_path, n, out_dir, f"{name}-reyes{n}")
            flip, rmse = errors(reference, read_exr(path))
            ours.append((n, seconds, flip, rmse))
            print(f"{name}: reyes {n}x{n}: {seconds:.2f} s, FLIP {flip:.4f}, RMSE {rmse:.4f}", flush=True)
        for s in CYCLES_SAMPLES:
            path, seconds = cycles(case_path, s, out_dir, f"{name}-cycles{s}")
            flip, rmse = errors(reference, read_exr(path))
            print(f"{name}: Cycles {s}: {seconds:.2f} s, FLIP {flip:.4f}, RMSE {rmse:.4f}", flush=True)
            match = min((o for o in ours if o[2] <= flip), key=lambda o: o[1], default=None)
            rows.append((name, s, seconds, flip, rmse, match))
    print("\n| case | Cycles spp | Cycles s | FLIP | RMSE | reyes setting | reyes s | FLIP | RMSE | speed-up |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for name, s, seconds, flip, rmse, match in rows:
        if match:
            n, t, f, r = match
            print(f"| {name} | {s} | {seconds:.1f} | {flip:.4f} | {rmse:.4f} | {n}x{n} | {t:.1f} | {f:.4f} | {r:.4f} | {seconds / t:.1f}x |")
        else:
            print(f"| {name} | {s} | {seconds:.1f} | {flip:.4f} | {rmse:.4f} | none as good | | | | |")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
