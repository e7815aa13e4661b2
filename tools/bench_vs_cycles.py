#!/usr/bin/env python3
"""Speed at equal error: reyes against Cycles on reference cases (not part of CI).

Run with the Blender venv of the README (it needs bpy, numpy, flip-evaluator and OpenEXR):

    .venv-blender/bin/pip install flip-evaluator OpenEXR
    cargo build --release
    .venv-blender/bin/python tools/bench_vs_cycles.py --res 1920x1080

Its cases are the teapot turntable frame with camera motion blur (issue 12) and a still of the
Utah teapot OBJ (issue 16), at --res. For each it renders a converged Cycles image
(--reference-samples, default 1024, another seed), then Cycles at --cycles-samples (default 16
and 64) and reyes at 2x2 to 16x16 pixel samples (--pixel-samples, N or NxM: 8x16 among them)
at shading rates 1, 2 and 4 (--shading-rates: where hiding, not shading, is the cost, as under
the turntable's blur, coarser micropolygons may reach an error for less), and measures each
image's error against the converged one over the pixels the subject covers as masked mean FLIP
(LDR, sRGB) and RMSE (linear, clamped to [0, 1]). The mask is the alpha > 0.5 of reyes' render
at the most pixel samples and the finest rate: Cycles renders the cases' black background
opaque, so its alpha is 1 everywhere, and a whole-frame mean is dominated by the empty
background. It prints, for each
Cycles sample count, the cheapest reyes setting with the same or lower masked FLIP and the time
ratio, then the same by RMSE.

Times are both wall and CPU seconds (all threads; Cycles' in its own process, reyes' of the
child) of a whole render, scene set-up included. The ratio is of CPU seconds, which hold on a
machine others share (wall times there measure the others' load); on an idle machine both
renderers keep every core busy, so the wall ratio is about the same.

Cycles renders take long (a converged 1080p frame, tens of minutes on two cores): they are kept
in --out-dir with their times, the patch tessellation and camera motion steps they were made with (NAME-cyclesN.json)
and reused, with a warning where the reference script would tessellate the case's patches
otherwise now (it scales the count with the frame: see blender_reference.patch_tessellation),
or where a blurred case's images predate the script's compensation of Cycles' shutter table
(blender_reference.cycles_shutter: before it, Cycles' rays covered [0.0019, 0.9942] of the
shutter, which put most of the turntable's masked FLIP between reyes and the reference).
They can be made ahead, under nice, while the machine is busy: --references-only renders the
converged images, --cycles-only the low-sample ones; a last run without either adds reyes and
prints the table.
"""

import argparse
import json
import os
import resource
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
CASES = ["teapot-turntable-motion-blur", "teapot-obj"]
CYCLES_SAMPLES = [16, 64]
# reyes' strata per pixel, N (NxN) or NxM: powers of two per side are Owen-scrambled nets
# (src/hiding/pattern/), which converge faster than the jittered strata of other counts (on the
# turntable 12x12, 144 samples, is noisier than 8x8), so 8x16 (128) stands between 8x8 and 16x16.
REYES_PIXEL_SAMPLES = ["2", "3", "4", "6", "8", "8x16", "16"]
REYES_SHADING_RATES = [1, 2, 4]


class Timer:
    """Wall and CPU seconds of what runs inside a `with` (CPU: this process's threads and the
    children waited for)."""

    def __enter__(self):
        self.wall = time.perf_counter()
        self.cpu = self._cpu()
        return self

    def __exit__(self, *_):
        self.wall = time.perf_counter() - self.wall
        self.cpu = self._cpu() - self.cpu

    @staticmethod
    def _cpu():
        own, children = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
        return own.ru_utime + own.ru_stime + children.ru_utime + children.ru_stime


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


def errors(reference, test, mask):
    """(mean FLIP, RMSE) of test against reference over the pixels of mask."""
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


def tessellation_of(case_path):
    """Quads per patch side the reference script gives the case's bicubic patches, or None for
    a scene of no patches (glTF, OBJ, USD)."""
    case = json.loads(Path(case_path).read_text())
    if Path(case["scene"]).suffix.lower() not in (".json", ".bpt", ""):
        return None
    return blender_reference.patch_tessellation(*case["resolution"])


def blurred(case_path):
    """Whether the case renders motion blur (its Cycles images then depend on the shutter)."""
    return bool(json.loads(Path(case_path).read_text()).get("motion_blur"))


