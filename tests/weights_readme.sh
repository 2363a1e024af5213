#!/usr/bin/env bash
# weights_readme.sh WEIGHTS_EXAMPLE README - the numpy snippet of
# weights/README.md (the python block after the "tests/weights_readme.sh"
# marker) evaluates a file written by msk_weights_save as msk_mlp_gradient
# does: l_mt and R = -dl/dq at 50 points, to 1e-12 relative. Also reads the
# metadata back with h5py. Skipped (exit 77) without /usr/bin/python3, h5py
# or numpy.
set -euo pipefail
example=$1 readme=$2
python=/usr/bin/python3
tmp=$(mktemp -d "${TMPDIR:-/tmp}/weights_readme.XXXXXX")
trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }

if [[ ! -x $python ]] || ! $python -c 'import h5py, numpy' 2>/dev/null; then
    echo "weights_readme: /usr/bin/python3 with h5py and numpy not available: skipped"
    exit 77
fi

awk '/tests\/weights_readme.sh runs the next python block/ { marked = 1; next }
     marked && /^```python$/ { inside = 1; next }
     inside && /^```$/ { exit }
     inside { print }' "$readme" >"$tmp/snippet.py"
[[ -s $tmp/snippet.py ]] || fail "no python block after the marker in $readme"

"$example" "$tmp/net.h5" >"$tmp/reference.tsv"

cat "$tmp/snippet.py" - >"$tmp/check.py" <<'PY'


import sys

path, reference = sys.argv[1], sys.argv[2]
net = load_network(path)
nin, ncoord = len(net["input_names"]), net["ncoord"]
assert (nin, ncoord) == (8, 3), (nin, ncoord)
assert net["muscle"] == "example_l", net["muscle"]
assert net["output_names"][0] == "example_l.length", net["output_names"]
with h5py.File(path, "r") as f:
    assert f.attrs["activation"] == b"tanh"
    assert f["w1"].shape == (16, 8) and f["w2"].shape == (11, 16) and f["w3"].shape == (11,)
    assert f["b3"].shape == () and f["out_scale"].shape == ()
    assert f.attrs["val_rmse_moment"].shape == (3,)
worst_l = worst_r = 0.0
rows = [list(map(float, line.split("\t"))) for line in open(reference)]
assert len(rows) == 50, len(rows)
for row in rows:
    x, l_ref, r_ref = row[:nin], row[nin], np.array(row[nin + 1:])
    length, moment_arms = evaluate(net, x)
    scale = max(abs(l_ref), np.max(np.abs(r_ref)))
    worst_l = max(worst_l, abs(length - l_ref) / scale)
    worst_r = max(worst_r, np.max(np.abs(moment_arms - r_ref)) / scale)
print(f"  numpy vs msk_mlp_gradient, 50 points: length {worst_l:.2e}, moment arms {worst_r:.2e} (relative)")
if worst_l > 1e-12 or worst_r > 1e-12:
    sys.exit("FAIL: the README's evaluate() disagrees with msk_mlp_gradient")
PY
$python "$tmp/check.py" "$tmp/net.h5" "$tmp/reference.tsv" || fail "snippet check"
echo "weights_readme: ok"
