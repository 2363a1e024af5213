#!/usr/bin/env bash
# setup.sh - everything a fresh Debian 12 machine needs, then the build.
# Idempotent: installs only missing packages (nothing at all, and no apt-get
# update, when they are all there), then configures and builds into build/.
set -euo pipefail
cd "$(dirname "$0")/.."

packages=(
    build-essential cmake pkg-config
    libxml2-dev                      # .osim reader and writer
    libhdf5-dev hdf5-tools           # datasets and network weights
    libsimbody-dev libsundials-dev   # validator: dynamics
    coinor-libipopt-dev              # optimizer
    libmumps-seq-dev libscotch-dev   # optimizer: mumps_order.c (Ipopt's MUMPS, its Scotch ordering)
    libopenblas0-serial              # optimizer: MUMPS's dense fronts (reference BLAS is ~10x slower)
    libopencv-dev                    # validator: plots
    libomp-dev clang                 # OpenMP under clang, libFuzzer targets
    valgrind
    python3-numpy python3-torch      # trainer cross-checks (bench vs PyTorch)
    python3-h5py                     # weights/README.md numpy snippet test
    libopenmpi-dev openmpi-bin       # mpirun -n N sampler run / trainer run
)

missing=()
for p in "${packages[@]}"; do
    if [[ $(dpkg-query -W -f='${Status}' "$p" 2>/dev/null) != "install ok installed" ]]; then
        missing+=("$p")
    fi
done

if ((${#missing[@]})); then
    echo "setup: installing ${missing[*]}" >&2
    sudo=()
    [[ $(id -u) == 0 ]] || sudo=(sudo)
    "${sudo[@]}" env DEBIAN_FRONTEND=noninteractive apt-get update -qq
    # Name a package the archive does not have, rather than let apt-get fail
    # on the whole list.
    for p in "${missing[@]}"; do
        candidate=$(apt-cache policy "$p" | awk '/Candidate:/ {print $2}')
        if [[ -z $candidate || $candidate == "(none)" ]]; then
            echo "setup: package $p is not available from apt" >&2
            exit 1
        fi
    done
    "${sudo[@]}" env DEBIAN_FRONTEND=noninteractive \
        apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

cmake -S . -B build -DCMAKE_BUILD_TYPE=Release
cmake --build build -j
