#!/usr/bin/env bash
# Installs the Debian 12 packages texel needs to build, test and run; ~1 s when all are present.
set -euo pipefail
PKGS=(
  build-essential cmake pkg-config ninja-build
  libeigen3-dev nlohmann-json3-dev libcli11-dev libspdlog-dev libfmt-dev
  libopencv-dev libassimp-dev libtbb-dev libnanoflann-dev libpng-dev libjpeg-dev
  libepoxy-dev libegl-dev libgl-dev libegl1 libegl-mesa0 libgl1-mesa-dri libgles-dev
  libglfw3-dev libimgui-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  xvfb xauth
)
# `install-deps.sh fuzz`: also clang and its sanitizer/libFuzzer runtimes (make fuzz).
if [ "${1:-}" = fuzz ]; then PKGS+=(clang libclang-rt-14-dev); fi
missing=()
for p in "${PKGS[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then exit 0; fi
echo "install-deps: installing ${missing[*]}" >&2
SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO="sudo"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -o DPkg::Lock::Timeout=600 >&2
$SUDO apt-get install -y --no-install-recommends -o DPkg::Lock::Timeout=600 "${missing[@]}" >&2
