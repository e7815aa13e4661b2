#!/usr/bin/env bash
# What a farm split costs: a turntable of the Duck rendered locally as one `reyes turntable`
# process against the same frames submitted through Slurm (`reyes submit --wait`, one frame
# per task), in one run, every render on one thread (so CPU time is the work done). Prints the
# CPU time of each (the farm's: the sum over its tasks, from their logs), the split's CPU
# overhead (each task starts a process and reads the file), and the scheduler's latency per
# task: the time the array held a CPU slot without a task rendering on it, per task
# ((slots × wall − Σ task walls) / tasks, slots = CPUs of the node), which counts Slurm's
# dispatch, the task script's start and `--wait` noticing the end. Checks every frame is the
# same file in both runs.
#
# Needs a running Slurm (tools/slurm-local.sh start). Environment: FRAMES (default 8), RES
# (640x360), PIXEL_SAMPLES (4), ASSET (the Khronos Duck in ../shared/assets), REYES_BIN (a
# built reyes to use instead of building the release binary).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
source tools/bench_common.sh
frames="${FRAMES:-8}"
res="${RES:-640x360}"
asset="${ASSET:-$root/../shared/assets/gltf/khronos/Duck/glTF-Binary/Duck.glb}"
[ -f "$asset" ] || { echo "no asset at $asset (set ASSET)" >&2; exit 1; }
timeout 10 sinfo -h >/dev/null 2>&1 || { echo "no Slurm answers (tools/slurm-local.sh start)" >&2; exit 1; }
if [ -n "${REYES_BIN:-}" ]; then bin=$REYES_BIN; else release_binary; fi
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
flags=(--frames "$frames" --res "$res" --pixel-samples "$pixel_samples" --threads 1 -q)
slots=$(sinfo -h -o %c | head -1)

mkdir "$work/local" "$work/farm"
/usr/bin/time -f "%e %U %S" -o "$work/local.time" \
    "$bin" turntable "$asset" "${flags[@]}" -o "$work/local/tt.####.png"
start=$(date +%s.%N)
"$bin" submit --frames-per-task 1 --wait turntable "$asset" "${flags[@]}" \
    -o "$work/farm/tt.####.png" >"$work/farm.summary"
farm_wall=$(echo "$(date +%s.%N) - $start" | bc)
for k in $(seq 1 "$frames"); do
    cmp -s "$work/local/tt.$(printf %04d "$k").png" "$work/farm/tt.$(printf %04d "$k").png" \
        || { echo "frame $k differs between the two runs" >&2; exit 1; }
done
python3 - "$frames" "$slots" "$farm_wall" "$work/local.time" "$work/farm.summary" <<'PY'
import re, sys
n, slots, farm_wall = int(sys.argv[1]), int(sys.argv[2]), float(sys.argv[3])
local_wall, user, system = map(float, open(sys.argv[4]).read().split())
local_cpu = user + system
summary = open(sys.argv[5]).read()
tasks = re.findall(r"in ([0-9.]+) s \(CPU ([0-9.]+) s\)", summary)
assert len(tasks) == n, summary
task_wall = sum(float(w) for w, _ in tasks)
farm_cpu = sum(float(c) for _, c in tasks)
latency = (slots * farm_wall - task_wall) / n
print(f"{n}-frame turntable, one thread per render, {slots} CPU slots; every frame identical")
print(f"{'':30} {'wall s':>8} {'CPU s':>8}")
print(f"{'local, one process':30} {local_wall:8.2f} {local_cpu:8.2f}")
print(f"{f'Slurm, {n} tasks of 1 frame':30} {farm_wall:8.2f} {farm_cpu:8.2f}")
print(f"CPU overhead of the split: {100 * (farm_cpu - local_cpu) / local_cpu:.1f} %")
print(f"scheduler latency per task: {1000 * latency:.0f} ms")
PY
