#!/usr/bin/env bash
# bad_osim.sh SAMPLER - bad input never crashes and never loads: broken
# variants of the shared model (made here with sed/head from the original)
# give `sampler info` exit status 1 and exactly one line on stderr naming the
# file, the line of the offending element (computed here from the file) and
# the problem. Also the TSV cases of `sampler eval` and `sampler scale` that
# sampler_cli.sh does not cover.
set -uo pipefail

sampler=$1
shared=${MSK_SHARED:-../shared}
model=$shared/models/Hamner_modified.osim
tmp=$(mktemp -d "${TMPDIR:-/tmp}/bad_osim.XXXXXX")
trap 'rm -rf "$tmp"' EXIT
source "$(dirname "$0")/expect.sh"

if [[ ! -r $model ]]; then
    echo "FAIL: cannot read $model (set MSK_SHARED)"
    exit 1
fi

# line_of ERE [FROM]: number of the first line of the model, at or after line
# FROM, matching ERE (empty when none).
line_of() {
    awk -v re="$1" -v from="${2:-1}" 'NR >= from && $0 ~ re { print NR; exit }' "$model"
}

# last_before ERE LINE: number of the last line before LINE matching ERE.
last_before() {
    awk -v re="$1" -v at="$2" 'NR >= at { exit } $0 ~ re { n = NR } END { print n }' "$model"
}

# variant NAME SED-SCRIPT: $tmp/NAME.osim, the model edited by SED-SCRIPT;
# fails (and returns 1) when the script changed nothing.
variant() {
    sed -e "$2" "$model" >"$tmp/$1.osim"
    if cmp -s "$model" "$tmp/$1.osim"; then
        fail "variant $1: sed script '$2' changed nothing (model changed?)"
        return 1
    fi
}

# bad NAME LINE REGEX: `sampler info` on $tmp/NAME.osim exits 1 with one line
# "FILE:LINE: ..." matching REGEX after the position.
bad() {
    local file=$tmp/$1.osim
    if [[ ! $2 =~ ^[0-9]+$ ]]; then
        fail "$1: no expected line number ('$2'): model changed?"
        return
    fi
    expect 1 "^sampler info: $(re_quote "$file"):$2: .*$3" "$sampler" info --model "$file"
}

# Start lines of the sets the cases edit: each edit lands in a component the
# reader visits (not in <defaults>).
bodyset=$(line_of '<BodySet')
jointset=$(line_of '<JointSet')
constraintset=$(line_of '<ConstraintSet')
forceset=$(line_of '<ForceSet')
for v in bodyset jointset constraintset forceset; do
    [[ -n ${!v} ]] || fail "model has no ${v}"
done

# ---- malformed XML ---------------------------------------------------------
# Cut after a whole line: libxml2 reports the end of the data, the (empty)
# line after the last newline.
keep=$((forceset + 100))
head -n "$keep" "$model" >"$tmp/truncated.osim"
bad truncated $((keep + 1)) "malformed XML: Premature end of data"

: >"$tmp/empty.osim"
bad empty 1 "malformed XML: Document is empty"

printf '\n\nthis is not XML\n' >"$tmp/text.osim"
bad text 3 "malformed XML: Start tag expected"

printf '<?xml version="1.0"?>\n<Model name="m">\n</Model>\n' >"$tmp/root.osim"
bad root 2 "root element is <Model>, not <OpenSimDocument>"

expect 1 "^sampler info: $(re_quote "$tmp/missing.osim"): cannot open: No such file" \
    "$sampler" info --model "$tmp/missing.osim"

# ---- bad numbers -----------------------------------------------------------
L=$(line_of '<mass>' "$bodyset")
variant mass_text "${L}s|<mass>[^<]*</mass>|<mass>heavy</mass>|" &&
    bad mass_text "$L" "Body '[^']+': field 'mass': 'heavy' is not a number"

L=$(line_of '<location>' "$forceset")
variant location_2 "${L}s|<location>[^<]*</location>|<location>0.01 0.02</location>|" &&
    bad location_2 "$L" "PathPoint '[^']+': field 'location': expected 3 numbers, got 2"
variant location_nan "${L}s|<location>[^<]*</location>|<location>0.01 nan 0.03</location>|" &&
    bad location_nan "$L" "field 'location': 'nan' is not a number"

L=$(line_of '<inertia>' "$bodyset")
variant inertia_inf "${L}s|<inertia>[^<]*</inertia>|<inertia>0.1 inf 0.05 0 0 0</inertia>|" &&
    bad inertia_inf "$L" "field 'inertia': 'inf' is not a number"

# ---- missing field ---------------------------------------------------------
# Reported at the muscle that lacks it.
L=$(line_of '<tendon_slack_length>' "$forceset")
M=$(last_before '<(Thelen2003Muscle|Millard2012EquilibriumMuscle|DeGrooteFregly2016Muscle) ' "$L")
variant no_tendon_slack "${L}d" &&
    bad no_tendon_slack "$M" "Muscle '[^']+': field 'tendon_slack_length' is missing"

