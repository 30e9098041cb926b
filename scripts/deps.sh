#!/usr/bin/env bash
# Installs the Debian packages armlab needs (build, tests, GUI under Xvfb). Idempotent:
# only missing packages are installed. Needs root (or sudo) when something is missing.
set -euo pipefail
PKGS=(
  build-essential cmake ninja-build pkg-config git
  libeigen3-dev liburdfdom-dev liburdfdom-headers-dev libtinyxml-dev
  libbullet-dev
  libimgui-dev libglfw3-dev libgl-dev libstb-dev
  nlohmann-json3-dev libcli11-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  liborocos-kdl-dev
  libnlopt-cxx-dev
  slurm-wlm munge
  clang-format ccache universal-ctags
  clang libclang-rt-14-dev
  xvfb xauth xdotool x11-utils x11-xkb-utils xkb-data xfonts-base imagemagick mesa-utils
  libgl1-mesa-dri fonts-dejavu-core optipng
  libhdf5-dev libmatio-dev
  python3 python3-dev pybind11-dev python3-numpy
  python3-h5py python3-scipy python3-matplotlib jupyter-nbconvert python3-ipykernel
  ffmpeg
)
missing=()
for p in "${PKGS[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  exit 0
fi
echo "armlab: installing missing Debian packages: ${missing[*]}" >&2
SUDO=""
if [ "$(id -u)" -ne 0 ]; then
  if command -v sudo >/dev/null 2>&1; then
    SUDO="sudo"
  else
    echo "armlab: these packages are missing and I am not root (no sudo either):" >&2
    echo "  apt-get install ${missing[*]}" >&2
    exit 2
  fi
fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq || { echo "armlab: apt-get update failed" >&2; exit 2; }
$SUDO apt-get install -y -qq "${missing[@]}" >/dev/null ||
  { echo "armlab: apt-get install failed for: ${missing[*]}" >&2; exit 2; }
