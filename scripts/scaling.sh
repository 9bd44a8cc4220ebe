#!/usr/bin/env bash
# The scaling table of the README: the library call (bench_pipeline, release
# build, default options) on nefertiti and its 1-to-4 refinements (49,971,
# 199,878, 799,506 and 3,198,018 vertices), each on 1 and on 2 threads, one
# process per run (so that each peak is its own). Prints the table and
# rewrites the README's section between the "scaling:begin" and
# "scaling:end" markers with it (unless --print).
#
#     scripts/scaling.sh [--levels "0 1 2 3"] [--threads "1 2"] [--print]
#
# Takes about 13 minutes on a 2-core Xeon at 2.00GHz; the 3.2M-vertex runs
# need about 3 GB of memory. Needs ../shared/meshes/valid/nefertiti.obj
# (or SPHERIZE_SHARED).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
levels="0 1 2 3"
threads="1 2"
write=1
while (($#)); do
    case $1 in
    --levels) levels=$2; shift 2 ;;
    --threads) threads=$2; shift 2 ;;
    --print) write=0; shift ;;
    *) sed -n '2,13p' "$0"; exit 2 ;;
    esac
done
cd "$ROOT"
# The revision measured: the tree as built here (a later edit does not change the binary).
rev=$(git rev-parse --short HEAD)$(git diff --quiet HEAD -- src cli Cargo.toml Cargo.lock || echo "+changes")
cargo build --release -q -p spherize-cli --example bench_pipeline
bin="${CARGO_TARGET_DIR:-$ROOT/target}/release/examples/bench_pipeline"
rows=$(mktemp)
trap 'rm -f "$rows"' EXIT
for l in $levels; do
    for t in $threads; do
        echo "subdivide $l, $t thread(s)..." >&2
        line=$("$bin" --subdivide "$l" --repeat 1 --threads "$t" | tail -n 1)
        echo "$t $line" >>"$rows"
    done
done
cpu=$(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2- | sed 's/^ *//')
cores=$(nproc)
table=$(python3 - "$rows" "$cpu" "$cores" "$rev" <<'EOF'
import math, sys
rows, cpu, cores, rev = sys.argv[1:]
# bench_pipeline's columns, after the thread count.
cols = ["mesh", "vertices", "total", "validate", "normalize", "simplify", "flatten",
        "project", "reinsert", "relax", "certify", "base", "fallback", "da", "ds",
        "peak", "library"]
runs = []
for line in open(rows):
    t, rest = line.split(" ", 1)
    cells = [c.strip() for c in rest.strip().strip("|").split("|")]
    r = dict(zip(cols, cells))
    r["threads"] = int(t)
    runs.append(r)
f = lambda r, k: float(r[k])
print(f"Measured by `scripts/scaling.sh` at `{rev}` on {cpu} ({cores} cores): the library call "
      "(`bench_pipeline --subdivide L --repeat 1 --threads T`, release build, default options, "
      "one process per run). Times in seconds; \"flatten+project\" is steps 3 and 4; "
      "\"library MB\" is the peak resident memory during the call minus that before it, "
      "\"peak MB\" the process's (reading and refining the mesh included). \"per n log n\" is "
      "the total time over n log2 n, relative to the smallest mesh on the same thread count "
      "(1.00: n log n growth); \"B/vertex\" is the library memory per vertex.")
print()
print("| vertices | threads | total | validate | normalize | simplify | flatten+project | reinsert "
      "| final phase | certify | per n log n | library MB | B/vertex | peak MB |")
print("|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
base = {}
for r in runs:
    n = f(r, "vertices")
    per = f(r, "total") / (n * math.log2(n))
    base.setdefault(r["threads"], per)
    print(f"| {int(n):,} | {r['threads']} | {f(r,'total'):.2f} | {f(r,'validate'):.2f} "
          f"| {f(r,'normalize'):.2f} | {f(r,'simplify'):.2f} "
          f"| {f(r,'flatten') + f(r,'project'):.2f} | {f(r,'reinsert'):.2f} "
          f"| {f(r,'relax'):.2f} | {f(r,'certify'):.2f} | {per / base[r['threads']]:.2f} "
          f"| {f(r,'library'):.0f} | {f(r,'library') * 2**20 / n:.0f} | {f(r,'peak'):.0f} |")
one = {r["vertices"]: r for r in runs if r["threads"] == 1}
two = [r for r in runs if r["threads"] == 2 and r["vertices"] in one]
if two:
    print()
    print("Speed-up from 1 to 2 threads (time on 1 over time on 2), per stage:")
    print()
    print("| vertices | total | validate | simplify | reinsert | final phase | certify |")
    print("|---:|---:|---:|---:|---:|---:|---:|")
    for r in two:
        o = one[r["vertices"]]
        s = lambda k: f"{f(o, k) / f(r, k):.2f}" if f(r, k) > 0 else "–"
        print(f"| {int(f(r,'vertices')):,} | {s('total')} | {s('validate')} | {s('simplify')} "
              f"| {s('reinsert')} | {s('relax')} | {s('certify')} |")
EOF
)
echo "$table"
if ((write)); then
    python3 - "$ROOT/README.md" "$table" <<'EOF'
import sys
path, table = sys.argv[1:]
text = open(path).read()
begin, end = "<!-- scaling:begin -->", "<!-- scaling:end -->"
i, j = text.find(begin), text.find(end)
if i < 0 or j < i:
    sys.exit(f"{path}: no {begin} ... {end} section")
text = text[: i + len(begin)] + "\n" + table + "\n" + text[j:]
open(path, "w").write(text)
print(f"rewrote the scaling section of {path}", file=sys.stderr)
EOF
fi
