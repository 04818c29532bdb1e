#!/usr/bin/env bash
# Peak resident memory (GNU time's "Maximum resident set size") of
#  1. quirk-convert reading a >= 2 GB HepMC2 file (BIG: the bench input SMALL repeated) to
#     /dev/null, with --threads 1 and 2, and SMALL itself for comparison; BIG gzipped (gzip -1);
#  2. quirk-merge on a large production file (the quirk-pair LHE repeated) to /dev/null;
#  3. quirk-convert on SMALL with one huge event (400000 particles, 44 MB of text) as its
#     second event, with --threads 1 and 2: the event alone is more than 64 MB in memory, so
#     this row is not judged against the target; it shows that a slow piece does not let the
#     reading thread pile up the pieces after it (the pipeline's window).
# Target (issue 5): under 64 MB, independent of the input size. Prints a markdown table.
# The big inputs are deleted at the end (--keep keeps them).
#
#   tools/bench_memory.sh [--size-gb N] [--merge-events N] [--workdir DIR] [--keep]
#
# Sources: the HepMC2 bench input of tools/bench.sh (built here when absent, from
# fixtures/scalar_m2000_gg.hepmc2.gz or the corpus); for quirk-merge,
# fixtures/quirk_pairs_m1000.lhe and fixtures/scalar_m2000_gg.hepmc2.gz, or, while they
# are absent, generated g g -> q' q'bar (m = 1000 GeV) and S(2000 GeV) -> g g events.
set -euo pipefail
cd "$(dirname "$0")/.."

size_gb=2
merge_events=50000
workdir=target/bench
keep=0
while [ $# -gt 0 ]; do
  case "$1" in
    --size-gb) size_gb=$2; shift ;;
    --merge-events) merge_events=$2; shift ;;
    --workdir) workdir=$2; shift ;;
    --keep) keep=1 ;;
    *) echo "usage: tools/bench_memory.sh [--size-gb N] [--merge-events N] [--workdir DIR] [--keep]" >&2; exit 2 ;;
  esac
  shift
done
mkdir -p "$workdir"

if [ ! -x /usr/bin/time ]; then
  echo "installing GNU time (apt-get install time)" >&2
  (apt-get install -y -qq time >/dev/null 2>&1 || { apt-get update -qq && apt-get install -y -qq time; }) >&2
fi

cargo build --quiet --release --bins
bin=target/release

big="$workdir/memory-big.hepmc2"
prod="$workdir/memory-production.lhe"
gen_jets="$workdir/memory-jets.hepmc2"
huge="$workdir/memory-huge-event.hepmc2"
cleanup() {
  if [ "$keep" = 0 ]; then rm -f "$big" "$big.gz" "$prod" "$gen_jets" "$huge"; fi
}
trap cleanup EXIT

# ---- 1. the >= 2 GB HepMC2 input: header, the bench input's events repeated, footer
small="$workdir/bench.hepmc2"
if [ ! -f "$small" ]; then
  bash tools/bench.sh --build-inputs --only hepmc2 --workdir "$workdir" >/dev/null
fi
first=$(grep -n -m1 '^E ' "$small" | cut -d: -f1)
total=$(wc -l < "$small")
small_bytes=$(stat -c %s "$small")
copies=$(( (size_gb * 1000000000 + small_bytes - 1) / small_bytes ))
echo "building $big: $copies copies of the events of $small" >&2
{
  head -n $((first - 1)) "$small"
  for _ in $(seq "$copies"); do sed -n "${first},$((total - 1))p" "$small"; done
  tail -n 1 "$small"
} > "$big"

rows=()
judge=1
measure() { # label, input, events, command...
  local label=$1 input=$2 events=$3; shift 3
  local log="$workdir/memory-time.log"
  /usr/bin/time -v "$@" 2> "$log" > /dev/null || { cat "$log" >&2; echo "failed: $*" >&2; exit 1; }
  local rss_kb wall
  rss_kb=$(grep 'Maximum resident set size' "$log" | awk '{print $NF}')
  wall=$(grep 'Elapsed (wall clock)' "$log" | awk '{print $NF}')
  local size_mb=$(( $(stat -c %s "$input") / 1000000 ))
  local verdict=PASS
  if [ "$rss_kb" -ge 65536 ]; then verdict=MISS; fi
  if [ "$judge" = 0 ]; then verdict="not judged (one huge event)"; fi
  rows+=("| \`$label\` | $size_mb | $events | $wall | $(( rss_kb / 1024 )) | $verdict |")
}

