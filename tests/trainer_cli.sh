#!/usr/bin/env bash
# trainer_cli.sh TRAINER SAMPLER TSV_COMPARE WEIGHTS_EQUAL - `trainer run` and `trainer
# eval` on a tiny dataset (20 models, vas_med_l and soleus_l, 30 epochs):
# usage errors exit 2; the networks are the same with 1 and 2 threads and
# whether a muscle is trained alone or with others; a sanity bound on the
# validation error; eval follows the sampler eval format and is close to the
# samples; --resume skips up-to-date networks and retrains missing or
# outdated ones; no overwrite without --resume/--force; damaged weights are
# refused with one line naming the file.
set -uo pipefail
trainer=$1 sampler=$2 compare=$3 weights_equal=$4
shared=${MSK_SHARED:-../shared}
model=$shared/models/Hamner_modified.osim
tmp=$(mktemp -d "${TMPDIR:-/tmp}/trainer_cli.XXXXXX")
trap 'rm -rf "$tmp"' EXIT
source "$(dirname "$0")/expect.sh"

# same_network A B: the same network and metadata, bit for bit, up to the
# training time (tests/weights_equal.c).
same_network() { "$weights_equal" "$1" "$2" >/dev/null; }

# ---- usage -----------------------------------------------------------------
expect 2 usage "$trainer"
expect 0 "" "$trainer" --version
grep -q '^trainer (morphosim) 0\.1\.0' "$tmp/out" || fail "--version: $(cat "$tmp/out")"
expect 0 "" "$trainer" --help
grep -q "missing coordinate takes the model's default" "$tmp/out" || fail "--help does not say what a missing coordinate is"
expect 2 "unknown command" "$trainer" bogus
expect 2 "missing option --data" "$trainer" run --out "$tmp/w"
expect 2 "missing option --out" "$trainer" run --data x.h5
expect 2 "missing option --input" "$trainer" eval --weights "$tmp/w"
expect 2 "unexpected argument --data" "$trainer" eval --weights "$tmp/w" --input x --data y
expect 2 "takes no value: --resume" "$trainer" run --data x --out y --resume=1
expect 2 "--epochs: '0' is not a whole number" "$trainer" run --data x --out y --epochs 0
expect 2 "--batch: '6.5' is not a whole number" "$trainer" run --data x --out y --batch 6.5
expect 2 "--hidden: '8,x'" "$trainer" run --data x --out y --hidden 8,x
expect 2 "--hidden: '0,8'" "$trainer" run --data x --out y --hidden 0,8
expect 2 "--lr: '-1' is not a positive number" "$trainer" run --data x --out y --lr -1
expect 2 "--moment-weight: 'nan'" "$trainer" run --data x --out y --moment-weight nan
expect 1 "/nonexistent.h5" "$trainer" run --data /nonexistent.h5 --out "$tmp/w"

# ---- a tiny dataset ---------------------------------------------------------
printf 'samples 1 2000\nsamples 2 2000\n' >"$tmp/plan.txt"
if ! "$sampler" run --model "$model" --plan "$tmp/plan.txt" --models 20 --muscles vas_med_l,soleus_l \
    --out "$tmp/d.h5" 2>"$tmp/err"; then
    fail "sampler run: $(cat "$tmp/err")"
    summary
    exit 1
fi
muscles="vas_med_l soleus_l"
train() { "$trainer" run --data "$tmp/d.h5" --epochs "${epochs:-30}" "$@"; }

# ---- same networks with 1 and 2 threads, alone or together ----------------
expect 0 "" train --threads 1 --out "$tmp/w1"
expect 0 "" train --threads 2 --out "$tmp/w2/"
expect 0 "" train --threads 2 --out "$tmp/alone" --muscles vas_med_l
for m in $muscles; do
    [[ -f "$tmp/w1/$m.h5" ]] || fail "no $tmp/w1/$m.h5"
    same_network "$tmp/w1/$m.h5" "$tmp/w2/$m.h5" || fail "$m: 1 and 2 threads give different networks"
done
same_network "$tmp/w1/vas_med_l.h5" "$tmp/alone/vas_med_l.h5" ||
    fail "vas_med_l trained alone differs from vas_med_l trained with soleus_l"
[[ ! -e "$tmp/alone/soleus_l.h5" ]] || fail "--muscles vas_med_l also trained soleus_l"
ls "$tmp/w1" | grep -q '\.tmp$' && fail "temporary files left in $tmp/w1"
passes=$((passes + 1))