def warn_if_stale(image, times, tessellation, motion_blur):
    """Warns when a kept Cycles image was made with another patch tessellation or camera
    motion steps than the reference script's now (images kept from before they were recorded
    had 32 quads at every size and 4 steps), or, for a blurred case, before the script
    compensated Cycles' shorter shutter (blender_reference.cycles_shutter)."""
    kept = json.loads(times.read_text())
    if motion_blur and not kept.get("shutter_compensated", False):
        print(f"{image}: kept from a run whose Cycles shutter covered [0.0019, 0.9942] of the case's: delete it (and {times.name}) to render it again", file=sys.stderr)
    made = kept.get("patch_tessellation", 32)
    if tessellation is not None and made != tessellation:
        print(f"{image}: kept from a run with {made} quads a patch side, not {tessellation}: delete it (and {times.name}) to render it again", file=sys.stderr)
    steps = kept.get("camera_motion_steps", 4)
    if steps != blender_reference.CAMERA_MOTION_STEPS:
        print(f"{image}: kept from a run with {steps} camera motion steps, not {blender_reference.CAMERA_MOTION_STEPS}: delete it (and {times.name}) to render it again", file=sys.stderr)


def cycles(case_path, samples, out_dir, tag, seed=0):
    """Renders with Cycles, or reuses the image and times kept from an earlier run: (image
    path, wall s, CPU s). The converged reference takes another seed, or the low-sample images
    (prefixes of its sample sequence) would look closer to it than they are."""
    out = Path(out_dir) / f"{tag}.exr"
    times = Path(out_dir) / f"{tag}.json"
    tessellation = tessellation_of(case_path)
    if out.exists() and times.exists():
        warn_if_stale(out, times, tessellation, blurred(case_path))
        kept = json.loads(times.read_text())
        return out, kept["wall_s"], kept["cpu_s"]
    with Timer() as timer:
        case, scene = blender_reference.build(case_path, samples)
        scene.cycles.seed = seed
        settings = scene.render.image_settings
        settings.file_format = "OPEN_EXR"
        settings.color_mode = "RGBA"
        settings.color_depth = "32"
        scene.render.filepath = str(out)
        bpy.ops.render.render(write_still=True)
    times.write_text(json.dumps({"samples": samples, "wall_s": timer.wall, "cpu_s": timer.cpu, "patch_tessellation": tessellation,
                                 "camera_motion_steps": blender_reference.CAMERA_MOTION_STEPS, "shutter_compensated": True}))
    return out, timer.wall, timer.cpu


def reyes_binary():
    """The reyes to measure: $REYES_BIN, else the release build in $CARGO_TARGET_DIR or the
    checkout's target/."""
    if os.environ.get("REYES_BIN"):
        return Path(os.environ["REYES_BIN"])
    return Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target")) / "release" / "reyes"


def strata(pixel_samples):
    """`N` or `NxM` as reyes' --pixel-samples takes it, as (N, M)."""
    nx, _, ny = pixel_samples.partition("x")
    return int(nx), int(ny or nx)


def label(pixel_samples, shading_rate):
    """A reyes setting as the table names it: `8x8`, `8x16`, or `8x8 sr 4` off shading rate 1."""
    nx, ny = strata(pixel_samples)
    return f"{nx}x{ny}" + ("" if shading_rate == 1 else f" sr {shading_rate:g}")


def reyes(case_path, pixel_samples, shading_rate, out_dir, tag):
    """Renders with reyes: (image path, wall s, CPU s)."""
    out = Path(out_dir) / f"{tag}-reyes{pixel_samples}{'' if shading_rate == 1 else f'-sr{shading_rate:g}'}.exr"
    command = [str(reyes_binary()), "render", "--case", str(case_path), "--pixel-samples", str(pixel_samples)]
    command += ["--shading-rate", str(shading_rate), "-q", "-o", str(out)]
    with Timer() as timer:
        subprocess.run(command, check=True, stderr=subprocess.DEVNULL)
    return out, timer.wall, timer.cpu


