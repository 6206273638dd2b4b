# openapi-python-client configuration (used by generate.sh; see requirements-generate.txt for the version).
project_name_override: redres-client
package_name_override: redres_client
# Formatting is part of the output: run ruff isolated from any pyproject so the result does not
# depend on where the tree is generated, and without a cache directory inside the package.
post_hooks:
  - "ruff check --isolated --no-cache --line-length 120 --extend-select=I --fix-only ."
  - "ruff format --isolated --no-cache --line-length 120 ."
