#!/usr/bin/env bash
# bench_sampler.sh [OUT.h5] [THREADS] - the full default run of `sampler run`
# (2,000 scaled models, all 92 muscles, the built-in plan) on this machine:
# wall time, samples per second and file size, beside the issue's target
# (under 1 minute). Writes data/hamner_default.h5 unless OUT is given.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
shared=${MSK_SHARED:-$root/../shared}
sampler=$root/build/sampler/sampler
out=${1:-$root/data/hamner_default.h5}
threads=${2:-$(nproc)}
log=$(mktemp)
trap 'rm -f "$log"' EXIT

start=$(date +%s.%N)
"$sampler" run --model "$shared/models/Hamner_modified.osim" --out "$out" --threads "$threads" --force 2>"$log"
end=$(date +%s.%N)

samples=$(grep -E '^sampling: ' "$log" | tail -1 | sed -E 's#^sampling: ([0-9]+)/.*#\1#')
seconds=$(awk -v a="$start" -v b="$end" 'BEGIN { print b - a }')
size=$(stat -c %s "$out")
printf '%-40s %14s %14s\n' "measurement ($threads threads, $(nproc) cores)" "value" "target"
printf '%-40s %14.1f %14s\n' "wall time of the full default run (s)" "$seconds" "< 60"
printf '%-40s %14d %14s\n' "samples" "$samples" "-"
printf '%-40s %14.0f %14s\n' "samples per second" "$(awk -v n="$samples" -v t="$seconds" 'BEGIN { print n / t }')" "-"
printf '%-40s %14.2f %14s\n' "file size (GB)" "$(awk -v s="$size" 'BEGIN { print s / 1e9 }')" "-"
printf '%-40s %14s\n' "sha256 of the file" "$(sha256sum "$out" | cut -c1-16)..."
