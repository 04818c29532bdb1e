#!/usr/bin/env bash
# The main job end to end on the shipped fixtures, as CI runs it: quirk-merge
# (E_frac 0.2 and 1.0, HepMC2 and HepMC3), pyhepmc reads the output, the
# Delphes rules hold, --threads changes no byte, gzip output is one valid stream for
# gzip, zcat and pyhepmc, and quirk-observe builds the
# selection table of the two signals against the dijet fixture, with
# N_tracks rising with E_frac. Prints one PASS/FAIL line per check and a
# closing 'N passed, N failed' line.
set -uo pipefail
cd "$(dirname "$0")/.."
BIN=${QUIRK_BIN_DIR:-target/release}
F=fixtures
W=$(mktemp -d)
trap 'rm -rf "$W"' EXIT
pass=0; fail=0
check() { local what=$1; shift; if "$@" >"$W/log" 2>&1; then echo "PASS  $what"; pass=$((pass+1)); else echo "FAIL  $what"; sed 's/^/      /' "$W/log" | tail -20; fail=$((fail+1)); fi; }

for ef in 0.2 1.0; do
  check "quirk-merge efrac $ef (HepMC2)" "$BIN/quirk-merge" $F/quirk_pairs_m1000.lhe --jets $F/scalar_m2000_gg.hepmc2.gz --recycle-jets --efrac $ef -n 200 -o "$W/sig_$ef.hepmc2" -q
done
check "quirk-merge --threads 2 gives the same bytes" bash -c "'$BIN/quirk-merge' $F/quirk_pairs_m1000.lhe --jets $F/scalar_m2000_gg.hepmc2.gz --recycle-jets --efrac 1.0 -n 200 -o '$W/t2.hepmc2' -q --threads 2 && cmp '$W/t2.hepmc2' '$W/sig_1.0.hepmc2'"
check "quirk-merge to stdout pipes (HepMC3)" bash -c "'$BIN/quirk-merge' $F/quirk_pairs_m1000.lhe --jets $F/scalar_m2000_gg.hepmc2.gz --recycle-jets --efrac 0.6 -n 20 --format hepmc3 -q > '$W/sig.hepmc3'"
check "pyhepmc reads the merged HepMC2 and HepMC3" python3 - "$W/sig_1.0.hepmc2" "$W/sig.hepmc3" <<'PY'
import sys, pyhepmc
for path, want in ((sys.argv[1], 200), (sys.argv[2], 20)):
    n = 0
    with pyhepmc.open(path) as f:
        for ev in f:
            n += 1
            assert len(ev.particles) > 100, (path, n, len(ev.particles))
            # four-momentum at the annihilation vertex (the one the quirks end in)
            for v in ev.vertices:
                ids = [p.pid for p in v.particles_in]
                if sorted(ids) == [-8, 8]:
                    pin = [sum(getattr(p.momentum, c) for p in v.particles_in) for c in "xyze"]
                    pout = [sum(getattr(p.momentum, c) for p in v.particles_out) for c in "xyze"]
                    assert max(abs(a - b) for a, b in zip(pin, pout)) < 1e-9 * pin[3], (pin, pout)
                    break
            else:
                raise AssertionError(f"{path}: event {n} has no quirk annihilation vertex")
    assert n == want, (path, n)
print("pyhepmc read every event; the annihilation vertices conserve four-momentum")
PY
# gzip output: independent 1 MiB members compressed in the workers; every gzip reader must
# see one stream with the plain output's bytes (about 6 MB here: several members)
check "gzip output (--threads 2): gzip -t passes, zcat gives the plain bytes" bash -c "
  '$BIN/quirk-merge' $F/quirk_pairs_m1000.lhe --jets $F/scalar_m2000_gg.hepmc2.gz --recycle-jets --efrac 0.6 -n 20 --format hepmc3 -q --threads 2 -o '$W/sig.hepmc3.gz' &&
  gzip -t '$W/sig.hepmc3.gz' && zcat '$W/sig.hepmc3.gz' | cmp - '$W/sig.hepmc3'"
check "gzip output: several members, pyhepmc reads every event" python3 - "$W/sig.hepmc3.gz" <<'PY'
import sys, zlib, pyhepmc
data, members = open(sys.argv[1], "rb").read(), 0
while data:
    d = zlib.decompressobj(wbits=31)
    d.decompress(data)
    assert d.eof, "a member ends early"
    members, data = members + 1, d.unused_data
assert members >= 2, members
with pyhepmc.open(sys.argv[1]) as f:
    n = sum(1 for _ in f)
assert n == 20, n
print(f"{members} gzip members; pyhepmc read {n} events")
PY
for ef in 0.2 1.0; do
  check "quirk-observe observe efrac $ef" "$BIN/quirk-observe" observe "$W/sig_$ef.hepmc2" -o "$W/sig_$ef.csv"
done
check "quirk-observe observe dijet" "$BIN/quirk-observe" observe $F/qcd_dijet.hepmc2.gz -o "$W/bkg.csv"
check "N_tracks rises with E_frac" python3 - "$W/sig_0.2.csv" "$W/sig_1.0.csv" <<'PY'
import csv, sys
def mean_ntracks(p):
    rows = list(csv.DictReader(open(p)))
    return sum(float(r["n_tracks"]) for r in rows) / len(rows)
a, b = mean_ntracks(sys.argv[1]), mean_ntracks(sys.argv[2])
print(f"mean N_tracks: E_frac 0.2 -> {a:.1f}, E_frac 1.0 -> {b:.1f}")
assert b > a * 1.5, (a, b)
PY
# the paper's signal region: the 68% rule on the E_frac = 1 sample, used for every E_frac
check "signal region from the E_frac = 1 sample" bash -c "'$BIN/quirk-observe' window '$W/sig_1.0.csv' --mass 1000 > '$W/window'"
check "selection table (Table I layout)" "$BIN/quirk-observe" select --signal "$W/sig_0.2.csv" --signal "$W/sig_1.0.csv" --label "E_frac=0.2" --label "E_frac=1.0" --window "$(cat "$W/window" 2>/dev/null)" --background "$W/bkg.csv" --csv "$W/table.csv"
check "plots" "$BIN/quirk-observe" plot --signal "$W/sig_1.0.csv" --background "$W/bkg.csv" -o "$W/plots"
for d in events.lhco events.csv events.tsv events_scan.txt; do
  check "quirk-observe on Delphes-like text $d" "$BIN/quirk-observe" observe $F/delphes/$d -o "$W/reco_$d.csv"
done
check "model table" "$BIN/quirk-observe" model --masses 750,1000,1500 --lambdas 10,100
echo "ci_merge_smoke: $pass passed, $fail failed"
[ "$fail" = 0 ]
