#!/usr/bin/env bash
# sampler_cli.sh SAMPLER - the sampler's command line: usage errors exit 2,
# bad input exits 1 with one line on stderr naming the file and line or
# column, placeholders say so, and eval follows its column rules.
set -uo pipefail

sampler=$1
shared=${MSK_SHARED:-../shared}
model=$shared/models/Hamner_modified.osim
tmp=$(mktemp -d "${TMPDIR:-/tmp}/sampler_cli.XXXXXX")
trap 'rm -rf "$tmp"' EXIT
source "$(dirname "$0")/expect.sh"

# ---- usage and placeholders ------------------------------------------------
expect 2 usage "$sampler"
expect 0 "" "$sampler" --version
grep -q '0\.1\.0' "$tmp/out" || fail "--version does not print 0.1.0"
expect 0 "" "$sampler" --help
expect 2 "unknown command" "$sampler" bogus
expect 2 "missing option --model" "$sampler" info
expect 2 "missing value for --model" "$sampler" info --model
expect 2 "missing value for --model" "$sampler" info --model --input x
expect 2 "given twice" "$sampler" info --model a --model b
expect 2 "unexpected argument" "$sampler" info --model "$model" extra
expect 2 "unexpected argument --input" "$sampler" info --model "$model" --input x
expect 2 "missing option --input" "$sampler" eval --model "$model"
expect 2 "missing option --out" "$sampler" scale --model "$model" --scales x
expect 2 "not a positive number" "$sampler" scale --model "$model" --scales x --out y --mass abc
expect 2 "not a positive number" "$sampler" scale --model "$model" --scales x --out y --mass -70
expect 2 "missing option --model" "$sampler" run --out x.h5
expect 2 "missing option --data" "$sampler" export --muscle x
expect 2 "takes no value: --force" "$sampler" run --model x --out y --force=1
expect 2 "--threads: '0' is not a whole number" "$sampler" run --model x --out y --threads 0

# ---- bad files -----------------------------------------------------------
expect 1 "/nonexistent.osim" "$sampler" info --model /nonexistent.osim
head -c 20000 "$model" >"$tmp/truncated.osim"
expect 1 "truncated.osim:[0-9]+" "$sampler" info --model "$tmp/truncated.osim"
printf 'not xml at all\0\1\2' >"$tmp/garbage.osim"
expect 1 "garbage.osim" "$sampler" info --model "$tmp/garbage.osim"

# ---- info ----------------------------------------------------------------
expect 0 "" "$sampler" info --model "$model"
cp "$tmp/out" "$tmp/info.txt"
# The default rule keeps a tree-path coordinate whose moment arm exceeds
# 1e-4 m anywhere in the running ranges: all 262 pairs, add_mag2_r/_l
# hip_rotation included (1.6e-5 m at the default pose, up to 6 mm elsewhere).
grep -Eq $'^counts\t.*\tcoordinates\t31\tmuscles\t92\tmuscle_coordinates\t262\t' "$tmp/info.txt" ||
    fail "info counts line: $(grep '^counts' "$tmp/info.txt")"
grep -Eq $'^vas_med_l\t[^\t]+\t[^\t]+\t[^\t]+\t[^\t]+\t[0-9]+\tknee_angle_l\tfemur_l,tibia_l$' "$tmp/info.txt" ||
    fail "info vas_med_l row: $(grep '^vas_med_l' "$tmp/info.txt")"
grep -Eq $'^add_mag2_l\t([^\t]+\t){5}hip_flexion_l,hip_adduction_l,hip_rotation_l\tpelvis,femur_l$' "$tmp/info.txt" ||
    fail "info add_mag2_l row: $(grep '^add_mag2_l' "$tmp/info.txt")"
