#!/usr/bin/env bash
# Compares the speed of two snell binaries side by side, in one run, on this machine:
#
#   bash scripts/speed-ab.sh BEFORE AFTER [ROUNDS]
#
# Each round renders every scene below with both binaries, in alternating order (A B,
# then B A) so that drift on a shared machine falls on both, and runs `snell bench` on
# the dragon with both. The report gives, per workload, the median wall-clock and CPU
# seconds of each binary and the ratio AFTER / BEFORE (below 1: AFTER is faster), and
# for the bench the median Mrays per CPU second per backend and workload.
#
# Images are written to a temporary folder and compared: both binaries must produce the
# same pixels (their PNGs are hashed), or the comparison is of different work.
#
# Environment: SNELL_ASSETS (the shared assets, for the dragon; default ../shared/assets),
# SPEED_SCENES to replace the scene list (`NAME|ARGS...` per line).
set -euo pipefail

if [[ $# -lt 2 ]]; then
    echo "usage: $0 BEFORE AFTER [ROUNDS]" >&2
    exit 2
fi
before=$(realpath "$1")
after=$(realpath "$2")
rounds=${3:-3}
cd "$(dirname "$0")/.."
export SNELL_ASSETS=${SNELL_ASSETS:-../shared/assets}
dragon="$SNELL_ASSETS/meshes/stanford_dragon_vrip.glb"
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT

default_scenes="showcase|showcase --width 640 --height 480 --spp 4
showcase-bvh|showcase --width 640 --height 480 --spp 4 --accel bvh
glass-dragon|scenes/glass-dragon.toml --width 256 --height 256 --spp 4
glass-dragon-bvh|scenes/glass-dragon.toml --width 256 --height 256 --spp 4 --accel bvh
prism-spectral|scenes/prism.toml --width 320 --height 240 --spp 4"
scenes=${SPEED_SCENES:-$default_scenes}

# run LABEL BIN NAME ARGS...: one timed render, appended to $out/times.
run() {
    local label=$1 bin=$2 name=$3
    shift 3
    local png="$out/$name-$label.png"
    /usr/bin/time -f "%e %U %S" -o "$out/t" "$bin" render "$@" -o "$png" > /dev/null 2>&1
    echo "$name $label $(cat "$out/t")" >> "$out/times"
}

for ((r = 1; r <= rounds; r++)); do
    while IFS='|' read -r name args; do
        [[ -z "$name" ]] && continue
        # shellcheck disable=SC2086
        if ((r % 2)); then
            run before "$before" "$name" $args
            run after "$after" "$name" $args
        else
            run after "$after" "$name" $args
            run before "$before" "$name" $args
        fi
    done <<< "$scenes"
    if [[ -f "$dragon" ]]; then
        for label in before after; do
            bin=$before
            [[ $label == after ]] && bin=$after
            "$bin" bench "$dragon" --threads 0 --reps 3 --width 512 --quality medium --robust true \
                --json "$out/bench-$label-$r.json" > /dev/null 2>&1
        done
    fi
    echo "round $r/$rounds done" >&2
done

while IFS='|' read -r name _; do
    [[ -z "$name" ]] && continue
    a=$(sha256sum < "$out/$name-before.png" | cut -c1-16)
    b=$(sha256sum < "$out/$name-after.png" | cut -c1-16)
    [[ $a == "$b" ]] || echo "WARNING: $name: the two binaries' images differ ($a vs $b)"
done <<< "$scenes"

python3 - "$out" "$rounds" <<'EOF'
import json, os, statistics as st, sys
out, rounds = sys.argv[1], int(sys.argv[2])
t = {}
for line in open(os.path.join(out, "times")):
    name, label, wall, user, sys_ = line.split()
    t.setdefault(name, {}).setdefault(label, []).append((float(wall), float(user) + float(sys_)))
print(f"{'workload':<20} {'before wall':>11} {'after wall':>10} {'ratio':>6}   {'before cpu':>10} {'after cpu':>9} {'ratio':>6}")
for name, d in t.items():
    bw, aw = st.median(x[0] for x in d["before"]), st.median(x[0] for x in d["after"])
    bc, ac = st.median(x[1] for x in d["before"]), st.median(x[1] for x in d["after"])
    print(f"{name:<20} {bw:>10.2f}s {aw:>9.2f}s {aw / max(bw, 1e-3):>6.3f}   {bc:>9.2f}s {ac:>8.2f}s {ac / max(bc, 1e-3):>6.3f}")
rates = {}
for r in range(1, rounds + 1):
    for label in ("before", "after"):
        p = os.path.join(out, f"bench-{label}-{r}.json")
        if os.path.exists(p):
            for rec in json.load(open(p)):
                key = (rec["backend"], rec["workload"])
                rates.setdefault(key, {}).setdefault(label, []).append(rec["mrays_per_cpu_s"])
if rates:
    print(f"\nsnell bench, dragon, Mrays per CPU second (median of {rounds}):")
    print(f"{'backend':<16} {'workload':<11} {'before':>8} {'after':>8} {'ratio':>6}")
    for (backend, workload), d in rates.items():
        b, a = st.median(d["before"]), st.median(d["after"])
        print(f"{backend:<16} {workload:<11} {b:>8.2f} {a:>8.2f} {a / b:>6.3f}")
EOF
