#!/usr/bin/env bash
# The whole test suite: installs what it needs where missing, then checks formatting
# and lints, and runs the tests with Embree (the system's) and without it (pure Rust),
# then against Embree 4 in a Debian 13 chroot (skip with SNELL_SKIP_EMBREE4=1).
#
# Test assets: SNELL_ASSETS (default ../shared/assets). Without the folder the asset
# tests are skipped with a notice, except under CI, where that is an error.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup-deps.sh --test

step() { printf '\n== %s\n' "$*" >&2; }

step "rustfmt"
cargo fmt --all --check
step "clippy (Embree)"
cargo clippy --release --all-targets -- -D warnings
step "clippy (pure Rust)"
cargo clippy --release --all-targets --no-default-features -- -D warnings
step "tests (Embree $(sed -n 's/#define RTC_VERSION_STRING "\(.*\)"/\1/p' /usr/include/embree*/rtcore_config.h 2>/dev/null | head -1))"
cargo test --release
step "tests (pure Rust, --no-default-features)"
cargo test --release --no-default-features
if [[ "${SNELL_SKIP_EMBREE4:-0}" != 1 ]]; then
    step "agreement tests against Embree 4 (Debian 13 chroot)"
    bash scripts/embree4-check.sh
fi
