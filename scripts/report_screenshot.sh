#!/usr/bin/env bash
# report_screenshot.sh [REPORT_DIR] [OUT.png] - renders a validator report
# (index.html, offline) with headless Chromium into a PNG, to check that the
# page and its plots display. Installs Debian's chromium if it is missing.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
dir=$(cd "${1:-$root/reports/Hamner_modified}" && pwd)
out=${2:-$dir/screenshot.png}
if ! command -v chromium >/dev/null; then
    sudo=()
    [[ $(id -u) == 0 ]] || sudo=(sudo)
    "${sudo[@]}" env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >&2
fi
profile=$(mktemp -d)
trap 'rm -rf "$profile"' EXIT
# No network: the report is self-contained; the flags keep Chromium from
# reaching for Google's services.
chromium --headless --no-sandbox --disable-gpu --disable-quic --no-first-run \
    --disable-background-networking --disable-component-update --disable-sync \
    --user-data-dir="$profile" --hide-scrollbars --window-size=1400,${HEIGHT:-5000} \
    --screenshot="$out" "file://$dir/index.html" 2>/dev/null
echo "$out"
