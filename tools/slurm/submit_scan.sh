#!/bin/bash
# Submit a quirk-merge scan over (mass, E_frac) points as one Slurm array job
# (one task per chunk of a point) plus a join job that runs after it.
# See README.md beside this script for the workflow.
#
#   tools/slurm/submit_scan.sh POINTS_FILE [options] [-- QUIRK-MERGE FLAGS...]
#
# POINTS_FILE: one point a line, `name production_file jets_file efrac seed`;
# `#` starts a comment; jets_file `-` or `none` runs without --jets; relative
# paths are relative to the directory of POINTS_FILE.
set -euo pipefail

here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)

# ---- Defaults: what a cluster user most often changes ----------------------
chunks=10            # chunks per point (array tasks per point)
outdir=quirk_scan    # where everything goes: OUTDIR/<point>/..., OUTDIR/logs/
partition=""         # empty: the cluster's default partition
account=""           # empty: your default account
time_limit=01:00:00  # wall time of one chunk task
mem=2G               # memory of one chunk task (quirk-merge streams: little is needed)
cpus=1               # CPUs of one chunk task; quirk-merge then runs that many --threads
join_time=01:00:00   # wall time of the join job (all points, one after the other)
join_mem=1G
max_running=""       # e.g. 50: at most 50 tasks at once (sbatch --array=...%50)
observe=0            # 1 (--observe): each task also writes the chunk's observables CSV
# -----------------------------------------------------------------------------

usage() {
  cat <<EOF
usage: $0 POINTS_FILE [options] [-- QUIRK-MERGE FLAGS...]

Submits one array job (points x chunks tasks, each 'quirk-merge ... --chunk I/N')
and a join job (--dependency=afterok) that joins each point's chunks in order
into OUTDIR/<point>/merged.hepmc2 and sums the summaries into summary.txt.

options (defaults in brackets):
  --chunks N          chunks per point [$chunks]
  --outdir DIR        output directory [$outdir]
  --partition P       Slurm partition [cluster default]
  --account A         Slurm account [your default]
  --time T            time limit of one chunk task [$time_limit]
  --mem M             memory of one chunk task [$mem]
  --cpus N            CPUs of one chunk task, used as quirk-merge --threads [$cpus]
  --join-time T       time limit of the join job [$join_time]
  --join-mem M        memory of the join job [$join_mem]
  --max-running K     run at most K array tasks at once
  --observe           each task also runs 'quirk-observe observe' on its chunk
                      (chunk_<I>.obs.csv); the join writes OUTDIR/<point>/observables.csv
  --sbatch-arg ARG    pass ARG to both sbatch calls (repeat as needed), e.g. --sbatch-arg=--qos=short
  --bin-dir DIR       where quirk-merge and quirk-convert are [\$QUIRK_BIN_DIR, else the
                      repository's target/release, else PATH]
  --array LIST        submit only these array indices (e.g. 5 or 3,7-9: a rerun), then a new join
  --join-only         submit only the join job (no dependency)
  --status            print which chunks are done or failed (with array indices); submit nothing
  --dry-run           print the sbatch commands instead of running them
QUIRK-MERGE FLAGS go to every chunk, e.g. -- --recycle-jets -n 100000 --skip-bad
(not -o, --chunk, --format, --jets, --efrac, --seed, --quiet: the scan sets those).
EOF
}

die() { echo "submit_scan: $*" >&2; exit 2; }

[ "$#" -ge 1 ] || { usage >&2; exit 2; }
case $1 in -h|--help) usage; exit 0 ;; esac
points_in=$1
shift
bin_dir=${QUIRK_BIN_DIR:-}
only_array="" join_only=0 status_only=0 dry_run=0
sbatch_extra=()
merge_flags=()
chunks_given=0 flags_given=0 observe_given=0
while [ "$#" -gt 0 ]; do
  case $1 in
    --chunks) chunks=${2:?}; chunks_given=1; shift ;;
    --outdir) outdir=${2:?}; shift ;;
    --partition) partition=${2:?}; shift ;;
    --account) account=${2:?}; shift ;;
    --time) time_limit=${2:?}; shift ;;
    --mem) mem=${2:?}; shift ;;
    --cpus) cpus=${2:?}; shift ;;
    --join-time) join_time=${2:?}; shift ;;
    --join-mem) join_mem=${2:?}; shift ;;
    --max-running) max_running=${2:?}; shift ;;
    --observe) observe=1; observe_given=1 ;;
    --sbatch-arg) sbatch_extra+=("${2:?}"); shift ;;
    --sbatch-arg=*) sbatch_extra+=("${1#--sbatch-arg=}") ;;
    --bin-dir) bin_dir=${2:?}; shift ;;
    --array) only_array=${2:?}; shift ;;
    --join-only) join_only=1 ;;
    --status) status_only=1 ;;
    --dry-run) dry_run=1 ;;
    -h|--help) usage; exit 0 ;;
    --) shift; merge_flags=("$@"); flags_given=1; break ;;
    *) die "unknown option '$1' (quirk-merge flags go after --; see --help)" ;;
  esac
  shift
