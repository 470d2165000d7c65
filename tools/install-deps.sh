#!/usr/bin/env bash
# Installs the Debian 12 packages mugen needs to build, test and run its demo.
# Idempotent and quick when everything is already there: it asks dpkg first and
# only calls apt-get for what is missing.
set -euo pipefail

PACKAGES=(
  # toolchain
  cmake ninja-build g++ pkg-config make git
  # core and stages
  libopencv-dev libeigen3-dev libtbb-dev nlohmann-json3-dev libcli11-dev libspdlog-dev libfmt-dev
  libopenvdb-dev libboost-iostreams-dev libcgal-dev libgmp-dev libmpfr-dev
  libtinygltf-dev libstb-dev libceres-dev
  # take frame codecs (and the libavcodec/libpng peers the codec benchmark compares)
  libzstd-dev liblz4-dev zlib1g-dev libavcodec-dev libavutil-dev libpng-dev
  # devices
  libaravis-dev aravis-tools libusb-1.0-0-dev libhidapi-dev
  # GL
  libegl-dev libgl-dev libegl-mesa0 libgl1-mesa-dri libglfw3-dev libglm-dev libglew-dev
  xvfb xauth
  # tests and benchmarks
  libgtest-dev libgmock-dev libbenchmark-dev assimp-utils ffmpeg python3-skimage iproute2 util-linux
  # preprocessing on Slurm (the tests run a one-node cluster)
  slurm-wlm munge
  # fuzzing (make fuzz): libFuzzer with ASan and UBSan
  clang-14 libfuzzer-14-dev
)

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  exit 0
fi

echo "install-deps: installing ${missing[*]}"
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -o DPkg::Lock::Timeout=600
$SUDO apt-get install -y --no-install-recommends -o DPkg::Lock::Timeout=600 "${missing[@]}"
