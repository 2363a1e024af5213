#!/usr/bin/env bash
# run.sh - set-up and build (setup.sh), then the main job: for now `sampler
# info` on the shared generic model. Set-up output goes to stderr so stdout is
# the job's alone.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh >&2
exec build/sampler/sampler info --model "${MSK_SHARED:-../shared}/models/Hamner_modified.osim"
