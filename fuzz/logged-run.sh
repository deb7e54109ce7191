#!/usr/bin/env bash
# The logged fuzzing run behind the README's fuzzing figures: each of the six targets in turn
# (one job at a time), for SECONDS_PER_TARGET seconds (default 60), from corpus/<target> and
# the shipped seeds/<target>, with the flags of fuzz/README.md. The full libFuzzer logs go to
# logs/raw/ (not committed); logs/summary.md gets the command and, per target, the executions,
# the final coverage and features, the corpus size, the exit status, any crash artifact and the
# wall time, then the totals.
#   cargo install cargo-fuzz --locked
#   cd fuzz && bash logged-run.sh           # RUSTC_BOOTSTRAP=1: the toolchain is stable
set -euo pipefail
cd "$(dirname "$0")"
secs="${SECONDS_PER_TARGET:-60}"
targets=(null_config psf_config lab_config coronagraph_config scc_config constructors)
mkdir -p logs/raw
# Build once first so the per-target time is fuzzing, not compiling.
RUSTC_BOOTSTRAP=1 cargo fuzz build -O
summary=logs/summary.md
{
    echo "# Logged fuzzing run"
    echo
    echo "Written by \`fuzz/logged-run.sh\` on $(date -u +%Y-%m-%d) ($(nproc) cores, $(rustc --version))."
    echo "One target at a time, each:"
    echo
    echo "    RUSTC_BOOTSTRAP=1 cargo fuzz run -O \$t corpus/\$t seeds/\$t -- \\"
    echo "      -max_total_time=$secs -rss_limit_mb=4096 -timeout=20"
    echo
    echo "| target | executions | exec/s | cov | ft | corpus | exit | crash artifacts | wall s |"
    echo "|---|---:|---:|---:|---:|---:|---:|---|---:|"
} >"$summary"
total_execs=0
total_wall=0
for t in "${targets[@]}"; do
    mkdir -p "corpus/$t" "seeds/$t"
    before="$(ls "artifacts/$t" 2>/dev/null | sort || true)"
    start=$SECONDS
    rc=0
    RUSTC_BOOTSTRAP=1 cargo fuzz run -O "$t" "corpus/$t" "seeds/$t" -- \
        -max_total_time="$secs" -rss_limit_mb=4096 -timeout=20 >"logs/raw/$t.log" 2>&1 || rc=$?
    wall=$((SECONDS - start))
    after="$(ls "artifacts/$t" 2>/dev/null | sort || true)"
    new="$(comm -13 <(echo "$before") <(echo "$after") | tr '\n' ' ')"
    log="logs/raw/$t.log"
    execs="$(sed -n 's/^Done \([0-9]*\) runs in.*/\1/p' "$log" | tail -1)"
    last="$(grep -E '^#[0-9]+' "$log" | tail -1)"
    [ -n "$execs" ] || execs="$(echo "$last" | sed -n 's/^#\([0-9]*\).*/\1/p')"
    field() { echo "$last" | sed -n "s|.* $1: \([0-9]*\).*|\1|p"; }
    echo "| \`$t\` | ${execs:-?} | $(field exec/s) | $(field cov) | $(field ft) | $(field corp) | $rc | ${new:-none} | $wall |" >>"$summary"
    total_execs=$((total_execs + ${execs:-0}))
    total_wall=$((total_wall + wall))
done
{
    echo
    echo "Total: $total_execs executions in $total_wall s of wall time over ${#targets[@]} targets."
    echo "Exit 0 with no artifact: no crash, hang (\`-timeout=20\`) or memory excess (\`-rss_limit_mb\`)."
} >>"$summary"
cat "$summary"
