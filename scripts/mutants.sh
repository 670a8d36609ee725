#!/usr/bin/env bash
# Mutation score of the HI-RL layer (issue 15): cargo-mutants over the four
# modules the paper's claims are about, crates/hirl-core/src/{belief,fusion,
# tabular,concept}, each mutant judged by hirl-core's own tests (its unit
# tests plus the claim tests of proofs-tests/ that are hirl-core targets),
# built with the `mutants` profile (release at opt-level 1). Not run in
# CI: the full run takes hours on two cores. Results and the surviving
# mutants: proofs-tests/MUTANTS.md.
#
#   scripts/mutants.sh                    # every mutant, one shard
#   scripts/mutants.sh --shard 0/4        # a quarter (run 0/4 .. 3/4 to cover all)
#   scripts/mutants.sh --in-diff my.diff  # only mutants in lines a diff touches
#   scripts/mutants.sh --list             # list the mutants, run nothing
#   scripts/mutants.sh --shuffle --iterate # random order, skipping what a run caught
#
# Extra arguments go to cargo-mutants. Output: mutants.out/ under
# $MUTANTS_OUT (default target/mutants), whose outcomes.json and caught.txt,
# missed.txt, unviable.txt, timeout.txt are the checkpoint of a shard.
# Needs cargo-mutants: `cargo install cargo-mutants --locked`.
set -euo pipefail
cd "$(dirname "$0")/.."

if ! cargo mutants --version >/dev/null 2>&1; then
    echo "cargo-mutants is not installed: cargo install cargo-mutants --locked" >&2
    exit 1
fi

out="${MUTANTS_OUT:-target/mutants}"
mkdir -p "$out"
files=()
for m in belief fusion tabular concept; do
    files+=(--file "crates/hirl-core/src/$m/*.rs")
done

# --sharding round-robin needs a --shard: the whole list unless one is given.
shard=(--shard 0/1)
for a in "$@"; do
    case "$a" in --shard|--shard=*) shard=() ;; esac
done

# Incremental builds with the `mutants` profile (Cargo.toml: release at
# opt-level 1, 256 codegen units): a mutant changes one function, so only
# its codegen units and the test binaries are rebuilt. Measured on this
# machine for one mutant of fusion/beta.rs: 37 s to rebuild with the release
# profile, 7 s to rebuild and run every test with this one.
export CARGO_INCREMENTAL=1
# The tests of each mutant: `cargo test --release -p hirl-core --tests`, i.e.
# hirl-core's unit tests and every hirl-core claim test (doctests left out:
# they only repeat the crate-level example). --timeout: the loaded 2-core
# machine needs room (the baseline test run takes about 10 s there; a mutant
# that loops is cut at 120 s and counted as a timeout).
exec nice -n 10 cargo mutants \
    --package hirl-core \
    "${files[@]}" \
    --test-tool cargo \
    --profile mutants \
    --cargo-test-arg=--tests \
    --sharding round-robin "${shard[@]}" \
    --timeout "${MUTANTS_TIMEOUT:-120}" \
    --build-timeout "${MUTANTS_BUILD_TIMEOUT:-600}" \
    --output "$out" \
    "$@"
