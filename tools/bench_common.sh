# Shared by the bench scripts (sourced, not run): the release binary and reading figures from
# the statistics `reyes render --stats-json` writes.

# The settings every bench script takes from the environment: RUNS (runs per measurement,
# best kept), RES, PIXEL_SAMPLES and SHADING_RATE (as `reyes render` names them).
runs="${RUNS:-3}"
res="${RES:-1920x1080}"
pixel_samples="${PIXEL_SAMPLES:-4}"
shading_rate="${SHADING_RATE:-1}"

# Builds the release binary and sets `bin` to it (CARGO_TARGET_DIR as cargo uses it).
release_binary() {
    cargo build --release
    bin="${CARGO_TARGET_DIR:-$root/target}/release/reyes"
    [ -x "$bin" ] || { echo "no binary at $bin" >&2; exit 1; }
}

# One figure of the statistics `reyes render --stats-json` writes (src/stats.rs, Stats::to_json):
# `stat_json FILE KEY [UNIT [FORMAT]]` prints KEY's value in UNITs (divided by UNIT) in Python's
# format FORMAT; nothing where the value is null.
stat_json() {
    python3 -c 'import json,sys
f, key, unit, fmt = (sys.argv[1:] + ["", ""])[:4]
v = json.load(open(f))[key]
print("" if v is None else format(v / float(unit) if unit else v, fmt))' "$@"
}

# `best_render OUT LABEL ARGS...`: runs `reyes render ARGS -q --stats-json` RUNS times and copies
# the statistics of the fastest run (by render_time_s) to OUT, printing each run's time on
# stderr as `LABEL run N: S s`.
best_render() {
    local out="$1" label="$2" best="" s json
    shift 2
    json="$(mktemp)"
    for run in $(seq 1 "$runs"); do
        "$bin" render "$@" -q --stats-json "$json"
        s="$(stat_json "$json" render_time_s 1 .3f)"
        echo "$label run $run: $s s" >&2
        if [ -z "$best" ] || awk -v a="$s" -v b="$best" 'BEGIN { exit !(a < b) }'; then
            best="$s"
            cp "$json" "$out"
        fi
    done
    rm -f "$json"
}
