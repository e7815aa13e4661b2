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

# Sets `tmp` to a new temporary folder, removed (with a baseline worktree left in it) when the
# script exits.
with_temporary_folder() {
    tmp="$(mktemp -d)"
    trap 'if [ -d "$tmp/baseline" ]; then git -C "$root" worktree remove --force "$tmp/baseline" || true; fi; rm -rf "$tmp"' EXIT
}

# Builds revision $1 in a temporary `git worktree` under $tmp (which the caller makes and
# removes) with its own target folder ($BASELINE_TARGET_DIR, else $tmp/target), and sets
# `base` to a copy of its release binary and `base_commit` to its short hash.
baseline_binary() {
    echo "building the baseline, $1" >&2
    git -C "$root" worktree add --quiet --detach "$tmp/baseline" "$1"
    local target="${BASELINE_TARGET_DIR:-$tmp/target}"
    (cd "$tmp/baseline" && CARGO_TARGET_DIR="$target" cargo build --release)
    base="$tmp/reyes-base"
    cp "$target/release/reyes" "$base"
    base_commit="$(git -C "$tmp/baseline" rev-parse --short HEAD)"
    git -C "$root" worktree remove --force "$tmp/baseline"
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

# Builds this checkout's release binary and revision $1's (as `baseline_binary` does), and sets
# `new` and `base` to copies of them in $tmp (made by `with_temporary_folder`), `base_commit`
# and `new_commit` to their short hashes. $BASELINE_BIN, when set, is a binary already built from
# revision $1, used instead of building it.
new_and_baseline_binaries() {
    release_binary
    new="$tmp/reyes-new"
    cp "$bin" "$new"
    if [ -n "${BASELINE_BIN:-}" ]; then
        base="$tmp/reyes-base"
        cp "$BASELINE_BIN" "$base"
        base_commit="$(git -C "$root" rev-parse --short "$1")"
    else
        baseline_binary "$1"
    fi
    new_commit="$(git -C "$root" rev-parse --short HEAD)"
}
