#!/usr/bin/env bash
# Generate the typed Python client (package redres_client/) from the committed OpenAPI spec.
#
#   bash clients/python/generate.sh            # spec: openapi/redres.json at the repo root
#   REDRES_SPEC=/path/spec.json bash generate.sh
#
# The generator and its formatter are pinned in requirements-generate.txt and installed into a
# venv of their own (.venv-gen, or $REDRES_GEN_VENV), so the output is reproducible: CI runs this
# script and fails when redres_client/ differs from what is committed (.ci/suites/python.sh).
# Never edit redres_client/ by hand; hand-written code lives in redres_lab/.
set -euo pipefail
HERE=$(cd "$(dirname "$0")" && pwd)
ROOT=$(cd "$HERE/../.." && pwd)
SPEC=${REDRES_SPEC:-$ROOT/openapi/redres.json}
VENV=${REDRES_GEN_VENV:-$HERE/.venv-gen}
PY=${PYTHON:-python3}

if [ ! -f "$SPEC" ]; then
  echo "generate.sh: no spec at $SPEC" >&2
  exit 1
fi

# --- the pinned generator ---------------------------------------------------------------------
stamp="$VENV/.requirements.sha256"
want=$(sha256sum "$HERE/requirements-generate.txt" | cut -d' ' -f1)
if [ ! -x "$VENV/bin/openapi-python-client" ] || [ "$(cat "$stamp" 2>/dev/null)" != "$want" ]; then
  echo "generate.sh: installing the generator into $VENV" >&2
  "$PY" -m venv "$VENV"
  "$VENV/bin/pip" install -q --disable-pip-version-check -r "$HERE/requirements-generate.txt"
  echo "$want" >"$stamp"
fi

# --- generate into a scratch dir, then replace the package ------------------------------------
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
"$VENV/bin/python" "$HERE/tools/prepare_spec.py" "$SPEC" "$work/spec.json"
(
  cd "$work"
  PATH="$VENV/bin:$PATH" openapi-python-client generate \
    --path "$work/spec.json" \
    --config "$HERE/openapi-python-client.yaml" \
    --meta none \
    --output-path "$work/redres_client" >"$work/log" 2>&1
) || { cat "$work/log" >&2; echo "generate.sh: generator failed" >&2; exit 1; }
# A warning means part of the spec was dropped from the client: treat it as an error.
if grep -qiE "warning|unable to process" "$work/log"; then
  cat "$work/log" >&2
  echo "generate.sh: the generator reported problems (above); fix the spec or tools/prepare_spec.py" >&2
  exit 1
fi
find "$work/redres_client" -name __pycache__ -prune -exec rm -rf {} + 2>/dev/null || true
rm -rf "$work/redres_client/.ruff_cache"
rm -rf "$HERE/redres_client"
cp -r "$work/redres_client" "$HERE/redres_client"
echo "generate.sh: redres_client/ generated from ${SPEC#$ROOT/} ($(find "$HERE/redres_client" -name '*.py' | wc -l) files)" >&2
