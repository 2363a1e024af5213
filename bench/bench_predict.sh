#!/usr/bin/env bash
# bench_predict.sh [BUILD] [OUT] - the paper's sim1 (generic sprint) and sim2
# (generic marathon) solved from scratch on this machine, one after the
# other, with their wall times, iterations and results beside the authors'
# (predictive-simulation.md section 8: 2.53 h / 696 iterations / 8.129 m/s
# and 1.67 h / 920 iterations / 3267 kcal, on 10 threads). Long: tens of
# minutes; not part of ctest. MSK_SHARED for the model; MSK_BENCH_CASES picks
# the cases (default "sim1 sim2"); a case already solved in OUT is not re-run.
# MSK_IPOPT_OPTIONS (name=value,...) reaches Ipopt over the built-in options,
# e.g. mumps_pivtol=1e-3,mumps_pivtolmax=1e-3 (README); MSK_PREDICT_ARGS more
# `optimizer predict` arguments (e.g. --one-phase, the single-phase baseline);
# both printed with the table, and OPENBLAS_CORETYPE (run the script under
# `env -u OPENBLAS_CORETYPE` for the CPU's own kernels).
set -euo pipefail
build=${1:-build}
out=${2:-reports/Hamner_modified/bench}
shared=${MSK_SHARED:-../shared}
opt=$build/optimizer/optimizer
cases=${MSK_BENCH_CASES:-sim1 sim2}
for name in $cases; do
    case $name in sim1) task=sprint ;; sim2) task=marathon ;; *) echo "bench_predict: unknown case $name" >&2; exit 2 ;; esac
    [ -s "$out/$name/summary.json" ] && continue
    mkdir -p "$out/$name"
    "$opt" predict --task "$task" --model "$shared/models/Hamner_modified.osim" --weights weights/Hamner_modified \
        --threads 2 ${MSK_PREDICT_ARGS:-} --out "$out/$name" 2>"$out/$name/log.txt" >/dev/null
done
get() { sed -n "s/.*\"$2\": \"\{0,1\}\([^\",]*\).*/\1/p" "$out/$1/summary.json" | head -1; }
echo "ipopt options over the built-in ones: ${MSK_IPOPT_OPTIONS:-none}; predict arguments: ${MSK_PREDICT_ARGS:-none}"
# the machine's OPENBLAS_CORETYPE=Haswell holds OpenBLAS to AVX2 kernels on an
# AVX-512 CPU: 8-10 % of a solve's time (README); say which was used
echo "OPENBLAS_CORETYPE: ${OPENBLAS_CORETYPE:-unset, OpenBLAS picks the kernels of this CPU}"
printf 'case\tstatus\titerations\tphase1_iterations\twall_min\tauthors_wall_min\tspeed_m_s\tauthors_speed\tkcal\tauthors_kcal\n'
for name in $cases; do
    case $name in sim1) authors="152 8.129 3677" ;; sim2) authors="100 3.33 3267" ;; esac
    read -r a_wall a_speed a_kcal <<<"$authors"
    printf '%s\t%s\t%s\t%s\t%.1f\t%s\t%s\t%s\t%s\t%s\n' "$name" "$(get $name status)" "$(get $name iterations)" \
        "$(get $name phase1_iterations)" \
        "$(awk -v s="$(get $name wall_seconds)" 'BEGIN {print s / 60}')" "$a_wall" \
        "$(get $name speed)" "$a_speed" "$(get $name marathon_kcal)" "$a_kcal"
done
