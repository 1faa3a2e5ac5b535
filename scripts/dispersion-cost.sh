#!/usr/bin/env bash
# What spectral transport and the split cost against RGB, side by side in one run:
#
#   bash scripts/dispersion-cost.sh [SNELL] [ROUNDS]
#
# For each dispersive scene, every round renders it in RGB (`--spectral rgb`), hero
# with 16 wavelengths, split with 16 and split with 32, in an order rotated from round
# to round so that drift on a shared machine falls on all alike. The report gives per
# scene and setting the median wall-clock and CPU seconds, their ratios to the RGB
# render, and the rays traced (from the render's statistics).
#
# Environment: SIZE (default "--width 320 --height 240 --spp 9").
set -euo pipefail

snell=$(realpath "${1:-target/release/snell}")
rounds=${2:-3}
cd "$(dirname "$0")/.."
size=${SIZE:---width 320 --height 240 --spp 9}
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT

scenes="scenes/prism.toml scenes/dispersive-gem.toml scenes/dispersive-sphere.toml"
settings=("rgb|--spectral rgb" "hero16|--spectral 16 --dispersion hero"
    "split16|--spectral 16 --dispersion split" "split32|--spectral 32 --dispersion split")

for ((r = 0; r < rounds; r++)); do
    for scene in $scenes; do
        for ((k = 0; k < ${#settings[@]}; k++)); do
            entry=${settings[$(((k + r) % ${#settings[@]}))]}
            label=${entry%%|*}
            args=${entry#*|}
            # shellcheck disable=SC2086
            /usr/bin/time -f "%e %U %S" -o "$out/t" "$snell" render "$scene" $size $args \
                -o "$out/image.exr" > "$out/log" 2>&1
            rays=$(sed -n 's/.*(\([0-9.M]*\) total.*/\1/p' "$out/log")
            echo "$(basename "$scene" .toml) $label $(cat "$out/t") $rays" >> "$out/times"
        done
    done
done

python3 - "$out/times" <<'EOF'
import statistics, sys
rows = [l.split() for l in open(sys.argv[1])]
def med(scene, label, col):
    return statistics.median(float(r[col]) if col == 2 else float(r[3]) + float(r[4])
                             for r in rows if r[0] == scene and r[1] == label)
print(f"{'scene':<20} {'setting':<8} {'wall s':>8} {'×RGB':>6} {'CPU s':>8} {'×RGB':>6}  rays")
for scene in dict.fromkeys(r[0] for r in rows):
    base_wall, base_cpu = med(scene, "rgb", 2), med(scene, "rgb", 3)
    for label in dict.fromkeys(r[1] for r in rows if r[0] == scene):
        wall, cpu = med(scene, label, 2), med(scene, label, 3)
        rays = next(r[5] for r in rows if r[0] == scene and r[1] == label)
        print(f"{scene:<20} {label:<8} {wall:8.3f} {wall / base_wall:6.2f} {cpu:8.3f} {cpu / base_cpu:6.2f}  {rays}")
EOF
