#!/bin/bash
# One array task of a quirk-merge scan: one chunk of one (mass, E_frac) point.
#
# Usually submitted by submit_scan.sh (see README.md there); by hand:
#   sbatch --array=0-$((POINTS*CHUNKS-1)) scan.sbatch POINTS_FILE CHUNKS OUTDIR BIN_DIR [QUIRK-MERGE FLAGS...]
#
# POINTS_FILE  one point a line: `name production_file jets_file efrac seed`
#              (`#` starts a comment; jets_file `-` or `none`: no --jets; relative
#              paths are relative to the directory of POINTS_FILE).
# CHUNKS       chunks per point (N of --chunk I/N).
# OUTDIR       writes OUTDIR/<name>/chunk_<I>.hepmc2, chunk_<I>.summary (quirk-merge's
#              summary from standard error) and chunk_<I>.rc (its exit code); when
#              OUTDIR/scan.args says observe=1 (submit_scan.sh --observe), also
#              chunk_<I>.obs.csv (quirk-observe observe of the chunk) and its log
#              chunk_<I>.obs.log, and chunk_<I>.rc is then the first failing exit code.
# BIN_DIR      directory holding quirk-merge (on a file system the nodes see).
# The remaining arguments go to every quirk-merge call (e.g. --recycle-jets -n 100000);
# with --cpus-per-task above 1, --threads follows it unless given here.
#
# Array task T maps to point P = T / CHUNKS (0-based line among the points) and
# chunk I = T % CHUNKS + 1, so the tasks of one point are consecutive.
#
# The defaults below are overridden by sbatch flags (submit_scan.sh passes
# --partition/--time/--mem/--output); change them here only for direct use.
#SBATCH --job-name=quirk-scan
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=1
#SBATCH --time=01:00:00
#SBATCH --mem=2G

set -euo pipefail

if [ "$#" -lt 4 ]; then
  echo "usage: sbatch --array=... scan.sbatch POINTS_FILE CHUNKS OUTDIR BIN_DIR [QUIRK-MERGE FLAGS...]" >&2
  exit 2
fi
points_file=$1 chunks=$2 outdir=$3 bin_dir=$4
shift 4
task=${SLURM_ARRAY_TASK_ID:?not an array task: submit with sbatch --array}

point=$((task / chunks))
chunk=$((task % chunks + 1))

# The point's line: comments and blank lines do not count.
line=$(awk -v want="$point" '
  { sub(/#.*/, "") }
  NF { if (n == want) { print; found = 1; exit } n++ }
  END { if (!found) exit 1 }' "$points_file") || {
  echo "scan: array task $task asks for point $point, but $points_file has fewer points" >&2
  exit 2
}
read -r name production jets efrac seed extra <<<"$line"
if [ -z "${seed:-}" ] || [ -n "${extra:-}" ]; then
  echo "scan: $points_file point $point: expected 'name production_file jets_file efrac seed', found: $line" >&2
  exit 2
fi

points_dir=$(cd "$(dirname "$points_file")" && pwd)
resolve() { case $1 in /*) printf '%s' "$1" ;; *) printf '%s/%s' "$points_dir" "$1" ;; esac; }
production=$(resolve "$production")
jets_flags=()
case $jets in
  -|none) ;;
  *) jets_flags=(--jets "$(resolve "$jets")") ;;
esac

# As many merge threads as Slurm gave us CPUs (submit_scan.sh --cpus), unless the
# flags say otherwise; the output bytes do not depend on the thread count.
threads=()
case " $* " in
  *" --threads "* | *" --threads="*) ;;
  *) [ "${SLURM_CPUS_PER_TASK:-1}" -gt 1 ] && threads=(--threads "$SLURM_CPUS_PER_TASK") ;;
esac

dir=$outdir/$name
mkdir -p "$dir"
out=$dir/chunk_$chunk.hepmc2
summary=$dir/chunk_$chunk.summary
rc_file=$dir/chunk_$chunk.rc
# A stale exit code from an earlier attempt must not vouch for this one.
rm -f "$rc_file"

echo "scan: task $task = point $name chunk $chunk/$chunks on $(hostname -s), start $(date -u +%FT%TZ)"
# (${a[@]+"${a[@]}"}: an empty array under set -u, also for the bash < 4.4 of older clusters)
command=("$bin_dir/quirk-merge" "$production" ${jets_flags[@]+"${jets_flags[@]}"} --efrac "$efrac"
  --seed "$seed" --chunk "$chunk/$chunks" -o "$out" --format hepmc2 ${threads[@]+"${threads[@]}"} "$@")
echo "scan: $(printf '%q ' "${command[@]}")"
start=$(date +%s)
set +e
"${command[@]}" 2>"$summary"
rc=$?
set -e
echo "scan: quirk-merge exit code $rc after $(($(date +%s) - start)) s; summary in $summary:"
cat "$summary"
if [ "$rc" = 0 ] && grep -qx 'observe=1' "$outdir/scan.args" 2>/dev/null; then
  obs=$dir/chunk_$chunk.obs.csv
  start=$(date +%s)
  set +e
  "$bin_dir/quirk-observe" observe "$out" -o "$obs" 2>"$dir/chunk_$chunk.obs.log"
  rc=$?
  set -e
  echo "scan: quirk-observe exit code $rc after $(($(date +%s) - start)) s: $(cat "$dir/chunk_$chunk.obs.log")"
fi
echo "$rc" >"$rc_file"
exit "$rc"
