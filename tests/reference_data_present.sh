#!/usr/bin/env bash
# reference_data_present.sh - the shared data the tests rely on are there, so
# that a wrong MSK_SHARED fails loudly instead of running fewer tests.
set -euo pipefail
shared=${MSK_SHARED:-../shared}
test -f "$shared/models/Hamner_modified.osim" || { echo "no $shared/models/Hamner_modified.osim"; exit 1; }
n=$(find "$shared/reference/opensim43" -name '*.inputs.tsv' | wc -l)
[[ $n == 39 ]] || { echo "$shared/reference/opensim43: $n muscles, expected 39"; exit 1; }
echo "1 passed, 0 failed"