# ---- summary files ----------------------------------------------------------
tsv=$tmp/w1/training.tsv
head -1 "$tsv" | grep -q $'^muscle\tnin\thidden\tncoord\tval_rmse_length_mm\tval_max_length_mm\tval_rmse_moment_mm\tbest_epoch\tseconds$' ||
    fail "training.tsv header: $(head -1 "$tsv")"
grep -Eq $'^vas_med_l\t7\t8,8\t1\t' "$tsv" || fail "training.tsv vas_med_l row: $(grep vas_med_l "$tsv")"
grep -Eq $'^soleus_l\t11\t12,12\t2\t[^\t]+\t[^\t]+\t[^\t,]+,[^\t,]+\t' "$tsv" ||
    fail "training.tsv soleus_l row: $(grep soleus_l "$tsv")"
# A sanity bound only: 30 epochs on 1,800 samples; the real numbers come
# from the full run.
awk -F'\t' '$1 == "vas_med_l" { found = 1; if (!($5 < 5)) exit 1 } END { exit !found }' "$tsv" ||
    fail "vas_med_l validation RMSE not below 5 mm: $(grep vas_med_l "$tsv")"
if true; then  # /usr/bin/python3 is installed by scripts/setup.sh: missing, the test fails
    /usr/bin/python3 - "$tmp/w1/training.json" <<'PY' || fail "training.json"
import json, sys
s = json.load(open(sys.argv[1]))
assert s["settings"]["epochs"] == 30 and s["settings"]["hidden"] == "auto", s["settings"]
m = {x["muscle"]: x for x in s["muscles"]}
assert sorted(m) == ["soleus_l", "vas_med_l"], list(m)
assert m["soleus_l"]["hidden"] == [12, 12] and len(m["soleus_l"]["val_rmse_moment_mm"]) == 2
assert m["vas_med_l"]["val_rmse_length_mm"] < 5 and m["vas_med_l"]["status"] == "trained"
PY
fi
passes=$((passes + 1))

# ---- eval: against the samples, format of sampler eval ---------------------
for m in $muscles; do
    "$sampler" export --data "$tmp/d.h5" --muscle "$m" >"$tmp/$m.tsv"
    nin=$(head -1 "$tmp/$m.tsv" | tr '\t' '\n' | grep -vc "^$m\.")
    cut -f "1-$nin" "$tmp/$m.tsv" >"$tmp/$m.in.tsv"
    cut -f "$((nin + 1))-" "$tmp/$m.tsv" >"$tmp/$m.out.tsv"
    expect 0 "" "$trainer" eval --weights "$tmp/w1" --input "$tmp/$m.in.tsv" --muscles "$m"
    cp "$tmp/out" "$tmp/$m.eval.tsv"
    # Header and row count exactly as exported; values within a loose
    # bound (30 epochs only).
    "$compare" "$tmp/$m.eval.tsv" "$tmp/$m.out.tsv" 0.05 >"$tmp/cmp" || fail "$m: $(cat "$tmp/cmp")"
    # Exactly the network of the file: the weights/README.md formula in numpy
    # on the same rows (1e-10 m; a moment arm 3% off is 1e-5 m off), and
    # the RMSE against the samples no worse than the network's own recorded
    # errors allow (1.5 x, on training and held-out rows together).
    /usr/bin/python3 - "$tmp/w1/$m.h5" "$tmp/$m.in.tsv" "$tmp/$m.eval.tsv" "$tmp/$m.out.tsv" <<'PY' >"$tmp/cmp" ||
import sys
import h5py
import numpy as np
path, inp, ev, ref = sys.argv[1:]
with h5py.File(path, "r") as f:
    n = {k: np.asarray(f[k][()], dtype=float) for k in ("in_mean", "in_scale", "out_mean", "out_scale", "w1", "b1", "w2", "b2", "w3", "b3")}
    names = [s.decode() for s in f["input_names"][()]]
    ncoord = int(f.attrs["ncoord"])
    rmse = max(float(f.attrs["val_rmse_length"]), float(f.attrs["train_rmse_length"]))
    rmse_r = np.maximum(f.attrs["val_rmse_moment"], f.attrs["train_rmse_moment"])
def table(p):
    rows = [l.split("\t") for l in open(p).read().splitlines()]
    return rows[0], np.array(rows[1:], dtype=float)
