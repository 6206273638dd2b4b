#!/usr/bin/env bash
# schemathesis against the served spec (called by .ci/test with REDRES_BIN set and the binary built):
#   1. a venv of its own with schemathesis and its dependencies pinned (schemathesis-requirements.txt;
#      reinstalled only when that file changes);
#   2. `redres serve` on a free loopback port, a temporary data dir, one dev admin token (admin may
#      call every route, so every operation is exercised past its role check), one solver worker and
#      a short per-job time limit (generated jobs are real solves: they must not hog the machine);
#   3. schemathesis on /openapi.json, every operation, positive and negative data, with the checks
#      not_a_server_error, status_code_conformance, content_type_conformance and
#      response_schema_conformance. Any failure fails the suite, and so does the warning that
#      an operation mostly rejects data generated from the spec ("schema validation mismatch":
#      the validator enforces a rule the spec does not state; schemathesis.toml, with the two
#      operations left out of it and why).
# Bounded: at most SCHEMATHESIS_MAX_EXAMPLES (default 50) generated cases per operation and phase,
# a fixed seed (SCHEMATHESIS_SEED, default 20261215) so CI runs are reproducible, and an overall
# timeout of SCHEMATHESIS_TIMEOUT_S (default 600) seconds.
set -euo pipefail
cd "$(dirname "$0")/../.."
ROOT=$(pwd)
export REDRES_BIN="${REDRES_BIN:-$ROOT/target/debug/redres}"
PY=${PYTHON:-python3}
VENV=${REDRES_ST_VENV:-$ROOT/.ci/.venv-schemathesis}
REQ="$ROOT/.ci/suites/schemathesis-requirements.txt"
MAX_EXAMPLES=${SCHEMATHESIS_MAX_EXAMPLES:-50}
SEED=${SCHEMATHESIS_SEED:-20261215}
TIMEOUT_S=${SCHEMATHESIS_TIMEOUT_S:-600}
export PIP_DISABLE_PIP_VERSION_CHECK=1

if [ ! -x "$REDRES_BIN" ]; then
  echo "schemathesis suite: no redres binary at $REDRES_BIN" >&2
  exit 1
fi

# --- 1. the pinned venv -----------------------------------------------------------------------
stamp="$VENV/.requirements.sha256"
want=$(sha256sum "$REQ" | cut -d' ' -f1)
if [ ! -x "$VENV/bin/schemathesis" ] || [ "$(cat "$stamp" 2>/dev/null)" != "$want" ]; then
  echo "-- schemathesis: venv $VENV"
  "$PY" -m venv "$VENV"
  "$VENV/bin/pip" install -q -r "$REQ"
  echo "$want" >"$stamp"
fi
"$VENV/bin/schemathesis" --version

# --- 2. the service ---------------------------------------------------------------------------
tmp=$(mktemp -d)
pid=""
cleanup() {
  if [ -n "$pid" ] && kill -0 "$pid" 2>/dev/null; then
    kill -TERM "$pid" 2>/dev/null || true
    for _ in $(seq 1 100); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
    kill -KILL "$pid" 2>/dev/null || true
  fi
  rm -rf "$tmp"
}
trap cleanup EXIT
port=$("$VENV/bin/python" -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1])')
base="http://127.0.0.1:$port"
TOKEN="st-admin-$(od -An -N8 -tx1 /dev/urandom | tr -d ' \n')"
REDRES_TOKENS="admin:$TOKEN" REDRES_WORKERS=1 REDRES_JOB_TIME_LIMIT_S=5 REDRES_SHUTDOWN_GRACE_S=1 \
  REDRES_LOG_FORMAT=json RUST_LOG=warn "$REDRES_BIN" serve --bind "127.0.0.1:$port" --data-dir "$tmp/data" >"$tmp/serve.log" 2>&1 &
pid=$!
for _ in $(seq 1 150); do
  curl -sf "$base/readyz" -o /dev/null && break
  kill -0 "$pid" 2>/dev/null || { cat "$tmp/serve.log" >&2; echo "schemathesis suite: redres serve exited" >&2; exit 1; }
  sleep 0.2
done
curl -sf "$base/readyz" -o /dev/null || { cat "$tmp/serve.log" >&2; echo "schemathesis suite: redres serve not ready" >&2; exit 1; }

# --- 3. schemathesis --------------------------------------------------------------------------
echo "-- schemathesis: $base/openapi.json (max $MAX_EXAMPLES examples per operation, seed $SEED)"
set +e
# run from the temp dir: schemathesis keeps a cache directory (.schemathesis/) in its working dir
(cd "$tmp" && timeout "$TIMEOUT_S" "$VENV/bin/schemathesis" --config-file "$ROOT/.ci/suites/schemathesis.toml" run "$base/openapi.json" \
  --url "$base" \
  --header "Authorization: Bearer $TOKEN" \
  --checks not_a_server_error,status_code_conformance,content_type_conformance,response_schema_conformance \
  --mode all \
  --max-examples "$MAX_EXAMPLES" \
  --seed "$SEED" \
  --workers 1 \
  --request-timeout 30 \
  --generation-database none \
  --no-color \
  --report junit --report-dir "$tmp/report")
rc=$?
set -e
if [ "$rc" -ne 0 ]; then
  echo "schemathesis suite: exit $rc (124 = timed out after $TIMEOUT_S s); last lines of the service log:" >&2
  tail -n 40 "$tmp/serve.log" >&2
  exit 1
fi
if grep -q '"level":"ERROR"' "$tmp/serve.log"; then
  echo "schemathesis suite: the service logged errors:" >&2
  grep '"level":"ERROR"' "$tmp/serve.log" | head -20 >&2
  exit 1
fi
echo "-- schemathesis: passed"
