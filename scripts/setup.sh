#!/usr/bin/env bash
# Installs the Debian packages wheelslam needs (only the missing ones, so repeat runs are fast)
# and builds it into build/ (Release, -j2). Usage: scripts/setup.sh [extra cmake -D options]
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"

packages=(build-essential cmake libceres-dev libeigen3-dev libsuitesparse-dev libyaml-cpp-dev
          libgtest-dev libgmock-dev libbenchmark-dev libcli11-dev nlohmann-json3-dev
          python3 python3-numpy python3-scipy python3-matplotlib
          python3-distributed  # montecarlo.py --scheduler (Dask), tested on a local cluster
          pybind11-dev python3-pybind11 python3-dev  # the Python module (python/)
          pkg-config  # tests/install: a program built from wheelslam.pc
          clang libclang-rt-14-dev)  # clang + libFuzzer (fuzz/, scripts/fuzz.sh)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  echo "setup.sh: installing ${missing[*]}" >&2
  sudo=""
  [[ $(id -u) -eq 0 ]] || sudo=sudo
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y --no-install-recommends "${missing[@]}"
fi

cmake -S "$root" -B "$root/build" -DCMAKE_BUILD_TYPE=Release "$@" >/dev/null
cmake --build "$root/build" -j2
echo "setup.sh: built $root/build/wheelslam" >&2
