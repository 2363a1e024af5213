#!/usr/bin/env bash
# sampler_run.sh SAMPLER TSV_COMPARE DATASET_CHECK - `sampler run` and
# `sampler export` on small runs: same bytes with 1 and 2 threads and with
# other chunk sizes; a run killed midway and resumed gives the same bytes;
# no overwrite without --force; stored outputs equal `sampler eval` on the
# stored inputs; inputs in bounds and uniform; h5dump reads the file;
# damaged and foreign files are refused.
set -euo pipefail
sampler=$1 compare=$2 check=$3
shared=${MSK_SHARED:-../shared}
model=$shared/models/Hamner_modified.osim
tmp=$(mktemp -d "${TMPDIR:-/tmp}/sampler_run.XXXXXX")
trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }

cat >"$tmp/plan.txt" <<'PLAN'
# small test plan
samples 1 300
samples 2 600
samples 3 900
PLAN
muscles=vas_med_l,soleus_r,glut_med1_l,ercspn_r
run() { "$sampler" run --model "$model" --plan "$tmp/plan.txt" --models 12 --seed "${seed:-7}" --muscles $muscles "$@"; }

# ---- same bytes whatever the thread count or chunking -------------------
run --threads 1 --out "$tmp/a.h5" 2>/dev/null
run --threads 2 --out "$tmp/b.h5" 2>/dev/null
cmp "$tmp/a.h5" "$tmp/b.h5" || fail "1 and 2 threads differ"
MSK_SAMPLER_CHUNK_MODELS=5 run --threads 2 --out "$tmp/c.h5" 2>/dev/null
cmp "$tmp/a.h5" "$tmp/c.h5" || fail "chunking changes the bytes"
seed=8 run --threads 2 --out "$tmp/other_seed.h5" 2>/dev/null
cmp -s "$tmp/a.h5" "$tmp/other_seed.h5" && fail "another seed gives the same file"

# ---- identity by content: the model's path string is not recorded ---------
# The same model file reached by other path strings (a copy in another
# folder, a relative path with ..) gives the same bytes; the file records
# its name and SHA-256 only.
mkdir -p "$tmp/elsewhere/deeper"
cp "$model" "$tmp/elsewhere/deeper/"
"$sampler" run --model "$tmp/elsewhere/deeper/../deeper/$(basename "$model")" --plan "$tmp/plan.txt" --models 12 \
    --seed 7 --muscles $muscles --out "$tmp/elsewhere/a.h5" 2>/dev/null
cmp "$tmp/a.h5" "$tmp/elsewhere/a.h5" || fail "another path string to the same model changes the bytes"
[[ $(sha256sum <"$tmp/a.h5") == $(sha256sum <"$tmp/elsewhere/a.h5") ]] || fail "another path, another SHA-256"
h5dump -a model_file "$tmp/a.h5" | grep -q "\"$(basename "$model")\"" || fail "model_file is not the file name"

# ---- killed midway, then resumed ------------------------------------------
set +e
MSK_SAMPLER_KILL_AFTER=1 MSK_SAMPLER_CHUNK_MODELS=5 run --out "$tmp/k.h5" 2>/dev/null
status=$?
set -e
[[ $status -ne 0 ]] || fail "the kill hook did not stop the run"
[[ ! -e "$tmp/k.h5" ]] || fail "a killed run left a final file"
[[ -d "$tmp/k.h5.parts" ]] || fail "a killed run left no parts"
if run --out "$tmp/k.h5" 2>"$tmp/err"; then fail "parts of a killed run were overwritten silently"; fi
grep -q -- "--resume" "$tmp/err" || fail "no hint to --resume: $(cat "$tmp/err")"
if seed=9 run --resume --out "$tmp/k.h5" 2>"$tmp/err"; then fail "resumed with another seed"; fi
MSK_SAMPLER_CHUNK_MODELS=5 run --resume --out "$tmp/k.h5" 2>/dev/null
cmp "$tmp/a.h5" "$tmp/k.h5" || fail "resumed run differs from an uninterrupted one"
[[ ! -e "$tmp/k.h5.parts" ]] || fail "parts left after a complete run"

# ---- no overwrite without --force ----------------------------------------
if run --out "$tmp/a.h5" 2>"$tmp/err"; then fail "overwrote without --force"; fi
grep -q -- "--force" "$tmp/err" || fail "no hint to --force: $(cat "$tmp/err")"
run --force --out "$tmp/a.h5" 2>/dev/null
cmp "$tmp/a.h5" "$tmp/b.h5" || fail "--force run differs"

# ---- stored outputs equal sampler eval on the stored inputs --------------
for m in ${muscles//,/ }; do
    "$sampler" export --data "$tmp/a.h5" --muscle "$m" >"$tmp/$m.tsv"
    nin=$(head -1 "$tmp/$m.tsv" | tr '\t' '\n' | grep -vc "^$m\.")
    cut -f "1-$nin" "$tmp/$m.tsv" >"$tmp/$m.in.tsv"
    cut -f "$((nin + 1))-" "$tmp/$m.tsv" >"$tmp/$m.out.tsv"
    rows=$(($(wc -l <"$tmp/$m.tsv") - 1))
    [[ $rows -gt 0 ]] || fail "$m: no rows exported"
    "$sampler" eval --model "$model" --input "$tmp/$m.in.tsv" --muscles "$m" >"$tmp/$m.eval.tsv"
    # Equal up to rounding: eval leaves the bodies off the muscle's path
    # unscaled, which moves its path in ground by a few 1e-16 m.
    "$compare" "$tmp/$m.eval.tsv" "$tmp/$m.out.tsv" 1e-14
done

# ---- bounds and uniformity (more models for the factor statistics) -------
cat >"$tmp/plan2.txt" <<'PLAN'
samples 1 4000
samples 3 4000
PLAN
"$sampler" run --model "$model" --plan "$tmp/plan2.txt" --models 400 --muscles vas_med_l,glut_med1_l \
    --out "$tmp/u.h5" 2>/dev/null
"$check" "$tmp/u.h5"

# ---- h5dump reads the file -------------------------------------------------
# (hdf5-tools, installed by scripts/setup.sh: a missing h5dump fails the test)
h5dump -H "$tmp/a.h5" >/dev/null || fail "h5dump -H (is hdf5-tools installed?)"
h5dump -d /muscles/vas_med_l/outputs "$tmp/a.h5" >/dev/null || fail "h5dump -d"

# ---- damaged and foreign files ---------------------------------------------
head -c $(($(stat -c %s "$tmp/a.h5") / 2)) "$tmp/a.h5" >"$tmp/half.h5"
echo "not hdf5" >"$tmp/text.h5"
cp "$tmp/a.h5" "$tmp/flip.h5"   # metadata overwritten: checksums fail
head -c 200 /dev/zero | tr '\0' '\377' | dd of="$tmp/flip.h5" bs=1 seek=800 conv=notrunc status=none
for bad in half text flip; do
    if "$sampler" export --data "$tmp/$bad.h5" --muscle vas_med_l >/dev/null 2>"$tmp/err"; then
        fail "$bad.h5 accepted"
    fi
    [[ $(wc -l <"$tmp/err") -eq 1 ]] && grep -q "$bad.h5" "$tmp/err" || fail "$bad.h5: message: $(cat "$tmp/err")"
done
if "$sampler" export --data "$tmp/a.h5" --muscle nope >/dev/null 2>"$tmp/err"; then fail "unknown muscle exported"; fi
echo "sampler_run: ok"
