#!/usr/bin/env bash
# bench_arch.sh - the hot numeric code (network evaluator core/src/mlp.c, training
# kernel trainer/kernel.c: MSK_FAST_FLAGS) built for this machine (-march=native)
# and for any AVX2 + FMA CPU (-march=x86-64-v3), side by side in one table:
#   evaluator, all muscle networks at one point (bench_trainer --no-train):
#     l_mt only; l_mt, R and dl/ds; with the second derivatives dR/dq, dR/ds
#   training throughput (bench_trainer --no-eval: train_muscle, Sobolev loss,
#     Adam, batch 64, 1 thread; steady samples/s over epochs 2..EPOCHS)
#   bench_geometry's full geometry evaluation (l_mt and all analytic moment arms;
#     that code is not in MSK_FAST_FLAGS, so it is the same in both builds)
# and the slowdown of x86-64-v3 against native (v3 time / native time; for the
# rates native / v3), checked against 1.5x. On a machine without AVX-512 both
# builds are AVX2 and the ratios are ~1.
#
# Builds two trees beside build/ (Release, only bench_trainer and bench_geometry):
# build-bench-native (-DMSK_ARCH=native) and build-bench-v3 (-DMSK_ARCH=x86-64-v3).
# Environment: DATA (default data/Hamner_modified.h5, any `sampler run` dataset
# with all muscles; it is read, not written), MUSCLES (training, comma-separated,
# default vas_med_l,soleus_l,glut_med1_l: 8-8, 12-12 and 16-16 hidden units),
# EPOCHS (default 5), EVAL_SECONDS (per bench_trainer --no-train run, default 3),
# GEOMETRY_SECONDS (default 2), REPEAT (default 3: every measurement is run that
# many times, the two builds alternating, and the best run is shown, since other
# work on the machine only slows runs down), JOBS (build, default nproc),
# MSK_SHARED (models, default ../shared). Run it on an otherwise idle machine.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
shared=${MSK_SHARED:-$root/../shared}
data=${DATA:-data/Hamner_modified.h5}
muscles=${MUSCLES:-vas_med_l,soleus_l,glut_med1_l}
epochs=${EPOCHS:-5}
eval_seconds=${EVAL_SECONDS:-3}
geometry_seconds=${GEOMETRY_SECONDS:-2}
repeat=${REPEAT:-3}
jobs=${JOBS:-$(nproc)}
limit=1.5

if [ ! -f "$data" ]; then
    echo "bench_arch.sh: $data missing; create it with" >&2
    echo "  build/sampler/sampler run --model $shared/models/Hamner_modified.osim --out $data" >&2
    exit 1
fi

names=(native v3)
declare -A arch=([native]=native [v3]=x86-64-v3)
log=$(mktemp)
trap 'rm -f "$log"' EXIT
for n in "${names[@]}"; do
    dir=build-bench-$n
    cmake -S . -B "$dir" -DCMAKE_BUILD_TYPE=Release -DMSK_NATIVE=ON -DMSK_ARCH="${arch[$n]}" \
          -DMSK_SHARED="$shared" >"$log" 2>&1 ||
        { cat "$log" >&2; echo "bench_arch.sh: configuring $dir failed" >&2; exit 1; }
    cmake --build "$dir" --target bench_trainer bench_geometry -j "$jobs" >"$log" 2>&1 ||
        { cat "$log" >&2; echo "bench_arch.sh: building $dir failed" >&2; exit 1; }
done

field() { # field KEY LINE
    sed -E "s/.*[ ]$1=([^ ]+).*/\1/" <<<"$2"
}
better() { # better A B low|high: is A better than B (B empty: yes)
    [ -z "$2" ] && return 0
    awk -v a="$1" -v b="$2" -v d="$3" 'BEGIN { exit !(d == "low" ? a < b : a > b) }'
}

# measure KEY... -- CMD: the RESULT fields KEY (all "low" are times, else rates)
# of CMD for both builds, REPEAT times alternating; keeps the best per build in
# best[build:key].
declare -A best
measure() {
    local keys=() k
    while [ "$1" != -- ]; do keys+=("$1"); shift; done
    shift
    local r n line v dir
    for ((r = 0; r < repeat; r++)); do
        for n in "${names[@]}"; do
            dir=build-bench-$n
            line=$("$root/$dir/bench/$@" | grep '^RESULT')
            best[$n:line]=$line
            for k in "${keys[@]}"; do
                v=$(field "${k%:*}" "$line")
                if better "$v" "${best[$n:${k%:*}]:-}" "${k#*:}"; then best[$n:${k%:*}]=$v; fi
            done
        done
    done
}

measure value_us:low geometry_us:low second_us:low -- \
    bench_trainer --data "$data" --no-train --eval-seconds "$eval_seconds"
nnet=$(field networks "${best[native:line]}")
IFS=, read -ra mlist <<<"$muscles"
declare -A shape
for m in "${mlist[@]}"; do
    measure steady:high -- bench_trainer --data "$data" --no-eval --muscle "$m" --epochs "$epochs"
    for n in "${names[@]}"; do best[$n:train_$m]=${best[$n:steady]}; unset "best[$n:steady]"; done
    shape[$m]=$(field shape "${best[native:line]}")
done
measure us:low -- bench_geometry "$shared/models/Hamner_modified.osim" "$geometry_seconds"

cpu=$(sed -nE 's/^model name[[:space:]]*: //p' /proc/cpuinfo | head -1)
grep -qw avx512f /proc/cpuinfo && simd="AVX-512" || simd="no AVX-512"
march=$(${CC:-cc} -march=native -Q --help=target 2>/dev/null | sed -nE 's/^ *-march=[[:space:]]+([^ ]+)$/\1/p' | head -1)
echo "CPU: $cpu ($simd; -march=native is ${march:-?}), $(${CC:-cc} --version | head -1)"
echo "1 core, best of $repeat runs per entry, the two builds alternating; $data"
echo
printf '| %-58s | %12s | %12s | %14s | %-12s |\n' "measurement" "native" "x86-64-v3" "v3 / native" "within ${limit}x"
printf '|%s|%s|%s|%s|%s|\n' "$(printf -- '-%.0s' {1..60})" "$(printf -- '-%.0s' {1..14})" \
       "$(printf -- '-%.0s' {1..14})" "$(printf -- '-%.0s' {1..16})" "$(printf -- '-%.0s' {1..14})"
all=yes
row() { # row LABEL KEY low|high FORMAT
    local a=${best[native:$2]} b=${best[v3:$2]} ratio ok
    ratio=$(awk -v a="$a" -v b="$b" -v d="$3" 'BEGIN { printf "%.2f", d == "low" ? b / a : a / b }')
    if awk -v r="$ratio" -v l="$limit" 'BEGIN { exit !(r <= l) }'; then ok=yes; else ok=NO; all=no; fi
    printf "| %-58s | $4 | $4 | %13sx | %-12s |\n" "$1" "$a" "$b" "$ratio" "$ok"
}
row "evaluator, $nnet networks: l_mt only (us)" value_us low %12.2f
row "evaluator, $nnet networks: l_mt, R, dl/ds (us)" geometry_us low %12.2f
row "evaluator, $nnet networks: + dR/dq, dR/ds (us)" second_us low %12.2f
for m in "${mlist[@]}"; do
    row "training $m ${shape[$m]} (samples/s, epochs 2..$epochs)" "train_$m" high %12.0f
done
row "bench_geometry: full geometry evaluation (us)" us low %12.2f
echo
echo "v3 / native: x86-64-v3 time over native time (for samples/s: native over v3)."
echo "all within ${limit}x: $all"