# The paper's rule (moment arm > 1e-4 m at the default pose): 260 pairs, the
# reference data's columns (add_mag2_l has no hip_rotation column).
paper_plan=$(dirname "$0")/../sampler/plans/paper-coordinate-rule.plan
expect 0 "" "$sampler" info --model "$model" --plan "$paper_plan"
grep -Eq $'^counts\t.*\tmuscle_coordinates\t260\t' "$tmp/out" ||
    fail "info --plan paper rule counts: $(grep '^counts' "$tmp/out")"
grep -Eq $'^add_mag2_l\t([^\t]+\t){5}hip_flexion_l,hip_adduction_l\tpelvis,femur_l$' "$tmp/out" ||
    fail "info --plan paper rule add_mag2_l row: $(grep '^add_mag2_l' "$tmp/out")"
printf 'coordinate_rule sometimes\n' >"$tmp/bad_rule.plan"
expect 1 "bad_rule.plan:1" "$sampler" info --model "$model" --plan "$tmp/bad_rule.plan"
grep -Eq $'^knee_angle_l\t[^\t]+\trad\t' "$tmp/info.txt" || fail "info knee_angle_l row"
grep -Eq $'^pelvis_tx\t[^\t]+\tm\t' "$tmp/info.txt" || fail "info pelvis_tx row"

# ---- eval: column rules ----------------------------------------------------
ev() { "$sampler" eval --model "$model" "$@"; }
printf 'knee_angle_l\tscale.femur_l.x\n-1\t1.1\n' >"$tmp/in.tsv"
expect 0 "" ev --input "$tmp/in.tsv" --muscles vas_med_l,rect_fem_l
[[ $(wc -l <"$tmp/out") == 2 ]] || fail "eval: expected header + 1 row"
head -1 "$tmp/out" | grep -Eq $'^vas_med_l\\.length\tvas_med_l\\.moment_arm\\.knee_angle_l\trect_fem_l\\.length\t' ||
    fail "eval header: $(head -1 "$tmp/out")"
header_cols=$(head -1 "$tmp/out" | awk -F'\t' '{print NF}')
row_cols=$(tail -1 "$tmp/out" | awk -F'\t' '{print NF}')
[[ $header_cols == "$row_cols" ]] || fail "eval: header has $header_cols columns, row $row_cols"

# all muscles, model order: 92 lengths + 262 moment arms
expect 0 "" ev --input "$tmp/in.tsv"
[[ $(head -1 "$tmp/out" | awk -F'\t' '{print NF}') == 354 ]] ||
    fail "eval all muscles: $(head -1 "$tmp/out" | awk -F'\t' '{print NF}') columns, expected 354"

# a missing coordinate takes its default, a missing factor is 1
default=$(awk -F'\t' '$1 == "knee_angle_l" {print $6}' "$tmp/info.txt")
printf 'hip_flexion_l\n0.3\n' >"$tmp/a.tsv"
printf 'hip_flexion_l\tknee_angle_l\tscale.femur_l.x\tscale.tibia_l.z\n0.3\t%s\t1\t1\n' "$default" >"$tmp/b.tsv"
ev --input "$tmp/a.tsv" >"$tmp/a.out" 2>&1 && ev --input "$tmp/b.tsv" >"$tmp/b.out" 2>&1 &&
    cmp -s "$tmp/a.out" "$tmp/b.out" || fail "eval: defaults differ from explicit values"
passes=$((passes + 1))

# header only: header out, no rows
printf 'knee_angle_l\n' >"$tmp/empty.tsv"
expect 0 "" ev --input "$tmp/empty.tsv" --muscles vas_med_l
[[ $(wc -l <"$tmp/out") == 1 ]] || fail "eval header-only input"

# consecutive rows with equal and different factors (the scaled-model cache)
printf 'scale.tibia_l.y\tknee_angle_l\n1.2\t-1\n1.2\t-1\n1\t-1\n1.2\t-1\n' >"$tmp/cache.tsv"
expect 0 "" ev --input "$tmp/cache.tsv" --muscles vas_med_l
mapfile -t rows < <(tail -n +2 "$tmp/out")
[[ ${rows[0]} == "${rows[1]}" && ${rows[0]} == "${rows[3]}" && ${rows[0]} != "${rows[2]}" ]] ||
    fail "eval: rows with equal factors differ, or scaling had no effect: ${rows[*]}"

