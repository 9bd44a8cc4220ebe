#!/usr/bin/env bash
# The `spherize` command against the library call it makes: writes the
# refinement of nefertiti (--subdivide L, default 2: 799,506 vertices) to an
# OBJ file, then maps it N times (default 3) with
#
#     spherize MESH.obj -o OUT.obj --report R.json --quiet
#
# and prints, per run, the command's wall-clock time (reading, validation,
# the map, writing the OBJ with 17 significant digits and the report) beside
# the library's time in its report (time_total: validation and the map),
# and their ratio; then the medians. Files go to a temporary directory
# (deleted after).
#
#     scripts/cli_overhead.sh [--levels L] [-n N] [-- SPHERIZE_ARGS...]
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
levels=2
n=3
extra=()
while (($#)); do
    case $1 in
    --levels) levels=$2; shift 2 ;;
    -n) n=$2; shift 2 ;;
    --) shift; extra=("$@"); break ;;
    *) sed -n '2,14p' "$0"; exit 2 ;;
    esac
done
cd "$ROOT"
cargo build --release -q -p spherize-cli --bin spherize --example bench_pipeline
target="${CARGO_TARGET_DIR:-$ROOT/target}/release"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
"$target/examples/bench_pipeline" --subdivide "$levels" --save "$tmp/mesh.obj" >/dev/null
echo "CPU: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2- | sed 's/^ *//') ($(nproc) cores); revision $(git rev-parse --short HEAD)"
echo "input: $(du -m "$tmp/mesh.obj" | cut -f1) MB OBJ"
echo "| run | command s | library s | ratio |"
echo "|---:|---:|---:|---:|"
ratios=()
for i in $(seq 1 "$n"); do
    start=$(date +%s.%N)
    "$target/spherize" "$tmp/mesh.obj" -o "$tmp/out.obj" --report "$tmp/r.json" --quiet "${extra[@]}"
    end=$(date +%s.%N)
    line=$(python3 - "$tmp/r.json" "$start" "$end" <<'EOF'
import json, sys
r = json.load(open(sys.argv[1]))
assert r["ok"], r
lib = r["report"]["time_total"]
wall = float(sys.argv[3]) - float(sys.argv[2])
print(f"{wall:.2f} {lib:.2f} {wall / lib:.3f}")
EOF
)
    read -r wall lib ratio <<<"$line"
    echo "| $i | $wall | $lib | $ratio |"
    ratios+=("$wall $lib $ratio")
done
printf '%s\n' "${ratios[@]}" | python3 -c '
import statistics, sys
rows = [list(map(float, l.split())) for l in sys.stdin if l.strip()]
m = [statistics.median(c) for c in zip(*rows)]
print(f"medians: command {m[0]:.2f} s, library {m[1]:.2f} s, ratio {m[2]:.3f} (goal: at most 1.5)")
'
