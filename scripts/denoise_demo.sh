#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# Installs the dependencies, builds the examples and runs the main job: the
# feature-preserving denoising example on its built-in noisy cube.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install_dependencies.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DBUILD_EXAMPLES=ON
cmake --build build -j2 --target emd_denoise_point_set
./build/examples/emd_denoise_point_set "$@"
