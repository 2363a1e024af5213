#!/usr/bin/env bash
# mpi_equal.sh SAMPLER TRAINER WEIGHTS_EQUAL - `mpirun -n 2` on localhost gives the same
# output as one process: the sampler's dataset byte for byte (chunks dealt
# over the ranks, rank 0 assembles), the trainer's networks up to their
# train_seconds attribute and its summary up to the times. Skipped (77)
# without mpirun. As root, OpenMPI needs OMPI_ALLOW_RUN_AS_ROOT(_CONFIRM).
set -uo pipefail
sampler=$1 trainer=$2 weights_equal=$3
command -v mpirun >/dev/null || { echo "SKIP: no mpirun"; exit 77; }
shared=${MSK_SHARED:-../shared}
model=$shared/models/Hamner_modified.osim
tmp=$(mktemp -d "${TMPDIR:-/tmp}/mpi_equal.XXXXXX")
trap 'rm -rf "$tmp"' EXIT
source "$(dirname "$0")/expect.sh"
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
# Small chunks, so both ranks get several (the bytes do not depend on it).
export MSK_SAMPLER_CHUNK_MODELS=3
mpi() { mpirun -n 2 --oversubscribe "$@"; }

# same_network A B: the same network and metadata, bit for bit, up to the
# training time (tests/weights_equal.c).
same_network() { "$weights_equal" "$1" "$2" >/dev/null; }
without_times() { sed -E 's/"(wall_seconds|seconds)": [0-9.e+-]+/"\1": T/g' "$1"; }

# ---- sampler: 20 models, 7 chunks, all muscles ----------------------------
printf 'samples 1 2000\nsamples 2 3000\nsamples 3 4000\n' >"$tmp/plan.txt"
run=(run --model "$model" --plan "$tmp/plan.txt" --models 20 --threads 1)
expect 0 "" "$sampler" "${run[@]}" --out "$tmp/one.h5"
expect 0 "" mpi "$sampler" "${run[@]}" --out "$tmp/two.h5"
cmp "$tmp/one.h5" "$tmp/two.h5" >/dev/null || fail "sampler: mpirun -n 2 and one process give different files"
[[ -e $tmp/two.h5.parts ]] && fail "sampler: parts left after the MPI run"
[[ $(grep -c 'sampling' "$tmp/err") == 1 ]] || fail "sampler: progress not from rank 0 alone: $(cat "$tmp/err")"
# An interrupted MPI run resumes to the same bytes.
MSK_SAMPLER_KILL_AFTER=1 mpi "$sampler" "${run[@]}" --out "$tmp/killed.h5" >/dev/null 2>&1
[[ -e $tmp/killed.h5 ]] && fail "sampler: killed MPI run wrote its file"
expect 0 "" mpi "$sampler" "${run[@]}" --out "$tmp/killed.h5" --resume
cmp "$tmp/one.h5" "$tmp/killed.h5" >/dev/null || fail "sampler: resumed MPI run differs"

# ---- trainer: 3 muscles, dealt over 2 ranks --------------------------------
muscles=vas_med_l,soleus_l,glut_med1_l
train=(run --data "$tmp/one.h5" --muscles "$muscles" --epochs 20 --threads 1)
expect 0 "" "$trainer" "${train[@]}" --out "$tmp/w1"
expect 0 "" mpi "$trainer" "${train[@]}" --out "$tmp/w2"
for m in ${muscles//,/ }; do
    [[ -f $tmp/w2/$m.h5 ]] || { fail "trainer: no $m.h5 from the MPI run"; continue; }
    same_network "$tmp/w1/$m.h5" "$tmp/w2/$m.h5" || fail "trainer: $m differs between mpirun -n 2 and one process"
done
diff <(without_times "$tmp/w1/training.json") <(without_times "$tmp/w2/training.json") >/dev/null ||
    fail "trainer: training.json differs beyond the times: $(diff <(without_times "$tmp/w1/training.json") <(without_times "$tmp/w2/training.json") | head -4)"
diff <(cut -f1-8 "$tmp/w1/training.tsv") <(cut -f1-8 "$tmp/w2/training.tsv") >/dev/null ||
    fail "trainer: training.tsv differs beyond the times"
# --resume under MPI keeps them all.
expect 0 "" mpi "$trainer" "${train[@]}" --out "$tmp/w2" --resume
grep -q "0 muscles trained, 3 skipped" "$tmp/err" || fail "trainer: MPI --resume: $(tail -1 "$tmp/err")"
summary
