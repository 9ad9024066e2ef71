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

# check's estimates against whole runs of every shipped spec (BENCHMARKS.md, "check's
# estimates against runs"): the estimate, the wall and CPU time of each command on
# this machine, one markdown row per command. Takes about 40 minutes on 2 cores.
estimates:
    #!/usr/bin/env bash
    set -euo pipefail
    cargo build --release --quiet
    bin="$PWD/target/release/drillsweep"
    out="$(mktemp -d)"
    echo "| spec | command | estimated (2 threads) | wall | CPU | CPU / estimate |"
    echo "|---|---|---|---|---|---|"
    for spec in sweeps/*.toml; do
        for cmd in $("$bin" check "$spec" --json | python3 -c 'import json,sys; print(" ".join(c["command"] for c in json.load(sys.stdin)["commands"]))'); do
            est=$("$bin" check "$spec" --json | python3 -c "import json,sys; c=[c for c in json.load(sys.stdin)['commands'] if c['command']=='$cmd'][0]; print(c['core_seconds'])")
            /usr/bin/time -f "%e %U %S" -o "$out/time" "$bin" "$cmd" "$spec" -q --threads 2 -o "$out/x.parquet" --force > /dev/null
            read -r wall user sys < "$out/time"
            python3 -c "e=$est; w=$wall; c=$user+$sys; print(f'| $(basename "$spec") | $cmd | {e/2:.1f} s | {w:.1f} s | {c:.1f} s | {c/e:.2f} |')"
        done
    done
    rm -rf "$out"