hi, xi = table(inp)
he, xe = table(ev)
hr, xr = table(ref)
assert he == hr, (he, hr)
x = xi[:, [hi.index(c) for c in names]]
z = (x - n["in_mean"]) / n["in_scale"]
h1 = np.tanh(z @ n["w1"].T + n["b1"])
h2 = np.tanh(h1 @ n["w2"].T + n["b2"])
w3 = np.ravel(n["w3"])
length = n["out_mean"] + n["out_scale"] * (h2 @ w3 + n["b3"])
dz = (((1 - h2 ** 2) * w3) @ n["w2"] * (1 - h1 ** 2)) @ n["w1"]
R = -(n["out_scale"] * dz / n["in_scale"])[:, len(names) - ncoord:]
want = np.column_stack([length, R])
worst = np.max(np.abs(want - xe))
print(f"max |trainer eval - numpy| {worst:.3g} m")
assert worst < 1e-10, worst
err = xe - xr
got = np.sqrt(np.mean(err ** 2, axis=0))
limit = 1.5 * np.concatenate([[rmse], rmse_r])
print("RMSE vs samples", got, "limit", limit)
assert np.all(got <= limit), (got, limit)
PY
        fail "$m: trainer eval is not its network: $(tail -3 "$tmp/cmp")"
    # The same header as sampler eval prints for the muscle.
    head -2 "$tmp/$m.in.tsv" >"$tmp/row.tsv"
    "$sampler" eval --model "$model" --input "$tmp/row.tsv" --muscles "$m" >"$tmp/ref.tsv" &&
        [[ $(head -1 "$tmp/ref.tsv") == "$(head -1 "$tmp/$m.eval.tsv")" ]] ||
        fail "$m: header differs from sampler eval: $(head -1 "$tmp/$m.eval.tsv")"
done
# Without --muscles: every network, in the order of training.tsv.
expect 0 "" "$trainer" eval --weights "$tmp/w1" --input "$tmp/vas_med_l.in.tsv"
want=$(cut -f1 "$tsv" | tail -n +2 | sed 's/$/.length/' | tr '\n' ' ')
got=$(head -1 "$tmp/out" | tr '\t' '\n' | grep '\.length$' | tr '\n' ' ')
[[ $got == "$want" ]] || fail "eval of all networks: lengths '$got', expected '$want'"
col=$(head -1 "$tmp/out" | tr '\t' '\n' | grep -n '^vas_med_l\.length$' | cut -d: -f1)
cut -f "$col-$((col + 1))" "$tmp/out" | cmp -s - "$tmp/vas_med_l.eval.tsv" ||
    fail "eval of all networks: vas_med_l columns differ from --muscles vas_med_l"
# A missing coordinate takes its default (0 for Hamner_modified), a missing factor 1;
# other columns are errors.
printf 'scale.femur_l.x\n1.1\n' >"$tmp/a.tsv"
printf 'scale.femur_l.x\tknee_angle_l\tscale.tibia_l.y\tscale.humerus_r.z\n1.1\t0\t1\t0.9\n' >"$tmp/b.tsv"
ev() { "$trainer" eval --weights "$tmp/w1" --muscles vas_med_l "$@"; }
ev --input "$tmp/a.tsv" >"$tmp/a.out" 2>&1 && ev --input "$tmp/b.tsv" >"$tmp/b.out" 2>&1 &&
    cmp -s "$tmp/a.out" "$tmp/b.out" || fail "eval: defaults differ from explicit values"
