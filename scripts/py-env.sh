#!/usr/bin/env bash
# Create (once) the project's Python test environment in target/py-venv and install the
# pinned packages of scripts/requirements-test.txt; prints the venv's python path.
# Needs python3 (3.9 or newer) with the venv module.
set -euo pipefail
cd "$(dirname "$0")/.."
venv=target/py-venv
req=scripts/requirements-test.txt
if [ ! -x "$venv/bin/python" ]; then
  python3 -m venv "$venv" >&2
fi
stamp="$venv/.requirements"
if ! cmp -s "$req" "$stamp"; then
  "$venv/bin/python" -m pip install --quiet --disable-pip-version-check -r "$req" >&2
  cp "$req" "$stamp"
fi
echo "$venv/bin/python"
