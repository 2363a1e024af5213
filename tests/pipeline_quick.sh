#!/usr/bin/env bash
# pipeline_quick.sh MORPHOSIM WEIGHTS_EQUAL - `morphosim run --quick` end to
# end on the shared model into a scratch directory: every stage (sampler,
# trainer, validator, optimizer) runs and leaves a stamp naming its inputs'
# and outputs' SHA-256; a second run does no work and changes no file; a
# changed output of one stage re-runs exactly that stage and those
# downstream whose inputs changed; --force re-runs all; a run whose trainer
# is killed (MSK_TRAINER_KILL_AFTER) fails, and the next run resumes the
# trainer (its finished networks are kept) and ends with the same networks,
# bit for bit, as the uninterrupted run.
set -uo pipefail
morphosim=$1 weights_equal=$2
shared=${MSK_SHARED:-../shared}
model=$shared/models/Hamner_modified.osim
tmp=$(mktemp -d "${TMPDIR:-/tmp}/pipeline_quick.XXXXXX")
trap 'rm -rf "$tmp"' EXIT
source "$(dirname "$0")/expect.sh"
work=$tmp/work
name=Hamner_modified_quick
job() { "$morphosim" run --model "$model" --quick --work "$work" "$@"; }
# Every file of the job with its checksum and modification time.
listing() { (cd "$work" && find . -type f -printf '%p %T@\n' | sort && find . -type f -exec sha256sum {} + | sort -k2); }

expect 2 "missing option --model" "$morphosim" run --quick
expect 1 "nonexistent" "$morphosim" run --model "$tmp/nonexistent.osim" --work "$work"

# ---- first run: every stage runs ------------------------------------------
start=$SECONDS
if ! job >"$tmp/run1.out" 2>"$tmp/run1.err"; then
    fail "first run: $(tail -5 "$tmp/run1.err")"
    summary
    exit 1
fi
echo "first run: $((SECONDS - start)) s"
cat "$tmp/run1.out"
for stage in sampler trainer validator optimizer; do
    grep -Eq "^  $stage +[0-9.]+ +ran$" "$tmp/run1.out" || fail "first run: $stage did not run: $(cat "$tmp/run1.out")"
done
for f in data/$name.h5 data/$name.h5.stamp weights/$name/training.json weights/$name/vetted.json \
    weights/$name.stamp reports/$name/index.html reports/$name/summary.json reports/$name.stamp \
    reports/$name/capacity/capacity.tsv reports/$name/capacity.stamp; do
    [[ -s $work/$f ]] || fail "first run: no $f"
done
# Each stamp: its stage, and the SHA-256 of what it read and wrote.
sha() { sha256sum <"$1" | cut -c1-64; }
stamp_has() { grep -q "$2" "$work/$1" || fail "$1 lacks $2: $(cat "$work/$1")"; }
stamp_has data/$name.h5.stamp '"stage": "sampler"'
stamp_has data/$name.h5.stamp "\"model\": \"$(sha "$model")\""
stamp_has data/$name.h5.stamp "\"dataset\": \"$(sha "$work/data/$name.h5")\""
stamp_has weights/$name.stamp '"stage": "trainer"'
stamp_has weights/$name.stamp "\"dataset\": \"$(sha "$work/data/$name.h5")\""
stamp_has reports/$name.stamp '"stage": "validator"'
stamp_has reports/$name.stamp "\"vetted\": \"$(sha "$work/weights/$name/vetted.json")\""
stamp_has reports/$name/capacity.stamp '"stage": "optimizer"'
stamp_has reports/$name/capacity.stamp "\"vetted\": \"$(sha "$work/weights/$name/vetted.json")\""
# Stamps name files by their names, never by the folder they are in.
grep -q "$work" "$work"/data/*.stamp "$work"/weights/*.stamp "$work"/reports/*.stamp "$work"/reports/$name/*.stamp &&
    fail "a stamp records a path: $(grep -l "$work" "$work"/*/*.stamp)"
passes=$((passes + 1))

# ---- second run: nothing to do, no file changed ---------------------------
listing >"$tmp/before"
expect 0 "" job
cp "$tmp/out" "$tmp/run2.out"
cat "$tmp/run2.out"
for stage in sampler trainer validator optimizer; do
    grep -Eq "^  $stage +[0-9.]+ +skipped \(up to date\)$" "$tmp/run2.out" || fail "second run: $stage was not skipped"