done

[[ $chunks =~ ^[1-9][0-9]*$ ]] || die "--chunks must be a positive whole number, not '$chunks'"
[[ $cpus =~ ^[1-9][0-9]*$ ]] || die "--cpus must be a positive whole number, not '$cpus'"
[ -z "$max_running" ] || [[ $max_running =~ ^[1-9][0-9]*$ ]] || die "--max-running must be a positive whole number"
[ -z "$only_array" ] || [[ $only_array =~ ^[0-9]+(-[0-9]+)?(,[0-9]+(-[0-9]+)?)*$ ]] ||
  die "--array takes indices like 5 or 3,7-9, not '$only_array'"
for f in ${merge_flags[@]+"${merge_flags[@]}"}; do
  case $f in
    -o|--output|--output=*|--chunk|--chunk=*|--format|--format=*|--jets|--jets=*|--efrac|--efrac=*|--seed|--seed=*|-q|--quiet)
      die "quirk-merge flag '$f' is set by the scan (from the points file); leave it out" ;;
  esac
done

# ---- The binaries --------------------------------------------------------------
if [ -z "$bin_dir" ]; then
  if [ -x "$here/../../target/release/quirk-merge" ]; then
    bin_dir=$here/../../target/release
  elif command -v quirk-merge >/dev/null; then
    bin_dir=$(dirname "$(command -v quirk-merge)")
  else
    die "quirk-merge not found: build it (cargo build --release --bins) or give --bin-dir"
  fi
fi
abs_bin_dir=$(cd "$bin_dir" 2>/dev/null && pwd) || die "binary directory '$bin_dir' not found"
bin_dir=$abs_bin_dir
for b in quirk-merge quirk-convert quirk-observe; do
  [ -x "$bin_dir/$b" ] || die "$bin_dir/$b is missing or not executable"
done

