#!/usr/bin/env bash
# test.sh - set-up and build (setup.sh), then every test; exits with ctest's
# status.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
exec ctest --test-dir build --output-on-failure