printf 'knee_angle_l\thip_flexion_l\n0\t0\n' >"$tmp/c.tsv"
expect 1 "c\.tsv: unknown column 'hip_flexion_l'" ev --input "$tmp/c.tsv"
printf 'knee_angle_l\tscale.femur_l\n0\t1\n' >"$tmp/c.tsv"
expect 1 "c\.tsv: column 'scale\.femur_l'" ev --input "$tmp/c.tsv"
printf 'knee_angle_l\tscale.femur_l.x\n0\t-1\n' >"$tmp/c.tsv"
expect 1 "c\.tsv:2: column 'scale\.femur_l\.x': scale factor must be positive" ev --input "$tmp/c.tsv"
printf 'knee_angle_l\n0x\n' >"$tmp/c.tsv"
expect 1 "c\.tsv:2" ev --input "$tmp/c.tsv"
expect 1 "nope\.h5" "$trainer" eval --weights "$tmp/w1" --input "$tmp/a.tsv" --muscles vas_med_l,nope
expect 1 "listed twice" "$trainer" eval --weights "$tmp/w1" --input "$tmp/a.tsv" --muscles vas_med_l,vas_med_l
# The training domain (scale factors U(0.8, 1.2), knee_angle_l in [-120, 10]
# deg): rows outside are evaluated but counted with the worst input; --strict
# makes that an error.
printf 'scale.femur_l.x\tknee_angle_l\n1.1\t-1\n3.0\t-1\n1.0\t0.5\n' >"$tmp/dom.tsv"
expect 0 "" ev --input "$tmp/dom.tsv"
[[ $(wc -l <"$tmp/out") == 4 ]] || fail "eval outside the domain: $(wc -l <"$tmp/out") lines, expected 4"
grep -Eq "dom\.tsv: 2 of 3 rows lie outside the networks' training domain; worst: line 3, muscle vas_med_l: scale\.femur_l\.x = 3 outside its domain \[0\.8, 1\.2\]" \
    "$tmp/err" || fail "eval outside the domain: warning: $(cat "$tmp/err")"
cp "$tmp/out" "$tmp/dom.out"
expect 1 "dom\.tsv: 2 of 3 rows lie outside.*scale\.femur_l\.x = 3 outside its domain \[0\.8, 1\.2\] \(--strict\)" \
    ev --input "$tmp/dom.tsv" --strict
expect 0 "" ev --input "$tmp/a.tsv" --strict
[[ ! -s $tmp/err ]] || fail "eval inside the domain warned: $(cat "$tmp/err")"
# A model whose defaults are not 0 (leg6dof9musc: knee_angle_r -0.647 rad):
# a coordinate left out of the input takes the default recorded with the
# network, not 0.
leg=$shared/models/opensim-models/leg6dof9musc.osim
"$sampler" run --model "$leg" --plan "$tmp/plan.txt" --models 10 --muscles vas_int_r --out "$tmp/leg.h5" 2>/dev/null ||
    fail "sampler run on leg6dof9musc"
expect 0 "" "$trainer" run --data "$tmp/leg.h5" --out "$tmp/legw" --epochs 3
knee=$(awk '/<Coordinate name="knee_angle_r"/ { on = 1 } on && /<default_value>/ { gsub(/.*<default_value>|<\/default_value>.*/, ""); print; exit }' "$leg")
printf 'scale.femur_r.x\n1\n' >"$tmp/leg_missing.tsv"
printf 'scale.femur_r.x\tknee_angle_r\n1\t%s\n' "$knee" >"$tmp/leg_given.tsv"
printf 'scale.femur_r.x\tknee_angle_r\n1\t0\n' >"$tmp/leg_zero.tsv"
for c in missing given zero; do
    "$trainer" eval --weights "$tmp/legw" --input "$tmp/leg_$c.tsv" >"$tmp/leg_$c.out" 2>/dev/null || fail "eval leg_$c"
done
cmp -s "$tmp/leg_missing.out" "$tmp/leg_given.out" || fail "a missing knee_angle_r is not its default $knee"
cmp -s "$tmp/leg_missing.out" "$tmp/leg_zero.out" && fail "a missing knee_angle_r is 0, not its default $knee"
mkdir "$tmp/empty"
expect 1 "empty: no networks" "$trainer" eval --weights "$tmp/empty" --input "$tmp/a.tsv"

# ---- --resume, --force, existing weights --------------------------------------
cp -r "$tmp/w1" "$tmp/keep"
expect 1 "soleus_l\.h5 exists: use --resume .* or --force" train --out "$tmp/w1"
expect 0 "" train --out "$tmp/w1" --resume
for m in $muscles; do
    grep -q "$m: skipped" "$tmp/err" || fail "--resume: no 'skipped' for $m: $(cat "$tmp/err")"
    cmp -s "$tmp/w1/$m.h5" "$tmp/keep/$m.h5" || fail "--resume changed $m.h5"