# ---- eval: bad input, one line naming file and column or line ------------
printf 'knee_angle_l\tbogus\n0\t0\n' >"$tmp/bad1.tsv"
expect 1 "bad1.tsv.*'bogus'" ev --input "$tmp/bad1.tsv"
printf 'scale.nobody.x\n1\n' >"$tmp/bad2.tsv"
expect 1 "bad2.tsv.*scale.nobody.x.*unknown body 'nobody'" ev --input "$tmp/bad2.tsv"
printf 'scale.femur_l.w\n1\n' >"$tmp/bad3.tsv"
expect 1 "bad3.tsv.*scale.femur_l.w" ev --input "$tmp/bad3.tsv"
printf 'scale.ground.x\n1\n' >"$tmp/bad4.tsv"
expect 1 "bad4.tsv.*ground" ev --input "$tmp/bad4.tsv"
printf 'knee_angle_l\tknee_angle_l\n0\t0\n' >"$tmp/bad5.tsv"
expect 1 "bad5.tsv:1: duplicate column 'knee_angle_l'" ev --input "$tmp/bad5.tsv"
printf 'knee_angle_l\n0\nabc\n' >"$tmp/bad6.tsv"
expect 1 "bad6.tsv:3: column 'knee_angle_l': 'abc' is not a finite number" ev --input "$tmp/bad6.tsv"
printf 'knee_angle_l\nnan\n' >"$tmp/bad7.tsv"
expect 1 "bad7.tsv:2: column 'knee_angle_l': 'nan'" ev --input "$tmp/bad7.tsv"
printf 'knee_angle_l\tscale.femur_l.x\n0\t1\n0\n' >"$tmp/bad8.tsv"
expect 1 "bad8.tsv:3: expected 2 columns, found 1" ev --input "$tmp/bad8.tsv"
printf 'scale.femur_l.x\n0\n' >"$tmp/bad9.tsv"
expect 1 "bad9.tsv:2: column 'scale.femur_l.x'.*positive" ev --input "$tmp/bad9.tsv"
printf 'knee_angle_l\n0\x00\n' >"$tmp/bad10.tsv"
expect 1 "bad10.tsv:2: NUL" ev --input "$tmp/bad10.tsv"
expect 1 "/nonexistent.tsv" ev --input /nonexistent.tsv
expect 1 "unknown muscle or path force 'nope'" ev --input "$tmp/in.tsv" --muscles vas_med_l,nope
expect 1 "listed twice" ev --input "$tmp/in.tsv" --muscles vas_med_l,vas_med_l
expect 1 "empty muscle name" ev --input "$tmp/in.tsv" --muscles vas_med_l,
if [[ -w /dev/full ]]; then
    "$sampler" eval --model "$model" --input "$tmp/in.tsv" >/dev/full 2>"$tmp/err"
    [[ $? == 1 ]] && grep -q "error writing standard output" "$tmp/err" ||
        fail "eval > /dev/full: $(cat "$tmp/err")"
    passes=$((passes + 1))
fi

# ---- scale -----------------------------------------------------------------
factors=$shared/reference/opensim43-scaled/case12_scale_factors.tsv
expect 0 "" "$sampler" scale --model "$model" --scales "$factors" --mass 78.09885033 --out "$tmp/scaled.osim"
expect 0 "" "$sampler" info --model "$tmp/scaled.osim"
grep -Eq $'^counts\t.*\ttotal_mass\t78\\.0988503' "$tmp/out" ||
    fail "scaled model total mass: $(grep '^counts' "$tmp/out")"