# ---- unsupported components ------------------------------------------------
L=$(line_of '<SimmSpline>' "$jointset")
E=$(line_of '</SimmSpline>' "$L")
variant gcvspline "${L}s/SimmSpline/GCVSpline/;${E}s/SimmSpline/GCVSpline/" &&
    bad gcvspline "$L" "unsupported function type 'GCVSpline'"

# A wrap object in the first body's (empty) WrapObjectSet, on a line of its own.
W=$(line_of '<WrapObjectSet' "$bodyset")
L=$(line_of '<objects />' "$W")
variant wrap_cylinder "${L}s|<objects />|<objects>\n<WrapCylinder name=\"cyl\"><radius>0.05</radius><length>0.1</length></WrapCylinder>\n</objects>|" &&
    bad wrap_cylinder $((L + 1)) "wrap object WrapCylinder 'cyl' on Body '[^']+' is not supported"

W=$(line_of '<PathWrapSet' "$forceset")
L=$(line_of '<objects />' "$W")
variant path_wrap "${L}s|<objects />|<objects>\n<PathWrap name=\"pw\"><wrap_object>cyl</wrap_object></PathWrap>\n</objects>|" &&
    bad path_wrap $((L + 1)) "muscle '[^']+': path wrap PathWrap 'pw' is not supported"

# Forces with a GeometryPath that are not the supported muscles are path
# forces (geometry only); a PathActuator needs one.
L=$(line_of '<objects>' "$forceset")
variant path_actuator_no_path "${L}s|<objects>|<objects>\n<PathActuator name=\"pa\"><optimal_force>10</optimal_force></PathActuator>|" &&
    bad path_actuator_no_path $((L + 1)) "PathActuator 'pa' has no GeometryPath$"

# Constraints: an enforced CoordinateCouplerConstraint with one independent
# coordinate is read; other constraints are refused unless not enforced
# (<isEnforced>false, or the older <isDisabled>true).
L=$(line_of '<objects />' "$constraintset")
# constraint_variant NAME XML...: the model with these lines (one each) as
# its constraints, from line L+1 on.
constraint_variant() {
    local name=$1 lines=""
    shift
    for x in "$@"; do lines+="\\n$x"; done
    variant "$name" "${L}s|<objects />|<objects>${lines}\\n</objects>|"
}
FN='<coupled_coordinates_function><LinearFunction><coefficients>1 0</coefficients></LinearFunction></coupled_coordinates_function>'
coupler() {   # coupler NAME INDEPENDENT DEPENDENT [EXTRA]
    printf '<CoordinateCouplerConstraint name="%s">%s<independent_coordinate_names>%s</independent_coordinate_names><dependent_coordinate_name>%s</dependent_coordinate_name>%s</CoordinateCouplerConstraint>' \
        "$1" "${4-$FN}" "$2" "$3" "${5-}"
}
constraint_variant coupler_ok "$(coupler couple knee_angle_r knee_angle_l)" &&
    expect 0 "" "$sampler" info --model "$tmp/coupler_ok.osim"
constraint_variant coupler_no_function "$(coupler couple knee_angle_r knee_angle_l "")" &&
    bad coupler_no_function $((L + 1)) "CoordinateCouplerConstraint 'couple': coupled_coordinates_function is missing"
constraint_variant coupler_two "$(coupler couple 'knee_angle_r hip_flexion_r' knee_angle_l)" &&
    bad coupler_two $((L + 1)) "CoordinateCouplerConstraint 'couple': 2 independent coordinates \('knee_angle_r hip_flexion_r'\) are not supported \(only one\)"
constraint_variant coupler_chain "$(coupler c1 knee_angle_r knee_angle_l)" "$(coupler c2 knee_angle_l ankle_angle_l)" &&
    bad coupler_chain $((L + 2)) "CoordinateCouplerConstraint 'c2': coordinate 'knee_angle_l' is dependent in one coupler and independent in the other \('c1'\): chained couplers are not supported"
constraint_variant coupler_twice "$(coupler c1 knee_angle_r knee_angle_l)" "$(coupler c2 hip_flexion_r knee_angle_l)" &&
    bad coupler_twice $((L + 2)) "CoordinateCouplerConstraint 'c2': coordinate 'knee_angle_l' is already the dependent coordinate of 'c1'"
constraint_variant coupler_unknown "$(coupler couple knee_angle_r nope)" &&
    bad coupler_unknown $((L + 1)) "CoordinateCouplerConstraint 'couple': unknown dependent coordinate 'nope'"
constraint_variant coupler_translational "$(coupler couple knee_angle_r pelvis_tx)" &&
    bad coupler_translational $((L + 1)) "CoordinateCouplerConstraint 'couple': dependent coordinate 'pelvis_tx' is translational \(scaling its coupler is not implemented\)"
constraint_variant coupler_disabled "$(coupler couple 'knee_angle_r hip_flexion_r' knee_angle_l "$FN" '<isEnforced>false</isEnforced>')" &&
    expect 0 "" "$sampler" info --model "$tmp/coupler_disabled.osim"
