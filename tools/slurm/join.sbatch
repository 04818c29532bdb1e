#!/bin/bash
# The final job of a quirk-merge scan: for every point, join its chunks in
# order into one file and sum the chunk summaries.
#
# Usually submitted by submit_scan.sh with --dependency=afterok:<array job>; by hand:
#   sbatch join.sbatch POINTS_FILE CHUNKS OUTDIR BIN_DIR
# (also fine to run directly, without Slurm: bash join.sbatch ...).
#
# For every point <name> it checks chunk_1 .. chunk_CHUNKS (output present,
# recorded exit code 0), then writes
#   OUTDIR/<name>/merged.hepmc2   quirk-convert chunk_1.hepmc2 ... chunk_N.hepmc2 (in order)
#   OUTDIR/<name>/summary.txt     events in / out / skipped (with reasons) summed over the chunks
#   OUTDIR/<name>/join.log        quirk-convert's standard error
#   OUTDIR/<name>/observables.csv quirk-observe join of chunk_1.obs.csv ... (when
#                                 OUTDIR/scan.args says observe=1), one row per event out
# and for the scan OUTDIR/scan_summary.txt (one line a point) and OUTDIR/join.rc.
# A point with a missing or failed chunk is reported with the array index to
# rerun, and the job exits 1; the other points are still joined.
#
# sbatch flags override these defaults (submit_scan.sh passes --join-time/--join-mem).
#SBATCH --job-name=quirk-join
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=1
#SBATCH --time=01:00:00
#SBATCH --mem=1G

set -euo pipefail

if [ "$#" -ne 4 ]; then
  echo "usage: sbatch join.sbatch POINTS_FILE CHUNKS OUTDIR BIN_DIR" >&2
  exit 2
fi
points_file=$1 chunks=$2 outdir=$3 bin_dir=$4

# Sum the quirk-merge summaries given as arguments (chunk order) into summary.txt form.
sum_summaries() {
  awk -v chunks="$chunks" '
    BEGIN { for (i = 1; i < ARGC; i++) position[ARGV[i]] = i }
    { chunk = position[FILENAME] }
    /^quirk-merge: events: [0-9]+ in, [0-9]+ out, [0-9]+ skipped/ {
      n_in = $3; n_out = $5; n_skip = $7
      tin += n_in; tout += n_out; tskip += n_skip; seen[chunk] = 1
      per[chunk] = sprintf("  chunk %d: %.0f in, %.0f out, %.0f skipped", chunk, n_in, n_out, n_skip)
      next
    }
    /^  skipped event [0-9]+: / {
      line = $0; sub(/^  skipped event /, "", line)
      number = line; sub(/:.*/, "", number)
      why = line; sub(/^[0-9]+: /, "", why)
      # The reason starts with "file (event N, number M): "; group by what follows.
      reason = why
      if (index(reason, "): ") > 0) reason = substr(reason, index(reason, "): ") + 3)
      if (!(reason in count)) order[++n_reasons] = reason
      count[reason]++
      listed[++n_listed] = "  event " number ": " why
      next
    }
    /^  \.\.\. and [0-9]+ more/ { unlisted += $3 }
    /^warning: [0-9]+ events had a jets scalar whose mass/ { mass_warnings += $2 }
    END {
      bad = 0
      for (c = 1; c <= chunks; c++) if (!seen[c]) { print "error: chunk " c " has no events line in its summary" > "/dev/stderr"; bad = 1 }
      if (bad) exit 1
      printf "events in: %.0f\nevents out: %.0f\nevents skipped: %.0f\n", tin, tout, tskip
      print "skipped, by reason:"
      if (n_reasons == 0 && unlisted == 0) print "  none"
      for (r = 1; r <= n_reasons; r++) printf "  %.0f  %s\n", count[order[r]], order[r]
      if (unlisted > 0) printf "  %.0f  (not listed by quirk-merge: it lists 100 per chunk)\n", unlisted
      if (n_listed > 0) { print "skipped events:"; for (k = 1; k <= n_listed; k++) print listed[k] }
      if (mass_warnings > 0) printf "warning: %.0f events had a jets scalar whose mass is not 2m within the tolerance\n", mass_warnings
      print "per chunk:"
      for (c = 1; c <= chunks; c++) print per[c]
    }' "$@"
}

