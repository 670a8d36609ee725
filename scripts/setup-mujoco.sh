#!/usr/bin/env bash
# Installs the MuJoCo C library that the `*-v5` environments load at run time.
#
# Fetches the pinned PyPI wheel `mujoco==3.17.0` (CPython 3.11, manylinux
# x86_64) with `pip download --no-deps`, and unpacks `libmujoco.so.3.17.0`
# and its headers into `<repo>/.mujoco/` (gitignored):
#   .mujoco/lib/libmujoco.so.3.17.0, .mujoco/lib/libmujoco.so -> libmujoco.so.3.17.0
#   .mujoco/include/mujoco/*.h
# hirl finds the library there, or in `$HIRL_MUJOCO_DIR` (same layout) when set.
# Idempotent: a complete install is left as it is.
set -euo pipefail

VERSION=3.17.0
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
DEST="${HIRL_MUJOCO_DIR:-$ROOT/.mujoco}"
LIB="$DEST/lib/libmujoco.so.$VERSION"

if [ -f "$LIB" ] && [ -L "$DEST/lib/libmujoco.so" ] && [ -f "$DEST/include/mujoco/mujoco.h" ] \
  && [ "$(cat "$DEST/VERSION" 2>/dev/null)" = "$VERSION" ]; then
  echo "setup-mujoco: MuJoCo $VERSION already in $DEST"
  exit 0
fi

PY="${PYTHON:-}"
if [ -z "$PY" ]; then
  for c in python3.11 python3; do
    if command -v "$c" >/dev/null 2>&1; then PY="$c"; break; fi
  done
fi
if [ -z "$PY" ] || ! "$PY" -m pip --version >/dev/null 2>&1; then
  echo "setup-mujoco: needs python3 with pip (to download the mujoco==$VERSION wheel)" >&2
  exit 1
fi

TMP="$(mktemp -d)"
trap 'rm -rf "$TMP"' EXIT
"$PY" -m pip download --quiet --no-deps --only-binary=:all: \
  --python-version 3.11 --implementation cp --abi cp311 \
  --platform manylinux_2_28_x86_64 "mujoco==$VERSION" -d "$TMP"
WHEEL="$(ls "$TMP"/mujoco-"$VERSION"-*.whl | head -n 1)"

"$PY" - "$WHEEL" "$TMP/unpacked" <<'PYEOF'
import sys, zipfile
wheel, out = sys.argv[1], sys.argv[2]
with zipfile.ZipFile(wheel) as z:
    names = [n for n in z.namelist()
             if n.startswith("mujoco/include/mujoco/") or n.startswith("mujoco/libmujoco.so")]
    z.extractall(out, names)
PYEOF

rm -rf "$DEST.new"
mkdir -p "$DEST.new/lib" "$DEST.new/include"
cp "$TMP/unpacked/mujoco/libmujoco.so.$VERSION" "$DEST.new/lib/"
ln -s "libmujoco.so.$VERSION" "$DEST.new/lib/libmujoco.so"
cp -r "$TMP/unpacked/mujoco/include/mujoco" "$DEST.new/include/"
echo "$VERSION" > "$DEST.new/VERSION"
rm -rf "$DEST"
mv "$DEST.new" "$DEST"
# The build looks for the library (build.rs: the tests that need it stop
# being ignored); touching build.rs makes the next cargo build look again.
touch "$ROOT/build.rs"
echo "setup-mujoco: MuJoCo $VERSION installed in $DEST (library $LIB, headers $DEST/include/mujoco)"
