#!/usr/bin/env bash
# Sets up what snell needs, builds it and renders the default showcase scene to showcase.png.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup-deps.sh
cargo run --release -- "$@"