small_events=$(grep -c '^E ' "$small")
big_events=$(( copies * small_events ))
measure "quirk-convert SMALL.hepmc2 /dev/null --to hepmc3 --threads 1" "$small" "$small_events" \
  "$bin/quirk-convert" "$small" /dev/null --to hepmc3 --threads 1 --quiet
measure "quirk-convert BIG.hepmc2 /dev/null --to hepmc3 --threads 1" "$big" "$big_events" \
  "$bin/quirk-convert" "$big" /dev/null --to hepmc3 --threads 1 --quiet
for t in 2 4 8 16 32; do
  # the pipeline holds up to 2N + 4 batches (of at most 16 MiB of input in all) and a
  # state per thread: memory grows with N by each thread's own buffers
  measure "quirk-convert BIG.hepmc2 /dev/null --to hepmc2 --threads $t" "$big" "$big_events" \
    "$bin/quirk-convert" "$big" /dev/null --to hepmc2 --threads "$t" --quiet
done
# the same gzipped: the inflate's state is bounded too
if command -v gzip >/dev/null; then
  echo "compressing $big (gzip -1)" >&2
  gzip -1 -c "$big" > "$big.gz"
  measure "quirk-convert BIG.hepmc2.gz /dev/null --to hepmc3 --threads 1" "$big.gz" "$big_events" \
    "$bin/quirk-convert" "$big.gz" /dev/null --to hepmc3 --threads 1 --quiet
  measure "quirk-convert BIG.hepmc2.gz /dev/null --to hepmc3 --threads 2" "$big.gz" "$big_events" \
    "$bin/quirk-convert" "$big.gz" /dev/null --to hepmc3 --threads 2 --quiet
  rm -f "$big.gz"
else
  echo "NOTICE: no gzip program: the gzip rows are left out" >&2
fi
rm -f "$big"

# ---- 2. quirk-merge on a large production file
jets=fixtures/scalar_m2000_gg.hepmc2.gz
src=fixtures/quirk_pairs_m1000.lhe
if [ ! -f "$src" ] || [ ! -f "$jets" ]; then
  echo "fixtures absent: generating g g -> q' q'bar production and S -> g g jets events" >&2
  jets="$gen_jets"
  python3 - "$prod" "$jets" "$merge_events" <<'EOF'
import math, random, sys
prod, jets, n = sys.argv[1], sys.argv[2], int(sys.argv[3])
rng = random.Random(5)
m, pid = 1000.0, 8  # quirk mass, PDG id (a stable fourth-generation quark)
with open(prod, "w") as f:
    f.write('<LesHouchesEvents version="3.0">\n<header>\n</header>\n<init>\n'
            ' 2212 2212 6500.0 6500.0 0 0 247000 247000 3 1\n 1.0 0.01 1.0 1\n</init>\n')
    for _ in range(n):
        e = m * (1.05 + 0.5 * rng.random())          # quirk energy in the pair frame
        p = math.sqrt(e * e - m * m)
        ct, ph = 2 * rng.random() - 1, 2 * math.pi * rng.random()
        st = math.sqrt(1 - ct * ct)
        q = (p * st * math.cos(ph), p * st * math.sin(ph), p * ct)
        beta = 0.6 * rng.random() - 0.3                 # the pair's boost along z
        g = 1 / math.sqrt(1 - beta * beta)
        bz = lambda pz, en: (g * (pz + beta * en), g * (en + beta * pz))
        g1, g2 = bz(e, e), bz(-e, e)
        q1, q2 = bz(q[2], e), bz(-q[2], e)
        f.write("<event>\n 4 1 1.0 %r 0.0078 0.118\n" % m)
        f.write(" 21 -1 0 0 501 502 0.0 0.0 %r %r 0.0 0 9\n" % g1)
        f.write(" 21 -1 0 0 502 503 0.0 0.0 %r %r 0.0 0 9\n" % g2)
        f.write(" %d 1 1 2 501 0 %r %r %r %r %r 0 9\n" % (pid, q[0], q[1], q1[0], q1[1], m))
        f.write(" %d 1 1 2 0 503 %r %r %r %r %r 0 9\n" % (-pid, -q[0], -q[1], q2[0], q2[1], m))
        f.write("</event>\n")
    f.write("</LesHouchesEvents>\n")
