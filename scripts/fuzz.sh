#!/usr/bin/env bash
# Runs every fuzz target (fuzz/fuzz_targets/) for SECONDS each, one after
# the other on one core, and prints one result line per target: its
# executions, coverage, corpus and the crashes (panics, overflows, OOMs,
# timeouts) libFuzzer left in fuzz/artifacts/TARGET/. Not part of the test
# suite or CI: it needs nightly and cargo-fuzz.
#
#   scripts/fuzz.sh [SECONDS] [TARGET...]    (default 600 s, every target)
#
# Each target starts from its working corpus fuzz/corpus/TARGET/ (not in
# git, where new inputs go) and its seeds fuzz/seeds/TARGET/. The logs are
# in fuzz/logs/TARGET.log. One libFuzzer process per target, on one core
# (`-jobs=1` would only fork a child that logs to fuzz-0.log instead).
# Exits non-zero if any target found a crash.
set -u
cd "$(dirname "$0")/../fuzz"
secs=${1:-600}
shift || true
if [ $# -gt 0 ]; then
    targets=("$@")
else
    targets=(parse_rad parse_cal read_octree read_mesh read_bsdf_xml read_tpm)
fi
cargo +nightly fuzz build || exit 2
mkdir -p logs
failed=0
for t in "${targets[@]}"; do
    mkdir -p "corpus/$t" "artifacts/$t"
    before=$(ls "artifacts/$t" | wc -l)
    nice -n 10 cargo +nightly fuzz run "$t" "corpus/$t" "seeds/$t" -- \
        -max_total_time="$secs" -rss_limit_mb=2048 -max_len=65536 -timeout=10 \
        > "logs/$t.log" 2>&1
    rc=$?
    found=$(( $(ls "artifacts/$t" | wc -l) - before ))
    # libFuzzer's last status line: "#N DONE cov: C ft: F corp: K/SIZE ..."
    status=$(grep -E '^#[0-9]+' "logs/$t.log" | tail -1)
    execs=$(echo "$status" | sed -nE 's/^#([0-9]+).*/\1/p')
    cov=$(echo "$status" | sed -nE 's/.* cov: ([0-9]+).*/\1/p')
    corp=$(echo "$status" | sed -nE 's/.* corp: ([0-9]+\/[0-9a-zA-Z]+).*/\1/p')
    echo "$t: ${secs}s, exit $rc, executions ${execs:-?}, coverage ${cov:-?}, corpus ${corp:-?}, crashes $found"
    if [ "$rc" -ne 0 ] || [ "$found" -ne 0 ]; then
        failed=1
        grep -m1 -E "panicked|ERROR: libFuzzer|SUMMARY" "logs/$t.log" | sed 's/^/    /'
        ls -t "artifacts/$t" | head -3 | sed "s|^|    artifacts/$t/|"
    fi
done
exit $failed
