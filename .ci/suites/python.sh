#!/usr/bin/env bash
# Python client suite (called by .ci/test with REDRES_BIN set and the binary built):
#   1. a venv with the test tools and the package installed by pip from clients/python;
#   2. regenerate clients/python/redres_client from openapi/redres.json with the pinned generator
#      and fail on any difference from what is committed;
#   3. pytest against a live `redres serve` (started by the tests' fixture), examples included.
# Exits non-zero on any failure, including pytest collecting no test (exit 5).
set -euo pipefail
cd "$(dirname "$0")/../.."
ROOT=$(pwd)
PYD="$ROOT/clients/python"
export REDRES_BIN="${REDRES_BIN:-$ROOT/target/debug/redres}"
PY=${PYTHON:-python3}
VENV=${REDRES_PY_VENV:-$PYD/.venv}
export PIP_DISABLE_PIP_VERSION_CHECK=1

if [ ! -x "$REDRES_BIN" ]; then
  echo "python suite: no redres binary at $REDRES_BIN" >&2
  exit 1
fi
"$PY" -c 'import sys; sys.exit(0 if sys.version_info >= (3, 11) else "python suite: Python >= 3.11 needed, found " + sys.version)'

# --- 1. venv, test tools, the package ---------------------------------------------------------
echo "-- python: venv $VENV"
"$PY" -m venv "$VENV"
"$VENV/bin/pip" install -q -r "$PYD/requirements-test.txt"
"$VENV/bin/pip" install -q "$PYD"
rm -rf "$PYD/build" "$PYD"/*.egg-info

# --- 2. regenerate and compare ----------------------------------------------------------------
echo "-- python: regenerate redres_client from the spec"
SPEC="$ROOT/openapi/redres.json"
if [ ! -f "$SPEC" ]; then
  # Until the spec file is committed, take it from the binary itself (GET /openapi.json).
  echo "python suite: WARNING: $SPEC is not committed; checking against the spec served by $REDRES_BIN" >&2
  tmp=$(mktemp -d)
  port=$("$VENV/bin/python" -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1])')
  REDRES_TOKENS="reader:r" "$REDRES_BIN" serve --bind "127.0.0.1:$port" --data-dir "$tmp" >"$tmp/log" 2>&1 &
  pid=$!
  for _ in $(seq 1 100); do
    curl -sf "http://127.0.0.1:$port/openapi.json" -o "$tmp/spec.json" && break
    sleep 0.2
  done
  kill "$pid" 2>/dev/null || true
  wait "$pid" 2>/dev/null || true
  [ -s "$tmp/spec.json" ] || { cat "$tmp/log" >&2; echo "python suite: could not fetch /openapi.json" >&2; exit 1; }
  SPEC="$tmp/spec.json"
  trap 'rm -rf "$tmp"' EXIT
fi
REDRES_SPEC="$SPEC" bash "$PYD/generate.sh"
if ! git diff --exit-code --stat -- clients/python/redres_client \
  || [ -n "$(git status --porcelain --untracked-files=all -- clients/python/redres_client)" ]; then
  git status --porcelain --untracked-files=all -- clients/python/redres_client >&2
  git diff -- clients/python/redres_client | head -200 >&2
  echo "python suite: clients/python/redres_client differs from the spec; run bash clients/python/generate.sh and commit" >&2
  exit 1
fi
echo "-- python: generated client matches the spec"

# --- 3. tests ---------------------------------------------------------------------------------
echo "-- python: pytest"
cd "$PYD"
set +e
timeout 900 "$VENV/bin/pytest" -q -p no:cacheprovider tests
rc=$?
set -e
if [ "$rc" -eq 5 ]; then
  echo "python suite: pytest collected no tests" >&2
  exit 1
fi
exit "$rc"
