#!/usr/bin/env bash
# validator_cli.sh SAMPLER TRAINER VALIDATOR PERTURB - the validator's static
# audit on small networks: a network with a deliberately perturbed layer
# fails and is left out of vetted.json; truncated or foreign weight files
# give a clear error; the same seed gives the same summary.
set -uo pipefail
sampler=$1 trainer=$2 validator=$3 perturb=$4
here=$(cd "$(dirname "$0")" && pwd)
source "$here/expect.sh"
shared=${MSK_SHARED:-../shared}
model=$shared/models/Hamner_modified.osim
tmp=$(mktemp -d "${TMPDIR:-/tmp}/validator_cli.XXXXXX")
trap 'rm -rf "$tmp"' EXIT

printf 'samples 1 4000\nsamples 2 4000\n' >"$tmp/plan.txt"
"$sampler" run --model "$model" --plan "$tmp/plan.txt" --models 40 --muscles vas_med_l,soleus_l \
    --out "$tmp/d.h5" 2>/dev/null || { echo "FAIL: sampler run"; exit 1; }
"$trainer" run --data "$tmp/d.h5" --out "$tmp/w" --epochs 150 2>/dev/null || { echo "FAIL: trainer run"; exit 1; }
v() { "$validator" run --model "$model" --test-models 10 --poses 30 --thresholds length=10,moment=20 "$@"; }

# ---- good networks pass ----------------------------------------------------
# 90 of the 92 muscles have no network: a non-zero exit naming the failures
if v --weights "$tmp/w" --out "$tmp/r" 2>"$tmp/err"; then fail "partial weights accepted"; fi
grep -q "some muscles failed" "$tmp/err" || fail "no failure message: $(tail -1 "$tmp/err")"
grep -q "FAILED glut_med1_r: no network" "$tmp/err" || fail "a muscle without a network is not named on stderr"
grep -q '"muscle": "vas_med_l"' "$tmp/w/vetted.json" || fail "vas_med_l not vetted"
grep -q '"muscle": "soleus_l"' "$tmp/w/vetted.json" || fail "soleus_l not vetted"
grep -q 'glut_med1_r.*no network' "$tmp/w/vetted.json" || fail "a muscle without a network is not named"
expect 0 "" v --weights "$tmp/w" --out "$tmp/r" --allow-partial
for f in summary.json audit.tsv index.html; do [[ -s $tmp/r/$f ]] || fail "no $f"; done

# ---- the same seed gives the same summary, another seed another ----------
cp "$tmp/r/summary.json" "$tmp/s1.json"
expect 0 "" v --weights "$tmp/w" --out "$tmp/r" --allow-partial --threads 1
cmp -s "$tmp/s1.json" "$tmp/r/summary.json" || fail "same seed, different summary"
expect 0 "" v --weights "$tmp/w" --out "$tmp/r" --allow-partial --seed 9
cmp -s "$tmp/s1.json" "$tmp/r/summary.json" && fail "another seed gives the same summary"

# ---- the default thresholds: 2 mm (l_mt) and 3 mm (moment arms) -----------
expect 0 "" "$validator" run --model "$model" --test-models 10 --poses 30 --weights "$tmp/w" --out "$tmp/rd" \
    --allow-partial
grep -q '"thresholds_mm": {"length_rmse": 2, "moment_arm_rmse": 3}' "$tmp/w/vetted.json" ||
    fail "default thresholds: $(grep thresholds "$tmp/w/vetted.json")"

# ---- the twin check: a mirrored copy of soleus_l as soleus_r differs from
# it by exactly 0 at mirrored inputs; a perturbed copy does not ------------
cp -r "$tmp/w" "$tmp/twin"
/usr/bin/python3 - "$tmp/w/soleus_l.h5" "$tmp/twin/soleus_r.h5" <<'PY' || fail "cannot write the mirrored network"
import shutil, sys
import h5py
import numpy as np
src, dst = sys.argv[1:]
shutil.copy(src, dst)
def swap(s):
    s = s.decode() if isinstance(s, bytes) else s
    return s.replace("_l.", "_r.").replace("_l", "_r") if s.endswith("_l") or "_l." in s else s
