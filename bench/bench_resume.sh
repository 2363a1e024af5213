#!/usr/bin/env bash
# bench_resume.sh [BUILD] [OUT] [MESH] [TASK] [KILL_AT] - issue 15's "a
# killed solve resumed with --resume reaches the same optimum": TASK
# (default the generic marathon) on MESH intervals (default 8) solved twice
# side by side, once uninterrupted and once killed with SIGKILL at iteration
# KILL_AT (default 139) and then resumed from its saved iterate (every 10
# iterations, in the phase it was saved in: a KILL_AT past the switch tests
# a resume in phase 2, e.g. the mesh-10 sprint switches at 331); prints both
# results and the phase each resume started in. A few minutes; not part of
# ctest. MSK_SHARED for the model.
set -euo pipefail
build=${1:-build}
out=${2:-reports/Hamner_modified/resume}
mesh=${3:-8}
task=${4:-marathon}
kill_at=${5:-139}
shared=${MSK_SHARED:-../shared}
opt=$build/optimizer/optimizer
# exec: a solve started as `(run ...) &` is the optimizer itself, so that $!
# is the process SIGKILL must hit (a plain function call in the background
# is a subshell, and killing it left the solve running, orphaned)
run() {
    exec "$opt" predict --task "$task" --model "$shared/models/Hamner_modified.osim" --weights weights/Hamner_modified \
        --mesh "$mesh" --threads 1 "$@"
}
rm -rf "$out/uninterrupted" "$out/killed"
mkdir -p "$out"
(run --out "$out/uninterrupted" >"$out/uninterrupted.txt" 2>"$out/uninterrupted.log") &
whole=$!
(run --out "$out/killed" >/dev/null 2>"$out/killed.log") &
victim=$!
until grep -q "^iter $(printf '%5d' "$kill_at") " "$out/killed.log" 2>/dev/null; do
    kill -0 "$victim" 2>/dev/null || { echo "bench_resume: the solve ended before iteration $kill_at" >&2; exit 1; }
    sleep 0.2
done
kill -9 "$victim"
wait "$victim" 2>/dev/null || true
echo "killed at: $(grep '^iter' "$out/killed.log" | tail -1)"
! pgrep -f -- "--out $out/killed\$" >/dev/null || { echo "bench_resume: the killed solve is still running" >&2; exit 1; }
(run --resume --out "$out/killed" >"$out/resumed.txt" 2>>"$out/killed.log")
wait "$whole"
grep -h "resuming from" "$out/killed.log" || true
get() { sed -n "s/.*\"$2\": \"\{0,1\}\([^\",]*\).*/\1/p" "$out/$1/summary.json" | head -1; }
printf 'run\tstatus\titerations\tphase1_iterations\tobjective\tfinal_time\tmarathon_kcal\n'
for r in uninterrupted killed; do
    printf '%s\t%s\t%s\t%s\t%s\t%s\t%s\n' "$r" "$(get $r status)" "$(get $r iterations)" "$(get $r phase1_iterations)" \
        "$(get $r objective)" "$(get $r final_time)" "$(get $r marathon_kcal)"
done
