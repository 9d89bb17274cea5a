#!/usr/bin/env bash
# Installs every Debian package tcrl needs to build, test and run. Idempotent.
# Runs apt-get as root, or through sudo when not root.
set -euo pipefail

packages=(
  build-essential cmake pkg-config clang libclang-rt-14-dev tmux
  libeigen3-dev catch2 libcli11-dev nlohmann-json3-dev
  libzmq3-dev cppzmq-dev libmsgpack-cxx-dev libspdlog-dev zlib1g-dev prometheus-cpp-dev prometheus
  libzip-dev libpugixml-dev libmuparser-dev libtomlplusplus-dev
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
else
  echo "setup.sh: installing ${missing[*]}"
  "${as_root[@]}" apt-get update -qq
  "${as_root[@]}" env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

# onnxruntime-node from npm: a real ONNX runtime (CPU binaries in the package) that the
# export tests run exported policies through; Debian's onnx has none. Optional: without
# node and npm, those checks are skipped and say why.
node_dir=${TCRL_NODE_DIR:-$HOME/.cache/tcrl/node}
onnxruntime_version=1.31.1
if [ -f "$node_dir/node_modules/onnxruntime-node/package.json" ] &&
   grep -q "\"version\": \"$onnxruntime_version\"" "$node_dir/node_modules/onnxruntime-node/package.json"; then
  echo "setup.sh: onnxruntime-node $onnxruntime_version already in $node_dir"
elif command -v npm >/dev/null 2>&1; then
  echo "setup.sh: installing onnxruntime-node $onnxruntime_version into $node_dir"
  mkdir -p "$node_dir"
  npm install --ignore-scripts --no-audit --no-fund --loglevel=error --prefix "$node_dir" \
    "onnxruntime-node@$onnxruntime_version" >/dev/null ||
    echo "setup.sh: npm could not install onnxruntime-node; the ONNX runtime checks will be skipped" >&2
else
  echo "setup.sh: no npm here, so no onnxruntime-node; the ONNX runtime checks will be skipped" >&2
fi
