#!/usr/bin/env bash
# Prints one line per render: a SHA-256 of the linear pixels (the EXR file, whose only
# content besides them is a fixed header) of every scene in scenes/, the built-in
# showcase, each shared glTF sample and McGuire's Cornell boxes, at 96×72 and 4 spp, on
# every backend of the binary and in RGB and spectral (16 wavelengths) transport.
#
# A refactoring that must not change images is checked by running this before and after
# and comparing the two outputs:
#
#     $ bash scripts/image-hashes.sh target/release/snell > before.txt
#     ... change the code, rebuild ...
#     $ bash scripts/image-hashes.sh target/release/snell > after.txt
#     $ diff before.txt after.txt
#
# A render that fails prints its error in place of the hash, so failures compare too.
# SNELL_ASSETS (default ../shared/assets) holds the samples; without it they are skipped.
set -euo pipefail
cd "$(dirname "$0")/.."
snell=$(realpath "${1:-target/release/snell}")
assets="${SNELL_ASSETS:-$(cd .. && pwd)/shared/assets}"
export SNELL_ASSETS="$assets"
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT

inputs=(showcase scenes/*.toml)
if [[ -d "$assets" ]]; then
    while IFS= read -r f; do inputs+=("$f"); done < <(
        find "$assets/gltf" \( -name '*.gltf' -o -name '*.glb' \) | sort
        find "$assets/obj/mcguire-cornell" -name '*.obj' | sort
    )
else
    echo "image-hashes: $assets not found; shared samples skipped" >&2
fi

backends=$("$snell" info | sed -n 's/^backends: \([^(]*\).*/\1/p' | tr -d ' ' | tr ',' ' ')
for input in "${inputs[@]}"; do
    name=${input#"$assets/"}
    for backend in $backends; do
        for transport in rgb 16; do
            exr="$out/x.exr"
            rm -f "$exr"
            if err=$("$snell" render "$input" -o "$exr" --width 96 --height 72 --spp 4 \
                --accel "$backend" --spectral "$transport" 2>&1 >/dev/null); then
                hash=$(sha256sum "$exr" | cut -c1-16)
            else
                hash="error: $(printf '%s' "$err" | tail -1)"
            fi
            printf '%s  %s %s %s\n' "$hash" "$name" "$backend" "$transport"
        done
    done
done
