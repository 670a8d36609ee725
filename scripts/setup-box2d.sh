#!/usr/bin/env bash
# Makes this machine able to build hirl's `box2d` feature: the native
# CarRacing (`CarRacing-box2d`, `CarRacingContinuous-box2d`) on Box2D 2.3.1,
# whose C++ the wrapped2d crate compiles with cmake and the C++ compiler.
#
# Installs cmake (Debian's package as root; otherwise cmake from PyPI into
# ~/.local with pip) when it is missing, checks g++, then says how to build.
# Idempotent; quiet unless something fails.
set -euo pipefail

fail() { echo "setup-box2d: $1" >&2; exit 1; }

if ! command -v cmake >/dev/null 2>&1; then
  if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then
    apt-get install -y -qq cmake >/dev/null 2>&1 \
      || { apt-get update -qq >/dev/null 2>&1 && apt-get install -y -qq cmake >/dev/null 2>&1; } \
      || fail "apt-get install cmake failed"
  else
    python3 -m pip install --user -q "cmake>=3.16,<4" || fail "pip install cmake failed"
    export PATH="$HOME/.local/bin:$PATH"
    echo "setup-box2d: cmake is in ~/.local/bin; add it to PATH"
  fi
fi
command -v cmake >/dev/null 2>&1 || fail "cmake still not found"
command -v c++ >/dev/null 2>&1 || fail "no C++ compiler (c++); install g++"
echo "setup-box2d: $(cmake --version | head -n1); build with: cargo build --release --features box2d"
