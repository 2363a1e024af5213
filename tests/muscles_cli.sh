#!/usr/bin/env bash
# muscles_cli.sh OPTIMIZER TRAINER WEIGHTS - `optimizer muscles` on random
# rows (every coordinate, speed, factor and muscle input) against an
# independent numpy evaluation (tests/muscles_numpy.py: parameters parsed from
# the .osim, the networks' geometry from `trainer eval`, every formula of
# spec 3.3, 4 and 5 written out again) to 1e-9, both gaits; the Jacobian
# file's form; bad input gives one line naming file, line and column.
set -uo pipefail
optimizer=$1 trainer=$2 weights=$3
here=$(cd "$(dirname "$0")" && pwd)
source "$here/expect.sh"
shared=${MSK_SHARED:-../shared}
model=$shared/models/Hamner_modified.osim
python=/usr/bin/python3
tmp=$(mktemp -d "${TMPDIR:-/tmp}/muscles_cli.XXXXXX")
trap 'rm -rf "$tmp"' EXIT
mus() { "$optimizer" muscles --model "$model" --weights "$weights" "$@"; }

# ---- random rows and the geometry tables for trainer eval ----------------------
"$python" - "$model" "$tmp" <<'PY' || fail "could not write the inputs"
import sys, random, xml.etree.ElementTree as ET
model, tmp = sys.argv[1:3]
root = ET.parse(model).getroot()
coords = [c.get("name") for c in root.find(".//CoordinateSet/objects")] if root.find(".//CoordinateSet/objects") is not None else []
if not coords:
    coords = [c.get("name") for c in root.iter("Coordinate")]
bodies = [b.get("name") for b in root.find(".//BodySet/objects")]
muscles = [m.get("name") for m in root.find(".//ForceSet/objects") if m.tag.endswith("Muscle")]
# trainer eval takes only the networks' coordinates (no muscle crosses these)
spanned = [c for c in coords if not c.startswith(("pelvis_", "arm_", "elbow_"))]
rng = random.Random(7)
rows, geom, zero = [], [], []
for n in range(3):
    q = {c: rng.uniform(-0.15, 0.15) for c in coords}
    q["mtp_angle_r"], q["mtp_angle_l"] = rng.uniform(0, 0.5), rng.uniform(0, 0.5)
    q["pelvis_ty"] = 0.9
    q["knee_angle_r"] = q["knee_angle_l"] = rng.uniform(-0.8, -0.1)
    s = {"scale.%s.%s" % (b, a): rng.uniform(0.9, 1.1) for b in bodies for a in "xyz"}
    r = dict(q)
    r.update({c + ".speed": rng.uniform(-4, 4) for c in coords})
    r.update(s)
    for m in muscles:
        r[m + ".activation"] = rng.uniform(0.05, 1)
        r[m + ".tendon_force"] = rng.uniform(0.05, 1.2)
        r[m + ".tendon_force_rate"] = rng.uniform(-10, 10)
        r[m + ".volume_factor"] = rng.uniform(1, 1.2)
    rows.append(r)
    g = {c: q[c] for c in spanned}; g.update(s); geom.append(g)
    z = {c: 0.0 for c in spanned}; z.update(s); zero.append(z)
def write(path, rs):
    keys = list(rs[0])
    with open(path, "w") as f:
        f.write("\t".join(keys) + "\n")
        for r in rs:
            f.write("\t".join(repr(r[k]) for k in keys) + "\n")
write(tmp + "/in.tsv", rows)
write(tmp + "/geom.tsv", geom)
write(tmp + "/zero.tsv", zero)
write(tmp + "/generic.tsv", [{c: 0.0 for c in spanned}])
PY
for f in geom zero generic; do
    "$trainer" eval --weights "$weights" --input "$tmp/$f.tsv" >"$tmp/$f.out.tsv" 2>"$tmp/err" ||
        fail "trainer eval $f: $(head -c 300 "$tmp/err")"