# ---- The points, with paths made absolute --------------------------------------
[ -f "$points_in" ] || die "points file '$points_in' not found"
points_dir=$(cd "$(dirname "$points_in")" && pwd)
resolve() { case $1 in /*) printf '%s' "$1" ;; *) printf '%s/%s' "$points_dir" "$1" ;; esac; }
normalized=""
names=" "
n_points=0
line_no=0
while IFS= read -r raw || [ -n "$raw" ]; do
  line_no=$((line_no + 1))
  line=${raw%%#*}
  read -r name production jets efrac seed extra <<<"$line" || true
  [ -n "${name:-}" ] || continue
  where="$points_in line $line_no"
  if [ -z "${seed:-}" ] || [ -n "${extra:-}" ]; then
    die "$where: expected 'name production_file jets_file efrac seed', found: $raw"
  fi
  [[ $name =~ ^[A-Za-z0-9._+-]+$ ]] || die "$where: point name '$name' may hold only letters, digits and . _ + -"
  case $names in *" $name "*) die "$where: point name '$name' used twice" ;; esac
  names="$names$name "
  production=$(resolve "$production")
  [ -f "$production" ] || die "$where: production file $production not found"
  case $jets in
    -|none) jets=- ;;
    *) jets=$(resolve "$jets"); [ -f "$jets" ] || die "$where: jets file $jets not found" ;;
  esac
  [[ $efrac =~ ^([0-9]+\.?[0-9]*|\.[0-9]+)([eE][-+]?[0-9]+)?$ ]] || die "$where: efrac '$efrac' is not a number"
  [[ $seed =~ ^[0-9]+$ ]] || die "$where: seed '$seed' is not a whole number"
  normalized+="$name $production $jets $efrac $seed"$'\n'
  n_points=$((n_points + 1))
done <"$points_in"
[ "$n_points" -gt 0 ] || die "$points_in holds no points"

if [ "$dry_run" = 1 ] && [ ! -d "$outdir" ]; then
  case $outdir in /*) ;; *) outdir=$PWD/$outdir ;; esac
else
  mkdir -p "$outdir/logs"
  outdir=$(cd "$outdir" && pwd)
fi
# The jobs read this copy, so editing POINTS_FILE later cannot change a running scan;
# the array index <-> (point, chunk) mapping depends on it, so a rerun must match.
# scan.args: "chunks=N", "observe=0|1" (read by scan.sbatch and join.sbatch too), then
# one "flag=..." line per quirk-merge flag. A later call
# on the same OUTDIR (--array, --join-only, --status) inherits what it leaves out.
if [ -f "$outdir/scan.args" ]; then
  recorded_flags=()
  while IFS= read -r entry; do
    case $entry in
      chunks=*) [ "$chunks_given" = 1 ] || chunks=${entry#chunks=} ;;
      observe=*) [ "$observe_given" = 1 ] || observe=${entry#observe=} ;;
      flag=*) recorded_flags+=("${entry#flag=}") ;;
    esac
  done <"$outdir/scan.args"
  [ "$flags_given" = 1 ] || merge_flags=(${recorded_flags[@]+"${recorded_flags[@]}"})
fi
scan_args=$(
  echo "chunks=$chunks"
  echo "observe=$observe"
  for f in ${merge_flags[@]+"${merge_flags[@]}"}; do echo "flag=$f"; done
)
if [ -f "$outdir/points.txt" ]; then
  if [ "$(cat "$outdir/points.txt")"$'\n' != "$normalized" ] ||
    [ "$(cat "$outdir/scan.args" 2>/dev/null)" != "$scan_args" ]; then
    die "$outdir holds a scan with other points, chunks or quirk-merge flags (see $outdir/points.txt, scan.args); use another --outdir"
  fi
elif [ "$status_only" = 0 ] && [ "$dry_run" = 0 ]; then
  printf '%s' "$normalized" >"$outdir/points.txt"
  printf '%s\n' "$scan_args" >"$outdir/scan.args"
fi
points=$outdir/points.txt
n_tasks=$((n_points * chunks))

# ---- --status: what is done -------------------------------------------------------
if [ "$status_only" = 1 ]; then
  [ -f "$points" ] || die "nothing submitted to $outdir yet"
  p=0 todo=()
  while read -r name _; do
    done_n=0
    for ((c = 1; c <= chunks; c++)); do
      rc=$(cat "$outdir/$name/chunk_$c.rc" 2>/dev/null || echo "not run or still running")
      if [ "$rc" = 0 ] && [ -f "$outdir/$name/chunk_$c.hepmc2" ]; then
        done_n=$((done_n + 1))
      else
        todo+=("$((p * chunks + c - 1))")
        echo "  $name chunk $c: $rc (array index $((p * chunks + c - 1)))"
      fi
    done
    joined=no
    [ -f "$outdir/$name/summary.txt" ] && joined=yes
    echo "$name: $done_n/$chunks chunks done; joined: $joined"
    p=$((p + 1))
  done <"$points"
  if [ "${#todo[@]}" -gt 0 ]; then
    list=$(IFS=,; echo "${todo[*]}")
    echo "to rerun the missing ones: $0 $points_in --outdir $outdir --array $list"
  fi
  exit 0
fi

# ---- Submit -----------------------------------------------------------------------
common=(--parsable --chdir="$PWD")
[ -z "$partition" ] || common+=(--partition="$partition")
[ -z "$account" ] || common+=(--account="$account")
common+=(${sbatch_extra[@]+"${sbatch_extra[@]}"})

run_sbatch() {
  if [ "$dry_run" = 1 ]; then
    printf '%q ' sbatch "$@" >&2
    echo >&2
    echo DRYRUN
  else
    local id
    id=$(sbatch "$@") || die "sbatch failed"
    echo "${id%%;*}"
  fi
}

dependency=()
if [ "$join_only" = 0 ]; then
  if [ -z "$only_array" ] && [ "$dry_run" = 0 ] && command -v scontrol >/dev/null; then
    max_array=$(scontrol show config 2>/dev/null | awk -F= '/^MaxArraySize/ { gsub(/ /, "", $2); print $2 }')
    if [ -n "$max_array" ] && [ "$n_tasks" -gt "$max_array" ]; then
      die "$n_points points x $chunks chunks = $n_tasks tasks, above the cluster's MaxArraySize $max_array: use fewer chunks, or split the points file over several --outdir"
    fi
  fi
  array=${only_array:-0-$((n_tasks - 1))}${max_running:+%$max_running}
  array_id=$(run_sbatch "${common[@]}" --array="$array" --job-name=quirk-scan \
    --time="$time_limit" --mem="$mem" --cpus-per-task="$cpus" --output="$outdir/logs/scan_%A_%a.log" \
    "$here/scan.sbatch" "$points" "$chunks" "$outdir" "$bin_dir" ${merge_flags[@]+"${merge_flags[@]}"})
  echo "submitted array job $array_id: $n_points points x $chunks chunks (tasks $array)"
  dependency=(--dependency=afterok:"$array_id" --kill-on-invalid-dep=yes)
fi
join_id=$(run_sbatch "${common[@]}" ${dependency[@]+"${dependency[@]}"} --job-name=quirk-join \
  --time="$join_time" --mem="$join_mem" --output="$outdir/logs/join_%j.log" \
  "$here/join.sbatch" "$points" "$chunks" "$outdir" "$bin_dir")
echo "submitted join job $join_id${dependency[*]+ (runs when every task of $array_id has succeeded)}"
echo "outputs: $outdir/<point>/merged.hepmc2$([ "$observe" = 1 ] && echo ", observables.csv") and summary.txt; logs: $outdir/logs/"
if [ "$dry_run" = 0 ]; then
  echo "${array_id:-} $join_id" >>"$outdir/jobs.txt"
fi
