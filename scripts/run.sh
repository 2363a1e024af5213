#!/usr/bin/env bash
# run.sh - set-up and build (setup.sh), then the main job on the default model:
# `morphosim run` on ../shared/models/Hamner_modified.osim, i.e. sampler ->
# trainer -> validator -> optimizer capacity into data/, weights/ and
# reports/ (stages whose outputs are current are skipped; the trainer keeps
# existing networks only when they were trained on a dataset with the same
# SHA-256, which includes the model path string, else it retrains: ~30 min).
# Set-up output goes to stderr.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh >&2
export MSK_SHARED="${MSK_SHARED:-$(cd .. && pwd)/shared}"
exec build/morphosim/morphosim run --model "$MSK_SHARED/models/Hamner_modified.osim" "$@"
