#!/usr/bin/env bash
# Review page in headless Debian chromium (playwright-core), against the real `redres serve`.
set -euo pipefail
cd "$(dirname "$0")/../.."
bash tests/web/run.sh
