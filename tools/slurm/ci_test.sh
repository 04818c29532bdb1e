#!/bin/bash
# CI test of the Slurm scan: bring up a real single-node Slurm (munged,
# slurmctld, slurmd, all private to a temporary directory), submit the scan
# over the fixtures with 4 chunks, wait for it, and check that each joined
# file is byte-identical to a single-process quirk-merge run and that the
# joined summaries add up.
#
#   bash tools/slurm/ci_test.sh        (from the repository root, as root)
#
# Needs the release binaries ($QUIRK_BIN_DIR, default target/release) and the
# Debian packages slurm-wlm and munge (installed here when missing; the test
# is skipped with a NOTICE when they cannot be installed).
# Overridable: QUIRK_SLURM_PRODUCTION, QUIRK_SLURM_JETS (fixture paths),
# QUIRK_SLURM_EVENTS (events per point, 40), QUIRK_SLURM_CHUNKS (4),
# QUIRK_SLURM_WAIT (seconds to wait for the jobs, 600), QUIRK_SLURM_EXTRA_FLAGS
# (more quirk-merge flags for both runs, e.g. --skip-bad), QUIRK_SLURM_KEEP=1
# (keep the temporary directory with the outputs and logs).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/../.."

production=${QUIRK_SLURM_PRODUCTION:-fixtures/quirk_pairs_m1000.lhe}
jets=${QUIRK_SLURM_JETS:-fixtures/scalar_m2000_gg.hepmc2.gz}
events=${QUIRK_SLURM_EVENTS:-40}
chunks=${QUIRK_SLURM_CHUNKS:-4}
job_wait=${QUIRK_SLURM_WAIT:-600}
bin_dir=${QUIRK_BIN_DIR:-target/release}

t0=$(date +%s)
say() { echo "slurm ci_test [$(($(date +%s) - t0)) s]: $*"; }
fail() { echo "slurm ci_test: FAIL: $*" >&2; exit 1; }
skip() { echo "NOTICE: $* -- Slurm test skipping"; exit 0; }
elapsed() { awk -v a="$1" -v b="$2" 'BEGIN { printf "%.1f", b - a }'; }

# ---- What the test needs --------------------------------------------------------
bin_dir=$(cd "$bin_dir" 2>/dev/null && pwd) ||
  fail "binary directory ${QUIRK_BIN_DIR:-target/release} not found (run cargo build --release --bins first)"
for b in quirk-merge quirk-convert quirk-observe; do
  [ -x "$bin_dir/$b" ] || fail "$bin_dir/$b missing (run cargo build --release --bins first)"
done
for f in "$production" "$jets"; do
  [ -f "$f" ] || fail "fixture $f not found"
done
production=$(cd "$(dirname "$production")" && pwd)/$(basename "$production")
jets=$(cd "$(dirname "$jets")" && pwd)/$(basename "$jets")

[ "$(id -u)" = 0 ] || skip "not root, cannot run slurmd and munged"
if ! command -v slurmctld >/dev/null || ! command -v slurmd >/dev/null || ! command -v munged >/dev/null; then
  say "installing slurm-wlm and munge"
  if ! { apt-get update -q && DEBIAN_FRONTEND=noninteractive apt-get install -y -q \
    --no-install-recommends slurm-wlm munge; } >/tmp/quirk-slurm-apt.log 2>&1; then
    tail -n 20 /tmp/quirk-slurm-apt.log
    skip "could not install slurm-wlm and munge with apt-get"
  fi
  say "installed"
fi
for b in slurmctld slurmd munged munge sbatch squeue sinfo scancel; do
  command -v "$b" >/dev/null || skip "$b still missing after installing slurm-wlm and munge"
done

# ---- A private temporary Slurm: everything under $tmp, stopped on exit ------------
tmp=$(mktemp -d /tmp/quirk-slurm.XXXXXX)
chmod 755 "$tmp"
munged_pid="" slurmctld_pid="" slurmd_pid="" job_ids=""
ok=0

show_logs() {
  for log in "$tmp"/munge/munged.log "$tmp"/log/slurmctld.log "$tmp"/log/slurmd.log \
    "$tmp"/log/slurmctld.out "$tmp"/log/slurmd.out "$tmp"/out/logs/*.log "$tmp"/out/*/join.log; do
    [ -s "$log" ] || continue
    # With -D the daemons also print their log on standard error: show that only when
    # the log file itself stayed empty (a failure before it was opened).
    case $log in *.out) [ -s "${log%.out}.log" ] && continue ;; esac
    echo "----- $log (last 40 lines)"
    tail -n 40 "$log"
  done
}

