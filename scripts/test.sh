#!/usr/bin/env bash
# Sets up, builds (release preset) and runs every test: C++ unit tests,
# Python tests, the installed-package consumer test and a CLI smoke.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
scripts/build.sh release
ctest --preset release --output-on-failure -j "${AIMPPI_JOBS:-2}"
