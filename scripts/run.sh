#!/usr/bin/env bash
# run.sh - set-up and build (setup.sh), then the main job on the default model:
# the training data of the paper, `sampler run` over 2,000 scaled models of
# ../shared/models/Hamner_modified.osim into data/hamner_default.h5 (about 20 s
# and 1.9 GB here). An interrupted run is continued; a finished one is kept.
# Set-up output goes to stderr.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh >&2
model="${MSK_SHARED:-../shared}/models/Hamner_modified.osim"
out=data/hamner_default.h5
build/sampler/sampler info --model "$model" | sed -n 1,2p
if [[ -e $out ]]; then
    echo "run: $out exists (delete it to sample again)" >&2
    exit 0
fi
exec build/sampler/sampler run --model "$model" --out "$out" --resume