done
# A killed run: a missing network is trained, the others are kept.
rm "$tmp/w1/soleus_l.h5"
expect 0 "" train --out "$tmp/w1" --resume --threads 2
grep -q "vas_med_l: skipped" "$tmp/err" || fail "--resume after a loss: vas_med_l not skipped"
grep -q "soleus_l: 11-12-12-1 trained" "$tmp/err" || fail "--resume after a loss: soleus_l not trained: $(cat "$tmp/err")"
cmp -s "$tmp/w1/vas_med_l.h5" "$tmp/keep/vas_med_l.h5" || fail "--resume changed vas_med_l.h5"
same_network "$tmp/w1/soleus_l.h5" "$tmp/keep/soleus_l.h5" || fail "resumed soleus_l differs"
# Other settings: retrained.
epochs=31 expect 0 "" train --out "$tmp/w1" --resume --muscles vas_med_l
grep -q "vas_med_l: retraining: 30 epochs, not 31" "$tmp/err" || fail "--resume --epochs 31: $(cat "$tmp/err")"
expect 0 "" train --out "$tmp/w1" --force --muscles vas_med_l
same_network "$tmp/w1/vas_med_l.h5" "$tmp/keep/vas_med_l.h5" || fail "--force gave another vas_med_l"
# The summary of a --muscles run keeps the other networks of the dataset.
[[ $(cut -f1 "$tsv" | tr '\n' ' ') == "muscle vas_med_l soleus_l " ]] ||
    fail "training.tsv after --muscles vas_med_l: $(cut -f1 "$tsv" | tr '\n' ' ')"
grep -q '"muscle": "soleus_l", "status": "kept"' "$tmp/w1/training.json" || fail "training.json: soleus_l not kept"
# The same samples in another dataset file (sampled from a copy of the model
# under another name, so the file's bytes differ): networks kept, only
# their records rewritten to name the new dataset and model.
mkdir "$tmp/copy"
cp "$model" "$tmp/copy/renamed.osim"
"$sampler" run --model "$tmp/copy/renamed.osim" --plan "$tmp/plan.txt" --models 20 --muscles vas_med_l,soleus_l \
    --out "$tmp/copy/other.h5" 2>/dev/null || fail "sampler run on the renamed model"
cmp -s "$tmp/d.h5" "$tmp/copy/other.h5" && fail "the renamed model's dataset has the same bytes"
cp -r "$tmp/w1" "$tmp/before_copy"
expect 0 "" "$trainer" run --data "$tmp/copy/other.h5" --epochs 30 --out "$tmp/w1" --resume
for m in $muscles; do
    grep -q "$m: network kept, its records now name other.h5" "$tmp/err" || fail "$m: not re-recorded: $(cat "$tmp/err")"
    "$weights_equal" "$tmp/w1/$m.h5" "$tmp/before_copy/$m.h5" --network-only >"$tmp/cmp" ||
        fail "$m: the network changed when re-recorded: $(cat "$tmp/cmp")"
    "$weights_equal" "$tmp/w1/$m.h5" "$tmp/before_copy/$m.h5" >/dev/null && fail "$m: records not rewritten"
    h5dump -a model_file "$tmp/w1/$m.h5" | grep -q '"renamed.osim"' || fail "$m: model_file not renamed.osim"
    h5dump -a dataset_file "$tmp/w1/$m.h5" | grep -q '"other.h5"' || fail "$m: dataset_file not other.h5"
done
expect 0 "" "$trainer" run --data "$tmp/d.h5" --epochs 30 --out "$tmp/w1" --resume
for m in $muscles; do cmp -s "$tmp/w1/$m.h5" "$tmp/before_copy/$m.h5" || fail "$m: back on d.h5, other bytes"; done
expect 1 "--muscles: no muscle 'nope'" train --out "$tmp/w1" --force --muscles vas_med_l,nope

# ---- damaged weights --------------------------------------------------------
cp -r "$tmp/keep" "$tmp/bad"
head -c 3000 "$tmp/keep/soleus_l.h5" >"$tmp/bad/soleus_l.h5"
expect 1 "bad/soleus_l\.h5" "$trainer" eval --weights "$tmp/bad" --input "$tmp/a.tsv"
expect 1 "bad/soleus_l\.h5" "$trainer" eval --weights "$tmp/bad" --input "$tmp/a.tsv" --muscles soleus_l
echo "not hdf5" >"$tmp/bad/soleus_l.h5"
expect 1 "bad/soleus_l\.h5" "$trainer" eval --weights "$tmp/bad" --input "$tmp/a.tsv"
# --resume retrains a damaged network instead of keeping it.
expect 0 "" train --out "$tmp/bad" --resume
grep -q "soleus_l: retraining: .*soleus_l\.h5" "$tmp/err" || fail "--resume on a damaged file: $(cat "$tmp/err")"
same_network "$tmp/bad/soleus_l.h5" "$tmp/keep/soleus_l.h5" || fail "retrained soleus_l differs"

summary
