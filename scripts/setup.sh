#!/bin/sh
# Installs, from Debian 12's packages, everything hoct needs to build, test and benchmark.
# Run as root (or with sudo). Safe to run again.
set -eu
SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"
export DEBIAN_FRONTEND=noninteractive
# NIfTI: CMake finds libniftiio (libniftiio-dev), libznz (libznz-dev) and nifti1.h
# (libnifti2-dev; libniftiio-dev pulls in neither of the last two).
# OpenGL renderer: glvnd's EGL and OpenGL (libegl-dev, libgl-dev) and Mesa's EGL and drivers
# (libegl-mesa0, libgl1-mesa-dri: llvmpipe where there is no GPU).
# Python module: python3-cffi (and python3-numpy), its tests python3-pytest.
# DICOM in: GDCM (libgdcm-dev; optional, the build goes on without it); the DICOM tests write
# their series with pydicom (python3-pydicom).
# The man page test renders docs/hoct.1 with groff (groff-base).
PKGS="build-essential cmake pkg-config zlib1g-dev libzstd-dev libteem-dev
      libniftiio-dev libznz-dev libnifti2-dev
      teem-apps python3-nibabel python3-vtk9 python3-numpy mricron-data libzfp-dev
      libpng-dev libcjson-dev xvfb xauth
      libegl-dev libgl-dev libegl-mesa0 libgl1-mesa-dri
      python3-cffi python3-pytest libgdcm-dev python3-pydicom groff-base"
# JPEG-LS (CharLS) for bench_volume's peer columns
PKGS="$PKGS libcharls-dev"
# The MPI build (hoct-mpi) and its tests: Open MPI
PKGS="$PKGS libopenmpi-dev openmpi-bin"
missing=""
for p in $PKGS; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing="$missing $p"
done
if [ -n "$missing" ]; then
  $SUDO apt-get update -q
  $SUDO apt-get install -y -q --no-install-recommends $missing
fi
