#!/usr/bin/env bash
# scale_reference.sh SAMPLER TSV_COMPARE OSIM_COMPARE CASE TOLERANCE -
# `sampler scale` of the generic model with ScaleTool case CASE's factors and
# subject mass writes the numbers of OpenSim 4.3's own scaled model
# (../shared/reference/opensim43-scaled/caseCASE_scaled.osim) to 1e-10
# relative, and gives the same muscle geometry (to TOLERANCE m) at 200 poses.
set -euo pipefail
sampler=$1 compare=$2 osim_compare=$3 case=$4 tol=$5
shared=${MSK_SHARED:-../shared}
ref=$shared/reference/opensim43-scaled
tmp=$(mktemp -d "${TMPDIR:-/tmp}/scale_reference.XXXXXX")
trap 'rm -rf "$tmp"' EXIT

# Deterministic poses over the leg, trunk and pelvis coordinates.
awk 'BEGIN {
    n = split("hip_flexion_l hip_adduction_l hip_rotation_l knee_angle_l ankle_angle_l subtalar_angle_l mtp_angle_l hip_flexion_r hip_adduction_r hip_rotation_r knee_angle_r ankle_angle_r subtalar_angle_r mtp_angle_r lumbar_extension lumbar_bending lumbar_rotation pelvis_tilt pelvis_list", c, " ")
    for (j = 1; j <= n; j++) printf "%s%s", (j > 1 ? "\t" : ""), c[j]; print ""
    srand(12345)
    for (i = 0; i < 200; i++) {
        for (j = 1; j <= n; j++) printf "%s%.17g", (j > 1 ? "\t" : ""), -1.0 + 1.3 * rand(); print ""
    }
}' >"$tmp/poses.tsv"

"$sampler" scale --model "$shared/models/Hamner_modified.osim" \
    --scales "$ref/case${case}_scale_factors.tsv" --mass 78.09885033 \
    --out "$tmp/scaled.osim" >/dev/null
"$osim_compare" "$tmp/scaled.osim" "$ref/case${case}_scaled.osim" 1e-10
"$sampler" eval --model "$tmp/scaled.osim" --generic "$shared/models/Hamner_modified.osim" \
    --input "$tmp/poses.tsv" >"$tmp/ours.tsv"
"$sampler" eval --model "$ref/case${case}_scaled.osim" --generic "$shared/models/Hamner_modified.osim" \
    --input "$tmp/poses.tsv" >"$tmp/opensim.tsv"
"$compare" "$tmp/ours.tsv" "$tmp/opensim.tsv" "$tol"
