#!/usr/bin/env bash
# Compares the end-to-end speed of the current tree with an older revision,
# on the same machine, in alternating runs of the bench_pipeline example:
#
#     scripts/bench_compare.sh [-r REV] [-n N] [-- BENCH_ARGS...]
#
#   -r REV   the reference revision (default b2b45f5); anything git rev-parse takes
#   -n N     runs of each side (default 3), alternating ref, new, ref, new, ...
#   BENCH_ARGS are passed to both sides unchanged, e.g. `-- --subdivide 2` or
#            `-- ../shared/meshes/valid/homer.obj --repeat 1` (see
#            cli/examples/bench_pipeline.rs: [MESH ...] [--subdivide N] [--repeat R])
#
# The reference is checked out (detached) as a git worktree in
# target/bench-ref/ (git-ignored) with its own target directory, built once
# and reused by later calls; nothing is committed and the current branch is
# not touched. "new" is the working tree as it is, uncommitted changes
# included. Both are built with `cargo build --release --locked` first, so
# that no build runs between timed runs. The script prints the CPU model,
# every run's table (per-stage seconds), and per mesh the medians of the
# end-to-end time ("total s", the fastest of bench_pipeline's --repeat) and
# the ratio new/ref (below 1: the current tree is faster).
#
# Environment: SPHERIZE_SHARED, the shared mesh directory (default ../shared
# next to the repository; passed to both sides, since the reference's own
# default would point inside target/). SPHERIZE_JOBS: build jobs (default 2).

set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
REV=b2b45f5
RUNS=3
while (($#)); do
    case "$1" in
    -r) REV="$2"; shift 2 ;;
    -n) RUNS="$2"; shift 2 ;;
    --) shift; break ;;
    -h | --help) sed -n '2,/^$/s/^# \{0,1\}//p' "$0"; exit 0 ;;
    *) echo "usage: $0 [-r REV] [-n N] [-- BENCH_ARGS...]" >&2; exit 2 ;;
    esac
done
BENCH_ARGS=("$@")
[[ $RUNS =~ ^[1-9][0-9]*$ ]] || { echo "-n needs a positive count, not '$RUNS'" >&2; exit 2; }
JOBS="${SPHERIZE_JOBS:-2}"
export SPHERIZE_SHARED="${SPHERIZE_SHARED:-$(cd "$ROOT/.." && pwd)/shared}"

COMMIT="$(git rev-parse --verify --quiet "$REV^{commit}")" || {
    echo "unknown revision: $REV" >&2
    exit 2
}
REF_DIR="$ROOT/target/bench-ref"
mkdir -p "$ROOT/target"
if [[ -e $REF_DIR/.git ]]; then
    git -C "$REF_DIR" checkout --quiet --detach "$COMMIT"
else
    rm -rf "$REF_DIR"
    git worktree prune
    git worktree add --quiet --detach "$REF_DIR" "$COMMIT"
fi
# the reference must be exactly the revision (a file left over from an earlier run would skew it)
if [[ -n $(git -C "$REF_DIR" status --porcelain --untracked-files=no) ]]; then
    echo "$REF_DIR has local changes; remove it (git worktree remove --force $REF_DIR)" >&2
    exit 1
fi
bench() { # DIR ARGS...: run the example of the tree in DIR
    local dir="$1"
    shift
    (cd "$dir" && cargo run --release --locked -q -p spherize-cli --example bench_pipeline -- "$@")
}

echo "reference: $REV = $(git log -1 --format='%h %s' "$COMMIT")"
echo "new:       $(git describe --always --dirty) (working tree $ROOT)"
echo "arguments: ${BENCH_ARGS[*]:-(none)}"
echo "shared:    $SPHERIZE_SHARED"
if command -v lscpu >/dev/null; then
    lscpu | grep -E '^(Model name|CPU\(s\)|Thread\(s\) per core|CPU max MHz)' || true
else
    grep -m1 'model name' /proc/cpuinfo || true
fi
uptime

echo "building the reference..."
(cd "$REF_DIR" && cargo build --release --locked -q -j "$JOBS" -p spherize-cli --example bench_pipeline)
echo "building the current tree..."
cargo build --release --locked -q -j "$JOBS" -p spherize-cli --example bench_pipeline

FAILURES=0
OUT="$(mktemp -d)"
trap 'rm -rf "$OUT"' EXIT
for ((i = 1; i <= RUNS; i++)); do
    for side in ref new; do
        dir="$ROOT"
        [[ $side == ref ]] && dir="$REF_DIR"
        echo
        echo "---- run $i, $side (load average $(cut -d" " -f1-3 /proc/loadavg))"
        if ! bench "$dir" "${BENCH_ARGS[@]}" | tee "$OUT/$side.$i"; then
            echo "run $i of $side failed (status ${PIPESTATUS[0]}); it is left out of the medians" >&2
            rm -f "$OUT/$side.$i"
            FAILURES=$((FAILURES + 1))
        fi
    done
done

# Per mesh (first column) the median of "total s" (third column) of each side.
echo
echo "---- medians over $RUNS runs of each side (end-to-end seconds, fastest of each run's repeats)"
for side in ref new; do
    { cat "$OUT/$side".* 2>/dev/null || true; } | awk -F'|' -v side="$side" \
        'NF > 4 && $2 !~ /^ *(mesh|-+) *$/ { gsub(/^ +| +$/, "", $2); gsub(/ /, "", $4); print side "\t" $2 "\t" $4 }'
done | sort -t$'\t' -k2,2 -k1,1 -k3,3g | awk -F'\t' '
    { key = $2 SUBSEP $1; n[key]++; v[key, n[key]] = $3; meshes[$2] = 1 }
    function median(key,    k, m) {
        m = n[key]
        if (m == 0) return "";
        if (m % 2) return v[key, (m + 1) / 2];
        return (v[key, m / 2] + v[key, m / 2 + 1]) / 2
    }
    END {
        printf "| mesh | ref median s | new median s | new/ref |\n|---|---:|---:|---:|\n"
        for (mesh in meshes) {
            r = median(mesh SUBSEP "ref"); w = median(mesh SUBSEP "new")
            ratio = (r > 0 && w != "") ? sprintf("%.3f", w / r) : "-"
            printf "| %s | %s | %s | %s |\n", mesh, r, w, ratio
        }
    }'
if ((FAILURES)); then
    echo "$FAILURES run(s) failed"
    exit 1
fi
