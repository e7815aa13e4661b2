#!/usr/bin/env bash
# Benchmark: renders the bundled teapot and Cornell box at 1920×1080, 4×4 pixel samples, shading
# rate 1, three times each, and prints a table of the best run: wall time, shaded micropolygons
# per second (in all and per core), sample tests per micropolygon and peak resident memory.
#
# Usage: tools/bench.sh [SCENE.json ...]      (default: scenes/teapot.json scenes/cornell-box.json)
# Environment: RUNS (default 3), RES (default 1920x1080), PIXEL_SAMPLES (4), SHADING_RATE (1),
# THREADS (default: all cores), CARGO_TARGET_DIR (as cargo uses it).
#
# Numbers come from the statistics `reyes render --stats-json` writes (src/stats.rs; read with
# python3) and, when GNU time is at /usr/bin/time, from `/usr/bin/time -v`. Nothing is installed.
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
# shellcheck source=tools/bench_common.sh
source "$root/tools/bench_common.sh"

cores="$(nproc)"
if [ "$#" -gt 0 ]; then
    scenes=("$@")
else
    scenes=(scenes/teapot.json scenes/cornell-box.json)
fi

release_binary

# Wall clock: date with nanoseconds where it has them, else bash's `time`.
if [ "$(date +%N)" != "N" ]; then
    now() { date +%s.%N; }
else
    now() { echo ""; }
fi

gnu_time=""
if [ -x /usr/bin/time ] && /usr/bin/time -v true >/dev/null 2>&1; then
    gnu_time=/usr/bin/time
fi

tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT

threads_args=()
if [ -n "${THREADS:-}" ]; then
    threads_args=(--threads "$THREADS")
fi

rows=()
for scene in "${scenes[@]}"; do
    name="$(basename "$scene" .json)"
    best_wall=""
    best_log=""
    best_json=""
    max_rss_kib=0
    for run in $(seq 1 "$runs"); do
        log="$tmp/$name.$run.log"
        timelog="$tmp/$name.$run.time"
        json="$tmp/$name.$run.json"
        cmd=("$bin" render "$scene" -o "$tmp/$name.exr" --stats-json "$json" --res "$res"
             --pixel-samples "$pixel_samples" --shading-rate "$shading_rate" ${threads_args[@]+"${threads_args[@]}"})
        start="$(now)"
        if [ -n "$gnu_time" ]; then
            "$gnu_time" -v -o "$timelog" "${cmd[@]}" >"$log"
        elif [ -n "$start" ]; then
            "${cmd[@]}" >"$log"
        else
            TIMEFORMAT=%R
            { time "${cmd[@]}" >"$log" 2>/dev/null; } 2>"$timelog.bash"
        fi
        end="$(now)"
        if [ -n "$start" ]; then
            wall="$(echo "$end - $start" | awk '{ printf "%.3f", $1 - $3 }')"
        else
            wall="$(cat "$timelog.bash")"
        fi
        if [ -n "$gnu_time" ]; then
            rss_kib="$(sed -n 's/.*Maximum resident set size (kbytes): *\([0-9]*\).*/\1/p' "$timelog")"
        else
            rss_kib="$(stat_json "$json" peak_rss_bytes 1024 .0f)"
        fi
        [ "${rss_kib:-0}" -gt "$max_rss_kib" ] && max_rss_kib="$rss_kib"
        echo "$name run $run: ${wall} s wall" >&2
        if [ -z "$best_wall" ] || awk -v a="$wall" -v b="$best_wall" 'BEGIN { exit !(a < b) }'; then
            best_wall="$wall"
            best_log="$log"
            best_json="$json"
        fi
    done
    echo "== $name, best of $runs: statistics" >&2
    cat "$best_log" >&2
    stats_rss="$(stat_json "$best_json" peak_rss_bytes 1048576 .1f)"
    mpolys="$(stat_json "$best_json" micropolygons)"
    shade_rate="$(stat_json "$best_json" shading_rate_per_thread 1e6 .2f)"
    tests_per="$(stat_json "$best_json" sample_tests_per_micropolygon 1 .1f)"
    render_s="$(stat_json "$best_json" render_time_s)"
    rows+=("$(awk -v name="$name" -v wall="$best_wall" -v render_s="$render_s" \
        -v mp="$mpolys" -v sr="$shade_rate" -v tp="$tests_per" -v cores="$cores" -v rss="$max_rss_kib" -v srss="${stats_rss:-0}" 'BEGIN {
            rate = mp / render_s / 1e6
            printf "| %-12s | %8.2f | %8.2f | %13d | %9.2f | %9.2f | %11s | %9s | %8.1f | %10.1f |",
                name, wall, render_s, mp, rate, rate / cores, sr, tp, rss / 1024, srss
        }')")
done

echo
echo "reyes render --res $res --pixel-samples $pixel_samples --shading-rate $shading_rate," \
     "$cores cores ($(uname -m)), best of $runs runs"
echo
echo "| scene        |   wall s | render s | micropolygons | Mµpoly/s  | per core  | shade M/s/t | tests/µp  | RSS MiB  | render RSS |"
echo "| ------------ | -------- | -------- | ------------- | --------- | --------- | ----------- | --------- | -------- | ---------- |"
for row in "${rows[@]}"; do
    echo "$row"
done
echo
echo "wall s: whole command (load, render, write EXR); render s: the bucket phase, over which"
echo "Mµpoly/s (shaded micropolygons per second) is measured; per core: divided by nproc = $cores;"
echo "shade M/s/t: micropolygons diced and shaded per second of one thread's dice + shade time;"
echo "tests/µp: point-in-micropolygon sample tests per micropolygon; RSS MiB: peak resident set"
echo "size of the whole command (GNU time when present, else as the renderer reports it); render"
echo "RSS: the peak the renderer reports at the end of the render, before the EXR is written."
