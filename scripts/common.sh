# Sourced by scripts/run.sh and scripts/test.sh: installs the Debian packages
# dynojepp needs (only those missing), then configures and builds.
# Environment: BUILD_DIR (default build), BUILD_TYPE (default Release),
# JOBS (default nproc), CMAKE_ARGS (extra configure arguments).
set -euo pipefail

DYNOJEPP_ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
BUILD_DIR=${BUILD_DIR:-$DYNOJEPP_ROOT/build}
BUILD_TYPE=${BUILD_TYPE:-Release}
JOBS=${JOBS:-$(nproc)}

DYNOJEPP_PACKAGES=(
  build-essential cmake pkg-config
  libceres-dev libeigen3-dev libsuitesparse-dev
  libgoogle-glog-dev libgflags-dev
  libopencv-dev
  libgtest-dev libgmock-dev libbenchmark-dev
)

dynojepp_install_packages() {
  local missing=()
  for p in "${DYNOJEPP_PACKAGES[@]}"; do
    if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
      missing+=("$p")
    fi
  done
  if [ ${#missing[@]} -eq 0 ]; then
    echo "[dynojepp] all Debian packages present"
    return
  fi
  echo "[dynojepp] installing: ${missing[*]}"
  local sudo=""
  [ "$(id -u)" -eq 0 ] || sudo="sudo"
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
}

dynojepp_build() {
  # shellcheck disable=SC2086
  cmake -S "$DYNOJEPP_ROOT" -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE="$BUILD_TYPE" ${CMAKE_ARGS:-}
  cmake --build "$BUILD_DIR" -j "$JOBS" "$@"
}