stop_pid() {  # stop_pid PID NAME: TERM, up to 10 s, then KILL
  local pid=$1 name=$2 k
  [ -n "$pid" ] && kill -0 "$pid" 2>/dev/null || return 0
  kill "$pid" 2>/dev/null || true
  for ((k = 0; k < 100; k++)); do
    kill -0 "$pid" 2>/dev/null || return 0
    sleep 0.1
  done
  echo "slurm ci_test: $name ($pid) did not stop on TERM, killing it" >&2
  kill -9 "$pid" 2>/dev/null || true
}

cleanup() {
  local rc=$?
  set +e
  # Stop the daemons even when our standard output has gone away (| head).
  trap '' PIPE
  if [ -n "$job_ids" ] && [ -n "$slurmctld_pid" ]; then
    # shellcheck disable=SC2086 # two job ids
    scancel $job_ids 2>/dev/null
    for ((k = 0; k < 20; k++)); do
      [ -z "$(squeue -h -o %i 2>/dev/null)" ] && break
      sleep 0.5
    done
  fi
  if [ "$rc" != 0 ] && [ "$ok" = 0 ]; then show_logs >&2; fi
  local t_stop
  t_stop=$(date +%s.%N)
  stop_pid "$slurmd_pid" slurmd
  stop_pid "$slurmctld_pid" slurmctld
  stop_pid "$munged_pid" munged
  [ -z "$slurmctld_pid" ] || say "daemons stopped in $(elapsed "$t_stop" "$(date +%s.%N)") s"
  if [ "${QUIRK_SLURM_KEEP:-0}" = 1 ]; then
    echo "slurm ci_test: kept $tmp"
  else
    rm -rf "$tmp"
  fi
  exit "$rc"
}
trap cleanup EXIT
trap 'exit 130' INT TERM HUP

mkdir -p "$tmp/etc" "$tmp/state" "$tmp/spool" "$tmp/log" "$tmp/munge" "$tmp/out"

# munge: the key where munge expects it, a munged with its own socket.
key=/etc/munge/munge.key
if [ ! -s "$key" ]; then
  mkdir -p /etc/munge
  if command -v mungekey >/dev/null; then
    mungekey --create --keyfile="$key" --force
  else
    dd if=/dev/urandom of="$key" bs=1024 count=1 status=none
  fi
  say "created $key"
fi
chown munge:munge /etc/munge "$key"
chmod 700 /etc/munge
chmod 400 "$key"
chown munge:munge "$tmp/munge"
socket=$tmp/munge/munge.socket
t_daemons=$(date +%s.%N)
runuser -u munge -- munged --socket="$socket" --key-file="$key" \
  --pid-file="$tmp/munge/munged.pid" --log-file="$tmp/munge/munged.log" \
  --seed-file="$tmp/munge/munged.seed" ||
  fail "munged did not start"
for ((k = 0; k < 50; k++)); do
  [ -s "$tmp/munge/munged.pid" ] && [ -S "$socket" ] && break
  sleep 0.1
done
munged_pid=$(cat "$tmp/munge/munged.pid" 2>/dev/null || true)
munge -n -S "$socket" | unmunge -S "$socket" >/dev/null || fail "munge credentials do not round-trip"

# slurm.conf: this host as controller and only node, on the loopback address.
host=$(hostname -s)
free_port() {  # first port from $1 on that nothing listens on 127.0.0.1
  local p=$1
  while (exec 3<>"/dev/tcp/127.0.0.1/$p") 2>/dev/null; do p=$((p + 1)); done
  echo "$p"
}
ctld_port=$(free_port 16817)
slurmd_port=$(free_port $((ctld_port + 1)))
cpus=$(($(nproc) < 2 ? $(nproc) : 2))
mem_mb=$(awk '/^MemTotal:/ { printf "%d", $2 / 1024 * 0.9 }' /proc/meminfo)
export SLURM_CONF=$tmp/etc/slurm.conf
cat >"$SLURM_CONF" <<EOF
# Minimal single-node Slurm for tools/slurm/ci_test.sh (no accounting).
ClusterName=quirkci
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$socket
StateSaveLocation=$tmp/state
SlurmdSpoolDir=$tmp/spool
SlurmctldPidFile=$tmp/slurmctld.pid
SlurmdPidFile=$tmp/slurmd.pid
SlurmctldLogFile=$tmp/log/slurmctld.log
SlurmdLogFile=$tmp/log/slurmd.log
SlurmctldDebug=info
SlurmdDebug=info
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerType=sched/backfill
MpiDefault=none
SwitchType=switch/none
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
JobCompType=jobcomp/none
ReturnToService=2
SlurmdTimeout=60
InactiveLimit=0
KillWait=5
MinJobAge=600
NodeName=$host NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=$mem_mb State=UNKNOWN
PartitionName=ci Nodes=$host Default=YES MaxTime=30 State=UP
EOF