M = 2000.0  # the scalar (PDG 35) at rest, decaying to two gluons
with open(jets, "w") as f:
    f.write("HepMC::Version 2.06.09\nHepMC::IO_GenEvent-START_EVENT_LISTING\n")
    for i in range(1, 101):
        ct, ph = 2 * rng.random() - 1, 2 * math.pi * rng.random()
        st = math.sqrt(1 - ct * ct)
        k = (M / 2 * st * math.cos(ph), M / 2 * st * math.sin(ph), M / 2 * ct)
        f.write("E %d -1 -1 -1 -1 0 -2 2 10001 10002 0 1 1.0\nU GEV MM\n" % i)
        f.write("V -1 0 0 0 0 0 2 1 0\n")
        f.write("P 10001 2212 0 0 1000 1000.00044 0.938 4 0 0 -1 0\n")
        f.write("P 10002 2212 0 0 -1000 1000.00044 0.938 4 0 0 -1 0\n")
        f.write("P 10003 35 0 0 0 2000 2000 2 0 0 -2 0\n")
        f.write("V -2 0 0 0 0 0 0 2 0\n")
        f.write("P 10004 21 %r %r %r %r 0 1 0 0 0 0\n" % (k[0], k[1], k[2], M / 2))
        f.write("P 10005 21 %r %r %r %r 0 1 0 0 0 0\n" % (-k[0], -k[1], -k[2], M / 2))
    f.write("HepMC::IO_GenEvent-END_EVENT_LISTING\n")
EOF
else
  # the fixture's events repeated to about --merge-events events
  n_src=$(grep -c '<event' "$src")
  copies=$(( (merge_events + n_src - 1) / n_src ))
  first=$(grep -n -m1 '<event' "$src" | cut -d: -f1)
  last=$(grep -n '</LesHouchesEvents' "$src" | tail -n 1 | cut -d: -f1)
  {
    head -n $((first - 1)) "$src"
    for _ in $(seq "$copies"); do sed -n "${first},$((last - 1))p" "$src"; done
    echo "</LesHouchesEvents>"
  } > "$prod"
fi
measure "quirk-merge PROD.lhe --jets JETS --recycle-jets --efrac 0.6 -o /dev/null --format hepmc2 --threads 1" "$prod" "$(grep -c '<event' "$prod")" \
  "$bin/quirk-merge" "$prod" --jets "$jets" --recycle-jets --efrac 0.6 -o /dev/null --format hepmc2 --threads 1 --quiet
for t in 2 4 8 16 32; do
  measure "quirk-merge PROD.lhe ... --threads $t" "$prod" "$(grep -c '<event' "$prod")" \
    "$bin/quirk-merge" "$prod" --jets "$jets" --recycle-jets --efrac 0.6 -o /dev/null --format hepmc2 --threads "$t" --quiet
done

# ---- 3. one huge event among ordinary ones
python3 - "$small" "$huge" <<'EOF'
import random, sys
src = open(sys.argv[1], "rb").read()
start = src.index(b"\nE ") + 1
second = src.index(b"\nE ", start) + 1
n = 400000
rng = random.Random(1)
lines = [b"E 999999 1 100 0.1 0.0078 1 -1 1 0 0 0 1 1\n", b"U GEV MM\n",
         b"V -1 0 0 0 0 0 0 %d 0\n" % n]
for i in range(n):
    lines.append(b"P %d 211 %.17g %.17g %.17g %.17g 0.13957 1 0 0 0 0\n" % (
        10001 + i, rng.gauss(0, 1), rng.gauss(0, 1), rng.gauss(0, 5), rng.uniform(1, 10)))
with open(sys.argv[2], "wb") as f:
    f.write(src[:second])
    f.write(b"".join(lines))
    f.write(src[second:])
EOF
judge=0
measure "quirk-convert HUGE-EVENT.hepmc2 /dev/null --to hepmc3 --threads 1" "$huge" "$((small_events + 1))" \
  "$bin/quirk-convert" "$huge" /dev/null --to hepmc3 --threads 1 --quiet
measure "quirk-convert HUGE-EVENT.hepmc2 /dev/null --to hepmc3 --threads 2" "$huge" "$((small_events + 1))" \
  "$bin/quirk-convert" "$huge" /dev/null --to hepmc3 --threads 2 --quiet
rm -f "$huge"

echo
echo "Peak resident memory ($(nproc) CPUs; target < 64 MB whatever the input size):"
echo
echo "| command | input MB | events | wall (m:ss) | peak RSS MB | < 64 MB |"
echo "|---|---:|---:|---:|---:|---|"
printf '%s\n' "${rows[@]}"
