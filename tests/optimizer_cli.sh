#!/usr/bin/env bash
# optimizer_cli.sh OPTIMIZER PERTURB WEIGHTS - `optimizer capacity` end to end
# on the committed networks (3 poses): the outputs exist and converge; the
# paper's protocol adds its rows (marked) and leaves the default's alone; a
# weights file altered after vetting is refused naming the muscle; a weights
# directory without vetted.json is refused; a muscle left out of vetted.json
# keeps its joints out of the output and is named. WEIGHTS is only read.
set -uo pipefail
optimizer=$1 perturb=$2 weights=$3
here=$(cd "$(dirname "$0")" && pwd)
source "$here/expect.sh"
shared=${MSK_SHARED:-../shared}
model=$shared/models/Hamner_modified.osim
tmp=$(mktemp -d "${TMPDIR:-/tmp}/optimizer_cli.XXXXXX")
trap 'rm -rf "$tmp"' EXIT
cap() { "$optimizer" capacity --model "$model" --poses 3 "$@"; }

# ---- works: 3 DOFs x 2 directions x 3 poses, all converged -----------------------
expect 0 "" cap --weights "$weights" --out "$tmp/r"
for f in capacity.tsv parameters.tsv models.tsv skipped.tsv capacity_hip_flexion_r_flexion.png \
         capacity_ankle_angle_r_plantarflexion.png; do
    [[ -s $tmp/r/$f ]] || fail "no $f"
done
[[ $(wc -l <"$tmp/r/capacity.tsv") == 19 ]] || fail "capacity.tsv: $(wc -l <"$tmp/r/capacity.tsv") lines, expected 19"
awk -F'\t' 'NR > 1 && ($10 != 0 || $13 != 0) {bad = 1} END {exit bad}' "$tmp/r/capacity.tsv" ||
    fail "an Ipopt solve did not succeed"
grep -q "not converged: 0" "$tmp/out" || fail "summary does not report convergence"
[[ $(wc -l <"$tmp/r/skipped.tsv") == 1 ]] || fail "joints skipped with all muscles vetted"

# ---- usage --------------------------------------------------------------------
expect 2 "" "$optimizer" capacity --model "$model" --weights "$weights"
expect 2 "" cap --weights "$weights" --out "$tmp/r" --poses 1

# ---- --protocol paper: the authors' poses on the left side (the hip's -45 and 90 deg lie
# beyond the networks' -30..70: refused, then evaluated with --allow-extrapolation) ------
expect 2 "--protocol: 'bogus' is not default or paper" cap --weights "$weights" --protocol bogus --out "$tmp/rq"
expect 1 "generic: muscle [a-z_0-9]+_l: hip_flexion_l = -0\.785398 outside its domain \[-0\.523599, 1\.22173\]" \
    cap --weights "$weights" --protocol paper --out "$tmp/rq"
expect 0 "" cap --weights "$weights" --protocol paper --allow-extrapolation --out "$tmp/rq"
grep -Eq "^paper protocol: solves: 36 .*not converged: 0" "$tmp/out" || fail "--protocol paper: $(head -3 "$tmp/out")"
[[ -s $tmp/rq/capacity_paper_knee_angle_l_extension.png ]] || fail "--protocol paper: no PNG"
/usr/bin/python3 - "$tmp/r" "$tmp/rq" <<'PY' || fail "--protocol paper rows"
import csv, sys
rows = lambda d: list(csv.DictReader(open(f"{d}/capacity.tsv"), delimiter="\t"))
plain, both = rows(sys.argv[1]), rows(sys.argv[2])
paper = [r for r in both if r["protocol"] == "paper"]
assert len(paper) == 18 and {r["coordinate"] for r in paper} == {"hip_flexion_l", "knee_angle_l", "ankle_angle_l"}
assert [r["pose_deg"] for r in paper[:3]] == ["-45", "22.5", "90"], paper[:3]
# the hip's outer poses are counted outside the domain, the knee's and ankle's are not
assert all((int(r["muscles_outside_domain"]) > 0) == (r["coordinate"] == "hip_flexion_l" and r["pose_deg"] != "22.5")
           for r in paper), [(r["coordinate"], r["pose_deg"], r["muscles_outside_domain"]) for r in paper]
for r in paper:
    net, form = float(r["capacity_network_Nm"]), float(r["capacity_closed_form_Nm"])
    assert r["ipopt_status"] == "0" and abs(net - form) < 1e-5 * max(1, abs(form)), r
# the default protocol's rows do not change with --protocol paper (but for the solve time)
drop = lambda r: {k: v for k, v in r.items() if k != "solve_ms"}
assert [drop(r) for r in plain] == [drop(r) for r in both if r["protocol"] == "default"]
PY

# ---- the training domain: a model outside it is refused, naming body, axis,
# value and domain; --allow-extrapolation evaluates it and says so ----------
printf 'body\tx\ty\tz\nfemur_r\t2.5\t1\t1\n' >"$tmp/femur25.tsv"
expect 1 "femur25: muscle [a-z_0-9]+_r: scale\.femur_r\.x = 2\.5 outside its domain \[0\.8, 1\.2\], where its network was not trained \(--allow-extrapolation" \
    cap --weights "$weights" --scales "$tmp/femur25.tsv" --out "$tmp/r_dom"
expect 0 "" cap --weights "$weights" --scales "$tmp/femur25.tsv" --allow-extrapolation --out "$tmp/r_dom"
grep -Eq "warning: [0-9]+ network evaluations outside their training domain" "$tmp/err" ||
    fail "--allow-extrapolation: no warning: $(head -c 300 "$tmp/err")"