printf 'body\tx\ty\tz\nnobody\t1\t1\t1\n' >"$tmp/badscale.tsv"
expect 1 "badscale.tsv" "$sampler" scale --model "$model" --scales "$tmp/badscale.tsv" --out "$tmp/x.osim"
[[ ! -e $tmp/x.osim ]] || fail "scale wrote output despite an error"

# ---- other OpenSim models: a plan derived from the model ---------------------
# gait10dof18musc and gait2392 have no arms, so the paper's plan (its groups
# name humerus_r ...) does not fit: one factor group per body, the paper's
# running range for coordinates of its names, the model's own range else.
others=$shared/models/opensim-models
printf 'samples 1 200\nsamples 2 200\nsamples 3 200\n' >"$tmp/small.plan"
for m in gait10dof18musc gait2392_millard2012muscle; do
    expect 0 "" "$sampler" run --model "$others/$m.osim" --models 4 --plan "$tmp/small.plan" --out "$tmp/$m.h5"
    h5dump -a plan "$tmp/$m.h5" >"$tmp/plan.txt" || fail "$m: no plan attribute"
    grep -q "group femur_r femur_r" "$tmp/plan.txt" || fail "$m: derived plan without a femur_r group: $(head -c 400 "$tmp/plan.txt")"
    grep -q "group humerus_r" "$tmp/plan.txt" && fail "$m: derived plan names humerus_r"
    grep -q "range hip_flexion_r -0.52359877559829882 1.2217304763960306 rad" "$tmp/plan.txt" ||
        fail "$m: hip_flexion_r not the running range (-30..70 deg)"
done
grep -q "range pelvis_tx -5 5" "$tmp/plan.txt" || fail "gait2392: pelvis_tx not its own range (-5..5 m)"
# A locked coordinate holds its value: never a muscle's coordinate, never
# sampled; a muscle only it moves (vasti_r, bifemsh_r) is left out, named.
line=$(grep -n '<Coordinate name="knee_angle_r"' "$others/gait10dof18musc.osim" | cut -d: -f1)
awk -v from="$line" 'NR > from && !done && /<locked>false<\/locked>/ { sub(/false/, "true"); done = 1 } { print }' \
    "$others/gait10dof18musc.osim" >"$tmp/locked.osim"
expect 0 "" "$sampler" info --model "$tmp/locked.osim"
grep -Eq $'^vasti_r\t([^\t]+\t){5}-\t' "$tmp/out" || fail "locked knee: vasti_r still has coordinates: $(grep '^vasti_r' "$tmp/out")"
grep -Eq $'^hamstrings_r\t([^\t]+\t){5}hip_flexion_r\t' "$tmp/out" ||
    fail "locked knee: hamstrings_r: $(grep '^hamstrings_r' "$tmp/out")"
expect 0 "" "$sampler" run --model "$tmp/locked.osim" --models 4 --plan "$tmp/small.plan" --out "$tmp/locked.h5"
grep -q "muscle 'vasti_r' is left out: no unlocked coordinate moves its path" "$tmp/err" ||
    fail "locked knee: vasti_r not named as left out: $(cat "$tmp/err")"
h5dump -a plan "$tmp/locked.h5" | grep -q "range knee_angle_r" && fail "locked knee_angle_r has a sampling range"
h5dump -n "$tmp/locked.h5" | grep -q "/muscles/vasti_r" && fail "locked knee: vasti_r sampled"
expect 1 "muscle 'vasti_r' spans 0 coordinates" "$sampler" run --model "$tmp/locked.osim" --models 4 \
    --plan "$tmp/small.plan" --muscles vasti_r --out "$tmp/locked_vasti.h5"

