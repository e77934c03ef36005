#!/usr/bin/env bash
# The main job: set up, build, then run the embedded default episode (run 10
# of the standard on-ramp merge set, driven by the interaction-aware planner
# with the shipped predictor), print its metrics and write its plot. Extra
# arguments are passed to `aimppi run`.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
scripts/build.sh release
mkdir -p out
build/release/apps/aimppi run --scenario onramp-merge --method ours --seed 1010 --coop 0.4737 \
  --plot out/run.png "$@"
