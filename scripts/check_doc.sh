#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# Builds the Doxygen manual (installing doxygen if needed) and fails on any warning.
set -euo pipefail
cd "$(dirname "$0")/.."
if ! command -v doxygen > /dev/null; then
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends doxygen
fi
cmake -S . -B build-doc -DBUILD_DOC=ON -DBUILD_TESTING=OFF -DBUILD_EXAMPLES=OFF > /dev/null
cmake --build build-doc --target doc 2>&1 | tee build-doc/doc.log > /dev/null
if grep -i "warning" build-doc/doc.log; then
  echo "check_doc: the manual has Doxygen warnings (above)" >&2
  exit 1
fi
echo "check_doc: the manual builds without warnings: build-doc/doc/html/index.html"