# A CoordinateCouplerConstraint (leg6dof9musc: knee_angle_pat_r follows
# knee_angle_r): the dependent coordinate is listed but is no muscle's
# coordinate, has no sampling range and is no column of the samples; the
# knee's moment arms carry its share (test_coupler).
leg=$others/leg6dof9musc.osim
expect 0 "" "$sampler" info --model "$leg"
grep -q $'^knee_angle_pat_r\ttib_pat_r\t' "$tmp/out" || fail "leg6dof9musc: knee_angle_pat_r not listed"
awk -F'\t' '$1 == "muscles" { on = 1; next } on && $7 ~ /(^|,)knee_angle_pat_r(,|$)/ { found = 1 } END { exit !found }' \
    "$tmp/out" && fail "leg6dof9musc: knee_angle_pat_r is a muscle's coordinate: $(grep knee_angle_pat_r "$tmp/out")"
grep -Eq $'^vas_int_r\t([^\t]+\t){5}knee_angle_r\t' "$tmp/out" ||
    fail "leg6dof9musc: vas_int_r: $(grep '^vas_int_r' "$tmp/out")"
expect 0 "" "$sampler" run --model "$leg" --models 4 --plan "$tmp/small.plan" --out "$tmp/leg6dof9musc.h5"
h5dump -a plan "$tmp/leg6dof9musc.h5" | grep -q "range knee_angle_r " || fail "leg6dof9musc: knee_angle_r has no sampling range"
h5dump -A "$tmp/leg6dof9musc.h5" | grep -q "knee_angle_pat_r" && fail "leg6dof9musc: knee_angle_pat_r in the samples or the plan"
h5dump -n "$tmp/leg6dof9musc.h5" | grep -q "/muscles/vas_int_r" || fail "leg6dof9musc: vas_int_r not sampled"

# Path forces (PathActuator, PathSpring): their own info section, eval
# columns when --muscles names them, never among the muscles.
cat >"$tmp/path_forces.osim" <<'OSIM'
<?xml version="1.0" encoding="UTF-8"?>
<OpenSimDocument Version="40000"><Model name="path_forces">
<BodySet><objects>
<Body name="thigh"><mass>1</mass><mass_center>0 0 0</mass_center><inertia>1 1 1 0 0 0</inertia></Body>
<Body name="shank"><mass>1</mass><mass_center>0 0 0</mass_center><inertia>1 1 1 0 0 0</inertia></Body>
</objects></BodySet>
<JointSet><objects>
<WeldJoint name="hip"><socket_parent_frame>ground</socket_parent_frame><socket_child_frame>thigh</socket_child_frame></WeldJoint>
<PinJoint name="knee"><socket_parent_frame>thigh</socket_parent_frame><socket_child_frame>shank</socket_child_frame>
<coordinates><Coordinate name="knee_angle"><range>-2 0</range></Coordinate></coordinates></PinJoint>
</objects></JointSet>
<ForceSet><objects>
<Thelen2003Muscle name="vastus"><max_isometric_force>100</max_isometric_force><optimal_fiber_length>0.1</optimal_fiber_length>
<tendon_slack_length>0.2</tendon_slack_length><pennation_angle_at_optimal>0</pennation_angle_at_optimal>
<GeometryPath><PathPointSet><objects>
<PathPoint><socket_parent_frame>/bodyset/thigh</socket_parent_frame><location>0.05 0.2 0</location></PathPoint>
<PathPoint><socket_parent_frame>/bodyset/shank</socket_parent_frame><location>0.04 -0.1 0</location></PathPoint>
</objects></PathPointSet></GeometryPath></Thelen2003Muscle>
<PathSpring name="tendon_spring"><resting_length>0.3</resting_length><stiffness>1000</stiffness><dissipation>0.1</dissipation>
<GeometryPath><PathPointSet><objects>
<PathPoint><socket_parent_frame>/bodyset/thigh</socket_parent_frame><location>-0.05 0.2 0</location></PathPoint>
<PathPoint><socket_parent_frame>/bodyset/shank</socket_parent_frame><location>-0.04 -0.1 0</location></PathPoint>
</objects></PathPointSet></GeometryPath></PathSpring>
</objects></ForceSet>
</Model></OpenSimDocument>
OSIM
expect 0 "" "$sampler" info --model "$tmp/path_forces.osim"
grep -Eq $'^counts\t.*\tmuscles\t1\t.*\tpath_forces\t1\t' "$tmp/out" ||
    fail "path forces: counts: $(grep '^counts' "$tmp/out")"
