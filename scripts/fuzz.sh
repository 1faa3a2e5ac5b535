#!/usr/bin/env bash
# The loaders' fuzzers (cargo fuzz, on the nightly toolchain).
#
#     $ bash scripts/fuzz.sh seeds             # build the seed inputs into fuzz/seeds/
#     $ bash scripts/fuzz.sh run TARGET SECS   # fuzz obj, gltf or toml for SECS seconds
#     $ bash scripts/fuzz.sh cmin TARGET       # minimize fuzz/corpus/TARGET in place
#
# Targets (fuzz/fuzz_targets/): `obj` (OBJ + MTL + a texture), `gltf` (glTF or GLB + a
# buffer + an image) and `toml` (a scene file + an OBJ + a texture); each input is those
# files joined by the separator in fuzz/harness.rs, rendered at 16×16, 1 spp, on every
# backend. `run` reads fuzz/corpus/TARGET (kept in git, minimized) and fuzz/seeds/TARGET
# (made by `seeds` from scenes/, the shared assets in SNELL_ASSETS and the bad-input
# reproductions in SNELL_REPRO, which stay out of git), adds what it finds to
# fuzz/corpus/TARGET, and leaves crashes in fuzz/artifacts/TARGET/. `cmin` keeps inputs
# up to 16 KiB (CORPUS_CAP_KIB) in fuzz/corpus/TARGET and moves larger ones to
# fuzz/corpus-large/TARGET (out of git; `run` reads it too). A crash, once fixed,
# goes to fuzz/regressions/TARGET/ under a name that says what it was; the ordinary test
# `fuzz_replay` (stable toolchain, part of the suite) replays the corpus and the
# regressions.
set -euo pipefail
cd "$(dirname "$0")/.."
assets="${SNELL_ASSETS:-$(cd .. && pwd)/shared/assets}"
repro="${SNELL_REPRO:-$assets/../repro}"
part=$'\n--snell-fuzz-part--\n'
# The largest input kept in git's corpus, in KiB.
CORPUS_CAP_KIB=${CORPUS_CAP_KIB:-16}

# join OUT FILE... : the files (or empty parts, for "-") joined by the separator.
join() {
    local out=$1 first=1
    shift
    : >"$out"
    for f in "$@"; do
        ((first)) || printf '%s' "$part" >>"$out"
        first=0
        [[ "$f" == - ]] || cat "$f" >>"$out"
    done
}

