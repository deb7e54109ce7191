#!/usr/bin/env bash
# The logged fuzzing run behind the README's fuzzing figures: the targets in turn (one job at
# a time, under `nice -n 19`), from corpus/<target> and the shipped seeds/<target>, with the
# flags of fuzz/README.md. The config and constructor targets run SECONDS_PER_TARGET seconds
# (default 60), the run targets (*_run) RUN_SECONDS_PER_TARGET (default 600); after a run
# target, its corpus is minimised (`cargo fuzz cmin`: the corpus committed and replayed by
# tests/tests/fuzz_replay.rs). TARGETS (space-separated) picks a subset; the summary keeps the
# rows of the targets not run this time (each row has its date and seconds). The full libFuzzer
# logs go to logs/raw/ (not committed); logs/summary.md gets the command and, per target, the
# executions, the final coverage and features, the corpus size (after cmin for a run target),
# the exit status, any crash artifact and the wall time, then the totals.
#   cargo install cargo-fuzz --locked
#   cd fuzz && bash logged-run.sh           # RUSTC_BOOTSTRAP=1: the toolchain is stable
#   cd fuzz && TARGETS="psf_run null_run" bash logged-run.sh
set -euo pipefail
cd "$(dirname "$0")"
secs="${SECONDS_PER_TARGET:-60}"
run_secs="${RUN_SECONDS_PER_TARGET:-600}"
all=(null_config psf_config lab_config coronagraph_config scc_config constructors
    psf_run null_run lab_run coronagraph_run scc_run)
read -r -a targets <<<"${TARGETS:-${all[*]}}"
mkdir -p logs/raw
summary=logs/summary.md
# The rows already in the summary, by target.
declare -A rows
if [ -f "$summary" ]; then
    while IFS= read -r line; do
        name="$(echo "$line" | sed -n 's/^| `\([a-z_]*\)` |.*/\1/p')"
        [ -n "$name" ] && rows[$name]="$line"
    done <"$summary"
fi
# Writes the summary from the rows (after each target, so a cut run keeps what finished).
write_summary() {
    {
        echo "# Logged fuzzing run"
        echo
        echo "Written by \`fuzz/logged-run.sh\` (last on $(date -u +%Y-%m-%d), $(nproc) cores, $(rustc --version))."
        echo "One target at a time, each for the row's seconds (\`-timeout=20\` for the config and"
        echo "constructor targets, \`-timeout=10\` and a \`cargo fuzz cmin\` after for the run targets):"
        echo
        echo "    RUSTC_BOOTSTRAP=1 nice -n 19 cargo fuzz run -O \$t corpus/\$t seeds/\$t -- \\"
        echo "      -max_total_time=\$seconds -rss_limit_mb=4096 -timeout=\$timeout -max_len=512"
        echo
        echo "| target | date | seconds | executions | exec/s | cov | ft | corpus | exit | crash artifacts | wall s |"
        echo "|---|---|---:|---:|---:|---:|---:|---:|---:|---|---:|"
    } >"$summary"
    total_execs=0
    total_wall=0
    count=0
    for t in "${all[@]}"; do
        [ -n "${rows[$t]:-}" ] || continue
        echo "${rows[$t]}" >>"$summary"
        e="$(echo "${rows[$t]}" | awk -F'|' '{gsub(/ /, "", $5); print $5}')"
        w="$(echo "${rows[$t]}" | awk -F'|' '{gsub(/ /, "", $12); print $12}')"
        e="${e//[^0-9]/}"
        w="${w//[^0-9]/}"
        total_execs=$((total_execs + ${e:-0}))
        total_wall=$((total_wall + ${w:-0}))
        count=$((count + 1))
    done
    {
        echo
        echo "Total: $total_execs executions in $total_wall s of wall time over $count targets."
        echo "Exit 0 with no artifact: no crash, hang (\`-timeout\`) or memory excess (\`-rss_limit_mb\`)."
    } >>"$summary"
}
# Build once first so the per-target time is fuzzing, not compiling.
for t in "${targets[@]}"; do
    RUSTC_BOOTSTRAP=1 nice -n 19 cargo fuzz build -O "$t"
done
for t in "${targets[@]}"; do
    mkdir -p "corpus/$t" "seeds/$t"
    case "$t" in
    *_run) s=$run_secs timeout=10 ;;
    *) s=$secs timeout=20 ;;
    esac
    before="$(ls "artifacts/$t" 2>/dev/null | sort || true)"
    start=$SECONDS
    rc=0
    RUSTC_BOOTSTRAP=1 nice -n 19 cargo fuzz run -O "$t" "corpus/$t" "seeds/$t" -- \
        -max_total_time="$s" -rss_limit_mb=4096 -timeout="$timeout" -max_len=512 \
        >"logs/raw/$t.log" 2>&1 || rc=$?
    wall=$((SECONDS - start))
    after="$(ls "artifacts/$t" 2>/dev/null | sort || true)"
    new="$(comm -13 <(echo "$before") <(echo "$after") | tr '\n' ' ')"
    log="logs/raw/$t.log"
    execs="$(sed -n 's/^Done \([0-9]*\) runs in.*/\1/p' "$log" | tail -1)"
    last="$(grep -E '^#[0-9]+' "$log" | tail -1)"
    [ -n "$execs" ] || execs="$(echo "$last" | sed -n 's/^#\([0-9]*\).*/\1/p')"
    field() { echo "$last" | sed -n "s|.* $1: \([0-9]*\).*|\1|p"; }
    corp="$(field corp)"
    if [[ "$t" == *_run ]]; then
        RUSTC_BOOTSTRAP=1 nice -n 19 cargo fuzz cmin -O "$t" "corpus/$t" -- -timeout="$timeout" \
            >"logs/raw/$t.cmin.log" 2>&1
        corp="$(find "corpus/$t" -type f | wc -l) (cmin)"
    fi
    rows[$t]="| \`$t\` | $(date -u +%Y-%m-%d) | $s | ${execs:-?} | $(field exec/s) | $(field cov) | $(field ft) | $corp | $rc | ${new:-none} | $wall |"
    write_summary
done
write_summary
cat "$summary"
