#!/usr/bin/env bash
# One-command, idempotent set-up on a fresh Debian 12 machine:
#   1. Debian packages (only those missing; needs root or sudo),
#   2. .venv with the pinned Python dependencies and the sng package (editable),
#   3. CMake configure + build of all C++ into build/ against the venv's Python, pybind11,
#      lcm and libtorch.
# A second run with nothing changed does no installs and an up-to-date incremental build.
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$PWD
VENV=$ROOT/.venv
BUILD=${SNG_BUILD_DIR:-$ROOT/build}
log() { printf '[setup] %s\n' "$*"; }

# ---- 1. Debian packages -----------------------------------------------------------------------
APT_PACKAGES=(build-essential cmake ninja-build pkg-config python3-venv python3-dev
  libeigen3-dev libopencv-dev libfcl-dev libgtest-dev libgmock-dev libbenchmark-dev
  nlohmann-json3-dev clang-format openjdk-17-jdk-headless xvfb imagemagick iproute2)
missing=()
for p in "${APT_PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  log "apt-get install ${missing[*]}"
  SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO=sudo
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

# ---- 2. Python virtual environment ------------------------------------------------------------
PY=${PYTHON:-python3}
if [ ! -x "$VENV/bin/python" ]; then
  log "creating $VENV"
  "$PY" -m venv "$VENV"
fi
stamp_want=$(cat python/requirements.txt python/pyproject.toml | sha256sum | cut -d' ' -f1)
stamp_have=$(cat "$VENV/.sng-requirements" 2>/dev/null || true)
if [ "$stamp_want" != "$stamp_have" ]; then
  log "pip install -r python/requirements.txt"
  "$VENV/bin/pip" install -q --disable-pip-version-check -r python/requirements.txt
  "$VENV/bin/pip" install -q --disable-pip-version-check --no-deps -e python
  echo "$stamp_want" > "$VENV/.sng-requirements"
fi

# ---- 3. C++ build -----------------------------------------------------------------------------
VPY=$VENV/bin/python
if [ ! -f "$BUILD/CMakeCache.txt" ] || ! grep -q "^Python_EXECUTABLE:[A-Z]*=$VPY\$" "$BUILD/CMakeCache.txt"; then
  log "configuring $BUILD"
  SITE=$("$VPY" -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')
  cmake -S . -B "$BUILD" -G Ninja \
    -DCMAKE_BUILD_TYPE=Release \
    -DSNG_WERROR="${SNG_WERROR:-ON}" \
    -DPython_EXECUTABLE="$VPY" \
    -Dpybind11_DIR="$("$VPY" -m pybind11 --cmakedir)" \
    -Dlcm_DIR="$SITE/lib/lcm/cmake" \
    -DLCM_GEN_EXECUTABLE="$VENV/bin/lcm-gen" \
    -DCMAKE_PREFIX_PATH="$("$VPY" -c 'import torch; print(torch.utils.cmake_prefix_path)')" \
    >/dev/null
fi
log "building $BUILD"
cmake --build "$BUILD" -j "${SNG_JOBS:-$(nproc)}"
log "ready: .venv, $BUILD"
