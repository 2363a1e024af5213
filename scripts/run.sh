#!/usr/bin/env bash
# run.sh - set-up and build (setup.sh), then the main job on the default model:
# `morphosim run` on ../shared/models/Hamner_modified.osim, i.e. sampler ->
# trainer -> validator -> optimizer capacity into data/, weights/ and
# reports/ (stages whose outputs are current are skipped; the trainer keeps
# every network whose samples are unchanged, identified by their SHA-256
# whatever folder the clone is in, so the committed networks are kept and the
# job takes minutes; a changed network's samples mean retraining it).
# Set-up output goes to stderr.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh >&2
export MSK_SHARED="${MSK_SHARED:-$(cd .. && pwd)/shared}"
exec build/morphosim/morphosim run --model "$MSK_SHARED/models/Hamner_modified.osim" "$@"
