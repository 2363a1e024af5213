#!/usr/bin/env bash
# table1_cli.sh OPTIMIZER WEIGHTS - `optimizer table1` end to end on a tiny
# mesh (2 intervals, 1 iteration per case): the fourteen cases in dependency
# order (sim5/sim6 load sim3/sim4's factors, sim9/sim10 sim7/sim8's volumes,
# sim3/sim4 again on the native geometry from their solutions, plus the
# factor sets the authors loaded), table1.tsv / table1.md; with the
# authors' factor sets the body mass, height and BMI are the authors' (spec 8:
# 83.35 kg, 1.808 m, 25.50 and 54.21 kg, 1.760 m, 17.50). --cases runs only
# the named cases.
set -uo pipefail
optimizer=$1 weights=$2
here=$(cd "$(dirname "$0")" && pwd)
source "$here/expect.sh"
shared=${MSK_SHARED:-../shared}
model=$shared/models/Hamner_modified.osim
tmp=$(mktemp -d "${TMPDIR:-/tmp}/table1_cli.XXXXXX")
trap 'rm -rf "$tmp"' EXIT
# --cases: only the named ones run (the table still lists all); a name that
# is no case's, or a case whose starting case is neither done nor named, is
# refused before anything runs
expect 0 "" "$optimizer" table1 --model "$model" --weights "$weights" --mesh 2 --max-iter 1 --cases sim1 --out "$tmp/c"
[[ -s $tmp/c/sim1/summary.json && ! -e $tmp/c/sim2 ]] || fail "--cases sim1 ran other cases or not sim1"
[[ $(grep -cE '^\| sim[^|]* \| (sprint|marathon) \|' "$tmp/c/table1.md") == 12 ]] || fail "--cases sim1: table1.md lacks rows"
expect 1 "'bogus' is not one of" "$optimizer" table1 --model "$model" --weights "$weights" --cases sim1,bogus --out "$tmp/c"
expect 1 "sim5 starts from sim3, which is neither finished nor in --cases" "$optimizer" table1 --model "$model" \
    --weights "$weights" --mesh 2 --max-iter 1 --cases sim5 --out "$tmp/c"
[[ ! -e $tmp/c/sim5 ]] || fail "--cases sim5 without sim3 started sim5"
expect 0 "" "$optimizer" table1 --model "$model" --weights "$weights" --mesh 2 --max-iter 1 --jobs 2 \
    --also-published-factors --out "$tmp/t"
rows() { grep -cE '^\| sim[^|]* \| (sprint|marathon) \|' "$tmp/t/table1.md"; }
[[ $(rows) == 14 ]] || fail "table1.md: $(rows) case rows"
[[ $(wc -l <"$tmp/t/table1.tsv") == 15 ]] || fail "table1.tsv: $(wc -l <"$tmp/t/table1.tsv") lines"
for c in sim1 sim3 sim5 sim9 sim10 sim5_published sim3_native sim4_native; do
    [[ -s $tmp/t/$c/summary.json ]] || fail "no $c/summary.json"
done
[[ -s $tmp/t/sim3/scales.tsv && -s $tmp/t/sim7/volumes.tsv ]] || fail "sim3 scales.tsv / sim7 volumes.tsv missing"
# the sprint cross-evaluations start from sim1's solution, the rest from spec 6.7's guess
for c in sim6 sim10 sim6_published; do
    grep -qF "\"initial_guess\": \"$tmp/t/sim1\"" "$tmp/t/$c/summary.json" || fail "$c did not start from sim1's solution"
done
for c in sim1 sim5 sim9 sim5_published; do
    grep -q '"initial_guess": "spec 6.7' "$tmp/t/$c/summary.json" || fail "$c did not start from spec 6.7's guess"
