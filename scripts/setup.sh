#!/usr/bin/env bash
# Installs the Debian packages evovox builds and tests against. Idempotent: packages that are
# already present are left alone, so a warm machine pays only for a dpkg query.
set -euo pipefail

packages=(
  build-essential cmake pkg-config
  libeigen3-dev            # dense/sparse linear algebra
  libsuitesparse-dev       # CHOLMOD sparse Cholesky
  libopenblas-dev          # optimised BLAS behind CHOLMOD (not the reference BLAS)
  libspectra-dev           # Lanczos eigensolvers
  nlohmann-json3-dev       # JSON material libraries and layouts
  libcli11-dev             # command-line parsing
  libgtest-dev libgmock-dev
  libbenchmark-dev
  calculix-ccx             # independent FEM reference used by the tests
  libcgal-dev              # exact geometry: mesh checks, voxelisation, coplanar-face merging
  lib3mf-dev               # 3MF export for multi-material printers
  libcairo2-dev            # PNG pictures of layouts and mode shapes
  libpng-dev               # printer slice stacks, written row by row
  libpugixml-dev           # XML of VoxCad .vxa files
  fonts-dejavu-core        # a font for the captions of those pictures
  python3-vtk9             # VTK's own reader, used by the tests to check our .vtu files
  gnuplot-nox              # evovox stats: fitness-over-generations plots
  libnlopt-cxx-dev         # MMA / CCSAQ / SLSQP for gradient frequency design
  libceres-dev             # least squares: lsq design and material calibration (with covariance)
  libopenmpi-dev openmpi-bin  # runs and evaluations across ranks and machines (mpirun, srun)
  libcpp-httplib-dev       # evovox serve: the run viewer's HTTP server
  chromium                 # headless browser for the viewer's tests (driven by playwright-core from npm)
)
# npm fetches three.js and playwright-core at build time (serve/web/package-lock.json); the
# machine's Node.js when it has one, Debian's otherwise.
if ! command -v npm >/dev/null 2>&1; then packages+=(nodejs npm); fi

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if ((${#missing[@]})); then
  echo "setup: installing ${missing[*]}"
  SUDO=""
  if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -qq
  $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

# CHOLMOD links libblas.so.3 through Debian's alternatives; make sure it resolves to OpenBLAS,
# which is several times faster than the reference BLAS in supernodal factorization.
arch=$(dpkg-architecture -qDEB_HOST_MULTIARCH 2>/dev/null || echo x86_64-linux-gnu)
for lib in libblas.so.3 liblapack.so.3; do
  current=$(update-alternatives --query "${lib}-${arch}" 2>/dev/null | awk '/^Value:/{print $2}')
  case "$current" in
    *openblas*) ;;
    *)
      candidate=$(update-alternatives --list "${lib}-${arch}" 2>/dev/null | grep openblas | head -n 1 || true)
      if [ -n "$candidate" ]; then
        ${SUDO:-} update-alternatives --set "${lib}-${arch}" "$candidate" >/dev/null
      fi
      ;;
  esac
done
