#!/usr/bin/env bash
# Short fuzz run for CI: every cargo-fuzz target of fuzz/ for FUZZ_SECONDS (20) seconds each,
# one after the other, seeded by fuzz/seed.sh. Exits non-zero when a target crashes, hangs
# (-timeout) or allocates too much (-rss_limit_mb); the failing input is left in
# fuzz/artifacts/<target>/.
#
# Installs nothing: without cargo-fuzz, or without a toolchain that takes -Zsanitizer (nightly,
# or the stable one with RUSTC_BOOTSTRAP=1), it prints a NOTICE and exits 0.
# Long runs: see fuzz/README.md.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds="${FUZZ_SECONDS:-20}"

if ! cargo fuzz --version >/dev/null 2>&1; then
    echo "NOTICE: cargo fuzz not available, skipping fuzz smoke run"
    exit 0
fi

# cargo-fuzz passes -Zsanitizer=address: take the default toolchain with RUSTC_BOOTSTRAP=1
# (its standard library ships the ASan runtime), else a nightly one.
probe="$(mktemp -d)"
trap 'rm -rf "$probe"' EXIT
echo 'fn main() {}' >"$probe/p.rs"
toolchain=()
if RUSTC_BOOTSTRAP=1 rustc -Zsanitizer=address "$probe/p.rs" -o "$probe/p" >/dev/null 2>&1; then
    export RUSTC_BOOTSTRAP=1
elif rustc +nightly -Zsanitizer=address "$probe/p.rs" -o "$probe/p" >/dev/null 2>&1; then
    toolchain=(+nightly)
else
    echo "NOTICE: cargo fuzz not available (no toolchain takes -Zsanitizer=address), skipping fuzz smoke run"
    exit 0
fi
# Cargo caches rustc's answers in target/.rustc_info.json without RUSTC_BOOTSTRAP in the
# key: an answer cached by a build without it would refuse -Z here.
rm -f fuzz/target/.rustc_info.json

bash fuzz/seed.sh >/dev/null
targets=$(cargo "${toolchain[@]}" fuzz list)
echo "building the fuzz targets: $(echo $targets)"
cargo "${toolchain[@]}" fuzz build

failed=()
for t in $targets; do
    echo "--- fuzz target $t: ${seconds} s"
    mkdir -p "fuzz/corpus/$t"
    if ! cargo "${toolchain[@]}" fuzz run "$t" "fuzz/corpus/$t" -- \
        -max_total_time="$seconds" -rss_limit_mb=512 -max_len=65536 -timeout=5 \
        -print_final_stats=1 >"$probe/$t.log" 2>&1; then
        # the finding (panic message, or libFuzzer's timeout / out-of-memory report) and its input
        grep -a -A8 -E "panicked at|ERROR: libFuzzer|==ERROR" "$probe/$t.log" | head -n 40 || true
        grep -a -E "Test unit written to|SUMMARY" "$probe/$t.log" || tail -n 30 "$probe/$t.log"
        failed+=("$t")
    else
        grep -E '^(stat::number_of_executed_units|stat::peak_rss_mb|Done)' "$probe/$t.log" || true
    fi
done

if [ "${#failed[@]}" -gt 0 ]; then
    echo "FUZZ SMOKE FAILED: ${failed[*]} (inputs in fuzz/artifacts/)"
    exit 1
fi
echo "fuzz smoke: $(echo $targets | wc -w) targets, ${seconds} s each, no crash"