with h5py.File(dst, "r+") as f:
    for name in ("input_names", "output_names"):
        v = [swap(x) for x in f[name][()]]
        del f[name]
        f.create_dataset(name, data=np.array(v, dtype=h5py.string_dtype()))
    f.attrs["muscle"] = "soleus_r"
PY
v --weights "$tmp/twin" --out "$tmp/rtw" --allow-partial 2>"$tmp/err" || fail "twin run: $(tail -1 "$tmp/err")"
/usr/bin/python3 - "$tmp/rtw/summary.json" 0 <<'PY' || fail "twin check of an exact mirror: $(grep -o '"mirror_max_mm": {[^}]*}' "$tmp/rtw/summary.json" | head -3)"
import json, sys
s = {m["muscle"]: m for m in json.load(open(sys.argv[1]))["static_audit"]}
mm = s["soleus_r"]["mirror_max_mm"]
assert mm["length"] == 0 and mm["moment_arm"] == 0, mm
PY
"$perturb" "$tmp/twin/soleus_r.h5" w3 1.01 >/dev/null || fail "perturb_weights"
v --weights "$tmp/twin" --out "$tmp/rtw" --allow-partial 2>"$tmp/err" || fail "perturbed twin run: $(tail -1 "$tmp/err")"
/usr/bin/python3 - "$tmp/rtw/summary.json" <<'PY' || fail "twin check of a perturbed mirror: $(grep -o '"mirror_max_mm": {[^}]*}' "$tmp/rtw/summary.json" | head -3)"
import json, sys
s = {m["muscle"]: m for m in json.load(open(sys.argv[1]))["static_audit"]}
mm = s["soleus_r"]["mirror_max_mm"]
assert mm["length"] > 0.01 and mm["moment_arm"] > 0, mm
PY

# ---- a perturbed layer fails and leaves vetted.json ------------------------
cp -r "$tmp/w" "$tmp/bad"
"$perturb" "$tmp/bad/soleus_l.h5" w2 1.5 || fail "perturb_weights"
expect 0 "FAILED soleus_l: .*RMSE" v --weights "$tmp/bad" --out "$tmp/rb" --allow-partial
grep -q '"muscle": "vas_med_l", "file"' "$tmp/bad/vetted.json" || fail "vas_med_l dropped with soleus_l"
grep -q '"muscle": "soleus_l", "file"' "$tmp/bad/vetted.json" && fail "perturbed soleus_l still vetted"
grep -q '"muscle": "soleus_l", "reason"' "$tmp/bad/vetted.json" || fail "perturbed soleus_l not named as failed"

# ---- damaged and foreign weight files ---------------------------------------
cp -r "$tmp/w" "$tmp/trunc"
head -c 3000 "$tmp/w/vas_med_l.h5" >"$tmp/trunc/vas_med_l.h5"
expect 1 "trunc/vas_med_l.h5" v --weights "$tmp/trunc" --out "$tmp/rt"
cp -r "$tmp/w" "$tmp/foreign"
echo "not a network" >"$tmp/foreign/soleus_l.h5"
expect 1 "foreign/soleus_l.h5" v --weights "$tmp/foreign" --out "$tmp/rf"
cp "$tmp/d.h5" "$tmp/foreign/soleus_l.h5"   # an HDF5 file of another kind
expect 1 "foreign/soleus_l.h5.*format" v --weights "$tmp/foreign" --out "$tmp/rf"
# --help ends with a newline (it must not run into the prompt)
[[ $("$validator" --help | tail -c 1 | od -An -c | tr -d ' ') == '\n' ]] || fail "--help does not end with a newline"

summary