printf 'body\tx\ty\tz\nfemur_r\t1.2\t0.8\t1.2\n' >"$tmp/edge.tsv"
expect 0 "" cap --weights "$weights" --scales "$tmp/edge.tsv" --out "$tmp/r_edge"
! grep -q "outside" "$tmp/err" || fail "the domain's edge counted outside: $(head -c 300 "$tmp/err")"

# ---- --paper and --volumes: the models and their parameters -----------------
printf 'muscle\tfactor\nsoleus_r\t1.2\n' >"$tmp/vol.tsv"
expect 0 "" cap --weights "$weights" --paper --volumes "$tmp/vol.tsv" --out "$tmp/rp"
/usr/bin/python3 - "$tmp/rp" <<'PY' || fail "--paper --volumes: $(tail -3 "$tmp/cmp")"
import csv, sys
d = sys.argv[1]
rows = lambda f: list(csv.DictReader(open(f"{d}/{f}"), delimiter="\t"))
models = {r["model"]: r for r in rows("models.tsv")}
assert list(models) == ["generic", "uniform_0.85", "uniform_1.15", "sprint_optimised", "marathon_optimised",
                        "generic+volumes"], list(models)
# uniform factors: segment masses scale with s^3, so k_mass = s^3
for s in (0.85, 1.15):
    assert abs(float(models[f"uniform_{s:.2f}"]["k_mass"]) - s ** 3) < 1e-6, models[f"uniform_{s:.2f}"]
# the paper's optimised bodies: 83.5 kg and 54.2 kg, 1.76 m (spec 8)
assert abs(float(models["sprint_optimised"]["body_mass_kg"]) - 83.5) < 0.1
assert abs(float(models["marathon_optimised"]["body_mass_kg"]) - 54.2) < 0.1
assert abs(float(models["marathon_optimised"]["height_m"]) - 1.76) < 0.005
p = {(r["model"], r["muscle"]): r for r in rows("parameters.tsv")}
g, v = p[("generic", "soleus_r")], p[("generic+volumes", "soleus_r")]
assert float(v["volume_factor"]) == 1.2 and abs(float(v["f_iso_N"]) / float(g["f_iso_N"]) - 1.2) < 1e-9, (g, v)
assert float(p[("generic+volumes", "glut_med1_r")]["f_iso_N"]) == float(p[("generic", "glut_med1_r")]["f_iso_N"])
c = [r for r in rows("capacity.tsv") if r["coordinate"] == "ankle_angle_r" and r["direction"] == "plantarflexion"]
gen = {r["pose_deg"]: float(r["capacity_network_Nm"]) for r in c if r["model"] == "generic"}
vol = {r["pose_deg"]: float(r["capacity_network_Nm"]) for r in c if r["model"] == "generic+volumes"}
assert gen and all(vol[k] > gen[k] for k in gen), (gen, vol)
PY

# ---- vetted for another model: refused ------------------------------------------
sed 's|</OpenSimDocument>|<!-- another file --></OpenSimDocument>|' "$model" >"$tmp/other.osim"
cmp -s "$model" "$tmp/other.osim" && fail "could not make another model file"
expect 1 "vetted for another model" "$optimizer" capacity --model "$tmp/other.osim" --poses 3 --weights "$weights" \
    --out "$tmp/r_other"

# ---- altered weights: refused, naming the muscle ------------------------------
mkdir -p "$tmp/w"
cp "$weights"/*.h5 "$weights"/vetted.json "$tmp/w/"
"$perturb" "$tmp/w/glut_max1_r.h5" w2 1.01 >/dev/null || fail "perturb_weights"
expect 1 "muscle glut_max1_r: refusing altered weights" cap --weights "$tmp/w" --out "$tmp/r2"
cp "$weights/glut_max1_r.h5" "$tmp/w/"

# ---- unvetted: a muscle missing from vetted.json keeps its joint out ------------------
grep -v '"muscle": "soleus_r"' "$weights/vetted.json" >"$tmp/w/vetted.json"
expect 0 "" cap --weights "$tmp/w" --out "$tmp/r3"
grep -q "ankle_angle_r not evaluated: muscle soleus_r not in vetted.json" "$tmp/err" ||
    fail "unvetted muscle not named on stderr: $(head -c 300 "$tmp/err")"
grep -q $'^ankle_angle_r\tsoleus_r\t' "$tmp/r3/skipped.tsv" || fail "skipped.tsv does not name soleus_r"
! grep -q ankle_angle_r "$tmp/r3/capacity.tsv" || fail "ankle evaluated with an unvetted muscle"
grep -q hip_flexion_r "$tmp/r3/capacity.tsv" || fail "hip not evaluated"

# ---- no vetted.json: refused ----------------------------------------------------------
rm "$tmp/w/vetted.json"
expect 1 "no vetted.json" cap --weights "$tmp/w" --out "$tmp/r4"

# ---- damaged vetted.json ----------------------------------------------------------
head -c 3000 "$weights/vetted.json" >"$tmp/w/vetted.json"
expect 1 "not a morphosim vetted.json" cap --weights "$tmp/w" --out "$tmp/r5"

# --help ends with a newline (it must not run into the prompt)
[[ $("$optimizer" --help | tail -c 1 | od -An -c | tr -d ' ') == '\n' ]] || fail "--help does not end with a newline"

summary
