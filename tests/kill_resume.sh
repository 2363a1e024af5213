#!/usr/bin/env bash
# kill_resume.sh SAMPLER TRAINER WEIGHTS_EQUAL - runs killed with SIGKILL at
# several moments (while parts are computed and written, while the HDF5
# file is assembled, while networks are trained and saved) and then resumed
# end with exactly what an uninterrupted run gives: the same dataset bytes,
# the same networks bit for bit. The moments are fractions of the measured
# uninterrupted run, so they fall at different stages on any machine.
set -uo pipefail
sampler=$1 trainer=$2 weights_equal=$3
shared=${MSK_SHARED:-../shared}
model=$shared/models/Hamner_modified.osim
tmp=$(mktemp -d "${TMPDIR:-/tmp}/kill_resume.XXXXXX")
trap 'rm -rf "$tmp"' EXIT
source "$(dirname "$0")/expect.sh"

# killed_at SECONDS CMD...: starts CMD, kills it (SIGKILL) after SECONDS;
# 0 when it was killed, 1 when it had finished already.
killed_at() {
    local delay=$1
    shift
    "$@" >/dev/null 2>&1 &
    local pid=$!
    sleep "$delay"
    if kill -9 "$pid" 2>/dev/null; then wait "$pid" 2>/dev/null; return 0; fi
    wait "$pid"
    return 1
}
fractions="0.05 0.2 0.4 0.6 0.75 0.9 0.97"
times() { awk -v a="$1" -v b="$2" 'BEGIN { print a * b }'; }

# ---- sampler: 80 models in chunks of 5, all 92 muscles ----------------------
printf 'samples 1 2000\nsamples 2 4000\nsamples 3 6000\n' >"$tmp/plan.txt"
export MSK_SAMPLER_CHUNK_MODELS=5
# Arrays, not functions: killed_at must kill the program itself.
srun=("$sampler" run --model "$model" --plan "$tmp/plan.txt" --models 80 --threads 2)
start=$(date +%s.%N)
"${srun[@]}" --out "$tmp/ref.h5" 2>/dev/null || fail "uninterrupted sampler run"
took=$(awk -v a="$(date +%s.%N)" -v b="$start" 'BEGIN { print a - b }')
killed=0
for f in $fractions; do
    rm -rf "$tmp/k.h5" "$tmp/k.h5.parts"
    if killed_at "$(times "$took" "$f")" "${srun[@]}" --out "$tmp/k.h5"; then
        killed=$((killed + 1))
        # Whatever the moment: the parts so far, a half-written .tmp, or a
        # final file with its parts not yet removed. --resume continues it.
        "${srun[@]}" --out "$tmp/k.h5" --resume --force 2>"$tmp/err" || fail "sampler resume after $f of the run: $(cat "$tmp/err")"
    fi
    cmp -s "$tmp/ref.h5" "$tmp/k.h5" || fail "sampler killed after $f of the run ($(times "$took" "$f") s), resumed: other bytes"
    [[ ! -e $tmp/k.h5.parts ]] || fail "sampler killed after $f: parts left after the resumed run"
    ls "$tmp" | grep -q '\.tmp' && fail "sampler killed after $f: a temporary file left: $(ls "$tmp")"
done
((killed >= 4)) || fail "only $killed of the sampler runs were killed before they ended (took $took s)"
passes=$((passes + 1))
echo "sampler: uninterrupted $took s; $killed runs killed at fractions $fractions, each resumed to the same bytes"

# ---- trainer: two muscles, 3000 epochs (about a second) ----------------------------------------
printf 'samples 1 3000\nsamples 2 3000\n' >"$tmp/plan2.txt"
"$sampler" run --model "$model" --plan "$tmp/plan2.txt" --models 20 --muscles vas_med_l,soleus_l \
    --out "$tmp/d.h5" 2>/dev/null || fail "sampler run for the trainer"
trun=("$trainer" run --data "$tmp/d.h5" --epochs 3000 --threads 2)
start=$(date +%s.%N)
"${trun[@]}" --out "$tmp/w_ref" 2>/dev/null || fail "uninterrupted trainer run"
took=$(awk -v a="$(date +%s.%N)" -v b="$start" 'BEGIN { print a - b }')
killed=0
for f in $fractions; do
    rm -rf "$tmp/w"
    if killed_at "$(times "$took" "$f")" "${trun[@]}" --out "$tmp/w"; then
        killed=$((killed + 1))
        "${trun[@]}" --out "$tmp/w" --resume 2>"$tmp/err" || fail "trainer resume after $f of the run: $(cat "$tmp/err")"
    fi
    for m in vas_med_l soleus_l; do
        "$weights_equal" "$tmp/w_ref/$m.h5" "$tmp/w/$m.h5" >"$tmp/cmp" ||
            fail "trainer killed after $f of the run, resumed: $m differs: $(cat "$tmp/cmp")"
    done
    ls "$tmp/w" | grep -q '\.tmp' && fail "trainer killed after $f: a temporary file left: $(ls "$tmp/w")"
done
((killed >= 4)) || fail "only $killed of the trainer runs were killed before they ended (took $took s)"
passes=$((passes + 1))
echo "trainer: uninterrupted $took s; $killed runs killed, each resumed to the same networks"
summary
