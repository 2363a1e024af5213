#!/usr/bin/env bash
# bench_resume.sh [BUILD] [OUT] [MESH] - issue 15's "a killed solve resumed
# with --resume reaches the same optimum": the generic marathon on MESH
# intervals (default 8) solved twice side by side, once uninterrupted and
# once killed with SIGKILL at iteration 139 and then resumed from its saved
# iterate; prints both results. A few minutes; not part of ctest.
# MSK_SHARED for the model.
set -euo pipefail
build=${1:-build}
out=${2:-reports/Hamner_modified/resume}
mesh=${3:-8}
shared=${MSK_SHARED:-../shared}
opt=$build/optimizer/optimizer
run() {
    "$opt" predict --task marathon --model "$shared/models/Hamner_modified.osim" --weights weights/Hamner_modified \
        --mesh "$mesh" --threads 1 "$@"
}
rm -rf "$out/uninterrupted" "$out/killed"
mkdir -p "$out"
run --out "$out/uninterrupted" >"$out/uninterrupted.txt" 2>"$out/uninterrupted.log" &
whole=$!
run --out "$out/killed" >/dev/null 2>"$out/killed.log" &
victim=$!
until grep -q "^iter   139 " "$out/killed.log" 2>/dev/null; do
    kill -0 "$victim" 2>/dev/null || { echo "bench_resume: the solve ended before iteration 139" >&2; exit 1; }
    sleep 0.2
done
kill -9 "$victim"
wait "$victim" 2>/dev/null || true
echo "killed at: $(grep '^iter' "$out/killed.log" | tail -1)"
run --resume --out "$out/killed" >"$out/resumed.txt" 2>>"$out/killed.log"
wait "$whole"
printf 'uninterrupted: %s\nkilled, resumed: %s\n' "$(cat "$out/uninterrupted.txt")" "$(cat "$out/resumed.txt")"
