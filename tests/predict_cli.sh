#!/usr/bin/env bash
# predict_cli.sh OPTIMIZER WEIGHTS - `optimizer predict` end to end on a small
# mesh (10 intervals, a few Ipopt iterations, both tasks): every output file,
# summary.json's fields, the full gait cycle in motion.mot (2 x 30 + 1 rows,
# the second half the mirror of the first), the iterate saved and --resume
# starting from it (and refusing another problem's iterate), the same
# solution on one thread and two, bad usage.
set -uo pipefail
optimizer=$1 weights=$2
here=$(cd "$(dirname "$0")" && pwd)
source "$here/expect.sh"
shared=${MSK_SHARED:-../shared}
model=$shared/models/Hamner_modified.osim
tmp=$(mktemp -d "${TMPDIR:-/tmp}/predict_cli.XXXXXX")
trap 'rm -rf "$tmp"' EXIT
pred() { "$optimizer" predict --model "$model" --weights "$weights" --mesh 10 --threads 2 "$@"; }

for task in sprint marathon; do
    expect 0 "" pred --task "$task" --max-iter 12 --out "$tmp/$task"
    for f in summary.json motion.mot grf.mot states.sto iterate.bin solution.bin forward.json report.html grf.png; do
        [[ -s $tmp/$task/$f ]] || fail "$task: no $f"
    done
    grep -q '"status": "Maximum_Iterations_Exceeded"' "$tmp/$task/summary.json" || fail "$task: summary status"
    grep -q '"iterations": 12' "$tmp/$task/summary.json" || fail "$task: summary iterations"
    for k in speed final_time step_length body_mass height bmi marathon_kcal objective_terms; do
        grep -q "\"$k\"" "$tmp/$task/summary.json" || fail "$task: summary.json lacks $k"
    done
    rows=$(awk 'f {n++} /^time/ {f = 1} END {print n}' "$tmp/$task/motion.mot")
    [[ $rows == 61 ]] || fail "$task: motion.mot has $rows rows, expected 61"
    grep -q "stopped at --max-iter 12" "$tmp/err" || fail "$task: no note that the solve stopped at --max-iter"
    grep -Eq "^iter +12 " "$tmp/err" || fail "$task: no progress line for iteration 12"
done
# the mirror: the second half is the first with sides swapped
python3=/usr/bin/python3
"$python3" - "$tmp/sprint/motion.mot" <<'PY' || fail "motion.mot: the second half is not the mirror of the first"
import sys
rows = [l.rstrip("\n").split("\t") for l in open(sys.argv[1])]
i = next(k for k, r in enumerate(rows) if r[0] == "time")
head, data = rows[i], [list(map(float, r)) for r in rows[i + 1:]]
c = {n: k for k, n in enumerate(head)}
half = (len(data) - 1) // 2
for k in range(1, half + 1):  # node 0 of the mirror is the (not yet periodic) end
    a, b = data[k], data[k + half]
    assert abs(b[c["hip_flexion_l"]] - a[c["hip_flexion_r"]]) < 1e-6, k
    assert abs(b[c["pelvis_list"]] + a[c["pelvis_list"]]) < 1e-6, k
assert data[2 * half][c["pelvis_tx"]] > data[half][c["pelvis_tx"]] >= data[0][c["pelvis_tx"]]
PY
# the same bytes whatever the thread count: 30 iterations on one thread and
# on two (without a fixed Scotch thread count, MUMPS's orderings differed
# run to run and so did the iterates after about ten iterations)
expect 0 "" "$optimizer" predict --model "$model" --weights "$weights" --mesh 10 --threads 1 --task sprint \
    --max-iter 30 --out "$tmp/one"
