#!/usr/bin/env bash
# hepaflow set-up: installs the Debian packages that are missing, builds, then either runs the demo
# on the sample data (`scripts/setup.sh demo`) or the whole test suite (`scripts/setup.sh test`).
# Idempotent and non-interactive; only what is missing is installed.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

mode=${1:-demo}
case "$mode" in
  demo | test | build) ;;
  *)
    echo "usage: scripts/setup.sh [demo|test|build]" >&2
    exit 2
    ;;
esac

packages=(
  cmake ninja-build g++ pkg-config git
  libeigen3-dev libcgal-dev libassimp-dev libopencv-dev libpcl-dev libinsighttoolkit5-dev
  libvtk9-dev libgdcm-tools libfftw3-dev nlohmann-json3-dev libtoml11-dev libcli11-dev libssl-dev
  libgtest-dev libgmock-dev libbenchmark-dev zlib1g-dev libyaml-cpp-dev
  libnlopt-cxx-dev libboost-dev openmpi-bin libopenmpi-dev libtbb-dev
  clang libclang-rt-14-dev clang-format cppcheck
)
missing=()
for package in "${packages[@]}"; do
  status=$(dpkg-query -W -f='${Status}' "$package" 2>/dev/null || true)
  [[ "$status" == "install ok installed" ]] || missing+=("$package")
done
if ((${#missing[@]} > 0)); then
  echo "setup: installing ${missing[*]}"
  sudo=""
  [[ "$(id -u)" -eq 0 ]] || sudo=sudo
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

build_dir=${HEPAFLOW_BUILD_DIR:-build}
werror=OFF
[[ "${CI:-}" == "true" ]] && werror=ON
cmake -S . -B "$build_dir" -G Ninja -DCMAKE_BUILD_TYPE=Release -DHEPAFLOW_WERROR="$werror" >/dev/null
cmake --build "$build_dir" -j "$(nproc)"
export PATH="$PWD/$build_dir/app:$PATH"

case "$mode" in
  test)
    ctest --test-dir "$build_dir" --output-on-failure -j "$(nproc)"
    HEPAFLOW_LINT_TIDY=0 scripts/lint.sh "$build_dir"   # clang-format and cppcheck (seconds)
    scripts/sanitize.sh                                # ASan + UBSan build of the core, graph and solver tests
    scripts/fuzz.sh "${HEPAFLOW_FUZZ_SECONDS:-5}"      # every reader's fuzz target, a short budget each
    ;;
  demo)
    scripts/demo.sh "$build_dir"
    ;;
  build) ;;
esac
