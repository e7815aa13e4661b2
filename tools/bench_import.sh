#!/usr/bin/env bash
# Import benchmark: times loading the Stanford bunny OBJ and the Fox .glb (issue 4's benchmark),
# or the files given, and prints best/median load time, counts and peak resident memory. Each
# file is measured in its own process so the memory figure is that file's.
#
# Usage: tools/bench_import.sh [FILE ...]     Environment: RUNS (default 5).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
if [ "$#" -gt 0 ]; then
    files=("$@")
else
    files=(../shared/assets/obj/stanford-bunny/stanford-bunny.obj
           ../shared/assets/gltf/khronos/Fox/glTF-Binary/Fox.glb)
fi
cargo build --release -q -p reyes-importers --example import_bench
bin="${CARGO_TARGET_DIR:-$root/target}/release/examples/import_bench"
for f in "${files[@]}"; do
    "$bin" --runs "${RUNS:-5}" "$f"
done
