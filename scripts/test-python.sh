#!/usr/bin/env bash
# The Python package's tests: builds the package's wheel (pip wheel, maturin), installs it with
# its test and notebook extras into a fresh virtual environment (target/python-venv, or
# $COMMINUTE_VENV) and runs python/tests with pytest, the example notebook included.
set -euo pipefail
cd "$(dirname "$0")/.."
venv="$(realpath -m "${COMMINUTE_VENV:-${CARGO_TARGET_DIR:-target}/python-venv}")"
python="${PYTHON:-python3}"
start=$(date +%s)
rm -rf "$venv"
"$python" -m venv "$venv"
"$venv/bin/python" -m pip install --quiet --upgrade pip
# The wheel first (what a user would install elsewhere), then the package from it with the test
# and notebook extras.
wheels="$venv/wheels"
"$venv/bin/python" -m pip wheel --quiet --no-deps . -w "$wheels"
wheel=$(ls "$wheels"/comminute-*.whl)
"$venv/bin/python" -m pip install --quiet "$wheel[test,notebook]"
built=$(date +%s)
# From outside the source tree, so the installed package is what is imported.
root="$PWD"
(cd "$venv" && COMMINUTE_REQUIRE_NOTEBOOK=1 "$venv/bin/python" -m pytest -q "$root/python/tests")
done=$(date +%s)
echo "test-python: $(basename "$wheel"): build and install $((built - start)) s, tests $((done - built)) s" >&2
