#!/usr/bin/env bash
# bench_predict.sh [BUILD] [OUT] - the paper's sim1 (generic sprint) and sim2
# (generic marathon) solved from scratch on this machine, one after the
# other, with their wall times, iterations and results beside the authors'
# (predictive-simulation.md section 8: 2.53 h / 696 iterations / 8.129 m/s
# and 1.67 h / 920 iterations / 3267 kcal, on 10 threads). Long: tens of
# minutes; not part of ctest. MSK_SHARED for the model.
set -euo pipefail
build=${1:-build}
out=${2:-reports/Hamner_modified/predict}
shared=${MSK_SHARED:-../shared}
opt=$build/optimizer/optimizer
for c in "sim1 sprint" "sim2 marathon"; do
    read -r name task <<<"$c"
    mkdir -p "$out/$name"
    "$opt" predict --task "$task" --model "$shared/models/Hamner_modified.osim" --weights weights/Hamner_modified \
        --threads 2 --out "$out/$name" 2>"$out/$name/log.txt" >/dev/null
done
get() { sed -n "s/.*\"$2\": \"\{0,1\}\([^\",]*\).*/\1/p" "$out/$1/summary.json" | head -1; }
printf 'case\tstatus\titerations\twall_min\tauthors_wall_min\tspeed_m_s\tauthors_speed\tkcal\tauthors_kcal\n'
printf 'sim1\t%s\t%s\t%.1f\t%.0f\t%s\t8.129\t%s\t3677\n' "$(get sim1 status)" "$(get sim1 iterations)" \
    "$(awk -v s="$(get sim1 wall_seconds)" 'BEGIN {print s / 60}')" "$(awk 'BEGIN {print 2.53 * 60}')" \
    "$(get sim1 speed)" "$(get sim1 marathon_kcal)"
printf 'sim2\t%s\t%s\t%.1f\t%.0f\t%s\t3.33\t%s\t3267\n' "$(get sim2 status)" "$(get sim2 iterations)" \
    "$(awk -v s="$(get sim2 wall_seconds)" 'BEGIN {print s / 60}')" "$(awk 'BEGIN {print 1.67 * 60}')" \
    "$(get sim2 speed)" "$(get sim2 marathon_kcal)"