slurmctld -D -c -f "$SLURM_CONF" >"$tmp/log/slurmctld.out" 2>&1 &
slurmctld_pid=$!
slurmd -D -f "$SLURM_CONF" >"$tmp/log/slurmd.out" 2>&1 &
slurmd_pid=$!
state=""
for ((k = 0; k < 600; k++)); do
  kill -0 "$slurmctld_pid" 2>/dev/null || fail "slurmctld exited"
  kill -0 "$slurmd_pid" 2>/dev/null || fail "slurmd exited"
  state=$(sinfo -h -n "$host" -o %T 2>/dev/null || true)
  [ "$state" = idle ] && break
  sleep 0.1
done
[ "$state" = idle ] || fail "node $host not idle after 60 s (state: '${state:-none}')"
t_idle=$(date +%s.%N)
say "munged, slurmctld, slurmd up; node $host idle after $(elapsed "$t_daemons" "$t_idle") s"

# ---- The scan: two points, $chunks chunks each -------------------------------------
points=$tmp/points.txt
cat >"$points" <<EOF
# name        production   jets   efrac  seed
m1000_e0.2  $production  $jets  0.2    11
m1000_e1.0  $production  $jets  1.0    12
EOF
# shellcheck disable=SC2206 # QUIRK_SLURM_EXTRA_FLAGS is a list of words on purpose
merge_flags=(--recycle-jets -n "$events" ${QUIRK_SLURM_EXTRA_FLAGS:-})
# submit_and_wait [submit_scan.sh options]: submit (all chunks, or --array LIST),
# then poll squeue until both jobs are gone. No accounting here, so success is
# read from what the jobs recorded themselves (exit codes, outputs) afterwards.
submit_and_wait() {
  local submit_out array_id join_id queue k t_submit t_array_done="" t_done
  t_submit=$(date +%s.%N)
  submit_out=$(bash tools/slurm/submit_scan.sh "$points" --chunks "$chunks" --outdir "$tmp/out" \
    --partition ci --time 00:10:00 --mem 500M --join-time 00:10:00 --join-mem 500M \
    --bin-dir "$bin_dir" --observe "$@" -- "${merge_flags[@]}") || fail "submit_scan.sh failed: $submit_out"
  echo "$submit_out"
  read -r array_id join_id < <(tail -n 1 "$tmp/out/jobs.txt")
  job_ids="$array_id $join_id"
  [[ $array_id =~ ^[0-9]+$ && $join_id =~ ^[0-9]+$ ]] ||
    fail "no job ids from submit_scan.sh (jobs.txt: $array_id $join_id)"
  for ((k = 0; k < job_wait * 2; k++)); do
    queue=$(squeue -h -j "$array_id,$join_id" -o '%i %T %r' 2>&1) || {
      case $queue in *"Invalid job id"*) queue="" ;; *) fail "squeue failed: $queue" ;; esac
    }
    if [ -z "$t_array_done" ] && ! grep -q "^${array_id}_" <<<"$queue"; then
      t_array_done=$(date +%s.%N)
    fi
    [ -z "$queue" ] && break
    sleep 0.5
  done
  [ -z "$queue" ] || fail "jobs still queued after $job_wait s: $queue"
  job_ids=""
  t_done=$(date +%s.%N)
  say "array job $array_id finished $(elapsed "$t_submit" "$t_array_done") s after submission; join job $join_id $(elapsed "$t_array_done" "$t_done") s later"

  local failed="" p=0 name c rc
  while read -r name _; do
    for ((c = 1; c <= chunks; c++)); do
      rc=$(cat "$tmp/out/$name/chunk_$c.rc" 2>/dev/null || echo missing)
      [ "$rc" = 0 ] || failed+=" $name/chunk_$c (array index $((p * chunks + c - 1)), exit code $rc)"
    done
    p=$((p + 1))
  done <"$tmp/out/points.txt"
  [ -z "$failed" ] || fail "chunk tasks failed or did not run:$failed"
  rc=$(cat "$tmp/out/join.rc" 2>/dev/null || echo missing)
  [ "$rc" = 0 ] || fail "the join job did not succeed (join.rc: $rc)"
}

