#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# Builds the robustness tests with AddressSanitizer and UBSan in build-sanitize/
# and runs them; any report fails (CI runs this after the README's test command).
set -euo pipefail
cd "$(dirname "$0")/.."
cmake -S . -B build-sanitize -DCMAKE_BUILD_TYPE=Debug -DCMAKE_CXX_FLAGS="-O1" \
      -DBUILD_TESTING=ON -DBUILD_EXAMPLES=OFF -DPOINT_SET_EMD_3_SANITIZE=ON \
      -DCGAL_DO_NOT_WARN_ABOUT_CMAKE_BUILD_TYPE=TRUE
cmake --build build-sanitize --target test_robustness -j2
UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1 ASAN_OPTIONS=halt_on_error=1 \
  ./build-sanitize/test/test_robustness