grep -q $'^path_forces\t1$' "$tmp/out" || fail "path forces: no path_forces section"
grep -q $'^tendon_spring\tPathSpring\t2\tknee_angle\tthigh,shank$' "$tmp/out" ||
    fail "path forces: tendon_spring row: $(grep '^tendon_spring' "$tmp/out")"
printf 'knee_angle\n-1\n' >"$tmp/knee.tsv"
expect 0 "" "$sampler" eval --model "$tmp/path_forces.osim" --input "$tmp/knee.tsv" --muscles tendon_spring,vastus
[[ $(head -n 1 "$tmp/out") == $'tendon_spring.length\ttendon_spring.moment_arm.knee_angle\tvastus.length\tvastus.moment_arm.knee_angle' ]] ||
    fail "path forces: eval header: $(head -n 1 "$tmp/out")"
awk -F'\t' 'NR == 2 && NF == 4 && $1 > 0.2 && $1 < 0.4 && $2 != 0 { ok = 1 } END { exit !ok }' "$tmp/out" ||
    fail "path forces: eval row: $(sed -n 2p "$tmp/out")"
expect 0 "" "$sampler" eval --model "$tmp/path_forces.osim" --input "$tmp/knee.tsv"
[[ $(head -n 1 "$tmp/out") == $'vastus.length\tvastus.moment_arm.knee_angle' ]] ||
    fail "path forces: eval without --muscles: $(head -n 1 "$tmp/out")"
# Scaling moves the path forces' points like the muscles': the scaled file
# gives what eval computes from scale columns.
printf 'body\tx\ty\tz\nthigh\t1.1\t1.2\t1.3\nshank\t0.9\t0.8\t1\n' >"$tmp/path_forces_scales.tsv"
expect 0 "" "$sampler" scale --model "$tmp/path_forces.osim" --scales "$tmp/path_forces_scales.tsv" \
    --out "$tmp/path_forces_scaled.osim"
expect 0 "" "$sampler" eval --model "$tmp/path_forces_scaled.osim" --input "$tmp/knee.tsv" --muscles tendon_spring
mv "$tmp/out" "$tmp/path_forces_scaled.txt"
printf 'knee_angle\tscale.thigh.x\tscale.thigh.y\tscale.thigh.z\tscale.shank.x\tscale.shank.y\tscale.shank.z\n-1\t1.1\t1.2\t1.3\t0.9\t0.8\t1\n' \
    >"$tmp/knee_scaled.tsv"
expect 0 "" "$sampler" eval --model "$tmp/path_forces.osim" --input "$tmp/knee_scaled.tsv" --muscles tendon_spring
cmp -s "$tmp/out" "$tmp/path_forces_scaled.txt" ||
    fail "path forces: scaled file $(tail -n 1 "$tmp/path_forces_scaled.txt") vs scale columns $(tail -n 1 "$tmp/out")"
expect 1 "unknown muscle 'tendon_spring'" "$sampler" run --model "$tmp/path_forces.osim" --models 2 \
    --muscles tendon_spring --out "$tmp/path_forces.h5"

# --help ends with a newline (it must not run into the prompt)
[[ $("$sampler" --help | tail -c 1 | od -An -c | tr -d ' ') == '\n' ]] || fail "--help does not end with a newline"

