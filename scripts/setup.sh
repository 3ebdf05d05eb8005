#!/usr/bin/env bash
# One-command set-up for a fresh Debian 12 machine (run as root, or with sudo available):
# installs the Debian packages tumbler needs (only those missing), configures and builds, then
#   bash scripts/setup.sh main      runs the main job on data_samples/ (scripts/main_job.sh)
#   bash scripts/setup.sh test      runs the whole test suite (ctest)
#   bash scripts/setup.sh sanitize  builds with ASan+UBSan and runs the unit tests
#   bash scripts/setup.sh build     only installs and builds (the default)
#   bash scripts/setup.sh peers     also installs the LIGGGHTS/LAMMPS peers (bench/dem_vs_peers)
# Environment: BUILD_DIR (default build/release), JOBS (default: nproc).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
MODE="${1:-build}"
JOBS="${JOBS:-$(nproc)}"

# --- 1. Debian packages ----------------------------------------------------------------------
PACKAGES=(
  build-essential cmake ninja-build pkg-config git ca-certificates
  libeigen3-dev libceres-dev libhdf5-dev libopencv-dev libboost-math-dev
  libtomlplusplus-dev libcli11-dev nlohmann-json3-dev libfmt-dev libnlopt-cxx-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  hdf5-tools ffmpeg opencv-doc
  python3 python3-numpy python3-h5py python3-matplotlib
  python3-pandas python3-paraview  # tests/cli/files_cli_test.cpp: tables into pandas; a run opened by pvpython
  chromium
  liggghts openmpi-bin   # tests/cli/liggghts_test.cpp runs the exported deck on 2 MPI ranks
  clang-format-14        # the Style.ClangFormat test (scripts/check_format.sh)
)
if [ "$MODE" = peers ]; then PACKAGES+=(liggghts lammps openmpi-bin time); fi

missing=()
for p in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  SUDO=""
  [ "$(id -u)" = 0 ] || SUDO=sudo
  echo "setup: installing ${missing[*]}" >&2
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >&2
fi

# --- 2. configure and build ------------------------------------------------------------------
build() {  # build DIR [cmake args...]
  local dir="$1"; shift
  cmake -S "$ROOT" -B "$dir" -G Ninja "$@" >&2
  cmake --build "$dir" -j "$JOBS" >&2
}

case "$MODE" in
  sanitize)
    # Only the unit suites run under the sanitizers, so only they (and their libraries) are built.
    cmake -S "$ROOT" -B "$ROOT/build/asan" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
      -DTUMBLER_SANITIZE=ON -DTUMBLER_BUILD_BENCH=OFF >&2
    targets=$(for f in core calibration imaging sim report render material; do
      ls "$ROOT/tests/$f"/*.cpp >/dev/null 2>&1 && echo "tumbler_${f}_tests"; done)
    cmake --build "$ROOT/build/asan" -j "$JOBS" --target $targets >&2
    ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
      ctest --test-dir "$ROOT/build/asan" -L unit --output-on-failure -j "$JOBS"
    ;;
  *)
    BUILD_DIR="${BUILD_DIR:-$ROOT/build/release}"
    build "$BUILD_DIR" -DCMAKE_BUILD_TYPE=Release -DTUMBLER_WERROR=ON
    case "$MODE" in
      main) TUMBLER="$BUILD_DIR/app/tumbler" bash "$ROOT/scripts/main_job.sh" ;;
      test) ctest --test-dir "$BUILD_DIR" --output-on-failure -j "$JOBS" --timeout 1200 ;;
      build|peers) echo "setup: built $BUILD_DIR/app/tumbler" >&2 ;;
      *) echo "setup: unknown mode '$MODE' (expected main, test, sanitize, build or peers)" >&2; exit 2 ;;
    esac
    ;;
esac