done
grep -q "resuming\|mesh 2" "$tmp/t/sim5/log.txt" || fail "sim5 has no log"
# the surrogate check: sim3/sim4 again on the native geometry, from their solutions
grep -q '"geometry": "native"' "$tmp/t/sim3_native/summary.json" || fail "sim3_native not on the native geometry"
grep -q '"geometry": "networks"' "$tmp/t/sim3/summary.json" || fail "sim3 not on the networks"
grep -q "Surrogate effect" "$tmp/t/table1.html" || fail "table1.html: no surrogate section"
grep -q "sim10 from sim1's solution, sim3_native from sim3's solution" "$tmp/t/table1.html" || fail "table1.html: starting points not said"
# sim5 (published) body = the authors' case 16 body
awk -F'\t' '$1 == "sim5 (published factors)" {
    if ($10 < 83.34 || $10 > 83.36 || $11 < 1.8075 || $11 > 1.8085 || $12 < 25.49 || $12 > 25.51) exit 1; f = 1}
    END {exit !f}' "$tmp/t/table1.tsv" || fail "sim5 with the authors' factors: not 83.35 kg, 1.808 m, BMI 25.50"
awk -F'\t' '$1 == "sim6 (published factors)" {
    if ($10 < 54.20 || $10 > 54.22 || $11 < 1.7595 || $11 > 1.7605 || $12 < 17.49 || $12 > 17.51) exit 1; f = 1}
    END {exit !f}' "$tmp/t/table1.tsv" || fail "sim6 with the authors' factors: not 54.21 kg, 1.760 m, BMI 17.50"
# table1.html and its figures; --evaluate rewrites them from what is on disk,
# and a finished shape case shows its own factors (a distinctive pelvis x
# written into sim3's scales.tsv) instead of "has not finished"
for f in table1.html bodies_sprint_side.png bodies_marathon_front.png volume_factors.png gait_sprint_knee_angle_r.png \
    capacity_shape.png capacity_volumes.png capacity_shape/peaks.tsv; do
    [[ -s $tmp/t/$f ]] || fail "no $f"
done
grep -q "sim3 has not finished" "$tmp/t/table1.html" || fail "table1.html: an unfinished sim3 is not said so"
# capacity with the paper's protocol: the authors' marathon body (case 14)
# keeps hip flexion / extension at about 80 % / 72 % of the generic body's
# (the paper's Fig 2F text); an unfinished sim3 is not evaluated
peak() { awk -F'\t' -v m="$2" -v c="$3" -v d="$4" '$1 == m && $3 == c && $4 == d {print $7}' "$tmp/t/$1/peaks.tsv"; }
awk -v f="$(peak capacity_shape authors_case14 hip_flexion_l flexion)" -v e="$(peak capacity_shape authors_case14 hip_flexion_l extension)" \
    'BEGIN {exit !(f > 0.76 && f < 0.84 && e > 0.68 && e < 0.76)}' ||
    fail "case 14 hip flexion/extension capacity $(peak capacity_shape authors_case14 hip_flexion_l flexion)/$(peak capacity_shape authors_case14 hip_flexion_l extension), not ~0.80/0.72"
grep -q "^sim3	" "$tmp/t/capacity_shape/peaks.tsv" && fail "capacity: an unfinished sim3 evaluated"
sed -i 's/"status": "[^"]*"/"status": "Solve_Succeeded"/' "$tmp/t/sim3/summary.json" "$tmp/t/sim1/summary.json"
awk -F'\t' 'BEGIN {OFS = "\t"} $1 == "pelvis" {$2 = "1.1234567"} {print}' "$tmp/t/sim3/scales.tsv" >"$tmp/s.tsv" &&
    mv "$tmp/s.tsv" "$tmp/t/sim3/scales.tsv"
