#!/usr/bin/env bash
# The whole test suite of spherize: the cargo tests, then the CMake build,
# install and consumer tests under ctest (and the C++ harness in cpp_tests/
# when present).
#
#     scripts/test.sh
#
# Missing Debian packages are installed with apt-get when run as root;
# otherwise the script says exactly what to install and exits 1.
#
# Environment:
#   SPHERIZE_BUILD_DIR   CMake build directory (default: build/ in the repository)
#   SPHERIZE_JOBS        parallel build jobs (default: 2)
#   SPHERIZE_CARGO_PROFILE  "release" (default: optimized, with debug
#                        assertions and overflow checks on) or "debug"
#
# Adding a section: write a function `section_<name>` below that returns
# non-zero on failure, and add `run_section <name> "<title>"` at the bottom.
# Every section runs even when an earlier one failed; the script exits 1 if
# any failed and prints a summary.

set -uo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
BUILD_DIR="${SPHERIZE_BUILD_DIR:-$ROOT/build}"
JOBS="${SPHERIZE_JOBS:-2}"
CARGO_PROFILE="${SPHERIZE_CARGO_PROFILE:-release}"

FAILED=()
PASSED=()

banner() { printf '\n======== %s ========\n' "$*"; }

run_section() {
    local name="$1" title="$2" start end
    banner "$title"
    start=$(date +%s)
    if "section_$name"; then
        end=$(date +%s)
        PASSED+=("$name ($((end - start)) s)")
    else
        end=$(date +%s)
        echo "FAILED: $title"
        FAILED+=("$name ($((end - start)) s)")
    fi
}

# ---------------------------------------------------------------------------
# 1. Prerequisites: Debian packages and the Rust toolchain.

# Packages the CMake harness needs (libgmp-dev and libmpfr-dev are CGAL's
# dependencies; they are listed so that the message below is complete).
REQUIRED_PACKAGES=(cmake g++ pkg-config libopenmesh-dev libcgal-dev libgmp-dev libmpfr-dev)

section_prerequisites() {
    local missing=() p
    for p in "${REQUIRED_PACKAGES[@]}"; do
        if ! dpkg -s "$p" >/dev/null 2>&1; then
            missing+=("$p")
        fi
    done
    if ((${#missing[@]})); then
        if [[ $(id -u) -eq 0 ]] && command -v apt-get >/dev/null; then
            echo "installing missing packages: ${missing[*]}"
            export DEBIAN_FRONTEND=noninteractive
            apt-get update -q || return 1
            apt-get install -y -q --no-install-recommends "${missing[@]}" || return 1
        else
            echo "missing Debian packages: ${missing[*]}"
            echo "install them with:"
            echo "    sudo apt-get update && sudo apt-get install -y ${missing[*]}"
            echo "then run scripts/test.sh again."
            exit 1
        fi
    fi
    for p in "${REQUIRED_PACKAGES[@]}"; do
        dpkg -s "$p" >/dev/null 2>&1 || { echo "package $p is still missing"; return 1; }
    done
    if ! command -v cargo >/dev/null; then
        echo "cargo is missing: install Rust (1.85 or newer) from https://rustup.rs"
        exit 1
    fi
    echo "packages: ${REQUIRED_PACKAGES[*]} (all installed)"
    cargo --version
    cmake --version | head -n 1
}

# ---------------------------------------------------------------------------
# 2. Cargo: every test of the workspace (library, C consumer, header, CLI);
#    --no-fail-fast runs every test binary even when one fails.

section_cargo() {
    if [[ $CARGO_PROFILE == release ]]; then
        # Optimized (the real-mesh tests stay fast on 2 cores) but with the
        # checks of a debug build.
        CARGO_PROFILE_RELEASE_DEBUG_ASSERTIONS=true \
            CARGO_PROFILE_RELEASE_OVERFLOW_CHECKS=true \
            cargo test --workspace --release --locked --no-fail-fast -j "$JOBS"
    else
        cargo test --workspace --locked --no-fail-fast -j "$JOBS"
    fi
}

# ---------------------------------------------------------------------------
# 3. CMake: build the library through cargo, install it into a prefix in the
#    build directory, and build and run the consumer projects (find_package
#    and pkg-config) and cpp_tests/ under ctest.

section_cmake() {
    cmake -S "$ROOT" -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE=Release -DSPHERIZE_BUILD_TESTS=ON &&
        cmake --build "$BUILD_DIR" -j "$JOBS" &&
        ctest --test-dir "$BUILD_DIR" --output-on-failure -j "$JOBS"
}

# ---------------------------------------------------------------------------
# 4. Python binding (pytest) and 5. the Blender add-on in real, headless
#    Blender. Each builds the release library (cargo build --release --lib).

section_python() {
    bash "$ROOT/python/run_tests.sh"
}

section_blender() {
    bash "$ROOT/blender/run_tests.sh"
}

# ---------------------------------------------------------------------------
# 6. A C program linked against target/release after a plain
#    `cargo build --release` (the README's copy-paste): it must start (the
#    SONAME link libspherize.so.0 that build.rs puts beside the library).

section_plain_cargo() {
    local out="$BUILD_DIR/plain-cargo"
    mkdir -p "$out" &&
        cargo build --release --locked --lib -j "$JOBS" &&
        cc -std=c99 -Wall -Wextra -Werror -pedantic tests/cmake_consumer/consumer.c -I include \
            -L target/release -lspherize -lm -o "$out/consumer" &&
        readelf -d "$out/consumer" | grep -q 'NEEDED.*\[libspherize\.so\.0\]' &&
        echo "with LD_LIBRARY_PATH=target/release:" &&
        LD_LIBRARY_PATH="$ROOT/target/release" "$out/consumer" &&
        cc -std=c99 tests/cmake_consumer/consumer.c -I include -L target/release -lspherize -lm \
            -Wl,-rpath,"$ROOT/target/release" -o "$out/consumer_rpath" &&
        echo "with -Wl,-rpath,target/release:" &&
        env -u LD_LIBRARY_PATH "$out/consumer_rpath"
}

# ---------------------------------------------------------------------------
# 7. The Python package as users get it: pip wheel, a fresh venv with no
#    SPHERIZE_LIBRARY, then trimesh, pymeshlab and dask.distributed (from PyPI
#    when missing) against the installed wheel.

section_python_package() {
    SPHERIZE_BUILD_DIR="$BUILD_DIR" bash "$ROOT/python/package_tests.sh"
}

# Later sections go here, each as a section_<name> function, and get a
# run_section line below.

run_section prerequisites "1. prerequisites (Debian packages, Rust)"
run_section cargo "2. cargo test --workspace ($CARGO_PROFILE)"
run_section cmake "3. CMake build, install and ctest ($BUILD_DIR)"
run_section python "4. Python binding (pytest)"
run_section blender "5. Blender add-on (headless Blender)"
run_section plain_cargo "6. C program linked against a plain cargo build (target/release)"
run_section python_package "7. Python package: wheel, fresh venv, trimesh, pymeshlab, Dask"

banner "summary"
for s in "${PASSED[@]}"; do echo "passed: $s"; done
for s in "${FAILED[@]}"; do echo "FAILED: $s"; done
echo "sections: ${#PASSED[@]} passed, ${#FAILED[@]} failed"
if ((${#FAILED[@]})); then
    exit 1
fi
echo "all sections passed"
