#!/usr/bin/env bash
# The Python package's tests: builds the package with `pip install .[test,notebook]` into a fresh
# virtual environment (target/python-venv, or $COMMINUTE_VENV) and runs python/tests with pytest,
# the example notebook included.
set -euo pipefail
cd "$(dirname "$0")/.."
venv="$(realpath -m "${COMMINUTE_VENV:-${CARGO_TARGET_DIR:-target}/python-venv}")"
python="${PYTHON:-python3}"
start=$(date +%s)
rm -rf "$venv"
"$python" -m venv "$venv"
"$venv/bin/python" -m pip install --quiet --upgrade pip
"$venv/bin/python" -m pip install --quiet ".[test,notebook]"
built=$(date +%s)
# From outside the source tree, so the installed package is what is imported.
root="$PWD"
(cd "$venv" && COMMINUTE_REQUIRE_NOTEBOOK=1 "$venv/bin/python" -m pytest -q "$root/python/tests")
done=$(date +%s)
echo "test-python: install $((built - start)) s, tests $((done - built)) s" >&2