def main(argv):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--res", default="1920x1080")
    parser.add_argument("--reference-samples", type=int, default=1024)
    parser.add_argument("--out-dir", default=str(ROOT / "target/bench-vs-cycles"))
    parser.add_argument("--cases", nargs="*", default=CASES)
    parser.add_argument("--cycles-samples", nargs="*", type=int, default=CYCLES_SAMPLES)
    parser.add_argument("--pixel-samples", nargs="*", default=REYES_PIXEL_SAMPLES, help="reyes' N (NxN) or NxM")
    parser.add_argument("--shading-rates", nargs="*", type=float, default=REYES_SHADING_RATES)
    phase = parser.add_mutually_exclusive_group()
    phase.add_argument(
        "--references-only",
        action="store_true",
        help="render the missing converged references and stop (start these long renders early, under nice)",
    )
    phase.add_argument("--cycles-only", action="store_true", help="render the missing low-sample Cycles images and stop")
    args = parser.parse_args(argv)
    width, height = (int(v) for v in args.res.split("x"))
    out_dir = Path(args.out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    rows = []
    for name in args.cases:
        case_path = case_at(name, width, height, out_dir)
        tag = f"{name}-{args.res}"
        ref_path = out_dir / f"{tag}-ref{args.reference_samples}.exr"
        if args.cycles_only:
            for s in args.cycles_samples:
                cycles(case_path, s, out_dir, f"{tag}-cycles{s}")
            continue
        ref_times = out_dir / f"{ref_path.stem}-rendering.json"
        if not ref_path.exists():
            made, _, _ = cycles(case_path, args.reference_samples, out_dir, ref_path.stem + "-rendering", seed=1)
            made.rename(ref_path)
        elif ref_times.exists():
            warn_if_stale(ref_path, ref_times, tessellation_of(case_path), blurred(case_path))
        if args.references_only:
            continue
        reference = read_exr(ref_path)
        by_count = sorted(args.pixel_samples, key=lambda n: strata(n)[0] * strata(n)[1])
        settings = [(n, r) for r in sorted(args.shading_rates) for n in by_count]
        renders = [(label(n, r), *reyes(case_path, n, r, out_dir, tag)) for n, r in settings]
        # The most samples at the finest rate: the render whose coverage is surest.
        mask = read_exr(renders[len(args.pixel_samples) - 1][1])[..., 3] > 0.5
        print(f"{name}: the subject covers {int(mask.sum())} pixels", flush=True)
        ours = []
        for setting, path, wall, cpu in renders:
            flip, rmse = errors(reference, read_exr(path), mask)
            ours.append((setting, wall, cpu, flip, rmse))
            print(f"{name}: reyes {setting}: {wall:.2f} s wall, {cpu:.2f} s CPU, FLIP {flip:.4f}, RMSE {rmse:.4f}", flush=True)
        for s in args.cycles_samples:
            path, wall, cpu = cycles(case_path, s, out_dir, f"{tag}-cycles{s}")
            flip, rmse = errors(reference, read_exr(path), mask)
            print(f"{name}: Cycles {s}: {wall:.2f} s wall, {cpu:.2f} s CPU, FLIP {flip:.4f}, RMSE {rmse:.4f}", flush=True)
            by_flip = min((o for o in ours if o[3] <= flip), key=lambda o: o[2], default=None)
            by_rmse = min((o for o in ours if o[4] <= rmse), key=lambda o: o[2], default=None)
            rows.append((name, s, wall, cpu, flip, rmse, by_flip, by_rmse))
    if rows:
        print_table(rows, args.reference_samples)
    return 0


def print_table(rows, reference_samples):
    """The README's table: per case and Cycles sample count, the cheapest reyes setting as good
    (masked FLIP no higher) and the ratio of CPU seconds; then the same by RMSE."""
    print(f"\nErrors against Cycles at {reference_samples} samples (another seed), over the subject's pixels.\n")
    print("| case | Cycles spp | Cycles s wall / CPU | FLIP | RMSE | cheapest reyes as good | reyes s wall / CPU | FLIP | RMSE | speed-up (CPU) |")
    print("| --- | ---: | ---: | ---: | ---: | --- | ---: | ---: | ---: | ---: |")
    for name, s, wall, cpu, flip, rmse, by_flip, _ in rows:
        print(f"| {name} | {s} | {wall:.1f} / {cpu:.1f} | {flip:.4f} | {rmse:.4f} | {match_cells(by_flip, cpu)}")
    print("\nThe same by RMSE (the cheapest reyes setting with an RMSE no higher):\n")
    print("| case | Cycles spp | Cycles CPU s | RMSE | cheapest reyes as good | reyes CPU s | FLIP | RMSE | speed-up (CPU) |")
    print("| --- | ---: | ---: | ---: | --- | ---: | ---: | ---: | ---: |")
    for name, s, _, cpu, _, rmse, _, by_rmse in rows:
        print(f"| {name} | {s} | {cpu:.1f} | {rmse:.4f} | {match_cells(by_rmse, cpu, wall=False)}")


def match_cells(match, cycles_cpu, wall=True):
    """The table cells of a matching reyes render, or of none."""
    if not match:
        return "none as good | | | | |"
    setting, t_wall, t_cpu, f, r = match
    times = f"{t_wall:.2f} / {t_cpu:.2f}" if wall else f"{t_cpu:.2f}"
    return f"{setting} | {times} | {f:.4f} | {r:.4f} | {cycles_cpu / t_cpu:.1f}x |"


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
