#!/usr/bin/env bash
# Mutation scores, in two scopes (results and the surviving mutants:
# proofs-tests/MUTANTS.md). Not run in CI: a full run takes hours on two
# cores. Every build uses the `mutants` profile (release at opt-level 1).
#
# - `core` (the default): the HI-RL layer, cargo-mutants over the four
#   modules the paper's claims are about, crates/hirl-core/src/{belief,
#   fusion,tabular,concept}, each mutant judged by hirl-core's own tests (its
#   unit tests plus the claim tests of proofs-tests/ that are hirl-core
#   targets).
# - `agents`: the HI code paths of src/agent, the functions of the HI-DQN,
#   HI-PPO, HI-SAC and HI-TD3 updates that compute the paper's equations
#   (`$AGENT_HI_FUNCTIONS` below) and the concept and belief plumbing of
#   hi_discrete.rs and concepts.rs, each mutant judged by hirl's unit tests
#   (the agents' equation tests among them); `MUTANTS_WITH_CLAIMS=1` adds
#   the three claim tests that call agent functions (hi_ppo_surrogate,
#   hi_sac_losses, hi_continuous_networks).
#
#   scripts/mutants.sh                    # every core mutant, one shard
#   scripts/mutants.sh agents             # every agents mutant
#   scripts/mutants.sh agents --list      # list the agents mutants, run nothing
#   scripts/mutants.sh --shard 0/4        # a quarter (run 0/4 .. 3/4 to cover all)
#   scripts/mutants.sh --in-diff my.diff  # only mutants in lines a diff touches
#   scripts/mutants.sh --list             # list the mutants, run nothing
#   scripts/mutants.sh --shuffle --iterate # random order, skipping what a run caught
#
# Extra arguments go to cargo-mutants (after the scope, if one is given).
# Output: mutants.out/ under $MUTANTS_OUT (default target/mutants for core,
# target/mutants-agents for agents), whose outcomes.json and caught.txt,
# missed.txt, unviable.txt, timeout.txt are the checkpoint of a shard.
# Needs cargo-mutants: `cargo install cargo-mutants --locked`.
set -euo pipefail
cd "$(dirname "$0")/.."

if ! cargo mutants --version >/dev/null 2>&1; then
    echo "cargo-mutants is not installed: cargo install cargo-mutants --locked" >&2
    exit 1
fi

scope=core
case "${1:-}" in
    core | agents)
        scope=$1
        shift
        ;;
esac

# The functions of the agents' updates that compute the HI-RL equations
# (cargo-mutants names a mutant after the function it is in). The rest of
# those files is the baselines' code, configuration and checkpointing,
# judged by other tests (agents_learning, determinism, resume, algo_registry).
AGENT_HI_FUNCTIONS='Dqn::hi_next_value|Ppo::hi_beta|hi_minibatch|hi_ratio|clipped_surrogate'
AGENT_HI_FUNCTIONS+='|Sac::critic_target|Sac::hi_belief_update|Sac::dist|HiSac::rows|[^_]fuse|soft_target|actor_objective'
AGENT_HI_FUNCTIONS+='|HiTd3::perturbation|hi_blend'
AGENT_HI_FUNCTIONS+='|ConceptBelief::(observe|belief_batch|concepts_of)|WarmupConcepts::(observe|assign|fit_now)'

files=()
case $scope in
    core)
        out="${MUTANTS_OUT:-target/mutants}"
        package=hirl-core
        for m in belief fusion tabular concept; do
            files+=(--file "crates/hirl-core/src/$m/*.rs")
        done
        # hirl-core's unit tests and every hirl-core claim test (doctests
        # left out: they only repeat the crate-level example).
        tests=(--cargo-test-arg=--tests)
        ;;
    agents)
        out="${MUTANTS_OUT:-target/mutants-agents}"
        package=hirl
        for f in dqn ppo sac td3 hi_discrete concepts; do
            files+=(--file "src/agent/$f.rs")
        done
        files+=(--re "$AGENT_HI_FUNCTIONS")
        # hirl's unit tests (the agents' equation tests in src/agent/*/):
        # seconds per mutant. Given to every cargo call (--cargo-arg), so a
        # mutant builds one test binary, not every test target of the crate.
        # MUTANTS_WITH_CLAIMS=1 adds the three claim tests that call agent
        # functions (each links its own copy of the library: about twice the
        # build per mutant); with --iterate it judges the mutants an
        # earlier run missed.
        tests=(--cargo-arg=--lib)
        if [ "${MUTANTS_WITH_CLAIMS:-0}" = 1 ]; then
            for t in hi_ppo_surrogate hi_sac_losses hi_continuous_networks; do
                tests+=("--cargo-arg=--test=$t")
            done
        fi
        ;;
esac
mkdir -p "$out"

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
# A run killed in the middle of a build can leave that cache inconsistent
# (the unmutated baseline then fails to link, "undefined hidden symbol"):
# remove target/mutants/incremental/hirl-* and start the shard again.
export CARGO_INCREMENTAL=1
# --timeout: the loaded 2-core machine needs room (the core baseline test
# run takes about 10 s there; a mutant that loops is cut at 120 s and
# counted as a timeout).
exec nice -n 10 cargo mutants \
    --package "$package" \
    "${files[@]}" \
    --test-tool cargo \
    --profile mutants \
    "${tests[@]}" \
    --sharding round-robin "${shard[@]}" \
    --timeout "${MUTANTS_TIMEOUT:-120}" \
    --build-timeout "${MUTANTS_BUILD_TIMEOUT:-600}" \
    --output "$out" \
    "$@"
