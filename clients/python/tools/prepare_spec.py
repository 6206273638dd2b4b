#!/usr/bin/env python3
"""Adapt the committed OpenAPI document for openapi-python-client, deterministically.

The spec (openapi/redres.json, emitted by the service) is the source of truth; this script does not
change what goes over the wire. It only works around generator limitations:

* openapi-python-client (0.29) rejects a property that is a ``oneOf``/``allOf``/``$ref`` to an object
  *and* carries a ``default`` ("ModelProperty cannot have a default value") and then drops the
  whole schema (here: ``Settings``). The service fills every default itself, so the default is
  removed from such properties and recorded in their description instead.

Usage: prepare_spec.py IN.json OUT.json
"""

import json
import sys


def is_ref_wrapper(schema: dict) -> bool:
    return "$ref" in schema or "oneOf" in schema or "allOf" in schema or "anyOf" in schema


def fix(node, path="#"):
    changed = []
    if isinstance(node, dict):
        if "default" in node and is_ref_wrapper(node) and isinstance(node["default"], (dict, list, str)):
            default = node.pop("default")
            note = "Default: `" + json.dumps(default, sort_keys=True, separators=(",", ":")) + "`."
            inner = node.get("oneOf") or node.get("allOf") or node.get("anyOf")
            if "description" not in node and inner and len(inner) == 1 and "description" in inner[0]:
                node["description"] = inner[0]["description"]
            node["description"] = (node.get("description", "") + " " + note).strip()
            changed.append(path)
        for k, v in node.items():
            changed += fix(v, f"{path}/{k}")
    elif isinstance(node, list):
        for i, v in enumerate(node):
            changed += fix(v, f"{path}/{i}")
    return changed


def main() -> int:
    if len(sys.argv) != 3:
        print(__doc__, file=sys.stderr)
        return 2
    with open(sys.argv[1], encoding="utf-8") as f:
        spec = json.load(f)
    changed = fix(spec)
    with open(sys.argv[2], "w", encoding="utf-8") as f:
        json.dump(spec, f, indent=2, ensure_ascii=False, sort_keys=False)
        f.write("\n")
    for p in changed:
        print(f"prepare_spec: moved default into description at {p}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