# check_point NAME: the joined file equals the single run, and summary.txt adds up.
check_point() {
  local name=$1 merged=$tmp/out/$1/merged.hepmc2 summary=$tmp/out/$1/summary.txt
  local n_in n_out n_skip single_line c want info
  [ -f "$merged" ] || fail "$merged not written"
  cmp "$tmp/single/$name.hepmc2" "$merged" ||
    fail "$name: the join of $chunks chunks differs from the single run ($tmp/single/$name.hepmc2 vs $merged)"
  n_in=$(sed -n 's/^events in: //p' "$summary")
  n_out=$(sed -n 's/^events out: //p' "$summary")
  n_skip=$(sed -n 's/^events skipped: //p' "$summary")
  [ "$n_in" = "$events" ] || fail "$name: summary.txt says events in: ${n_in:-none}, expected $events"
  [ $((n_out + n_skip)) = "$events" ] || fail "$name: events out $n_out + skipped $n_skip != $events"
  single_line=$(grep '^quirk-merge: events:' "$tmp/single/$name.summary")
  [ "$single_line" = "quirk-merge: events: $n_in in, $n_out out, $n_skip skipped" ] ||
    fail "$name: summed chunk summaries ($n_in in, $n_out out, $n_skip skipped) differ from the single run ($single_line)"
  grep -q ': ok$' "$summary" || fail "$name: summary.txt check line not ok: $(tail -n 1 "$summary")"
  ! grep -q 'MISMATCH' "$summary" || fail "$name: summary.txt: $(grep MISMATCH "$summary")"
  # The joined observables are those of the single run, byte for byte.
  "$bin_dir/quirk-observe" observe "$tmp/single/$name.hepmc2" -o "$tmp/single/$name.obs.csv" 2>/dev/null </dev/null ||
    fail "$name: quirk-observe of the single run failed"
  cmp "$tmp/single/$name.obs.csv" "$tmp/out/$name/observables.csv" ||
    fail "$name: observables.csv joined from $chunks chunks differs from quirk-observe of the single run"
  for ((c = 1; c <= chunks; c++)); do
    want=$(((c * events) / chunks - ((c - 1) * events) / chunks))
    grep -q "^  chunk $c: $want in," "$summary" || fail "$name: chunk $c did not get $want events (summary.txt)"
    # Each chunk is a complete file on its own (for Delphes per chunk).
    info=$("$bin_dir/quirk-convert" --info "$tmp/out/$name/chunk_$c.hepmc2" 2>&1) ||
      fail "$name: chunk_$c.hepmc2 does not read on its own: $info"
    [ "$(sed -n 's/^events: *//p' <<<"$info")" = "$(sed -n "s/^  chunk $c: [0-9]* in, \([0-9]*\) out.*/\1/p" "$summary")" ] ||
      fail "$name: chunk_$c.hepmc2 does not hold the events its summary says: $info"
  done
  say "$name: joined file ($(wc -c <"$merged") bytes, $n_out events out, $n_skip skipped) and observables.csv identical to the single run; summary sums ok"
}

submit_and_wait

# ---- The same merges in one process -------------------------------------------------
mkdir -p "$tmp/single"
while read -r name prod jet efrac seed; do
  t_single=$(date +%s.%N)
  "$bin_dir/quirk-merge" "$prod" --jets "$jet" --efrac "$efrac" --seed "$seed" \
    -o "$tmp/single/$name.hepmc2" --format hepmc2 "${merge_flags[@]}" 2>"$tmp/single/$name.summary" </dev/null ||
    fail "single-process quirk-merge for $name failed: $(cat "$tmp/single/$name.summary")"
  say "single-process run of $name: $(elapsed "$t_single" "$(date +%s.%N)") s"
  check_point "$name"
done <"$tmp/out/points.txt"
[ "$(grep -c ' ok$' "$tmp/out/scan_summary.txt")" = 2 ] || fail "scan_summary.txt: $(cat "$tmp/out/scan_summary.txt")"
cat "$tmp/out/scan_summary.txt"

# ---- The README's recovery: lose one chunk, find it with --status, rerun it -------
lost=$tmp/out/m1000_e0.2
rm -f "$lost/chunk_2.hepmc2" "$lost/chunk_2.rc" "$lost/chunk_2.summary" "$lost/chunk_2.obs.csv" "$lost/merged.hepmc2"
status=$(bash tools/slurm/submit_scan.sh "$points" --outdir "$tmp/out" --bin-dir "$bin_dir" --status)
grep -q -- '--array 1$' <<<"$status" || fail "--status does not name array index 1 for the lost chunk: $status"
# (with 2 CPUs, so quirk-merge runs --threads 2: the bytes must not change)
submit_and_wait --array 1 --cpus 2
check_point m1000_e0.2
ok=1
say "passed"
