#!/usr/bin/env bash
# The shadow rays' Embree scene as a render builds it (reyes::raytrace::Occluders), in one run:
# the Utah teapot OBJ, the subdivided Suzanne (the suzanne-subdiv case) and the Cornell box as a
# 1920×1080 render tessellates them for shadows, and a 999,698-triangle height field. Prints per
# scene its triangles, the build time (tessellation included), the MiB the scene holds and
# shadow rays per second on one thread, through opaque surfaces and through the same surfaces
# at half opacity (every hit through the occlusion filter) (examples/bench_bvh.rs; 2 M rays
# each).
#
# Usage: tools/bench_bvh.sh      (CARGO_TARGET_DIR as cargo uses it)
# The teapot OBJ and Suzanne come from ../shared and are skipped with a note when absent.
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
shared="${REYES_SHARED_DIR:-$root/../shared}"

cargo build --release --example bench_bvh
bench="${CARGO_TARGET_DIR:-$root/target}/release/examples/bench_bvh"

scenes=()
teapot="$shared/assets/obj/utah-teapot/teapot.obj"
if [ -f "$teapot" ]; then
    scenes+=("$teapot")
else
    echo "skipped: the teapot OBJ ($teapot not found)" >&2
fi
suzanne="$shared/cases/suzanne-subdiv.json"
if [ -f "$shared/assets/obj/suzanne/suzanne.obj" ]; then
    scenes+=(--case "$suzanne")
else
    echo "skipped: Suzanne (../shared/assets/obj/suzanne not found)" >&2
fi
scenes+=(scenes/cornell-box.json)

echo "$(nproc) cores ($(uname -m)); $(date -u +%Y-%m-%d)"
# 707² · 2 = 999,698 triangles.
"$bench" "${scenes[@]}" --grid 707