seeds() {
    local s=fuzz/seeds t
    rm -rf "$s"
    mkdir -p "$s/obj" "$s/gltf" "$s/toml"
    t=$(mktemp -d)
    trap 'rm -rf "$t"' RETURN
    # OBJ: every OBJ with its first material library (renamed m.mtl) and texture.
    local n=0 obj mtl tex
    while IFS= read -r obj; do
        n=$((n + 1))
        mtl=$(sed -n 's/^mtllib[[:space:]]\+\(.*\)$/\1/p' "$obj" | head -1 | tr -d '\r' || true)
        sed 's/^mtllib[[:space:]].*/mtllib m.mtl/' "$obj" >"$t/m.obj"
        if [[ -n "$mtl" && -f "$(dirname "$obj")/$mtl" ]]; then
            tex=$(sed -n 's/^[[:space:]]*map_Kd[[:space:]]\+\(.*\)$/\1/p' "$(dirname "$obj")/$mtl" | head -1 | tr -d '\r' || true)
            sed 's/^\([[:space:]]*map_Kd\)[[:space:]].*/\1 t.png/' "$(dirname "$obj")/$mtl" >"$t/m.mtl"
            if [[ -n "$tex" && -f "$(dirname "$obj")/$tex" ]]; then
                join "$s/obj/$n" "$t/m.obj" "$t/m.mtl" "$(dirname "$obj")/$tex"
            else
                join "$s/obj/$n" "$t/m.obj" "$t/m.mtl"
            fi
        else
            join "$s/obj/$n" "$t/m.obj"
        fi
    done < <(
        find scenes -name '*.obj'
        [[ -d "$assets/obj" ]] && find "$assets/obj" -name '*.obj' -size -256k
        [[ -d "$repro" ]] && find "$repro" -name '*.obj'
    )
    # glTF: GLBs as they are; .gltf files with their first buffer (renamed b.bin) and
    # first image (renamed t.png).
    n=0
    local g bin img
    while IFS= read -r g; do
        n=$((n + 1))
        if [[ "$g" == *.glb ]]; then
            cp "$g" "$s/gltf/$n"
            continue
        fi
        bin=$(grep -o '"uri"[[:space:]]*:[[:space:]]*"[^"]*\.bin"' "$g" | head -1 | sed 's/.*"\([^"]*\)"$/\1/' || true)
        img=$(grep -o '"uri"[[:space:]]*:[[:space:]]*"[^"]*\.\(png\|jpg\|jpeg\)"' "$g" | head -1 | sed 's/.*"\([^"]*\)"$/\1/' || true)
        sed -e "s|\"$bin\"|\"b.bin\"|g" -e "s|\"$img\"|\"t.png\"|g" "$g" >"$t/m.gltf"
        local files=("$t/m.gltf")
        [[ -n "$bin" && -f "$(dirname "$g")/$bin" ]] && files+=("$(dirname "$g")/$bin") || files+=(-)
        [[ -n "$img" && -f "$(dirname "$g")/$img" ]] && files+=("$(dirname "$g")/$img")
        join "$s/gltf/$n" "${files[@]}"
    done < <(
        [[ -d "$assets/gltf" ]] && find "$assets/gltf" \( -name '*.gltf' -o -name '*.glb' \) -size -2048k
        [[ -d "$repro" ]] && find "$repro" -name '*.gltf' -size -1024k
    )
    # TOML: every scene file, its first included OBJ renamed m.obj.
    n=0
    local toml inc
    while IFS= read -r toml; do
        n=$((n + 1))
        inc=$(sed -n 's/^file[[:space:]]*=[[:space:]]*"\([^"]*\.obj\)".*/\1/p' "$toml" | head -1 || true)
        sed "s|\"$inc\"|\"m.obj\"|" "$toml" >"$t/scene.toml"
        if [[ -n "$inc" && -f "$(dirname "$toml")/$inc" ]]; then
            join "$s/toml/$n" "$t/scene.toml" "$(dirname "$toml")/$inc"
        else
            join "$s/toml/$n" "$t/scene.toml"
        fi
    done < <(
        find scenes -name '*.toml'
        [[ -d "$repro" ]] && find "$repro" -maxdepth 1 -name '*.toml'
    )
    echo "seeds: $(ls "$s/obj" | wc -l) obj, $(ls "$s/gltf" | wc -l) gltf, $(ls "$s/toml" | wc -l) toml in $s" >&2
}

case "${1:-}" in
    seeds) seeds ;;
    run)
        target=${2:?target: obj, gltf or toml}
        secs=${3:?seconds}
        [[ -d fuzz/seeds/$target ]] || seeds
        mkdir -p "fuzz/corpus/$target" "fuzz/corpus-large/$target" "fuzz/artifacts/$target"
        cd fuzz
        cargo +nightly fuzz run "$target" "corpus/$target" "corpus-large/$target" "seeds/$target" -- \
            -max_total_time="$secs" -max_len=65536 -rss_limit_mb=4096 -timeout=20 \
            -print_final_stats=1
        ;;
    cmin)
        target=${2:?target: obj, gltf or toml}
        cd fuzz
        mkdir -p "corpus/$target" "corpus-large/$target"
        find "corpus-large/$target" -type f -exec mv -t "corpus/$target" {} +
        cargo +nightly fuzz cmin "$target" "corpus/$target" -- -max_len=65536 -rss_limit_mb=4096 -timeout=20
        # Inputs over the cap stay here, out of git (most are the assets' models with
        # their buffers and images, which `seeds` rebuilds); `run` still reads them.
        find "corpus/$target" -type f -size +"${CORPUS_CAP_KIB}"k -exec mv -t "corpus-large/$target" {} +
        echo "cmin: $(ls "corpus/$target" | wc -l) inputs kept in fuzz/corpus/$target (git)," \
            "$(ls "corpus-large/$target" | wc -l) over ${CORPUS_CAP_KIB} KiB in fuzz/corpus-large/$target" >&2
        ;;
    *)
        sed -n '2,/^set -euo/p' "$0" | sed '$d' | sed 's/^# \{0,1\}//'
        exit 2
        ;;
esac
