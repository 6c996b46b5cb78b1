#!/usr/bin/env bash
# Installs the Debian 12 packages mmm needs, by name. Idempotent: installs only what is missing,
# and does nothing (not even apt-get update) when everything is there. Runs as root or through sudo.
set -euo pipefail

packages=(
  g++ make cmake pkg-config git ca-certificates
  libeigen3-dev          # linear algebra everywhere
  liboctomap-dev         # .bt/.ot maps
  libpcl-dev             # in tests: the second reader of .pcd/.ply clouds (pcl_common, pcl_io only)
  libcgal-dev            # convex hulls in mmm-star, point-in-mesh references
  libqhull-dev           # the second hull implementation in tests
  libassimp-dev assimp-utils  # OBJ/glTF export; assimp's reader in tests
  libsuitesparse-dev     # CHOLMOD for shift-invert eigensolves
  libspectra-dev         # sparse eigensolver for clustering
  libnanoflann-dev       # k-d trees
  nlohmann-json3-dev     # JSON summaries and inputs
  libcli11-dev           # command-line options
  zlib1g-dev libpng-dev  # CRC32 and compression; PNG pictures
  libgtest-dev libgmock-dev libbenchmark-dev  # tests and benchmarks
  coinor-cbc             # exact reference for the planners
  python3                # small helper scripts in pipelines and benchmarks
  python3-open3d         # a third reader of our PLY/OBJ/glb exports in tests
  groff-base             # man pages: the build writes them, tests check them with groff
  clang libclang-rt-14-dev  # libFuzzer: the fuzz harnesses of fuzz/ (scripts/test.sh, phase 3)
)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages present" >&2
  exit 0
fi
echo "install-deps: installing ${missing[*]}" >&2
sudo=""
if [ "$(id -u)" -ne 0 ]; then
  command -v sudo >/dev/null || { echo "install-deps: run as root or install sudo" >&2; exit 1; }
  sudo="sudo"
fi
export DEBIAN_FRONTEND=noninteractive
$sudo apt-get update -qq
$sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
