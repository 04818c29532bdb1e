#!/usr/bin/env bash
# Reading and writing speed of quirk-merge against every baseline, in one run:
# cat > /dev/null (the limit), the hepmc2 and lhef crates, pyhepmc, pylhe, and
# the time just to format the same numbers (zmij/ryu + itoa); each input also gzipped
# (level 6), read by us, inflated alone (zlib-rs, miniz_oxide) and by gzip -dc. Prints a markdown
# table (MB/s, events/s, ratios) and the issue-5 targets with PASS/MISS.
#
#   tools/bench.sh                     inputs of >= 200 MB each, best of 5 (tools timed in turns)
#   tools/bench.sh --size-mb 50        smaller inputs
#   tools/bench.sh --quick             CI: 2 MB inputs, every tool once, checks only (no timings),
#                                      then --threads 2 against --threads 1, byte for byte
#
#   tools/bench.sh --no-threads        without the thread-scaling table (tools/bench_threads.py)
#   tools/bench.sh --no-corpus         without the second table, on generator files of the corpus
#
# When the corpus is there (../shared/corpus), the full run then repeats the HepMC2 and LHE
# rows on files as generators write them: Pythia 8 / HepMC 2.06 IO_GenEvent (%.16e floats,
# hepmc3-tests/inputIO6.hepmc) and MadGraph 3.5.8 LHE with 145 <wgt> weights per event
# (lhe-real/pylhe-testfile-madgraph5-3.5.8-pp_to_jj.lhe.gz), each repeated to >= 200 MB.
# After the reading/writing tables, the full run times quirk-merge and quirk-convert with
# --threads 1 and 2 (tools/bench_threads.py) and prints those ratios too.
# Other options go to the bench program (tools/bench/src/main.rs):
#   --repeats N --workdir DIR --only hepmc2,hepmc3,lhe --no-python
#   --hepmc-source FILE --lhe-source FILE
# The sources default to the fixtures (fixtures/scalar_m2000_gg.hepmc2.gz,
# fixtures/quirk_pairs_m1000.lhe) and, while those are absent, to the corpus
# (hepmc3-tests/inputIO6.hepmc, lhe-real/pylhe-testfile-madgraph5-3.5.8-pp_to_jj.lhe.gz).
#
# The GPL baselines (hepmc2, lhef) live only in the bench crate tools/bench,
# which is not part of the library's build.
set -euo pipefail
cd "$(dirname "$0")/.."

quick=0
have_hepmc=0
have_lhe=0
threads=1
corpus_rows=1
workdir=target/bench
prev=""
for a in "$@"; do
  case "$a" in
    --quick) quick=1 ;;
    --hepmc-source) have_hepmc=1 ;;
    --lhe-source) have_lhe=1 ;;
    --no-threads) threads=0 ;;
    --no-corpus) corpus_rows=0 ;;
    --only | --hepmc-source | --lhe-source) corpus_rows=0 ;;
  esac
  [ "$prev" = --workdir ] && workdir=$a
  prev=$a
done

corpus=""
for c in "${QUIRK_CORPUS:-}" ../shared/corpus /work/shared/corpus; do
  if [ -n "$c" ] && [ -d "$c" ]; then corpus="$c"; break; fi
done

pick() { # first existing file of the arguments
  for f in "$@"; do
    if [ -n "$f" ] && [ -f "$f" ]; then echo "$f"; return 0; fi
  done
  return 1
}

extra=()
if [ "$have_hepmc" = 0 ]; then
  src=$(pick fixtures/scalar_m2000_gg.hepmc2.gz "${corpus:+$corpus/hepmc3-tests/inputIO6.hepmc}") || {
    echo "bench.sh: no HepMC source (fixtures/scalar_m2000_gg.hepmc2.gz or the corpus); give --hepmc-source FILE" >&2
    exit 2
  }
  extra+=(--hepmc-source "$src")
fi
if [ "$have_lhe" = 0 ]; then
  src=$(pick fixtures/quirk_pairs_m1000.lhe "${corpus:+$corpus/lhe-real/pylhe-testfile-madgraph5-3.5.8-pp_to_jj.lhe.gz}") || {
    echo "bench.sh: no LHE source (fixtures/quirk_pairs_m1000.lhe or the corpus); give --lhe-source FILE" >&2
    exit 2
  }
  extra+=(--lhe-source "$src")
fi