expect 0 "" pred --task sprint --max-iter 30 --out "$tmp/two"
cmp -s "$tmp/one/solution.bin" "$tmp/two/solution.bin" || fail "1 and 2 threads: different solutions after 30 iterations"
# resume from the saved iterate, in the phase it was saved in
expect 0 "" pred --task sprint --max-iter 3 --resume --out "$tmp/sprint"
grep -q "resuming from .*iterate.bin in phase 1" "$tmp/err" || fail "--resume did not start from the phase-1 iterate"
expect 0 "" pred --task sprint --max-iter 3 --one-phase --out "$tmp/onephase"
expect 0 "" pred --task sprint --max-iter 3 --resume --out "$tmp/onephase"
grep -q "resuming from .*iterate.bin in phase 2" "$tmp/err" || fail "--resume of a --one-phase iterate not in phase 2"
# the two phases: from scratch phase 1 (pivot tolerance 1e-3) stops where
# the objective has first spread by less than 3e-4 over 31 iterations with
# inf_pr < 1e-2 and no lower than over the 31 before (iteration 331 on this
# mesh), phase 2 goes on from there
# within the same --max-iter, and a resume stays in phase 2
expect 0 "" pred --task sprint --max-iter 360 --out "$tmp/phases"
cp "$tmp/err" "$tmp/phases.err"
n=$(sed -n 's/.*objective stalled at iteration \([0-9]*\);.*/\1/p' "$tmp/phases.err")
[[ -n $n ]] || fail "phases: phase 1 did not stop within 360 iterations"
grep -q "\"phase1_iterations\": $n," "$tmp/phases/summary.json" || fail "phases: summary.json phase1_iterations is not $n"
grep -q '"iterations": 360,' "$tmp/phases/summary.json" || fail "phases: the two phases did not share --max-iter 360"
"$python3" - "$tmp/phases.err" "$n" <<'PY' || fail "phases: phase 1 did not stop at the first stalled window"
import sys
rows = [l.split() for l in open(sys.argv[1]) if l.startswith("iter ")]
n = int(sys.argv[2])
obj = {int(r[1]): float(r[3]) for r in rows[::-1]}   # phase 1's line where a number repeats
inf = {int(r[1]): float(r[5]) for r in rows[::-1]}
def stalled(k):
    w = [obj[j] for j in range(k - 30, k + 1)]
    before = [obj[j] for j in range(k - 61, k - 30)]
    return inf[k] < 1e-2 and max(w) - min(w) < 3e-4 * max(1, abs(obj[k])) and min(w) >= min(before)
assert stalled(n), "no stall at %d" % n
assert not any(stalled(k) for k in range(61, n)), "an earlier window stalled"
PY
expect 0 "" pred --task sprint --max-iter 2 --resume --out "$tmp/phases"
grep -q "resuming from .*iterate.bin in phase 2" "$tmp/err" || fail "phases: --resume after the switch not in phase 2"
expect 1 "iterate of another problem" "$optimizer" predict --model "$model" --weights "$weights" --mesh 8 \
    --task sprint --max-iter 1 --resume --out "$tmp/sprint"
# --evaluate: the outputs of a saved solution, no solve
expect 0 "" pred --task sprint --guess "$tmp/sprint" --evaluate --out "$tmp/evaluated"
grep -q '"status": "Evaluated_Only"' "$tmp/evaluated/summary.json" || fail "--evaluate: summary status"
cmp -s "$tmp/sprint/solution.bin" "$tmp/evaluated/solution.bin" || fail "--evaluate changed the solution"
grep -q "time budget" "$tmp/evaluated/forward.json" && fail "--evaluate: the default forward check ran out of time"
# --forward-seconds: the forward check's budget (this far-off iterate takes
# 2-6 s to integrate; with 1 s it stops and says so)
expect 0 "" pred --task sprint --guess "$tmp/sprint" --evaluate --forward-seconds 1 --out "$tmp/budget"
grep -q "time budget (1 s) ran out" "$tmp/err" || fail "--forward-seconds 1: the check did not stop at its budget"
grep -q '"completed": false' "$tmp/budget/forward.json" || fail "--forward-seconds 1: forward.json says completed"
expect 2 "" pred --task sprint --forward-seconds 0 --out "$tmp/w"
# usage
expect 2 "" "$optimizer" predict --task sprint --model "$model" --weights "$weights"
expect 1 "--task: 'walk' is not sprint or marathon" pred --task walk --out "$tmp/w"
expect 2 "" pred --task sprint --mesh 0 --out "$tmp/w"
summary
