# Everyday recipes. `just` is optional: every recipe is a plain cargo command.

# fmt + clippy + tests
check:
    cargo fmt --all -- --check
    cargo clippy --workspace --all-targets -- -D warnings
    cargo test --workspace

# the test suite (what CI runs)
test:
    cargo test --workspace

# the benchmarks recorded in BENCHMARKS.md
bench:
    cargo bench -p drillsweep-model --bench stability
    cargo bench -p drillsweep-model --bench simulate
    cargo bench -p drillsweep-sweep --bench sweep

# run a shipped spec: `just sweep nw2013-lobes`
sweep NAME:
    cargo run --release -- run sweeps/{{NAME}}.toml
