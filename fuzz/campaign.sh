#!/usr/bin/env bash
# A longer local fuzzing campaign that accumulates: every target runs for SECONDS from its
# committed seeds (fuzz/seeds/TARGET), the local corpus (fuzz/corpus/TARGET, not committed) and
# its regressions; then the seeds are replaced by a minimized merge of all of them (libFuzzer
# -merge=1 keeps the smallest inputs that together reach the same coverage) and the cumulative
# executions per target are updated in fuzz/executions.tsv and in the table of fuzz/README.md.
# Commit fuzz/seeds, fuzz/executions.tsv and fuzz/README.md afterwards; CI starts from the seeds.
#
# Usage: fuzz/campaign.sh [SECONDS] [TARGET...]   (default 300 s, every [[bin]] of Cargo.toml)
#        JOBS=2 runs two targets at a time (default 1).
set -euo pipefail

cd "$(dirname "$0")/.."
seconds="${1:-300}"
shift || true
jobs="${JOBS:-1}"
if [[ $# -gt 0 ]]; then
    targets=("$@")
    named=1
else
    mapfile -t targets < <(awk '
        /^\[\[bin\]\]/ { inbin = 1; next }
        /^\[/ { inbin = 0 }
        inbin && /^[[:space:]]*name[[:space:]]*=/ { gsub(/.*=[[:space:]]*"|".*/, ""); print }
    ' fuzz/Cargo.toml)
fi
log_dir="$(mktemp -d)"
trap 'rm -rf "$log_dir"' EXIT

if [[ -n "${named:-}" ]]; then
    for t in "${targets[@]}"; do cargo +nightly fuzz build --fuzz-dir fuzz "$t"; done
else
    cargo +nightly fuzz build --fuzz-dir fuzz
fi

# Runs one target and merges its corpora into fresh seeds; prints "TARGET EXECUTIONS SEEDS".
campaign() {
    local t="$1" log="$log_dir/$1.log"
    mkdir -p "fuzz/corpus/$t" "fuzz/seeds/$t"
    local dirs=("fuzz/corpus/$t" "fuzz/seeds/$t")
    [[ -d "fuzz/regressions/$t" ]] && dirs+=("fuzz/regressions/$t")
    # New inputs land in the first directory: the local corpus, never the seeds or regressions.
    if ! cargo +nightly fuzz run --fuzz-dir fuzz "$t" "${dirs[@]}" -- \
        -max_total_time="$seconds" -print_final_stats=1 >"$log" 2>&1; then
        echo "$t FAILED (input in fuzz/artifacts/$t/); last lines of its log:" >&2
        tail -n 30 "$log" >&2
        return 1
    fi
    local runs
    runs=$(grep -E '^stat::number_of_executed_units:' "$log" | tail -n 1 | awk '{print $2}')
    local merged="$log_dir/seeds-$t"
    mkdir -p "$merged"
    cargo +nightly fuzz run --fuzz-dir fuzz "$t" "$merged" "fuzz/seeds/$t" "fuzz/corpus/$t" -- \
        -merge=1 >"$log_dir/$t.merge.log" 2>&1
    rm -rf "fuzz/seeds/$t"
    mv "$merged" "fuzz/seeds/$t"
    echo "$t ${runs:-0} $(find "fuzz/seeds/$t" -type f | wc -l)"
}

results="$log_dir/results"
: >"$results"
running=0
for t in "${targets[@]}"; do
    campaign "$t" >>"$results" &
    running=$((running + 1))
    if [[ $running -ge $jobs ]]; then
        wait -n || echo "a target failed" >&2
        running=$((running - 1))
    fi
done
wait || true

# Cumulative executions: fuzz/executions.tsv holds "TARGET<TAB>EXECUTIONS" lines.
table=fuzz/executions.tsv
touch "$table"
while read -r t runs n_seeds; do
    old=$(awk -F'\t' -v t="$t" '$1 == t { print $2 }' "$table")
    total=$(( ${old:-0} + runs ))
    awk -F'\t' -v t="$t" '$1 != t' "$table" >"$table.new"
    printf '%s\t%s\n' "$t" "$total" >>"$table.new"
    sort "$table.new" >"$table"
    rm -f "$table.new"
    printf '%-14s %12s executions now (%s in all), %s seeds\n' "$t" "$runs" "$total" "$n_seeds"
done <"$results"

# The README table between its markers.
{
    echo "| target | executions (cumulative) | seeds |"
    echo "|---|---:|---:|"
    while IFS=$'\t' read -r t total; do
        echo "| \`$t\` | $total | $(find "fuzz/seeds/$t" -type f 2>/dev/null | wc -l) |"
    done <"$table"
} >"$log_dir/table.md"
awk -v table="$log_dir/table.md" '
    /<!-- executions:begin -->/ { print; while ((getline line < table) > 0) print line; skip = 1; next }
    /<!-- executions:end -->/ { skip = 0 }
    !skip { print }
' fuzz/README.md >"$log_dir/README.md"
cp "$log_dir/README.md" fuzz/README.md
du -sh fuzz/seeds
