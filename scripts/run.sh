#!/usr/bin/env bash
# The main job: set up, build, then run the embedded default episode and
# write its plot (extra arguments are passed to `aimppi run`).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
scripts/build.sh release
mkdir -p out
build/release/apps/aimppi run --plot out/run.png "$@"
