#!/usr/bin/env bash
# Installs the Debian/Ubuntu packages snell needs, where missing.
#   libembree-dev   Intel Embree (3.13 on Debian 12, 4.x on Debian 13 / Ubuntu 24.04)
#   libclang-dev    for bindgen, which reads Embree's headers
#   pkg-config      to find Embree 4's .pc file where there is one
#   g++             the image-error metric (nv-flip) builds NVIDIA's FLIP from C++
#   assimp-testmodels, debootstrap   only for the test suite (pass --test)
#   slurm-wlm, munge                  the test suite's one-node Slurm cluster (tests/slurm.rs)
# and with --test, from PyPI where pip is there and the package is not:
#   kubernetes-validate               the k8s manifests' offline check (tests/k8s.rs)
set -euo pipefail

packages=(libembree-dev libclang-dev pkg-config g++)
if [[ "${1:-}" == "--test" ]]; then
    packages+=(assimp-testmodels debootstrap slurm-wlm munge)
    if command -v python3 >/dev/null && ! python3 -c 'import kubernetes_validate' 2>/dev/null; then
        echo "snell: installing kubernetes-validate (pip)" >&2
        python3 -m pip install -q --disable-pip-version-check --root-user-action=ignore kubernetes-validate ||
            echo "snell: pip install kubernetes-validate failed; tests/k8s.rs will say so" >&2
    fi
fi

missing=()
for p in "${packages[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]} == 0)); then
    exit 0
fi

sudo=()
if [[ $(id -u) -ne 0 ]]; then
    command -v sudo >/dev/null || { echo "snell: need root (or sudo) to install: ${missing[*]}" >&2; exit 1; }
    sudo=(sudo)
fi
echo "snell: installing ${missing[*]}" >&2
"${sudo[@]}" apt-get update -qq
DEBIAN_FRONTEND=noninteractive "${sudo[@]}" apt-get install -y -qq "${missing[@]}" >/dev/null

command -v cargo >/dev/null || {
    echo "snell: no Rust toolchain found; install one with rustup (https://rustup.rs), then run this again" >&2
    exit 1
}