# a case resumed once: its iterations and wall time summed over both runs;
# the switch to phase 2 (the same iteration again, the clock going on) is
# not a new run
line() { printf 'iter %5d  objective 1  inf_pr 1  inf_du 1  speed 1 m/s  tf 1 s  %s s\n' "$1" "$2"; }
{
    echo 'optimizer predict: sprint'
    line 0 1.0
    line 5 6.0
    echo 'optimizer predict: the objective stalled at iteration 5; on at pivot tolerance 1e-6'
    line 5 7.0
    line 7 10.0
    echo 'resuming from iterate.bin in phase 2'
    line 3 8.0
} >"$tmp/t/sim9/log.txt"
# a case begun but not finished (its log, no summary) and one never begun
rm "$tmp/t/sim10/summary.json"
rm -r "$tmp/t/sim4_native"
expect 0 "" "$optimizer" table1 --model "$model" --weights "$weights" --mesh 2 --evaluate --out "$tmp/t"
# the paper's findings: sim3's speed against sim1's (both finished now),
# sim4's energy against sim2's only once both finish; the authors' -1.5 %
# for sim8 from spec 8's 3219 and 3267 kcal
col() { awk -F'\t' -v c="$1" -v k="$2" '$1 == c {print $k}' "$tmp/t/table1.tsv"; }
change=$(awk -v a="$(col sim3 7)" -v b="$(col sim1 7)" 'BEGIN {printf "%+.1f %%", 100 * (a / b - 1)}')
row=$(grep '^| sim3 | sim1 | ' "$tmp/t/table1.md")
[[ $(awk -F' [|] ' '{print $5}' <<<"$row") == "$change" ]] || fail "findings: sim3 against sim1 '$row', not $change"
grep -q '^| sim4 | sim2 | .* | - / - | - | 2074 / 3267 | -36.5 % |$' "$tmp/t/table1.md" ||
    fail "findings: sim4 (unfinished) against sim2: $(grep '^| sim4 | sim2' "$tmp/t/table1.md")"
grep -q '^| sim8 | sim2 | .* | -1.5 % |$' "$tmp/t/table1.md" || fail "findings: the authors' sim8 not -1.5 %"
grep -q "<td>$change</td>" "$tmp/t/table1.html" || fail "table1.html: findings without sim3's $change"
grep -q '^| sim10 | sprint | unfinished | ' "$tmp/t/table1.md" || fail "table1.md: sim10 (a log, no summary) not 'unfinished'"
grep -q '^| sim4_native | marathon | not run | - | - | - (3.330) ' "$tmp/t/table1.md" ||
    fail "table1.md: sim4_native (no folder) not 'not run' with dashes"
grep -qi 'nan' "$tmp/t/table1.md" && fail "table1.md: 'nan' in a cell"
awk -F'\t' '$1 == "sim9" && $5 == 10 && $6 == 0.005 {f = 1} END {exit !f}' "$tmp/t/table1.tsv" ||
    fail "sim9 resumed once: $(awk -F'\t' '$1 == "sim9" {print $5, $6}' "$tmp/t/table1.tsv"), not 10 iterations, 0.005 h"
grep -q "(2 runs)" "$tmp/t/table1.html" || fail "table1.html: no '(2 runs)' for a case resumed once"
grep -q "h wall for 10 of the ten cases here .* h for all 11 cases run here" "$tmp/t/table1.html" ||
    fail "table1.html: the compute line does not set the ten cases apart from the 11 run"
grep -q "<td>1.1235</td>" "$tmp/t/table1.html" || fail "table1.html: sim3's pelvis x factor 1.1235 not shown"
grep -q "sim3 has not finished" "$tmp/t/table1.html" && fail "table1.html: a finished sim3 said unfinished"
# ... and its capacity is evaluated, from its own factors (the wider pelvis
# moves its hip capacity off the generic body's)
awk -v f="$(peak capacity_shape sim3 hip_flexion_l flexion)" 'BEGIN {exit !(f != "" && (f < 0.99 || f > 1.01))}' ||
    fail "capacity: sim3's hip flexion capacity '$(peak capacity_shape sim3 hip_flexion_l flexion)'"
grep -q "<td>sim3</td>" "$tmp/t/table1.html" || fail "table1.html: no capacity row of sim3"
# a case whose guess (sim1's solution) is neither finished nor named is refused
sed -i 's/"status": "[^"]*"/"status": "Solve_Succeeded"/' "$tmp/t/sim4/summary.json"
mv "$tmp/t/sim1/summary.json" "$tmp/sim1_summary.json"
expect 1 "sim6 starts from sim1, which is neither finished nor in --cases" "$optimizer" table1 --model "$model" \
    --weights "$weights" --mesh 2 --max-iter 1 --cases sim6 --out "$tmp/t"
expect 2 "" "$optimizer" table1 --model "$model" --weights "$weights"
summary
