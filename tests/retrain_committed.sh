#!/usr/bin/env bash
# retrain_committed.sh SAMPLER TRAINER WEIGHTS_EQUAL WEIGHTS - the committed
# networks are what the default recipe makes: two one-coordinate muscles
# (vas_med_l, bifemsh_r) sampled alone with the default plan (2,000 models;
# a muscle's samples do not depend on the others sampled with it) and
# trained with the default settings (1000 epochs) give the committed files'
# samples_sha256 and, bit for bit, their networks.
# ISA (avx512 or other): whether this build's training kernel computes as
# the one that made the committed networks (AVX-512, no sanitizers); others
# skip (77).
set -uo pipefail
sampler=$1 trainer=$2 weights_equal=$3 weights=$4 isa=${5:-avx512}
if [[ $isa != avx512 ]]; then
    echo "SKIP: not an AVX-512 build without sanitizers; the committed networks are reproduced bit for bit by such builds only"
    exit 77
fi
shared=${MSK_SHARED:-../shared}
model=$shared/models/Hamner_modified.osim
tmp=$(mktemp -d "${TMPDIR:-/tmp}/retrain_committed.XXXXXX")
trap 'rm -rf "$tmp"' EXIT
source "$(dirname "$0")/expect.sh"
muscles=vas_med_l,bifemsh_r

expect 0 "" "$sampler" run --model "$model" --muscles "$muscles" --out "$tmp/d.h5"
expect 0 "" "$trainer" run --data "$tmp/d.h5" --out "$tmp/w"
for m in ${muscles//,/ }; do
    for f in "$tmp/w/$m.h5" "$weights/$m.h5"; do
        h5dump -a samples_sha256 "$f" | grep -o '"[0-9a-f]\{64\}"' >>"$tmp/$m.sha" || fail "$f: no samples_sha256"
    done
    [[ $(sort -u "$tmp/$m.sha" | wc -l) == 1 ]] || fail "$m: other samples than the committed network's: $(cat "$tmp/$m.sha")"
    "$weights_equal" "$tmp/w/$m.h5" "$weights/$m.h5" --network-only >"$tmp/cmp" ||
        fail "$m: retrained network differs from the committed one: $(cat "$tmp/cmp")"
done
summary
