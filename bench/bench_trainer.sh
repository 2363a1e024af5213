#!/usr/bin/env bash
# bench_trainer.sh [MUSCLES] [EPOCHS] - training throughput of the C trainer
# (build/bench/bench_trainer: train_muscle, Sobolev loss, Adam, batch 64, 1 thread)
# beside PyTorch 1.13 on 1 thread (bench/bench_trainer.py: same network, loss,
# optimiser, batch and data), in one table with the issue's target (>= 20x), then
# the evaluation of all the dataset's muscle networks against <= 20 us.
#
# MUSCLES: comma-separated (default vas_med_l,soleus_l,glut_med1_l,ext_dig_l:
# 1, 2, 3 coordinates and 3 coordinates with more inputs). EPOCHS: epochs of the
# C run over the muscle's full training set (default 20). PyTorch is ~50x slower,
# so it runs TORCH_EPOCHS (default 3: one warm-up, then 2 timed) on the first
# TORCH_SAMPLES rows (default 40000) - throughput is per sample, so the rates
# compare. Environment: DATA (default data/hamner_default.h5; created with
# `sampler run` if missing), PYTHON (default /usr/bin/python3), TORCH_EPOCHS,
# TORCH_SAMPLES, LAMBDA (derivative weight, default 1), REPEAT (default 3: every
# measurement is run that many times and the fastest run is shown, since other
# work on the machine only slows runs down).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
shared=${MSK_SHARED:-$root/../shared}
muscles=${1:-vas_med_l,soleus_l,glut_med1_l,ext_dig_l}
epochs=${2:-20}
data=${DATA:-data/hamner_default.h5}
python=${PYTHON:-/usr/bin/python3}
torch_epochs=${TORCH_EPOCHS:-3}
torch_samples=${TORCH_SAMPLES:-40000}
lambda=${LAMBDA:-1}
repeat=${REPEAT:-3}
bench=$root/build/bench/bench_trainer

# Build if needed (re-configures build/ so a new target is known).
cmake -S . -B build >/dev/null
cmake --build build --target bench_trainer -j "$(nproc)" >/dev/null ||
    { echo "bench_trainer.sh: could not build bench_trainer (needs trainer_core from trainer/)" >&2; exit 1; }
if [ ! -f "$data" ]; then
    echo "bench_trainer.sh: $data missing, creating it with sampler run (~20 s, 1.9 GB)" >&2
    cmake --build build --target sampler -j "$(nproc)" >/dev/null
    build/sampler/sampler run --model "$shared/models/Hamner_modified.osim" --out "$data"
fi

field() { # field KEY LINE
    sed -E "s/.*[ ]$1=([^ ]+).*/\1/" <<<"$2"
}

# best() CMD...: runs CMD $repeat times, prints the RESULT line with the highest
# value of field $key (the least disturbed run: other work on the machine only
# ever slows a run down).
best() {
    local top="" topv=-1 line v i
    for ((i = 0; i < repeat; i++)); do
        line=$("$@" | grep '^RESULT')
        v=$(field "$key" "$line")
        if awk -v a="$v" -v b="$topv" 'BEGIN { exit !(a > b) }'; then top=$line; topv=$v; fi
    done
    echo "$top"
}

rows=()
IFS=, read -ra list <<<"$muscles"
for m in "${list[@]}"; do
    key=steady c=$(best "$bench" --data "$data" --muscle "$m" --epochs "$epochs" --lambda "$lambda" --no-eval)
    key=rate p=$(best "$python" bench/bench_trainer.py "$m" "$torch_epochs" --data "$data" \
        --max-samples "$torch_samples" --lambda "$lambda")
    rows+=("$m $(field shape "$c") $(field ncoord "$c") $(field ntrain "$c") $(field steady "$c") \
$(field overall "$c") $(field nsample "$p") $(field rate "$p")")
done
key=rate mse=$(best "$python" bench/bench_trainer.py vas_med_l "$torch_epochs" --data "$data" \
    --max-samples "$torch_samples" --mse --hidden 12,12)
# Fewest microseconds = highest 1/us: the evaluator's best run.
ev=""; evbest=1e30
for ((i = 0; i < repeat; i++)); do
    line=$("$bench" --data "$data" --no-train --eval-seconds 2 | grep '^RESULT eval')
    v=$(field geometry_us "$line")
    if awk -v a="$v" -v b="$evbest" 'BEGIN { exit !(a < b) }'; then ev=$line; evbest=$v; fi
done

echo "Training throughput, 1 thread each, batch 64, Sobolev loss (lambda $lambda), Adam; $(nproc)-core $(uname -m)"
echo "Best of $repeat runs each. C: $epochs epochs over each muscle's training rows (90 %); samples/s/core over epochs 2..$epochs"
echo "   (\"incl. set-up\": whole train_muscle call, with normalisation and final metrics)."
echo "PyTorch $("$python" -c 'import torch; print(torch.__version__)'): first $torch_samples rows, $torch_epochs epochs" \
     "(first one a warm-up, not timed)."
printf '\n| %-12s | %-10s | %6s | %17s | %14s | %17s | %7s | %6s |\n' muscle shape coords "C samples/s/core" \
    "C incl. set-up" "PyTorch samples/s" ratio target
printf '|%s|%s|%s|%s|%s|%s|%s|%s|\n' -------------- ------------ -------- ------------------- ---------------- \
    ------------------- --------- --------
for r in "${rows[@]}"; do
    read -r m shape nc ntrain steady overall tn rate <<<"$r"
    awk -v m="$m" -v s="$shape" -v nc="$nc" -v c="$steady" -v o="$overall" -v p="$rate" 'BEGIN {
        printf "| %-12s | %-10s | %6d | %17.0f | %14.0f | %17.0f | %6.1fx | %6s |\n", m, s, nc, c, o, p, c / p, ">= 20x" }'
done
awk -v p="$(field rate "$mse")" -v s="$(field shape "$mse")" 'BEGIN {
    printf "\nPyTorch, plain MSE on l_mt only (no derivative term), vas_med_l widened to %s: %.0f samples/s\n", s, p }'
awk -v g="$(field geometry_us "$ev")" -v v="$(field value_us "$ev")" -v h="$(field second_us "$ev")" \
    -v n="$(field networks "$ev")" -v t="$(field target_us "$ev")" 'BEGIN {
    printf "\nEvaluator, all %d muscle networks at one point, 1 core (msk_mlp_geometry):\n", n
    printf "| %-36s | %10s | %9s |\n", "evaluation", "us", "target"
    printf "|%s|%s|%s|\n", "--------------------------------------", "------------", "-----------"
    printf "| %-36s | %10.2f | %9s |\n", "l_mt, R, dl/ds", g, "<= " t
    printf "| %-36s | %10.2f | %9s |\n", "l_mt only", v, "-"
    printf "| %-36s | %10.2f | %9s |\n", "+ dR/dq, dR/ds (second derivatives)", h, "-" }'
