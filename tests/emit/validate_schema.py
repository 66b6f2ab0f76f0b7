# SPDX-License-Identifier: MIT
# Validates JSON files against a JSON Schema (draft 2020-12) with
# python3-jsonschema: checks the schema against its meta-schema, then each
# file. Prints "ok FILE" or "invalid FILE: PATH: MESSAGE" per file; exit 0
# when all are valid, 1 otherwise, 3 when jsonschema is missing.
import json
import sys

try:
    import jsonschema
except ImportError:
    print("jsonschema is not installed (Debian package python3-jsonschema)")
    sys.exit(3)

schema = json.load(open(sys.argv[1]))
jsonschema.Draft202012Validator.check_schema(schema)
validator = jsonschema.Draft202012Validator(schema)
bad = 0
for path in sys.argv[2:]:
    errors = sorted(validator.iter_errors(json.load(open(path))), key=lambda e: list(e.path))
    if errors:
        bad += 1
        e = errors[0]
        print("invalid %s: /%s: %s" % (path, "/".join(str(p) for p in e.path), e.message))
    else:
        print("ok %s" % path)
sys.exit(1 if bad else 0)