constraint_variant weld '<WeldConstraint name="weld"><isEnforced>true</isEnforced></WeldConstraint>' &&
    bad weld $((L + 1)) "constraint WeldConstraint 'weld' is not supported"
constraint_variant weld_old '<WeldConstraint name="weld"><isDisabled>false</isDisabled></WeldConstraint>' &&
    bad weld_old $((L + 1)) "constraint WeldConstraint 'weld' is not supported"
constraint_variant weld_disabled '<WeldConstraint name="weld"><isDisabled>true</isDisabled></WeldConstraint>' &&
    expect 0 "" "$sampler" info --model "$tmp/weld_disabled.osim"

L=$(line_of '<WeldJoint ' "$jointset")
E=$(line_of '</WeldJoint>' "$L")
variant ellipsoid_joint "${L}s/WeldJoint/EllipsoidJoint/;${E}s/WeldJoint/EllipsoidJoint/" &&
    bad ellipsoid_joint "$L" "unsupported joint type 'EllipsoidJoint' \(joint '[^']+'\)$"
# A supported type with the wrong number of coordinates (the weld has none).
variant ball_no_coordinates "${L}s/WeldJoint/BallJoint/;${E}s/WeldJoint/BallJoint/" &&
    bad ball_no_coordinates "$L" "BallJoint '[^']+' needs exactly 3 coordinates, has 0$"

# ---- unknown references ----------------------------------------------------
L=$(line_of '<socket_parent_frame>/bodyset/' "$forceset")
variant unknown_body "${L}s|/bodyset/[^<]*|/bodyset/nobody|" &&
    bad unknown_body "$L" "PathPoint '[^']+': unknown body '/bodyset/nobody'"

C=$(line_of '<ConditionalPathPoint ' "$forceset")
L=$(line_of '<socket_coordinate>' "$C")
variant unknown_coordinate "${L}s|<socket_coordinate>[^<]*<|<socket_coordinate>/jointset/knee_r/no_such_angle<|" &&
    bad unknown_coordinate "$L" "ConditionalPathPoint '[^']+': unknown coordinate '/jointset/knee_r/no_such_angle'"

# ---- TSV input not covered by sampler_cli.sh ---------------------------------
# (there: unknown column, nan and non-numeric cells, ragged rows, NUL)
ev() { "$sampler" eval --model "$model" --muscles vas_med_l "$@"; }
printf 'knee_angle_l\n0\n-inf\n' >"$tmp/inf.tsv"
expect 1 "^sampler eval: $(re_quote "$tmp/inf.tsv"):3: column 'knee_angle_l': '-inf' is not a finite number" \
    ev --input "$tmp/inf.tsv"
printf 'knee_angle_l\n1e999\n' >"$tmp/overflow.tsv"
expect 1 "overflow.tsv:2: column 'knee_angle_l': '1e999' is not a finite number" \
    ev --input "$tmp/overflow.tsv"
printf 'knee_angle_l\tscale.femur_l.x\n0\t1\n0\t\n' >"$tmp/empty_cell.tsv"
expect 1 "empty_cell.tsv:3: column 'scale.femur_l.x': '' is not a finite number" \
    ev --input "$tmp/empty_cell.tsv"
printf 'knee_angle_l\n0\t1\n' >"$tmp/wide.tsv"
expect 1 "wide.tsv:2: expected 1 columns, found 2" ev --input "$tmp/wide.tsv"
: >"$tmp/empty.tsv"
expect 1 "empty.tsv: no header row" ev --input "$tmp/empty.tsv"

# ---- scales file -------------------------------------------------------------
sc() { "$sampler" scale --model "$model" --out "$tmp/scaled.osim" "$@"; }
printf 'body\tx\ty\tz\npelvis\t1\t1\t1\nnobody\t1\t1\t1\n' >"$tmp/scale_body.tsv"
expect 1 "^sampler scale: $(re_quote "$tmp/scale_body.tsv"):3: unknown body 'nobody'" \
    sc --scales "$tmp/scale_body.tsv"
printf 'body\tx\ty\tz\npelvis\t1\t1\t1\nfemur_r\t1\tbig\t1\n' >"$tmp/scale_text.tsv"
expect 1 "^sampler scale: $(re_quote "$tmp/scale_text.tsv"):3: column 'y': 'big' is not a finite number" \
    sc --scales "$tmp/scale_text.tsv"
printf 'body\tx\ty\tz\npelvis\tnan\t1\t1\n' >"$tmp/scale_nan.tsv"
expect 1 "scale_nan.tsv:2: column 'x': 'nan' is not a finite number" sc --scales "$tmp/scale_nan.tsv"
printf 'body\tx\ty\n' >"$tmp/scale_header.tsv"
expect 1 "scale_header.tsv:1: expected the header" sc --scales "$tmp/scale_header.tsv"
[[ ! -e $tmp/scaled.osim ]] || fail "scale wrote output despite an error"

summary
