#!/usr/bin/env bash
# Runs the spherize command on MESH under address-space limits (ulimit -v)
# from FROM to TO KiB in steps of STEP KiB, and prints "limit exit-code" per
# run, then a count of each exit code. Every run must exit 0 (mapped) or 7
# (out of memory, with a message); anything else (134: an abort, any signal)
# is a failure, and the script then exits 1.
#
#     scripts/memory_sweep.sh MESH FROM STEP TO
#     scripts/memory_sweep.sh ../shared/meshes/valid/dino.off 20000 2000 200000
#
# Environment: SPHERIZE_BIN, the command (default: target/release/spherize,
# built with cargo build --release -p spherize-cli).
set -uo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BIN="${SPHERIZE_BIN:-$ROOT/target/release/spherize}"
if (($# != 4)); then
    sed -n '2,12p' "$0"
    exit 2
fi
mesh=$1 from=$2 step=$3 to=$4
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
declare -A count
bad=0
for kb in $(seq "$from" "$step" "$to"); do
    (ulimit -v "$kb" && exec "$BIN" "$mesh" -q -o "$tmp/out.obj") >/dev/null 2>"$tmp/err"
    rc=$?
    echo "$kb $rc $(head -c 160 "$tmp/err" | tr '\n' ' ')"
    count[$rc]=$((${count[$rc]:-0} + 1))
    if ((rc != 0 && rc != 7)); then
        bad=1
    fi
done
for rc in "${!count[@]}"; do
    echo "exit $rc: ${count[$rc]} runs"
done
exit $bad