# --moment-arms: OpenSim's convention (default) and -dl/dq agree on a model of
# CustomJoints; they differ only for Ball/Free rotations (test_joint_types)
printf 'knee_angle_l\thip_rotation_l\tscale.femur_l.x\n-1\t0.3\t1.1\n' >"$tmp/ma.tsv"
expect 0 "" "$sampler" eval --model "$model" --input "$tmp/ma.tsv" --muscles add_mag2_l,vas_med_l
cp "$tmp/out" "$tmp/ma_opensim.tsv"
expect 0 "" "$sampler" eval --model "$model" --input "$tmp/ma.tsv" --muscles add_mag2_l,vas_med_l --moment-arms derivative
cmp -s "$tmp/out" "$tmp/ma_opensim.tsv" || fail "--moment-arms derivative differs on Hamner_modified"
expect 2 "--moment-arms: 'torque' is not 'opensim' or 'derivative'" "$sampler" eval --model "$model" \
    --input "$tmp/ma.tsv" --moment-arms torque

# --derivatives (issue 16): the native geometry's values equal the scaled
# model's (1e-12), its dR/dq column a central difference of the moment arm
# (rows at knee -1 +- 1e-5), its dl/df one of the length (femur x +- 1e-5)
printf 'knee_angle_l\thip_rotation_l\tscale.femur_l.x\n-1\t0.3\t1.1\n-0.99999\t0.3\t1.1\n-1.00001\t0.3\t1.1\n-1\t0.3\t1.10001\n-1\t0.3\t1.09999\n' \
    >"$tmp/nd.tsv"
expect 0 "" "$sampler" eval --model "$model" --input "$tmp/nd.tsv" --muscles add_mag2_l,vas_med_l --derivatives
cp "$tmp/out" "$tmp/nd_native.tsv"
expect 0 "" "$sampler" eval --model "$model" --input "$tmp/nd.tsv" --muscles add_mag2_l,vas_med_l --moment-arms derivative
awk -F'\t' 'NR == FNR { if (FNR == 1) for (i = 1; i <= NF; i++) col[$i] = i; else for (i = 1; i <= NF; i++) v[FNR, i] = $i; next }
     FNR == 1 { for (i = 1; i <= NF; i++) nat[$i] = i; for (n in col) if (!(n in nat)) { print "missing " n; bad = 1 } next }
     { for (n in col) { d = $nat[n] - v[FNR, col[n]]; if (d < 0) d = -d; if (d > 1e-12) { print n " row " FNR ": " d; bad = 1 } } }
     END { exit bad }' "$tmp/out" "$tmp/nd_native.tsv" || fail "--derivatives: values differ from the scaled model's"
awk -F'\t' 'NR == 1 { for (i = 1; i <= NF; i++) c[$i] = i; next } { for (i = 1; i <= NF; i++) v[NR, i] = $i }
     END {
         fd = (v[3, c["vas_med_l.moment_arm.knee_angle_l"]] - v[4, c["vas_med_l.moment_arm.knee_angle_l"]]) / 2e-5
         ex = v[2, c["vas_med_l.moment_arm.knee_angle_l.d.knee_angle_l"]]
         fl = (v[5, c["vas_med_l.length"]] - v[6, c["vas_med_l.length"]]) / 2e-5
         el = v[2, c["vas_med_l.length.d.scale.femur_l.x"]]
         d1 = fd - ex; d2 = fl - el; if (d1 < 0) d1 = -d1; if (d2 < 0) d2 = -d2
         if (d1 > 1e-8 || d2 > 1e-8) { print "dR/dq " ex " vs " fd ", dl/df " el " vs " fl; exit 1 } }' \
    "$tmp/nd_native.tsv" || fail "--derivatives: columns are not the derivatives"
expect 2 "--derivatives gives moment arms as -dl/dq" "$sampler" eval --model "$model" --input "$tmp/nd.tsv" \
    --derivatives --moment-arms opensim
expect 1 "--derivatives: 'tendon_spring' is a path force" "$sampler" eval --model "$tmp/path_forces.osim" \
    --input "$tmp/knee.tsv" --muscles tendon_spring,vastus --derivatives

summary
