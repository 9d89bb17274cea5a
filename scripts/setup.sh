#!/usr/bin/env bash
# Installs every Debian package tcrl needs to build, test and run. Idempotent.
# Runs apt-get as root, or through sudo when not root.
set -euo pipefail

packages=(
  build-essential cmake pkg-config clang libclang-rt-14-dev tmux
  libeigen3-dev catch2 libcli11-dev nlohmann-json3-dev
  libzmq3-dev cppzmq-dev libmsgpack-cxx-dev libspdlog-dev zlib1g-dev prometheus-cpp-dev prometheus
  python3 python3-zmq python3-msgpack python3-yaml python3-numpy python3-scipy python3-pytest python3-matplotlib python3-onnx python3-pip python3-venv
)
# libxsmm (the nets' matrix products, CMake option TCRL_LIBXSMM) is packaged for amd64 only.
if [ "$(dpkg --print-architecture)" = amd64 ]; then
  packages+=(libxsmm-dev)
fi

if [ "$(id -u)" -eq 0 ]; then
  as_root=()
elif command -v sudo >/dev/null 2>&1; then
  as_root=(sudo)
else
  echo "setup.sh: needs root or sudo to install: ${packages[*]}" >&2
  exit 1
fi

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "setup.sh: all ${#packages[@]} packages already installed"
  exit 0
fi

echo "setup.sh: installing ${missing[*]}"
"${as_root[@]}" apt-get update -qq
"${as_root[@]}" env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}"