done
grep -q "nothing to do" "$tmp/run2.out" || fail "second run does not say there was nothing to do"
grep -q "running" "$tmp/err" && fail "second run started a stage: $(grep running "$tmp/err")"
listing >"$tmp/after"
diff "$tmp/before" "$tmp/after" >/dev/null || fail "second run changed files: $(diff "$tmp/before" "$tmp/after" | head -5)"
passes=$((passes + 1))

# ---- a changed output re-runs its stage and what depends on it -------------
# ran_and_skipped OUT "ran stages" "skipped stages"
ran_and_skipped() {
    for stage in $2; do
        grep -Eq "^  $stage +[0-9.]+ +(ran|resumed)$" "$1" || fail "$4: $stage did not run: $(cat "$1")"
    done
    for stage in $3; do
        grep -Eq "^  $stage +[0-9.]+ +skipped" "$1" || fail "$4: $stage ran: $(cat "$1")"
    done
}
# The validator's report edited: the validator runs again; its vetted.json
# comes out the same, so the optimizer (whose inputs are the weights and
# vetted.json) stays skipped, as do the stages upstream.
echo "edited" >>"$work/reports/$name/summary.json"
expect 0 "" job
ran_and_skipped "$tmp/out" "validator" "sampler trainer optimizer" "edited report"
# A trainer output edited (its summary training.tsv): the trainer runs
# (--resume keeps every network, up to date by its samples and settings,
# and writes the summaries again), then the validator and the optimizer,
# whose input (the weights directory's digest) changed with them.
echo "edited" >>"$work/weights/$name/training.tsv"
expect 0 "" job
ran_and_skipped "$tmp/out" "trainer validator optimizer" "sampler" "edited training.tsv"
# --force: everything again.
expect 0 "" job --force
ran_and_skipped "$tmp/out" "sampler trainer validator optimizer" "" "--force"
passes=$((passes + 1))

# ---- a run killed in the trainer resumes ----------------------------------
cp -r "$work/weights/$name" "$tmp/uninterrupted"
rm -rf "$work/weights/$name" "$work/weights/$name.stamp"
MSK_TRAINER_KILL_AFTER=30 job >"$tmp/kill.out" 2>"$tmp/kill.err"
status=$?
[[ $status == 1 ]] || fail "killed trainer: exit $status, expected 1"
grep -q "trainer was killed" "$tmp/kill.err" || fail "killed trainer: no message: $(tail -3 "$tmp/kill.err")"
[[ -e $work/weights/$name.stamp ]] && fail "killed trainer left a stamp"
saved=$(ls "$work/weights/$name" | grep -c '\.h5$')
((saved >= 30 && saved < 92)) || fail "killed trainer: $saved networks saved, expected 30..91"
if ! job >"$tmp/resume.out" 2>"$tmp/resume.err"; then
    fail "resumed run: $(tail -5 "$tmp/resume.err")"
else
    cat "$tmp/resume.out"
    grep -Eq "^  sampler +[0-9.]+ +skipped" "$tmp/resume.out" || fail "resumed run: the sampler ran again"
    grep -Eq "^  trainer +[0-9.]+ +resumed$" "$tmp/resume.out" || fail "resumed run: trainer not resumed"
    grep -Eq -- "--resume" "$tmp/resume.err" || fail "resumed run: trainer not run with --resume"
    skipped=$(grep -c 'skipped (.* is up to date)' "$tmp/resume.err")
    [[ $skipped == "$saved" ]] || fail "resumed run: $skipped networks kept, expected the $saved saved ones"
    grep -q "trainer run: $((92 - saved)) muscles trained, $saved skipped" "$tmp/resume.err" ||
        fail "resumed run: $(grep 'muscles trained' "$tmp/resume.err")"
    [[ $(ls "$work/weights/$name" | grep -c '\.h5$') == 92 ]] || fail "resumed run: not 92 networks"
    for f in "$tmp/uninterrupted"/*.h5; do
        "$weights_equal" "$f" "$work/weights/$name/$(basename "$f")" >"$tmp/cmp" ||
            fail "resumed run: $(basename "$f") differs from the uninterrupted run: $(cat "$tmp/cmp")"
    done
    [[ -s $work/weights/$name.stamp ]] || fail "resumed run: no trainer stamp"
    expect 0 "" job
    grep -q "nothing to do" "$tmp/out" || fail "run after the resumed one did work: $(cat "$tmp/out")"
    passes=$((passes + 1))
fi
summary
