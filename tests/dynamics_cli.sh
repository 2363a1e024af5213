#!/usr/bin/env bash
# dynamics_cli.sh OPTIMIZER TSV_COMPARE - `optimizer dynamics` against OpenSim
# 4.5.2's own inverse dynamics with SmoothSphereHalfSpaceForce
# ($MSK_SHARED/reference/opensim452-dynamics: 4 cases x 50 rows, ScaleTool and
# paper shape rules, no contact / sprint / running floors), every output to
# 1e-8 (N m, N, m, kg); the Jacobian file's form; bad input gives one line.
set -uo pipefail
optimizer=$1 compare=$2
here=$(cd "$(dirname "$0")" && pwd)
source "$here/expect.sh"
shared=${MSK_SHARED:-../shared}
model=$shared/models/Hamner_modified.osim
ref=$shared/reference/opensim452-dynamics
tmp=$(mktemp -d "${TMPDIR:-/tmp}/dynamics_cli.XXXXXX")
trap 'rm -rf "$tmp"' EXIT
dyn() { "$optimizer" dynamics --model "$model" "$@"; }

# ---- OpenSim 4.5.2 ---------------------------------------------------------------
while IFS=$'\t' read -r case contact shape; do
    [[ $case == case ]] && continue
    if ! dyn --input "$ref/$case.inputs.tsv" --contact "$contact" --shape "$shape" >"$tmp/$case.tsv"; then
        fail "$case: optimizer dynamics failed"
        continue
    fi
    if "$compare" "$tmp/$case.tsv" "$ref/$case.expected.tsv" 1e-8 >"$tmp/cmp" 2>&1; then
        passes=$((passes + 1))
        echo "$case: $(cat "$tmp/cmp")"
    else
        fail "$case against OpenSim 4.5.2: $(cat "$tmp/cmp")"
    fi
done <"$ref/cases.tsv"

# ---- Jacobian file: long form, rows from 1, inputs named as the columns ------------
head -4 "$ref/paper_sprint.inputs.tsv" >"$tmp/three.tsv"
expect 0 "" dyn --input "$tmp/three.tsv" --contact sprint --shape paper --jacobian "$tmp/J.tsv"
[[ $(head -1 "$tmp/J.tsv") == $'row\toutput\tinput\tvalue' ]] || fail "J.tsv header: $(head -1 "$tmp/J.tsv")"
awk -F'\t' 'NR > 1 && ($1 < 1 || $1 > 3 || NF != 4) {bad = 1} END {exit bad}' "$tmp/J.tsv" ||
    fail "J.tsv: a row index outside 1..3 or a line without 4 fields"
# d pelvis_ty.force / d pelvis_ty.acceleration is the total mass (M's entry).
mass=$(awk -F'\t' 'NR == 1 {for (i = 1; i <= NF; i++) if ($i == "body_mass") c = i} NR == 2 {print $c}' "$tmp/out")
entry=$(awk -F'\t' '$1 == 1 && $2 == "pelvis_ty.force" && $3 == "pelvis_ty.acceleration" {print $4}' "$tmp/J.tsv")
awk -v a="$mass" -v b="$entry" 'BEGIN {d = a - b; exit !(d < 1e-9 && d > -1e-9)}' ||
    fail "d pelvis_ty.force / d pelvis_ty.acceleration = '$entry', body mass $mass"
grep -q $'\tscale.femur_r.y\t' "$tmp/J.tsv" || fail "J.tsv has no scale.femur_r.y column"
ls "$tmp" | grep -q 'J.tsv.tmp' && fail "a temporary Jacobian file was left behind"

# ---- bad input: one line naming the file, line and column ---------------------------
printf 'hip_flexion_r\tfoo\n0\t1\n' >"$tmp/unknown.tsv"
expect 1 "unknown.tsv:1: unknown column 'foo'" dyn --input "$tmp/unknown.tsv"
printf 'hip_flexion_r\thip_flexion_r.speed\n0\tnan\n' >"$tmp/nan.tsv"
expect 1 "nan.tsv:2: column 'hip_flexion_r.speed'" dyn --input "$tmp/nan.tsv"
printf 'hip_flexion_r\thip_flexion_r\n0\t1\n' >"$tmp/twice.tsv"
expect 1 "twice.tsv:1: duplicate column 'hip_flexion_r'" dyn --input "$tmp/twice.tsv"
printf 'scale.femur_r.x\n0\n' >"$tmp/zero.tsv"
expect 1 "zero.tsv:2: column 'scale.femur_r.x': a scale factor must be non-zero" dyn --input "$tmp/zero.tsv"
printf 'scale.ground.x\n1\n' >"$tmp/ground.tsv"
expect 1 "unknown column 'scale.ground.x'" dyn --input "$tmp/ground.tsv"
expect 1 "unknown shape rule 'cylinder' \\(scaletool or paper\\)" dyn --input "$tmp/three.tsv" --shape cylinder
expect 1 "unknown contact 'ice'" dyn --input "$tmp/three.tsv" --contact ice
expect 1 "no-such.tsv: cannot open" dyn --input "$tmp/no-such.tsv"
printf 'name\tbody\tx\ty\tz\tradius\ns1\tcalcn_r\t0\t0\t0\t-1\n' >"$tmp/spheres.tsv"
expect 1 "spheres.tsv:2: column 'radius'" dyn --input "$tmp/three.tsv" --contact sprint --spheres "$tmp/spheres.tsv"
printf 'name\tbody\tx\ty\tz\tradius\ns1\ttorso\t0\t0\t0\t0.03\n' >"$tmp/spheres.tsv"
expect 1 "spheres.tsv:2: column 'body': 'torso' is on no side" dyn --input "$tmp/three.tsv" --contact sprint --spheres "$tmp/spheres.tsv"
expect 2 "" "$optimizer" dynamics --model "$model"
summary