done
for gait in sprint running; do
    if mus --input "$tmp/in.tsv" --gait "$gait" >"$tmp/out.$gait.tsv" 2>"$tmp/err"; then
        if "$python" "$here/muscles_numpy.py" "$model" "$shared" "$tmp/in.tsv" "$tmp/out.$gait.tsv" \
            "$tmp/geom.out.tsv" "$tmp/zero.out.tsv" "$tmp/generic.out.tsv" "$gait" >"$tmp/np" 2>&1; then
            passes=$((passes + 1))
            echo "$gait against numpy:"; cat "$tmp/np"
        else
            fail "$gait against numpy: $(cat "$tmp/np")"
        fi
    else
        fail "optimizer muscles --gait $gait: $(head -c 300 "$tmp/err")"
    fi
done

# ---- Jacobian file ------------------------------------------------------------------
head -2 "$tmp/in.tsv" >"$tmp/one.tsv"
expect 0 "" mus --input "$tmp/one.tsv" --jacobian "$tmp/J.tsv"
[[ $(head -1 "$tmp/J.tsv") == $'row\toutput\tinput\tvalue' ]] || fail "J.tsv header: $(head -1 "$tmp/J.tsv")"
# d tendon_force / d tendon_force (normalised) = F_iso' = tendon_force / fT
awk -F'\t' -v m=soleus_r 'NR == 1 {for (i = 1; i <= NF; i++) h[$i] = i} NR == 2 {print $h[m ".tendon_force"]}' \
    "$tmp/out" >"$tmp/F"
entry=$(awk -F'\t' '$2 == "soleus_r.tendon_force" && $3 == "soleus_r.tendon_force" {print $4}' "$tmp/J.tsv")
ft=$(awk -F'\t' 'NR == 1 {for (i = 1; i <= NF; i++) h[$i] = i} NR == 2 {print $h["soleus_r.tendon_force"]}' "$tmp/one.tsv")
awk -v F="$(cat "$tmp/F")" -v e="$entry" -v ft="$ft" 'BEGIN {d = F / ft - e; exit !(d < 1e-6 && d > -1e-6)}' ||
    fail "d soleus_r.tendon_force / d soleus_r.tendon_force = '$entry', F_T / fT = $(cat "$tmp/F") / $ft"
grep -q $'\tscale.femur_r.y\t' "$tmp/J.tsv" || fail "J.tsv has no scale.femur_r.y column"

# ---- bad input ------------------------------------------------------------------------
printf 'soleus_x.activation\n0.5\n' >"$tmp/unknown.tsv"
expect 1 "unknown.tsv:1: unknown column 'soleus_x.activation'" mus --input "$tmp/unknown.tsv"
printf 'soleus_r.activation\tsoleus_r.tendon_force\n0.5\tinf\n' >"$tmp/inf.tsv"
expect 1 "inf.tsv:2: column 'soleus_r.tendon_force'" mus --input "$tmp/inf.tsv"
printf 'soleus_r.activation\n1.5\n' >"$tmp/act.tsv"
expect 1 "act.tsv:2: column 'soleus_r.activation': 1.5: an activation must be in \\[0, 1\\]" mus --input "$tmp/act.tsv"
printf 'soleus_r.tendon_force\n-0.3\n' >"$tmp/ft.tsv"
expect 1 "ft.tsv:2: column 'soleus_r.tendon_force': -0.3: a normalised tendon force must exceed -0.25" \
    mus --input "$tmp/ft.tsv"
printf 'scale.femur_r.x\n1.5\n' >"$tmp/domain.tsv"
expect 1 "domain.tsv:2: muscle .*scale.femur_r.x = 1.5 outside its domain" mus --input "$tmp/domain.tsv"
expect 0 "" mus --input "$tmp/domain.tsv" --allow-extrapolation
grep -q "outside their training domain" "$tmp/err" || fail "--allow-extrapolation does not count the evaluations"
expect 1 "unknown gait 'walk'" mus --input "$tmp/one.tsv" --gait walk
expect 2 "" "$optimizer" muscles --model "$model" --input "$tmp/one.tsv"
summary