# pyhepmc and pylhe: installed from tools/requirements.txt when missing; without them the
# Python rows are left out (with a notice), never silently.
if ! python3 -c "import pyhepmc, pylhe" 2>/dev/null; then
  if [ -f tools/requirements.txt ]; then
    python3 -m pip install --quiet --disable-pip-version-check \
      "$(grep -E '^pyhepmc==' tools/requirements.txt)" "$(grep -E '^pylhe==' tools/requirements.txt)" || true
  fi
  if ! python3 -c "import pyhepmc, pylhe" 2>/dev/null; then
    echo "NOTICE: pyhepmc/pylhe not importable: Python baselines skipped" >&2
    extra+=(--no-python)
  fi
fi

if [ "$quick" = 1 ]; then
  # checks only: the debug build is enough and builds faster
  cargo build --quiet --manifest-path tools/bench/Cargo.toml
  bin=tools/bench/target/debug/quirk-bench
  extra+=(--workdir target/bench-quick)
else
  cargo build --quiet --release --manifest-path tools/bench/Cargo.toml
  bin=tools/bench/target/release/quirk-bench
  extra+=(--workdir target/bench)
fi

# later options win: the user's --workdir overrides the default
if [ "$quick" = 0 ]; then
  bench_args=()
  for a in "$@"; do
    case "$a" in --no-threads | --no-corpus) ;; *) bench_args+=("$a") ;; esac
  done
  "$bin" "${extra[@]}" "${bench_args[@]}"
  if [ "$corpus_rows" = 1 ] && [ -n "$corpus" ]; then
    io6=$corpus/hepmc3-tests/inputIO6.hepmc
    mg=$corpus/lhe-real/pylhe-testfile-madgraph5-3.5.8-pp_to_jj.lhe.gz
    if [ -f "$io6" ] && [ -f "$mg" ]; then
      py=()
      for a in "${extra[@]}"; do [ "$a" = --no-python ] && py=(--no-python); done
      echo
      echo "## The same on generator files (corpus): Pythia 8 / HepMC 2.06 HepMC2, MadGraph 3.5.8 LHE with 145 weights per event"
      "$bin" "${py[@]}" "${bench_args[@]}" --workdir "$workdir/corpus" --only hepmc2 --hepmc-source "$io6"
      "$bin" "${py[@]}" "${bench_args[@]}" --workdir "$workdir/corpus" --only lhe --lhe-source "$mg"
    else
      echo "NOTICE: corpus files for the generator-file table missing: table skipped" >&2
    fi
  fi
  if [ "$threads" = 1 ]; then
    # --threads 1 against --threads 2 for quirk-merge and quirk-convert, on the inputs just built
    cargo build --quiet --release --bins
    python3 tools/bench_threads.py --workdir "$workdir"
  fi
  exit 0
fi
"$bin" "${extra[@]}" "$@"

# The parallel paths on the quick inputs: --threads 2 gives the bytes of --threads 1
# (quirk-convert to every format, gzip in parallel blocks, and quirk-merge).
cargo build --quiet --release --bins
q=target/bench-quick
rel=target/release
par_checks=0
same() { # what, then the command without --threads and its output file as the last word
  local what=$1; shift
  local out=${*: -1}
  "$@" --threads 1 >/dev/null 2>&1 || { echo "bench --quick: FAIL: $what (--threads 1) failed" >&2; exit 1; }
  mv "$out" "$out.t1"
  "$@" --threads 2 >/dev/null 2>&1 || { echo "bench --quick: FAIL: $what (--threads 2) failed" >&2; exit 1; }
  cmp -s "$out" "$out.t1" || { echo "bench --quick: FAIL: $what: --threads 2 differs from --threads 1" >&2; exit 1; }
  rm -f "$out" "$out.t1"
  par_checks=$((par_checks + 1))
}
same "convert hepmc2 -> hepmc3" "$rel/quirk-convert" "$q/bench.hepmc2" "$q/par.hepmc3"
same "convert hepmc3 -> hepmc2.gz" "$rel/quirk-convert" "$q/bench.hepmc3" "$q/par.hepmc2.gz"
same "convert lhe -> lhe" "$rel/quirk-convert" "$q/bench.lhe" "$q/par.lhe"
same "convert lhe -> hepmc2" "$rel/quirk-convert" "$q/bench.lhe" "$q/par2.hepmc2"
same "merge lhe + jets -> hepmc2" "$rel/quirk-merge" fixtures/quirk_pairs_m1000.lhe --jets fixtures/scalar_m2000_gg.hepmc2.gz \
  --recycle-jets --efrac 0.6 -n 64 -q -o "$q/par_merge.hepmc2"
echo "bench --quick: parallel paths: $par_checks checks, --threads 2 byte-identical to --threads 1"
# the thread-scaling script of the full run, once on the quick inputs (it must run; no timings judged)
python3 tools/bench_threads.py --smoke --workdir "$q"
