#!/usr/bin/env bash
# score_reference.sh [WEIGHTS_DIR] - scores trained networks on OpenSim 4.3's
# own geometry, ../shared/reference/opensim43 (39 muscles, 500 scaled models
# and poses each, 102 muscle-coordinate pairs): RMSE of l_mt per muscle and
# of each moment arm per pair (mm), with `trainer eval` on the reference
# inputs. Prints one row per muscle, then medians and maxima beside the
# published networks' (reference-implementation.md) and the 2x-better target.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
shared=${MSK_SHARED:-$root/../shared}
weights=${1:-$root/weights/Hamner_modified}
trainer=$root/build/trainer/trainer
ref=$shared/reference/opensim43
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

printf 'muscle\tl_mt_rmse_mm\tmoment_arm_rmse_mm (per coordinate)\n'
for input in "$ref"/*.inputs.tsv; do
    m=$(basename "$input" .inputs.tsv)
    if [[ ! -e $weights/$m.h5 ]]; then echo "$m: no network in $weights, skipped" >&2; continue; fi
    "$trainer" eval --weights "$weights" --input "$input" --muscles "$m" >"$tmp/$m.tsv"
    # RMSE per column of (ours - OpenSim), columns matched by name: every
    # reference column must be among ours (ours may have more: add_mag2_l's
    # hip_rotation_l, which the reference's coordinate rule drops; its
    # reference rows hold hip_rotation_l at 0, as trainer eval does).
    paste "$tmp/$m.tsv" "$ref/$m.expected.tsv" | awk -F'\t' -v m="$m" -v nours="$(head -1 "$tmp/$m.tsv" | awk -F'\t' '{ print NF }')" '
        NR == 1 { n = NF - nours
                  for (i = 1; i <= nours; i++) at[$i] = i
                  for (j = 1; j <= n; j++) { c = $(nours + j); if (!(c in at)) { print "no column " c " in trainer eval" > "/dev/stderr"; exit 1 } col[j] = at[c] }
                  next }
        { for (j = 1; j <= n; j++) { d = $(col[j]) - $(nours + j); s[j] += d * d } rows++ }
        END { printf "%s\t%.4f\t", m, 1000 * sqrt(s[1] / rows)
              for (j = 2; j <= n; j++) printf "%s%.4f", (j > 2 ? "," : ""), 1000 * sqrt(s[j] / rows)
              printf "\n"
              printf "L\t%.6f\n", 1000 * sqrt(s[1] / rows) >> "/dev/fd/3"
              for (j = 2; j <= n; j++) printf "R\t%.6f\n", 1000 * sqrt(s[j] / rows) >> "/dev/fd/3" }' 3>>"$tmp/all.txt"
done
summary() { # kind label published_median published_max
    sort -g <(awk -F'\t' -v k="$1" '$1 == k { print $2 }' "$tmp/all.txt") >"$tmp/$1.sorted"
    awk -v label="$2" -v pm="$3" -v px="$4" '
        { v[NR] = $1 } END {
            med = NR % 2 ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2
            printf "%-34s %5d %9.3f %9.3f   %9.2f %9.2f   %6.1fx %6.1fx\n", label, NR, med, v[NR], pm, px, pm / med, px / v[NR] }' "$tmp/$1.sorted"
}
echo
printf '%-34s %5s %9s %9s   %9s %9s   %7s %7s\n' "RMSE on OpenSim 4.3 data (mm)" "n" "median" "max" "pub.med" "pub.max" "better" "better"
summary L "l_mt per muscle" 0.76 2.09
summary R "moment arm per muscle-coordinate" 0.74 4.55
echo "(target: at least 2x better than the published networks on each of the four)"