observe=0
grep -qx 'observe=1' "$outdir/scan.args" 2>/dev/null && observe=1
point_index=0
failed=0
scan_summary=$outdir/scan_summary.txt
printf '%-24s %10s %10s %10s  %s\n' point events_in events_out skipped status >"$scan_summary.part"
while read -r name production jets efrac seed; do
  dir=$outdir/$name
  status=ok
  missing=()
  for ((c = 1; c <= chunks; c++)); do
    rc=$(cat "$dir/chunk_$c.rc" 2>/dev/null || echo none)
    if [ "$rc" != 0 ] || [ ! -f "$dir/chunk_$c.hepmc2" ] ||
      { [ "$observe" = 1 ] && [ ! -f "$dir/chunk_$c.obs.csv" ]; }; then
      missing+=("chunk $c (exit code: $rc; array index $((point_index * chunks + c - 1)))")
    fi
  done
  if [ "${#missing[@]}" -gt 0 ]; then
    echo "join: point $name is incomplete, rerun these array indices:" >&2
    printf '  %s\n' "${missing[@]}" >&2
    status=incomplete
    # An earlier join of this point no longer matches its chunks.
    rm -f "$dir/merged.hepmc2" "$dir/summary.txt" "$dir/observables.csv"
  else
    inputs=()
    summaries=()
    observed=()
    for ((c = 1; c <= chunks; c++)); do
      inputs+=("$dir/chunk_$c.hepmc2")
      summaries+=("$dir/chunk_$c.summary")
      observed+=("$dir/chunk_$c.obs.csv")
    done
    rows=""
    if [ "$observe" = 1 ]; then
      if "$bin_dir/quirk-observe" join "${observed[@]}" -o "$dir/observables.csv" 2>"$dir/observe_join.log" </dev/null; then
        rows=$(sed -n 's/.* -> \([0-9]*\) rows in .*/\1/p' "$dir/observe_join.log")
      else
        echo "join: quirk-observe join failed for point $name:" >&2
        cat "$dir/observe_join.log" >&2
        rows=failed
      fi
    fi
    if ! "$bin_dir/quirk-convert" "${inputs[@]}" "$dir/merged.hepmc2" 2>"$dir/join.log" </dev/null; then
      echo "join: quirk-convert failed for point $name:" >&2
      cat "$dir/join.log" >&2
      status=join-failed
    elif ! sums=$(sum_summaries "${summaries[@]}"); then
      echo "join: point $name: unreadable chunk summaries" >&2
      status=bad-summary
    else
      written=$(sed -n 's/^quirk-convert: [0-9]* events read, \([0-9]*\) written.*/\1/p' "$dir/join.log")
      events_out=$(sed -n 's/^events out: //p' <<<"$sums")
      {
        echo "point: $name"
        echo "production: $production"
        echo "jets: $jets"
        echo "efrac: $efrac"
        echo "seed: $seed"
        echo "chunks: $chunks"
        echo "$sums"
        echo "joined: $dir/merged.hepmc2 ($(cat "$dir/join.log"))"
        if [ "$observe" = 1 ]; then
          echo "observables: $dir/observables.csv (${rows:-?} rows)"
          if [ "$rows" = "$events_out" ]; then
            echo "check: rows of observables.csv ($rows) == events out summed over the chunks: ok"
          else
            echo "check: rows of observables.csv (${rows:-?}) != events out summed over the chunks ($events_out): MISMATCH"
          fi
        fi
        if [ "$written" = "$events_out" ]; then
          echo "check: events in the joined file ($written) == events out summed over the chunks: ok"
        else
          echo "check: events in the joined file (${written:-?}) != events out summed over the chunks ($events_out): MISMATCH"
        fi
      } >"$dir/summary.txt.part"
      mv "$dir/summary.txt.part" "$dir/summary.txt"
      [ "$written" = "$events_out" ] || status=count-mismatch
      [ "$observe" = 0 ] || [ "$rows" = "$events_out" ] || status=count-mismatch
      read -r _ _ n_in <<<"$(grep '^events in:' <<<"$sums")"
      read -r _ _ n_skip <<<"$(grep '^events skipped:' <<<"$sums")"
      printf '%-24s %10s %10s %10s  %s\n' "$name" "$n_in" "$events_out" "$n_skip" "$status" >>"$scan_summary.part"
    fi
  fi
  if [ "$status" != ok ]; then
    failed=1
    [ "$status" = count-mismatch ] || printf '%-24s %10s %10s %10s  %s\n' "$name" - - - "$status" >>"$scan_summary.part"
  fi
  echo "join: point $name: $status"
  point_index=$((point_index + 1))
done < <(awk '{ sub(/#.*/, "") } NF' "$points_file")
mv "$scan_summary.part" "$scan_summary"
echo "$failed" >"$outdir/join.rc"
cat "$scan_summary"
exit "$failed"
