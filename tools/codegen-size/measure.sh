#!/usr/bin/env bash
# Generated code size and build time against the horizon (issue 4, "Measured").
#
# For each horizon N in $STEPS (default "10 20 40"): specs/c_runner_sea.json with
# horizon.steps = N (dt unchanged: N dt >= t_min of eq. 35 holds for N >= 9), generated
# with `mpc-codegen generate`, put alone into a small crate that depends on mpc-runtime by
# path (no_std, as crate mpc-generated), and built with cargo in debug and release.
#
# Printed per horizon: non-blank lines of the generated file; the problem data, VARIABLES
# and ROWS of the condensed QP and the entries of its dense H (VARIABLES^2) and A
# (ROWS x VARIABLES); the build time of the crate alone (mpc-runtime prebuilt, best of
# $REPEAT runs, non-incremental) in debug and release.
#
# Usage: tools/codegen-size/measure.sh [WORKDIR]   (WORKDIR defaults to a new temp dir)
# Environment: STEPS, REPEAT (default 2), CARGO_TARGET_DIR (for building mpc-codegen).
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
work="${1:-$(mktemp -d -t codegen-size.XXXXXX)}"
steps_list="${STEPS:-10 20 40}"
repeat="${REPEAT:-2}"
mkdir -p "$work"

command -v jq >/dev/null || { echo "error: jq is required" >&2; exit 1; }

echo "building mpc-codegen (release) ..." >&2
cargo build --quiet --release -p mpc-codegen --manifest-path "$root/Cargo.toml"
codegen="${CARGO_TARGET_DIR:-$root/target}/release/mpc-codegen"
[ -x "$codegen" ] || { echo "error: $codegen not found" >&2; exit 1; }

# One target dir for all the measured crates, so that mpc-runtime is built once per profile.
export CARGO_TARGET_DIR="$work/target"
export CARGO_INCREMENTAL=0

# The integer value of `pub const NAME: usize = <value>;` in a generated file.
const_of() {
    sed -n "s/^pub const $1: usize = \([0-9]*\);$/\1/p" "$2"
}

# Seconds of one `cargo build` of package $2 in crate dir $1 with extra flags $3.
time_build() {
    local dir="$1" pkg="$2" flags="$3" t0 t1
    touch "$dir/src/lib.rs" "$dir/src/solver.rs"
    t0=$(date +%s.%N)
    # shellcheck disable=SC2086
    cargo build --quiet $flags -p "$pkg" --manifest-path "$dir/Cargo.toml"
    t1=$(date +%s.%N)
    echo "$t1 - $t0" | bc -l
}

min() { printf '%s\n' "$@" | sort -g | head -n 1; }

rows=()
for N in $steps_list; do
    crate="gen_h$N"
    dir="$work/$crate"
    mkdir -p "$dir/src"
    jq --argjson n "$N" '.horizon.steps = $n' \
        "$root/specs/c_runner_sea.json" >"$work/c_runner_sea_h$N.json"
    "$codegen" generate "$work/c_runner_sea_h$N.json" -o "$dir/src/solver.rs"
    if [ "$N" = 10 ] && diff -q <(tail -n +2 "$dir/src/solver.rs") \
        <(tail -n +2 "$root/generated/src/c_runner_sea.rs") >/dev/null; then
        echo "N = 10: identical to generated/src/c_runner_sea.rs apart from the header" >&2
    fi
    cat >"$dir/Cargo.toml" <<EOF
[package]
name = "$crate"
version = "0.1.0"
edition = "2024"
publish = false

[dependencies]
mpc-runtime = { path = "$root/runtime", default-features = false }

[workspace]
EOF
    printf '#![no_std]\n#[rustfmt::skip]\npub mod solver;\n' >"$dir/src/lib.rs"
    cp "$root/rust-toolchain.toml" "$dir/"
    # The workspace's lock file: the same dependency versions, no resolution.
    cp "$root/Cargo.lock" "$dir/"

    file="$dir/src/solver.rs"
    loc=$(grep -cv '^[[:space:]]*$' "$file")
    plan=$(const_of PLAN "$file")
    nrows=$(const_of ROWS "$file")
    # VARIABLES is `PLAN` (soft rows keep their slacks inside the kernel).
    vars=$(const_of VARIABLES "$file")
    vars="${vars:-$plan}"
    h_entries=$((vars * vars))
    a_entries=$((nrows * vars))

    times=()
    for profile in debug release; do
        flags=""
        [ "$profile" = release ] && flags="--release"
        t0=$(date +%s.%N)
        # shellcheck disable=SC2086
        cargo build --quiet $flags -p mpc-runtime --manifest-path "$dir/Cargo.toml"
        t1=$(date +%s.%N)
        printf 'N = %s: mpc-runtime (%s) built in %.1f s (0 when already built)\n' \
            "$N" "$profile" "$(echo "$t1 - $t0" | bc -l)" >&2
        runs=()
        for _ in $(seq "$repeat"); do
            runs+=("$(time_build "$dir" "$crate" "$flags")")
        done
        times+=("$(min "${runs[@]}")")
        echo "N = $N $profile runs (s): ${runs[*]}" >&2
    done
    rows+=("$(printf '| %s | %s | %s | %s | %s | %s | %.2f | %.2f |' \
        "$N" "$loc" "$vars" "$nrows" "$h_entries" "$a_entries" "${times[0]}" "${times[1]}")")
done

echo "| N | lines (non-blank) | VARIABLES | ROWS | H entries | A entries | build debug (s) | build release (s) |"
echo "|---|---|---|---|---|---|---|---|"
printf '%s\n' "${rows[@]}"
echo "(crates in $work; load: $(uptime | sed 's/.*load average/load average/'))"
