#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# Installs the Debian 12 packages Point_set_EMD_3 needs (run as root).
set -euo pipefail
export DEBIAN_FRONTEND=noninteractive
packages=(build-essential cmake libcgal-dev libeigen3-dev libboost-dev libtbb-dev
          libsuitesparse-dev libopenblas-dev
          python3-dev pybind11-dev python3-numpy python3-pytest python3-dask python3-distributed)
missing=()
for p in "${packages[@]}"; do
  [ "$(dpkg-query -W -f='${Status}' "$p" 2>/dev/null)" = "install ok installed" ] || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi
# CHOLMOD is about 3x faster with OpenBLAS than with the reference BLAS.
echo "BLAS in use: $(readlink -f /etc/alternatives/libblas.so.3-x86_64-linux-gnu 2>/dev/null || echo unknown)"
