#!/usr/bin/env bash
# The whole test suite: installs what it needs where missing, checks formatting and
# lints, runs the tests with Embree (the system's) at its default ISA, then the
# Embree-backed tests once per ISA Embree offers on this CPU, the BVH tests with its
# portable kernels, the tests without Embree (pure Rust, with the command line:
# `--no-default-features --features cli`), and the agreement tests
# against Embree 4 in a Debian 13 chroot (skip with SNELL_SKIP_EMBREE4=1).
#
# Every step runs even after one fails; a summary of each (passed, failed or skipped,
# and seconds) ends the output, and the exit status is 1 when any step failed.
#
# Test assets: SNELL_ASSETS (default ../shared/assets). Without the folder the asset
# tests are skipped with a notice, except under CI, where that is an error.
#
# The fuzz corpus (fuzz/corpus, fuzz/regressions) is replayed twice: in the first
# run, and once more with debug assertions (the dev profile), as the fuzzers run.
#
# Filters of the repeated runs (the first test run covers everything once):
#   per ISA (SNELL_EMBREE_CONFIG=isa=X for X in the CPU's flags from /proc/cpuinfo
#   ∩ {sse2, sse4.2, avx, avx2, avx512}, each kept only when Embree accepts it):
#     --lib accel::embree                      Embree's unit tests, its validity range
#     --test tests agreement:: instancing:: stability:: watertight:: render::
#                                              both backends ray by ray, instances,
#                                              offsets and acne, watertightness, and
#                                              renders on the default (Embree) backend
#   portable BVH kernels (SNELL_NO_SIMD=1; the first run used the AVX2 kernels where
#   the CPU has them):
#     --lib accel::bvh                         the BVH's unit tests (which also compare
#                                              both kernels bit for bit)
#     --test tests watertight::                our BVH on closed meshes
set -uo pipefail
cd "$(dirname "$0")/.."

EMBREE_UNIT_FILTERS=(accel::embree)
EMBREE_TEST_FILTERS=(agreement:: instancing:: stability:: watertight:: render::)
BVH_UNIT_FILTERS=(accel::bvh)
BVH_TEST_FILTERS=(watertight::)

names=() results=() seconds=()
now_ms() { echo $(($(date +%s%N) / 1000000)); }
# seconds MS: milliseconds as seconds with one decimal.
seconds_of() { printf '%d.%d' $(($1 / 1000)) $(($1 % 1000 / 100)); }
started=$(now_ms)

# step NAME COMMAND...: runs COMMAND, records whether it passed and how long it took.
step() {
    local name=$1 start status
    shift
    printf '\n== %s\n' "$name" >&2
    start=$(now_ms)
    if "$@"; then status=passed; else status=failed; fi
    names+=("$name") results+=("$status") seconds+=("$(seconds_of $(($(now_ms) - start)))")
    [[ $status == passed ]] || printf '== %s: FAILED\n' "$name" >&2
}

# skip NAME WHY: records a step that did not run.
skip() {
    printf '\n== %s: skipped (%s)\n' "$1" "$2" >&2
    names+=("$1 ($2)") results+=(skipped) seconds+=(0)
}

# The Embree ISAs whose flags /proc/cpuinfo lists, narrowest first.
cpu_isas() {
    local flags
    flags=" $(grep -m1 '^flags' /proc/cpuinfo | cut -d: -f2) "
    local -A flag=([sse2]=sse2 [sse4.2]=sse4_2 [avx]=avx [avx2]=avx2 [avx512]=avx512f)
    for isa in sse2 sse4.2 avx avx2 avx512; do
        [[ $flags == *" ${flag[$isa]} "* ]] && echo "$isa"
    done
}

# embree_tests ISA: the Embree-backed tests with SNELL_EMBREE_CONFIG=isa=ISA.
embree_tests() {
    local config=isa=$1
    SNELL_EMBREE_CONFIG=$config cargo run --release -q -- info | grep -E '^  (configuration|ISA)' >&2 || return 1
    SNELL_EMBREE_CONFIG=$config cargo test --release --lib -- "${EMBREE_UNIT_FILTERS[@]}" &&
        SNELL_EMBREE_CONFIG=$config cargo test --release --test tests -- "${EMBREE_TEST_FILTERS[@]}"
}

# The library alone pulls in none of the command line's crates.
library_dependencies() {
    local tree found
    tree=$(cargo tree -e normal --no-default-features --prefix none) || return 1
    found=$(grep -E '^(clap|anyhow|plotters|ctrlc|indicatif) ' <<<"$tree" | sort -u)
    [[ -z $found ]] || { printf 'the library depends on:\n%s\n' "$found" >&2; return 1; }
}

bvh_portable_tests() {
    SNELL_NO_SIMD=1 cargo test --release --lib -- "${BVH_UNIT_FILTERS[@]}" &&
        SNELL_NO_SIMD=1 cargo test --release --test tests -- "${BVH_TEST_FILTERS[@]}"
}

embree_version=$(sed -n 's/#define RTC_VERSION_STRING "\(.*\)"/\1/p' /usr/include/embree*/rtcore_config.h 2>/dev/null | head -1)

step "setup-deps" bash scripts/setup-deps.sh --test
step "rustfmt" cargo fmt --all --check
step "clippy (Embree)" cargo clippy --release --all-targets -- -D warnings
step "clippy (pure Rust)" cargo clippy --release --all-targets --no-default-features --features cli -- -D warnings
step "clippy (library alone)" cargo clippy --release --lib --no-default-features -- -D warnings
step "library dependencies (no CLI crates)" library_dependencies
step "rustdoc (no broken or private links)" env RUSTDOCFLAGS="-D warnings" cargo doc --release --no-deps --lib
step "tests (Embree ${embree_version:-?}, default ISA)" cargo test --release --no-fail-fast
for isa in $(cpu_isas); do
    if SNELL_EMBREE_CONFIG=isa=$isa cargo run --release -q -- info >/dev/null 2>&1; then
        step "Embree tests, isa=$isa" embree_tests "$isa"
    else
        skip "Embree tests, isa=$isa" "the CPU lists it, but Embree refuses it"
    fi
done
step "BVH tests, SNELL_NO_SIMD=1 (portable kernels)" bvh_portable_tests
# The fuzzers run with debug assertions, which catch integer overflow in our code and
# in the crates we call; so is the corpus they found, and the crashes they found.
step "fuzz corpus and regressions, with debug assertions" cargo test --no-fail-fast --test tests -- fuzz_replay::
step "tests (pure Rust, --no-default-features --features cli)" cargo test --release --no-fail-fast --no-default-features --features cli
if [[ "${SNELL_SKIP_EMBREE4:-0}" != 1 ]]; then
    step "agreement tests against Embree 4 (Debian 13 chroot)" bash scripts/embree4-check.sh
else
    skip "agreement tests against Embree 4" "SNELL_SKIP_EMBREE4=1"
fi

passed=0 failed=0 skipped=0
printf '\n== summary (%s s in all)\n' "$(seconds_of $(($(now_ms) - started)))"
for i in "${!names[@]}"; do
    printf '  %-8s %7s s  %s\n' "${results[$i]}" "${seconds[$i]}" "${names[$i]}"
    case ${results[$i]} in
        passed) passed=$((passed + 1)) ;;
        failed) failed=$((failed + 1)) ;;
        *) skipped=$((skipped + 1)) ;;
    esac
done
echo "test.sh: $passed passed, $failed failed, $skipped skipped"
((failed == 0))
