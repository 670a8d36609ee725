#!/usr/bin/env bash
# Tests the Python package python/ (hirl_core) as a user gets it: a fresh
# Python 3.11 venv in a temporary folder, `pip install ./python pytest numpy`
# (maturin's PEP 517 build, maturin itself from PyPI as pinned in
# python/pyproject.toml; mypy too, for its stub check), then the pytest suite
# python/tests, which compares the bindings with hirl-core's values in
# python/tests/reference.json.
#
# The extension is built in the workspace's target/ (python/ is a workspace
# member), so a second run only relinks; the first one compiles pyo3, numpy
# and hirl-core. Quiet unless something fails; pytest's summary is printed.
# Environment: PYTHON3_11 (interpreter, default python3.11); HIRL_TEST_SB3=1
# also installs stable-baselines3 (and torch: several GB), so that the test of
# python/examples/sb3_dqn_hi_target.py runs instead of skipping.
set -euo pipefail
start=$(date +%s)
repo="$(cd "$(dirname "$0")/.." && pwd)"
py311="${PYTHON3_11:-python3.11}"
tmp="$(mktemp -d -t hirl-py-package.XXXXXX)"
trap 'rm -rf "$tmp"' EXIT
log="$tmp/log"

fail() {
  echo "test-python-package: $1" >&2
  [ -s "$log" ] && { echo "--- log ---" >&2; tail -n 60 "$log" >&2; }
  exit 1
}

command -v "$py311" >/dev/null 2>&1 || fail "$py311 not found (the package targets CPython >= 3.11; set PYTHON3_11)"
command -v cargo >/dev/null 2>&1 || fail "cargo not found (pip builds the extension from source)"

"$py311" -m venv "$tmp/venv" >>"$log" 2>&1 || fail "could not create a venv with $py311"
pip=("$tmp/venv/bin/python" -m pip -q --disable-pip-version-check)
# mypy: its stubtest checks the type stubs against the extension.
"${pip[@]}" install "$repo/python" pytest==9.2.0 numpy==2.4.6 mypy==2.4.1 >>"$log" 2>&1 \
  || fail "pip install ./python failed"

# The installed package, not the source folder, must be the one imported.
(cd "$tmp" && "$tmp/venv/bin/python" -c 'import hirl_core, sys; assert "site-packages" in hirl_core.__file__, hirl_core.__file__') \
  >>"$log" 2>&1 || fail "hirl_core does not import from the venv"

if [ "${HIRL_TEST_SB3:-0}" = "1" ]; then
  # Lets tests/test_example.py run the example instead of skipping.
  "${pip[@]}" install stable-baselines3 >>"$log" 2>&1 || fail "pip install stable-baselines3 failed"
fi

cd "$tmp"
"$tmp/venv/bin/pytest" -q -p no:cacheprovider "$repo/python/tests" \
  || fail "pytest failed"
echo "test-python-package: finished in $(( $(date +%s) - start )) s"
