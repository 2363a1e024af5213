#!/usr/bin/env bash
# eval_reference.sh SAMPLER TSV_COMPARE MUSCLE TOLERANCE - `sampler eval`
# against OpenSim 4.3's lengths and moment arms for one muscle on 500 scaled
# models and poses (../shared/reference/opensim43/MUSCLE.*.tsv). The
# reference columns follow the paper's coordinate rule (add_mag2_l without
# hip_rotation), hence its plan.
set -euo pipefail
sampler=$1 compare=$2 muscle=$3 tol=$4
shared=${MSK_SHARED:-../shared}
ref=$shared/reference/opensim43
out=$(mktemp "${TMPDIR:-/tmp}/eval_reference.XXXXXX")
trap 'rm -f "$out"' EXIT
plan=$(dirname "$0")/../sampler/plans/paper-coordinate-rule.plan
"$sampler" eval --model "$shared/models/Hamner_modified.osim" --plan "$plan" \
    --input "$ref/$muscle.inputs.tsv" --muscles "$muscle" >"$out"
"$compare" "$out" "$ref/$muscle.expected.tsv" "$tol"
