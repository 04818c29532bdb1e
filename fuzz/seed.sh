#!/usr/bin/env bash
# Seed the fuzz corpora fuzz/corpus/<target>/ (gitignored) from the shared test corpus and
# the Delphes fixtures. Big files are cut to their header and first events (a few KB), so the
# fuzzer spends its time on structure, not on long runs of particle lines.
#
# Corpus: $QUIRK_CORPUS, else <repo>/../shared/corpus, else /work/shared/corpus; without one
# only the fixtures (and the minimised crash inputs of fixtures/fuzz/) are used.
# Usage: fuzz/seed.sh            (idempotent; existing corpus files are kept)
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
repo="$(dirname "$here")"
corpus=""
for c in "${QUIRK_CORPUS:-}" "$repo/../shared/corpus" /work/shared/corpus; do
    if [ -n "$c" ] && [ -f "$c/MANIFEST.md" ]; then corpus="$c"; break; fi
done
[ -n "$corpus" ] || echo "NOTICE: corpus not found, seeding from the fixtures only"
out="$here/corpus"
mkdir -p "$out"/{lhe,hepmc2,hepmc3,lhco,table,scan,detect,pieces}

python3 - "$corpus" "$repo" "$out" <<'PY'
import gzip, hashlib, os, sys

corpus, repo, out = sys.argv[1], sys.argv[2], sys.argv[3]
BUDGET = 4096          # aim: a seed of a few KB
HARD_CAP = 16384       # never more than this (the fuzzers run with -max_len=65536)

def put(target, data, gz=False):
    if not data:
        return
    name = hashlib.sha1(data).hexdigest()[:16]
    with open(os.path.join(out, target, name), "wb") as f:
        f.write(data)
    if gz:  # the detection target also sees it compressed
        put("detect", gzip.compress(data, mtime=0))

def read(path):
    with open(path, "rb") as f:
        raw = f.read()
    return gzip.decompress(raw) if raw[:2] == b"\x1f\x8b" else raw

def cut_lhe(data):
    """Header up to </init>, then events while under budget, then the end tag."""
    lines = data.splitlines(keepends=True)
    head, i = [], 0
    while i < len(lines):
        head.append(lines[i]); i += 1
        if lines[i - 1].strip().startswith(b"</init>"):
            break
    head = b"".join(head)
    if len(head) > HARD_CAP // 2:   # big MadGraph headers: keep the root tag and <init> only
        start = head.find(b"<header>")
        stop = head.find(b"</header>")
        if 0 <= start < stop:
            head = head[:start] + head[stop + len(b"</header>"):]
        head = head[-(HARD_CAP // 2):] if len(head) > HARD_CAP // 2 else head
    body, events = [], 0
    cur = []
    for line in lines[i:]:
        cur.append(line)
        if line.strip().startswith(b"</event>"):
            body.append(b"".join(cur)); cur = []; events += 1
            if len(head) + sum(map(len, body)) > BUDGET or events >= 3:
                break
    return head + b"".join(body) + b"</LesHouchesEvents>\n"

def cut_hepmc(data):
    """Header lines, then events (from an 'E ' line) while under budget, then the footer."""
    lines = data.splitlines(keepends=True)
    footer = next((l for l in reversed(lines) if b"END_EVENT_LISTING" in l), b"")
    head, i = [], 0
    while i < len(lines) and not lines[i].startswith(b"E "):
        head.append(lines[i]); i += 1
    seed = b"".join(head)
    events = 0
    for line in lines[i:]:
        if line.startswith(b"E "):
            if events and (len(seed) > BUDGET or events >= 3):
                break
            events += 1
        if b"END_EVENT_LISTING" in line:
            break
        if len(seed) + len(line) > HARD_CAP:
            return seed          # a huge first event: keep it cut (a truncation seed)
        seed += line
    return seed + footer

def is_hepmc3(data):
    head = data[:4096]
    if b"IO_GenEvent-START" in head:   # HepMC3's HepMC2 writer says "HepMC::Version 3..."
        return False
    return b"Asciiv3" in head or b"HepMC::Version 3" in head or b"HepMC::GenEvent-START" in head

if corpus:
    for sub in sorted(os.listdir(corpus)):
        d = os.path.join(corpus, sub)
        if not os.path.isdir(d):
            continue
        for fn in sorted(os.listdir(d)):
            path = os.path.join(d, fn)
            data = read(path)
            if b"<LesHouchesEvents" in data[:1 << 16]:
                seed = data if len(data) <= BUDGET else cut_lhe(data)
                put("lhe", seed, gz=True)
                put("detect", seed)
                put("pieces", seed)
            elif b"HepMC::" in data[:4096] or data.lstrip()[:2] == b"E ":
                target = "hepmc3" if is_hepmc3(data) else "hepmc2"
                seed = data if len(data) <= BUDGET else cut_hepmc(data)
                put(target, seed, gz=True)
                put("detect", seed)
                put("pieces", seed)

fixtures = os.path.join(repo, "fixtures", "delphes")
for fn in sorted(os.listdir(fixtures)) if os.path.isdir(fixtures) else []:
    data = read(os.path.join(fixtures, fn))[:HARD_CAP]
    target = {"lhco": "lhco", "csv": "table", "tsv": "table"}.get(fn.rsplit(".", 1)[-1], "scan")
    put(target, data, gz=True)
    put("detect", data)

# Earlier findings, minimised: fixtures/fuzz/<target>/<name>.
found = os.path.join(repo, "fixtures", "fuzz")
for target in sorted(os.listdir(found)) if os.path.isdir(found) else []:
    d = os.path.join(found, target)
    if os.path.isdir(d) and os.path.isdir(os.path.join(out, target)):
        for fn in sorted(os.listdir(d)):
            with open(os.path.join(d, fn), "rb") as f:
                put(target, f.read())
PY
for t in "$out"/*; do
    printf '%-8s %3d seeds, %6d bytes\n' "$(basename "$t")" "$(ls "$t" | wc -l)" "$(cat "$t"/* 2>/dev/null | wc -c)"
done
