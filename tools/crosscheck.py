#!/usr/bin/env python3
"""Cross-check quirk-merge's readers and writers against the real consumers.

For every file of the shared corpus (``$QUIRK_CORPUS``, else ``<repo>/../shared/corpus``,
else ``/work/shared/corpus``) and every fixture in ``<repo>/fixtures`` this script

1. converts the file with our ``quirk-convert IN OUT --to hepmc2|hepmc3|lhe|jsonl``
   (binaries from ``$QUIRK_BIN_DIR``, else ``target/release``, else ``target/debug``);
2. reads our HepMC2 and HepMC3 outputs with pyhepmc and compares them with our JSON Lines
   dump of the same input: particles (pdg id, status, momentum and generated mass to 1e-12
   relative, colour-flow values, theta/phi), the vertex structure (every vertex as the set
   of its incoming and outgoing particles, compared through a canonical matching of the
   particles), vertex status, position and weights, event weights and weight names, and
   the event attributes (scale, couplings, process id, MPI, cross section, PDF info);
3. reads our LHE output with pylhe and compares it with our JSON Lines dump (of the LHE
   input itself, or, for HepMC inputs whose LHE view is a subset, of our LHE output);
4. reads every original input with the consumer that can read it (pyhepmc for HepMC,
   pylhe for LHE) and compares it with our JSON Lines dump of it.

Every consumer read runs in a subprocess with a timeout: a consumer that crashes, hangs or
raises on an original input (or reads no event and reports nothing) is recorded as "consumer
cannot read" (SKIP), not as a failure of ours. A consumer that fails on our output is a
failure, unless it fails on the original too (then the content, not our writer, is what it
cannot read: SKIP). Inputs a consumer reads wrongly without an error are listed, with the
reason, in CONSUMER_LIMITS (compared through a twin file, on their first events, or skipped).
Malformed inputs (MALFORMED) must be refused by quirk-convert with an error naming the line;
their complete events are then checked with ``-n``.

Comparison details: floats agree to 1e-12 relative (momenta relative to the particle's largest
component); particles are matched through a canonical order (pdg id, status, momentum, then the
labels of their parents and children), so a writer may reorder them; colour flows are compared
as (index, value) pairs, or by value where pyhepmc's HepMC2 reader drops the indices; HepMC3
output maps whitespace in weight names to '_' (the format cannot hold it); HepMC3 pads the
cross-section list to the number of weights, so only the values we wrote are compared; an
absent attribute on our side equals HepMC2's -1 ("unset") on the consumer's.

Output: one line per (file, check) with PASS, FAIL or SKIP, then one line
``crosscheck: N passed, N failed, N skipped``. Exit status 1 when anything failed.

Usage: tools/crosscheck.py [-k SUBSTRING] [--timeout SECONDS] [--keep DIR] [-v]
       tools/crosscheck.py --dump {pyhepmc2,pyhepmc3,pylhe} FILE OUT.json [-n N]   (internal)
"""

from __future__ import annotations

import argparse
import gzip
import json
import math
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent

# Relative tolerance for floating-point values (momenta, masses, positions, weights).
REL_TOL = 1e-12

# Inputs that are malformed on purpose: how many complete events they hold before the
# defect (None: count the complete events from the content). Our converter must refuse
# the whole file with an error naming the line; the checks then run on those events (-n).
MALFORMED = {
    "inputIO30.hepmc": 2,
    "h03_truncated_last_event.hepmc": None,
}

# Consumer failures the corpus manifest documents (only used to word the SKIP notice).
KNOWN_CONSUMER_FAILURES = {
    ("inputSherpa140Crash.hepmc", "pyhepmc"): "pyhepmc 2.16 crashes on it (MANIFEST.md)",
    ("inputIO13.lhe", "pyhepmc"): "pyhepmc 2.16 hangs on it (MANIFEST.md)",
}

# Inputs a consumer reads without error but wrongly, found by this script and checked by
# hand; how the comparison works around them:
#   ("twin", FILE, why): the consumer reads FILE instead, the same events in a layout it can read;
#   ("first", N, why): only the first N events are compared, in the input and in our outputs;
#   ("skip", why): no comparison with this consumer, for the input and our outputs.
CONSUMER_LIMITS = {
    ("h06_tabs.hepmc", "pyhepmc"): ("twin", "h01_baseline.hepmc", "pyhepmc reads no event from tab-separated HepMC2 (the same file with spaces is h01)"),
    ("h07_double_space.hepmc", "pyhepmc"): ("twin", "h01_baseline.hepmc", "pyhepmc splits HepMC2 lines at single spaces, so double spaces shift its fields (the same file with single spaces is h01)"),
    ("inputIO30.hepmc", "pyhepmc"): ("first", 1, "pyhepmc reads event 2 (extra spacing) with status 0 and shifted fields"),
    ("inputSingleVertexHepMC2.hepmc", "pyhepmc"): ("skip", "pyhepmc makes the two status-4 particles incoming to the single vertex although the file lists all 120 particles as its outgoing ones"),
}

MAX_DIFFS = 6  # differences printed per check


# ---------------------------------------------------------------------------
# Paths and formats
# ---------------------------------------------------------------------------


def corpus_dir() -> Path | None:
    env = os.environ.get("QUIRK_CORPUS")
    candidates = [Path(env)] if env else []
    candidates += [REPO.parent / "shared" / "corpus", Path("/work/shared/corpus")]
    for c in candidates:
        if c.is_dir():
            return c
    return None


def bin_dir() -> Path | None:
    env = os.environ.get("QUIRK_BIN_DIR")
    # An explicit directory is the only one tried.
    candidates = [Path(env)] if env else [REPO / "target" / "release", REPO / "target" / "debug"]
    for c in candidates:
        if (c / "quirk-convert").is_file():
            return c
    return None


def open_text(path: Path):
    """Open a possibly gzipped (multi-member) file as text."""
    with open(path, "rb") as f:
        magic = f.read(2)
    if magic == b"\x1f\x8b":
        return gzip.open(path, "rt", encoding="utf-8", errors="replace", newline="")
    return open(path, encoding="utf-8", errors="replace", newline="")


def sniff(path: Path) -> str | None:
    """Format from the content: 'lhe', 'hepmc2', 'hepmc3' or None."""
    try:
        with open_text(path) as f:
            head = f.read(1 << 16)
    except OSError:
        return None
    if "HepMC::Asciiv3" in head:
        return "hepmc3"
    if "HepMC::IO_GenEvent" in head:
        return "hepmc2"
    if "<LesHouchesEvents" in head:
        return "lhe"
    return None


def complete_hepmc_events(path: Path) -> int:
    """Number of events in a HepMC file whose next E line (or footer) follows: the complete ones."""
    n = 0
    with open_text(path) as f:
        for line in f:
            if line.startswith("E "):
                n += 1
    return max(n - 1, 0)


def inputs(corpus: Path | None) -> list[tuple[str, Path]]:
    files = []
    if corpus is not None:
        for p in sorted(corpus.rglob("*")):
            if p.is_file() and p.name != "MANIFEST.md":
                files.append(("corpus/" + str(p.relative_to(corpus)), p))
    fixtures = REPO / "fixtures"
    if fixtures.is_dir():
        for p in sorted(fixtures.iterdir()):
            if p.is_file() and not p.name.endswith(".md"):
                files.append(("fixtures/" + p.name, p))
    return files


# ---------------------------------------------------------------------------
# Consumer dumps (run in a subprocess): normalised JSON of what the consumer read
# ---------------------------------------------------------------------------
#
# HepMC form, one dict per event:
#   n: event number, mu/lu: units, w: weights, names: run weight names,
#   P: [pdg, status, px, py, pz, e, m, [flow values], theta, phi, prod_vertex, end_vertex]
#      (vertex indices into V, -1 for none),
#   V: [status, x, y, z, t, position_set, [incoming], [outgoing], [weights]],
#   A: event attributes {scale, alpha_qcd, alpha_qed, process_id, mpi, xs, xs_err, pdf}.


def _attr_float(attrs, name):
    if name not in attrs:
        return None
    try:
        return float(str(attrs[name]))
    except ValueError:
        return None


def _attr_ints(val) -> list[int]:
    if isinstance(val, (list, tuple)):
        return [int(x) for x in val]
    return [int(x) for x in str(val).replace(",", " ").strip("[] ").split()]


def dump_pyhepmc(path: str, fmt: str, limit: int | None) -> dict:
    import pyhepmc

    events = []
    names: list[str] = []
    with pyhepmc.open(path, "r", format=fmt) as reader:
        for ev in reader:
            if limit is not None and len(events) >= limit:
                break
            if ev.run_info is not None:
                names = list(ev.run_info.weight_names)
            pidx = {p.id: i for i, p in enumerate(ev.particles)}
            vidx = {v.id: j for j, v in enumerate(ev.vertices)}
            P = []
            for p in ev.particles:
                a = p.attributes
                if "flows" in a:  # HepMC2 reader: the values in file order, indices dropped
                    flows = [[None, v] for v in _attr_ints(a["flows"])]
                else:  # HepMC3: attributes flow1, flow2, ..
                    flows = sorted([int(k[4:]), int(str(a[k]))] for k in a if re.fullmatch(r"flow\d+", k))
                theta = _attr_float(a, "theta") or 0.0
                phi = _attr_float(a, "phi") or 0.0
                pv, evx = p.production_vertex, p.end_vertex
                mom = p.momentum
                P.append(
                    [
                        p.pid,
                        p.status,
                        mom.px,
                        mom.py,
                        mom.pz,
                        mom.e,
                        p.generated_mass,
                        flows,
                        theta,
                        phi,
                        vidx.get(pv.id, -1) if pv is not None and pv.id != 0 else -1,
                        vidx.get(evx.id, -1) if evx is not None and evx.id != 0 else -1,
                    ]
                )
            V = []
            for v in ev.vertices:
                pos = v.position
                w = []
                if "weights" in v.attributes:
                    val = v.attributes["weights"]
                    if isinstance(val, (list, tuple)):
                        w = [float(x) for x in val]
                    else:
                        w = [float(x) for x in str(val).replace(",", " ").strip("[] ").split()]
                V.append(
                    [
                        v.status,
                        pos.x,
                        pos.y,
                        pos.z,
                        pos.t,
                        bool(v.has_set_position()),
                        [pidx[q.id] for q in v.particles_in],
                        [pidx[q.id] for q in v.particles_out],
                        w,
                    ]
                )
            a = ev.attributes
            A = {
                "scale": _attr_float(a, "event_scale"),
                "alpha_qcd": _attr_float(a, "alphaQCD"),
                "alpha_qed": _attr_float(a, "alphaQED"),
                "process_id": _attr_float(a, "signal_process_id"),
                "mpi": _attr_float(a, "mpi"),
            }
            cs = ev.cross_section
            if cs is not None:
                xs, err = [], []
                i = 0
                while True:
                    try:
                        xs.append(cs.xsec(i))
                        err.append(cs.xsec_err(i))
                    except IndexError:
                        break
                    i += 1
                A["xs"], A["xs_err"] = xs, err
            pdf = ev.pdf_info
            if pdf is not None:
                A["pdf"] = [
                    pdf.parton_id1,
                    pdf.parton_id2,
                    pdf.x1,
                    pdf.x2,
                    pdf.scale,
                    pdf.xf1,
                    pdf.xf2,
                    pdf.pdf_id1,
                    pdf.pdf_id2,
                ]
            events.append(
                {
                    "n": ev.event_number,
                    "mu": "MEV" if "MEV" in str(ev.momentum_unit).upper() else "GEV",
                    "lu": "CM" if "CM" in str(ev.length_unit).upper() else "MM",
                    "w": list(ev.weights),
                    "P": P,
                    "V": V,
                    "A": A,
                }
            )
    return {"names": names, "events": events}


# LHE form: init {beams, energies, pdfg, pdfs, idwtup, procs}, weight_ids, and per event
#   info [NUP, IDPRUP, XWGTUP, SCALUP, AQEDUP, AQCDUP], particles [[13 columns]],
#   weights {id: value}, scales {name: value}, attrs {name: value}, comments [...].


def dump_pylhe(path: str, limit: int | None) -> dict:
    import warnings

    import pylhe

    # pylhe warns and stops silently at an XML error: make that a failure to read.
    warnings.simplefilter("error", RuntimeWarning)
    lhef = pylhe.LHEFile.fromfile(path)
    ii = lhef.init.initInfo
    init = {
        "beams": [ii.beamA, ii.beamB],
        "energies": [ii.energyA, ii.energyB],
        "pdfg": [ii.PDFgroupA, ii.PDFgroupB],
        "pdfs": [ii.PDFsetA, ii.PDFsetB],
        "idwtup": ii.weightingStrategy,
        "nproc": ii.numProcesses,
        "procs": [[p.xSection, p.error, p.unitWeight, p.procId] for p in lhef.init.procInfo],
    }
    weight_ids = lhef.header.initrwgt.list_weights_ids() if lhef.header else []
    events = []
    for ev in lhef.events:
        if limit is not None and len(events) >= limit:
            break
        ei = ev.eventinfo
        events.append(
            {
                "info": [ei.nparticles, ei.pid, ei.weight, ei.scale, ei.aqed, ei.aqcd],
                "particles": [
                    [
                        p.id,
                        p.status,
                        p.mother1,
                        p.mother2,
                        p.color1,
                        p.color2,
                        p.px,
                        p.py,
                        p.pz,
                        p.e,
                        p.m,
                        p.lifetime,
                        p.spin,
                    ]
                    for p in ev.particles
                ],
                "weights": dict(ev.weights),
                "scales": dict(ev.scales),
                "attrs": dict(ev.attributes),
                "comments": list(ev.optional),
            }
        )
    return {"init": init, "weight_ids": weight_ids, "events": events}


def run_dump(mode: str, path: Path, limit: int | None, timeout: float, workdir: Path):
    """Run a consumer dump in a subprocess. Returns (data, None) or (None, reason)."""
    out = workdir / f"dump-{mode}-{abs(hash(str(path)))}.json"
    cmd = [sys.executable, str(Path(__file__).resolve()), "--dump", mode, str(path), str(out)]
    if limit is not None:
        cmd += ["-n", str(limit)]
    try:
        r = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        return None, f"timed out after {timeout:.0f} s"
    if r.returncode != 0:
        if r.returncode < 0:
            return None, f"crashed (signal {-r.returncode})"
        last = (r.stderr.strip().splitlines() or ["?"])[-1]
        return None, f"raised: {last[:200]}"
    with open(out) as f:
        data = json.load(f)
    out.unlink()
    return data, None


# ---------------------------------------------------------------------------
# Our side: quirk-convert and its JSON Lines dump
# ---------------------------------------------------------------------------

EXT = {"hepmc2": "hepmc2", "hepmc3": "hepmc3", "lhe": "lhe", "jsonl": "jsonl"}


def convert(bindir: Path, src: Path, dst: Path, fmt: str, limit: int | None, timeout: float):
    cmd = [str(bindir / "quirk-convert"), str(src), str(dst), "--to", fmt, "--quiet"]
    if limit is not None:
        cmd += ["-n", str(limit)]
    try:
        r = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        return False, f"quirk-convert timed out after {timeout:.0f} s"
    if r.returncode != 0:
        msg = " ".join(r.stderr.split())
        return False, f"quirk-convert exit {r.returncode}: {msg[:300]}"
    if not dst.exists():
        return False, "quirk-convert succeeded but wrote no output"
    return True, ""


def load_jsonl(path: Path) -> tuple[dict, list[dict]]:
    run: dict = {}
    events = []
    with open(path) as f:
        for i, line in enumerate(f):
            obj = json.loads(line)
            if i == 0:
                if "run" not in obj:
                    raise ValueError("first JSON line has no 'run'")
                run = obj["run"]
            else:
                events.append(obj["event"])
    return run, events


def _num(x):
    """JSON null (our non-finite numbers) back to NaN."""
    return math.nan if x is None else x


def _vid(x):
    if x is None:
        return -1
    if isinstance(x, dict):  # tolerate a struct serialisation
        return int(next(iter(x.values())))
    return int(x)


def ours_hepmc_form(run: dict, events: list[dict]) -> dict:
    """Our JSON Lines in the HepMC form dump_pyhepmc produces."""
    out = []
    for ev in events:
        P = []
        for p in ev["particles"]:
            m = p["momentum"]
            P.append(
                [
                    p["pdg_id"],
                    p["status"],
                    _num(m["px"]),
                    _num(m["py"]),
                    _num(m["pz"]),
                    _num(m["e"]),
                    _num(p["mass"]),
                    [[int(f[0]), int(f[1])] for f in p.get("flows", [])],
                    _num(p.get("theta", 0.0)),
                    _num(p.get("phi", 0.0)),
                    _vid(p.get("production_vertex")),
                    _vid(p.get("end_vertex")),
                ]
            )
        V = []
        for v in ev["vertices"]:
            pos = v.get("position") or {}
            xyzt = [_num(pos.get(k, 0.0)) for k in ("px", "py", "pz", "e")]
            V.append(
                [
                    v.get("status", 0),
                    *xyzt,
                    any(c != 0.0 for c in xyzt),
                    [int(i) for i in v.get("incoming", [])],
                    [int(i) for i in v.get("outgoing", [])],
                    [_num(w) for w in v.get("weights", [])],
                ]
            )
        A = {
            "scale": ev.get("scale"),
            "alpha_qcd": ev.get("alpha_qcd"),
            "alpha_qed": ev.get("alpha_qed"),
            "process_id": ev.get("process_id"),
            "mpi": ev.get("mpi"),
        }
        cs = ev.get("cross_section")
        if cs:
            A["xs"], A["xs_err"] = cs.get("value", []), cs.get("error", [])
        pdf = ev.get("pdf")
        if pdf:
            ids = pdf.get("pdf_id") or [0, 0]
            A["pdf"] = [
                *pdf["parton_id"],
                *pdf["x"],
                pdf["scale"],
                *pdf["xf"],
                *ids,
            ]
        out.append(
            {
                "n": ev.get("number", 0),
                "mu": "MEV" if str(ev.get("momentum_unit", "GeV")).lower() == "mev" else "GEV",
                "lu": "CM" if str(ev.get("length_unit", "Mm")).lower() == "cm" else "MM",
                # our HepMC writers print an absent weight (NaN, null in JSONL) as 0
                "w": [0.0 if w is None else w for w in ev.get("weights", [])],
                "P": P,
                "V": V,
                "A": A,
            }
        )
    return {"names": list(run.get("weight_names", [])), "events": out}


# LHE view of our model. The LHE reader maps ISTUP to a HepMC-like status (src/io/lhe/reader.rs:
# 1 -> 1, -1 -> 21, 2 -> 22, -9 -> 4, others kept); this is the inverse, to compare with pylhe.
LHE_STATUS_FROM_MODEL: dict[int, int] = {1: 1, 21: -1, 22: 2, 4: -9}


def pylhe_visible_comments(lhe: dict) -> list[str]:
    """The '#' lines pylhe reports: those in the event's text before its first sub-element."""
    leading = [t.strip() for t in lhe.get("leading", [])]
    trailer = lhe.get("trailer", [])
    layout = lhe.get("weight_layout") or {}
    stop = len(trailer)
    if layout.get("has_rwgt"):
        stop = min(stop, int(layout.get("rwgt_at", stop)))
    if layout.get("has_weights_tag"):
        stop = min(stop, int(layout.get("weights_at", stop)))
    for k, t in enumerate(trailer[:stop]):
        if t.strip().startswith("<"):
            stop = k
            break
    shown = [t for t in leading if t.startswith("#")]
    shown += [t.strip() for t in trailer[:stop] if t.strip().startswith("#")]
    return shown


def ours_lhe_form(run: dict, events: list[dict]) -> dict:
    """Our JSON Lines in the LHE form dump_pylhe produces (the synthesised beams dropped)."""
    beams = run.get("beams") or []
    procs = run.get("processes") or []
    init = {
        "beams": [b.get("pdg_id") for b in beams],
        "energies": [b.get("energy") for b in beams],
        "pdfg": [b.get("pdf_group") for b in beams],
        "pdfs": [b.get("pdf_set") for b in beams],
        "idwtup": run.get("weighting_strategy"),
        "nproc": len(procs),
        "procs": [[p["cross_section"], p["error"], p["max_weight"], p["id"]] for p in procs],
    }
    names = list(run.get("weight_names", []))
    out = []
    for ev in events:
        parts = ev["particles"]
        lhe = ev.get("lhe") or {}
        beam_ids = set()
        if lhe.get("synthesized_beams", True):
            beam_ids = {int(b) for b in (ev.get("beams") or []) if b is not None}
        keep = [i for i in range(len(parts)) if i not in beam_ids]
        pos = {i: k + 1 for k, i in enumerate(keep)}  # model index -> LHE line (1-based)
        raw_mothers = lhe.get("mothers") or []
        single_zero = bool(lhe.get("single_mother_zero"))
        rows = []
        for k, i in enumerate(keep):
            p = parts[i]
            m = p["momentum"]
            if len(raw_mothers) == len(keep):
                m1, m2 = raw_mothers[k]
            else:
                mothers = []
                pv = p.get("production_vertex")
                if pv is not None:
                    mothers = sorted(pos[j] for j in ev["vertices"][_vid(pv)]["incoming"] if j in pos)
                if not mothers:
                    m1, m2 = 0, 0
                elif len(mothers) == 1:
                    m1, m2 = mothers[0], 0 if single_zero else mothers[0]
                else:
                    m1, m2 = mothers[0], mothers[-1]
            col = {int(f[0]): int(f[1]) for f in p.get("flows", [])}
            st = p["status"]
            rows.append(
                [
                    p["pdg_id"],
                    LHE_STATUS_FROM_MODEL.get(st, st),
                    m1,
                    m2,
                    col.get(1, 0),
                    col.get(2, 0),
                    _num(m["px"]),
                    _num(m["py"]),
                    _num(m["pz"]),
                    _num(m["e"]),
                    _num(p["mass"]),
                    _num(p.get("lifetime")),
                    _num(p.get("spin")),
                ]
            )
        w = [_num(x) for x in ev.get("weights", [])]
        out.append(
            {
                "info": [
                    len(rows),
                    ev.get("process_id"),
                    w[0] if w else None,
                    ev.get("scale"),
                    ev.get("alpha_qed"),
                    ev.get("alpha_qcd"),
                ],
                "particles": rows,
                "weights_list": w,
                "scales": {k: v for k, v in lhe.get("scales", [])},
                "attrs_raw": lhe.get("tag_attributes", ""),
                "comments": pylhe_visible_comments(lhe),
            }
        )
    return {"init": init, "names": names, "events": out}


# ---------------------------------------------------------------------------
# Comparison
# ---------------------------------------------------------------------------


def close(a, b, scale=0.0, rel=REL_TOL) -> bool:
    if a is None or b is None:
        return a is None and b is None
    a, b = float(a), float(b)
    if math.isnan(a) or math.isnan(b):
        return math.isnan(a) and math.isnan(b)
    if a == b:
        return True
    return abs(a - b) <= rel * max(abs(a), abs(b), abs(scale))


def _round(x: float) -> float:
    return float(f"{x:.9e}") if math.isfinite(x) else 0.0


class Diffs:
    def __init__(self):
        self.items: list[str] = []
        self.count = 0

    def add(self, msg: str):
        self.count += 1
        if len(self.items) < MAX_DIFFS:
            self.items.append(msg)

    def __bool__(self):
        return self.count > 0

    def text(self) -> str:
        more = f" (+{self.count - len(self.items)} more)" if self.count > len(self.items) else ""
        return "; ".join(self.items) + more


def canonical_order(ev: dict) -> list[int]:
    """Particle indices in an order that depends only on content and topology labels."""
    P = ev["P"]
    V = ev["V"]

    def label(i):
        return (P[i][0], P[i][1])

    sig = []
    for i, p in enumerate(P):
        parents = sorted(label(j) for j in V[p[10]][6]) if 0 <= p[10] < len(V) else []
        children = sorted(label(j) for j in V[p[11]][7]) if 0 <= p[11] < len(V) else []
        sig.append((tuple(parents), tuple(children)))
    return sorted(
        range(len(P)),
        key=lambda i: (
            P[i][0],
            P[i][1],
            _round(P[i][2]),
            _round(P[i][3]),
            _round(P[i][4]),
            _round(P[i][5]),
            P[i][2],
            P[i][3],
            P[i][4],
            P[i][5],
            sig[i],
        ),
    )


def flows_equal(ours: list, theirs: list) -> bool:
    """Flows as [index, value]; a consumer that drops the indices (index None) is compared by
    the values in order, otherwise by the sorted pairs."""
    if any(f[0] is None for f in theirs):
        return [f[1] for f in ours] == [f[1] for f in theirs]
    return sorted(map(tuple, ours)) == sorted(map(tuple, theirs))


def compare_hepmc(ref: dict, got: dict, d: Diffs, attrs: bool = False, hepmc3: bool = False, first: int | None = None):
    """Compare two HepMC-form dumps; ref is ours, got the consumer's. hepmc3: the file was
    Asciiv3, whose weight names cannot hold whitespace (our writer maps it to '_').
    first: compare only the first N events."""
    if first is not None:
        ref = {"names": ref["names"], "events": ref["events"][:first]}
        got = {"names": got["names"], "events": got["events"][:first]}
    if not attrs:
        rn, gn = ref["names"], got["names"]
        if hepmc3:
            rn = [re.sub(r"\s", "_", n) for n in rn]
        default = [str(i) for i in range(len(gn))]
        if rn != gn and not (not rn and gn == default[: len(gn)]):
            d.add(f"weight names: ours {rn[:5]} consumer {gn[:5]}")
    re_, ge = ref["events"], got["events"]
    if len(re_) != len(ge):
        d.add(f"event count: ours {len(re_)} consumer {len(ge)}")
    for k, (a, b) in enumerate(zip(re_, ge)):
        where = f"event {k + 1}"
        if attrs:
            compare_event_attrs(a, b, d, where)
        else:
            compare_event_hepmc(a, b, d, where, hepmc3)
        if d.count >= 4 * MAX_DIFFS:
            break


def compare_event_attrs(a: dict, b: dict, d: Diffs, where: str):
    for key in ("scale", "alpha_qcd", "alpha_qed", "process_id", "mpi"):
        x, y = a["A"].get(key), b["A"].get(key)
        # HepMC2 has no "unset": -1 (or 0 for the process id) on one side equals absent on the other.
        if x is None and y in (None, -1.0, 0.0) or y is None and x in (-1.0,):
            continue
        if not close(x, y):
            d.add(f"{where}: {key} ours {x} consumer {y}")
    for key in ("xs", "xs_err"):
        x, y = a["A"].get(key), b["A"].get(key)
        if x is None and y is None:
            continue
        # HepMC3 sizes the cross-section list to the number of weights, padding with zeros
        # (HepMC2 input) or copies of the first value: compare the values we wrote.
        if x is None or y is None or len(y) < len(x) or not all(close(u, v) for u, v in zip(x, y)):
            d.add(f"{where}: cross section {key} ours {x} consumer {y}")
    x, y = a["A"].get("pdf"), b["A"].get("pdf")
    if (x is None) != (y is None) or x is not None and not all(close(u, v) for u, v in zip(x, y)):
        d.add(f"{where}: pdf ours {x} consumer {y}")
    if a["mu"] != b["mu"] or a["lu"] != b["lu"]:
        d.add(f"{where}: units ours {a['mu']} {a['lu']} consumer {b['mu']} {b['lu']}")


def compare_event_hepmc(a: dict, b: dict, d: Diffs, where: str, hepmc3: bool = False):
    if a["n"] != b["n"]:
        d.add(f"{where}: event number ours {a['n']} consumer {b['n']}")
    if len(a["w"]) != len(b["w"]) or not all(close(x, y) for x, y in zip(a["w"], b["w"])):
        d.add(f"{where}: weights ours {a['w'][:4]} consumer {b['w'][:4]}")
    if a["mu"] != b["mu"] or a["lu"] != b["lu"]:
        d.add(f"{where}: units ours {a['mu']} {a['lu']} consumer {b['mu']} {b['lu']}")
    PA, PB = a["P"], b["P"]
    oa, ob = canonical_order(a), canonical_order(b)
    if len(oa) != len(ob):
        d.add(f"{where}: {len(PA)} particles ours, {len(PB)} consumer")
        return
    sigma = {}  # our index -> consumer index
    bad = 0
    for i, j in zip(oa, ob):
        p, q = PA[i], PB[j]
        sigma[i] = j
        if (p[0], p[1]) != (q[0], q[1]):
            d.add(f"{where}: particle {i + 1} (pdg {p[0]} status {p[1]}) pairs with consumer pdg {q[0]} status {q[1]}")
            bad += 1
        else:
            e = max(abs(x) for x in p[2:6] if math.isfinite(x)) if any(math.isfinite(x) for x in p[2:6]) else 0.0
            for name, k in (("px", 2), ("py", 3), ("pz", 4), ("e", 5)):
                if not close(p[k], q[k], e):
                    d.add(f"{where}: particle {i + 1} (pdg {p[0]}) {name} ours {p[k]!r} consumer {q[k]!r}")
                    bad += 1
            if not close(p[6], q[6], e):
                d.add(f"{where}: particle {i + 1} (pdg {p[0]}) mass ours {p[6]!r} consumer {q[6]!r}")
            if not flows_equal(p[7], q[7]):
                d.add(f"{where}: particle {i + 1} (pdg {p[0]}) flows ours {p[7]} consumer {q[7]}")
            if not close(p[8], q[8]) or not close(p[9], q[9]):
                d.add(f"{where}: particle {i + 1} (pdg {p[0]}) theta/phi ours {p[8]},{p[9]} consumer {q[8]},{q[9]}")
        if bad > MAX_DIFFS:
            return
    # Vertex structure through the matching: each vertex as (incoming set, outgoing set).
    VA, VB = a["V"], b["V"]
    inv = {j: i for i, j in sigma.items()}

    def key_a(v):
        return (frozenset(v[6]), frozenset(v[7]))

    def key_b(v):
        return (
            frozenset(inv.get(x, -1 - x) for x in v[6]),
            frozenset(inv.get(x, -1 - x) for x in v[7]),
        )

    ka = {}
    for v in VA:
        # our HepMC3 writer dissolves vertices without incoming particles
        # (HepMC3's reader refuses `V id status []`): their particles have no parent
        if hepmc3 and not v[6]:
            continue
        if v[6] or v[7]:
            ka.setdefault(key_a(v), []).append(v)
    kb = {}
    for v in VB:
        if v[6] or v[7]:
            kb.setdefault(key_b(v), []).append(v)
    missing = [k for k in ka if k not in kb]
    extra = [k for k in kb if k not in ka]
    for k in missing[:3]:
        d.add(f"{where}: our vertex in={sorted(i + 1 for i in k[0])} out={sorted(i + 1 for i in k[1])} not found in consumer's")
    for k in extra[:3]:
        d.add(f"{where}: consumer vertex in={sorted(i + 1 for i in k[0])} out={sorted(i + 1 for i in k[1])} not in ours")
    if missing or extra:
        return
    for k, vs in ka.items():
        ws = kb[k]
        if len(vs) != len(ws):
            d.add(f"{where}: {len(vs)} vertices ours, {len(ws)} consumer with particles {sorted(k[0])}->{sorted(k[1])}")
            continue
        for v, w in zip(vs, ws):
            if v[0] != w[0]:
                d.add(f"{where}: vertex in={sorted(i + 1 for i in k[0])} status ours {v[0]} consumer {w[0]}")
            # HepMC3 reports an unset position as the ancestors' position: compare set ones only.
            if w[5] or v[5]:
                scale = max(abs(x) for x in v[1:5] + w[1:5])
                if not all(close(x, y, scale) for x, y in zip(v[1:5], w[1:5])):
                    d.add(f"{where}: vertex in={sorted(i + 1 for i in k[0])} position ours {v[1:5]} consumer {w[1:5]}")
            if len(v[8]) != len(w[8]) or not all(close(x, y) for x, y in zip(v[8], w[8])):
                # HepMC3 prints vertex weights with %f-like precision: compare to 1e-6.
                if not (len(v[8]) == len(w[8]) and all(close(x, y, rel=1e-6) for x, y in zip(v[8], w[8]))):
                    d.add(f"{where}: vertex in={sorted(i + 1 for i in k[0])} weights ours {v[8]} consumer {w[8]}")


def compare_lhe(ref: dict, got: dict, d: Diffs):
    """ref: ours (ours_lhe_form), got: pylhe (dump_pylhe)."""
    ri, gi = ref["init"], got["init"]
    for key in ("beams", "pdfg", "pdfs", "idwtup", "nproc"):
        if ri[key] != gi[key]:
            d.add(f"init {key}: ours {ri[key]} pylhe {gi[key]}")
    if len(ri["energies"]) != 2 or not all(close(x, y) for x, y in zip(ri["energies"], gi["energies"])):
        d.add(f"init energies: ours {ri['energies']} pylhe {gi['energies']}")
    if len(ri["procs"]) != len(gi["procs"]):
        d.add(f"init processes: ours {len(ri['procs'])} pylhe {len(gi['procs'])}")
    for k, (p, q) in enumerate(zip(ri["procs"], gi["procs"])):
        if not all(close(x, y) for x, y in zip(p, q)):
            d.add(f"init process {k + 1}: ours {p} pylhe {q}")
    names = ref["names"]
    re_, ge = ref["events"], got["events"]
    if len(re_) != len(ge):
        d.add(f"event count: ours {len(re_)} pylhe {len(ge)}")
    for k, (a, b) in enumerate(zip(re_, ge)):
        where = f"event {k + 1}"
        ia, ib = a["info"], b["info"]
        if ia[0] != ib[0] or ia[1] != ib[1]:
            d.add(f"{where}: NUP/IDPRUP ours {ia[:2]} pylhe {ib[:2]}")
        for name, x, y in zip(("XWGTUP", "SCALUP", "AQEDUP", "AQCDUP"), ia[2:], ib[2:]):
            if not close(x, y):
                d.add(f"{where}: {name} ours {x} pylhe {y}")
        if len(a["particles"]) != len(b["particles"]):
            d.add(f"{where}: {len(a['particles'])} particles ours, {len(b['particles'])} pylhe")
        else:
            cols = ("IDUP", "ISTUP", "MOTHUP1", "MOTHUP2", "ICOLUP1", "ICOLUP2", "PX", "PY", "PZ", "E", "M", "VTIMUP", "SPINUP")
            for n, (p, q) in enumerate(zip(a["particles"], b["particles"])):
                e = max(abs(x) for x in p[6:10])
                for c in range(13):
                    ok = p[c] == q[c] if c < 6 else close(p[c], q[c], e if c < 11 else 0.0)
                    if c >= 11 and not ok and math.isnan(p[c]) and q[c] == 0.0:
                        ok = True  # absent column read as 0 by pylhe
                    if not ok:
                        d.add(f"{where}: particle {n + 1} {cols[c]} ours {p[c]!r} pylhe {q[c]!r}")
        # Named weights: pylhe gives {id: value}; ours a list named by the run's weight names.
        ours_w = dict(zip(names, a["weights_list"]))
        for wid, val in b["weights"].items():
            if wid not in ours_w:
                d.add(f"{where}: pylhe weight '{wid}' not among our weight names")
            elif not close(ours_w[wid], val):
                d.add(f"{where}: weight '{wid}' ours {ours_w[wid]} pylhe {val}")
        for sk, sv in b["scales"].items():
            if sk not in a["scales"] or not close(a["scales"][sk], sv):
                d.add(f"{where}: scale {sk} ours {a['scales'].get(sk)} pylhe {sv}")
        if a["comments"] != b["comments"]:
            d.add(f"{where}: '#' lines ours {a['comments'][:2]} pylhe {b['comments'][:2]}")
        if d.count >= 4 * MAX_DIFFS:
            break


# ---------------------------------------------------------------------------
# Driver
# ---------------------------------------------------------------------------


class Report:
    def __init__(self, verbose: bool):
        self.passed = self.failed = self.skipped = 0
        self.verbose = verbose

    def line(self, result: str, name: str, check: str, detail: str = ""):
        if result == "PASS":
            self.passed += 1
        elif result == "FAIL":
            self.failed += 1
        else:
            self.skipped += 1
        text = f"{result}  {name}  {check}"
        if detail:
            text += f"  -- {detail}"
        print(text, flush=True)


def check_file(name: str, path: Path, bindir: Path | None, tmp: Path, rep: Report, timeout: float):
    fmt = sniff(path)
    if fmt is None:
        rep.line("SKIP", name, "all", "not a standalone event file (an LHE event list read through another file's <eventfiles>)")
        return
    limit = None
    if path.name in MALFORMED:
        limit = MALFORMED[path.name]
        if limit is None:
            limit = complete_hepmc_events(path)

    consumer = "pylhe" if fmt == "lhe" else "pyhepmc"
    dump_mode = {"lhe": "pylhe", "hepmc2": "pyhepmc2", "hepmc3": "pyhepmc3"}[fmt]

    # (3, consumer side) the consumer on the original input, or on its twin.
    lim = CONSUMER_LIMITS.get((path.name, consumer))
    first = lim[1] if lim and lim[0] == "first" else None
    source = path.with_name(lim[1]) if lim and lim[0] == "twin" else path
    orig, orig_err = run_dump(dump_mode, source, limit, timeout, tmp)

    if bindir is None:
        if orig_err:
            rep.line("SKIP", name, f"{consumer} reads original", f"consumer cannot read: {orig_err}")
        else:
            n = len(orig["events"])
            rep.line("SKIP", name, f"{consumer} reads original", f"{consumer} read {n} events; quirk-convert not built, nothing to compare")
        return

    work = tmp / re.sub(r"[^A-Za-z0-9_.-]", "_", name)
    work.mkdir(parents=True, exist_ok=True)

    if path.name in MALFORMED:
        ok, msg = convert(bindir, path, work / "whole.jsonl", "jsonl", None, timeout)
        if ok:
            rep.line("FAIL", name, "rejects malformed input", "quirk-convert accepted a malformed file")
        elif "line" in msg:
            at = msg.find(str(path))
            rep.line("PASS", name, "rejects malformed input", msg[at:][:200] if at >= 0 else msg[-200:])
        else:
            rep.line("FAIL", name, "rejects malformed input", f"error does not name a line: {msg[:200]}")

    outputs = {}
    for f in ("jsonl", "hepmc2", "hepmc3", "lhe"):
        dst = work / f"out.{EXT[f]}"
        ok, msg = convert(bindir, path, dst, f, limit, timeout)
        rep.line("PASS" if ok else "FAIL", name, f"quirk-convert --to {f}", "" if ok else msg)
        if ok:
            outputs[f] = dst

    ours_run = ours_events = None
    if "jsonl" in outputs:
        try:
            ours_run, ours_events = load_jsonl(outputs["jsonl"])
        except (ValueError, KeyError, json.JSONDecodeError) as e:
            rep.line("FAIL", name, "jsonl parses", str(e)[:200])
    if ours_events is None:
        for check in ("pyhepmc reads hepmc2 output", "pyhepmc reads hepmc3 output", "pylhe reads lhe output", f"reader agrees with {consumer}"):
            rep.line("SKIP", name, check, "no JSON Lines dump of ours to compare with")
        return
    ours_h = ours_hepmc_form(ours_run, ours_events)
    from_lhe = fmt == "lhe"
    if not orig_err and not orig["events"] and ours_events:
        # e.g. pyhepmc on tab-separated HepMC2: no error, no event
        orig_err = f"{consumer} read no event at all and no error (we read {len(ours_events)})"

    # (1) pyhepmc on our HepMC2 / HepMC3 output against our JSONL of the input.
    for f in ("hepmc2", "hepmc3"):
        check = f"pyhepmc reads {f} output"
        if f not in outputs:
            rep.line("SKIP", name, check, "no output")
            continue
        if lim and lim[0] == "skip" and consumer == "pyhepmc":
            rep.line("SKIP", name, check, f"consumer reads this content wrongly: {lim[-1]}")
            continue
        got, err = run_dump("pyhepmc2" if f == "hepmc2" else "pyhepmc3", outputs[f], None, timeout, tmp)
        if err:
            known = fmt != "lhe" and orig_err is not None
            rep.line("SKIP" if known else "FAIL", name, check, f"consumer cannot read our output: {err}" + (" (it cannot read the original either)" if known else ""))
            continue
        d = Diffs()
        compare_hepmc(ours_h, got, d, hepmc3=f == "hepmc3")
        rep.line("FAIL" if d else "PASS", name, check, d.text() if d else f"{len(got['events'])} events")
        d = Diffs()
        compare_hepmc(ours_h, got, d, attrs=True)
        rep.line("FAIL" if d else "PASS", name, f"pyhepmc {f} event attributes", d.text() if d else "")

    # (2) pylhe on our LHE output.
    check = "pylhe reads lhe output"
    if "lhe" not in outputs:
        rep.line("SKIP", name, check, "no output")
    else:
        if from_lhe:
            ref_run, ref_events = ours_run, ours_events
        else:
            # HepMC to LHE keeps a subset: compare with our reading of our LHE output.
            back = work / "lhe_back.jsonl"
            ok, msg = convert(bindir, outputs["lhe"], back, "jsonl", None, timeout)
            ref_run = ref_events = None
            if ok:
                ref_run, ref_events = load_jsonl(back)
                if len(ref_events) != len(ours_events):
                    rep.line("FAIL", name, "lhe output keeps every event", f"{len(ours_events)} events in, {len(ref_events)} in our LHE output")
            else:
                rep.line("FAIL", name, check, f"cannot read our own LHE output back: {msg}")
        if ref_events is not None:
            got, err = run_dump("pylhe", outputs["lhe"], None, timeout, tmp)
            if err:
                # our LHE output keeps the header verbatim: what pylhe cannot read in the
                # original (non-XML text) it cannot read in ours either
                known = from_lhe and orig_err is not None
                rep.line("SKIP" if known else "FAIL", name, check, f"consumer cannot read our output: {err}" + (" (it cannot read the original either)" if known else ""))
            else:
                d = Diffs()
                compare_lhe(ours_lhe_form(ref_run, ref_events), got, d)
                rep.line("FAIL" if d else "PASS", name, check, d.text() if d else f"{len(got['events'])} events")

    # (3) our reader against the consumer on the original.
    check = f"reader agrees with {consumer}"
    note = f" ({lim[-1]}: {'compared with ' + lim[1] if lim[0] == 'twin' else 'first ' + str(lim[1]) + ' event(s) compared'})" if lim and lim[0] != "skip" else ""
    if lim and lim[0] == "skip":
        rep.line("SKIP", name, check, f"consumer reads this content wrongly: {lim[-1]}")
    elif orig_err:
        known = KNOWN_CONSUMER_FAILURES.get((path.name, consumer))
        rep.line("SKIP", name, check, f"consumer cannot read: {orig_err}" + (f"; {known}" if known else ""))
    else:
        d = Diffs()
        if from_lhe:
            compare_lhe(ours_lhe_form(ours_run, ours_events), orig, d)
        else:
            compare_hepmc(ours_h, orig, d, hepmc3=fmt == "hepmc3", first=first)
            compare_hepmc(ours_h, orig, d, attrs=True, first=first)
        n = len(orig["events"]) if first is None else min(first, len(orig["events"]))
        rep.line("FAIL" if d else "PASS", name, check, d.text() if d else f"{n} events{note}")


def check_grown_names(bindir: Path, tmp: Path, rep: Report, timeout: float):
    """Weight names first met in the middle of an input (an LHE weight id from event 13 on):
    pyhepmc must read, for every event of our HepMC2 and HepMC3 output, the names and the
    weights we wrote (HepMC3 declares the grown names with a W line before that event)."""
    name = "generated/lhe_weight_id_from_event_13"
    try:
        import pyhepmc
    except ImportError:
        rep.line("SKIP", name, "all", "pyhepmc is not installed")
        return
    src = REPO / "fixtures" / "quirk_pairs_m1000.lhe"
    if not src.is_file():
        rep.line("SKIP", name, "all", "fixtures/quirk_pairs_m1000.lhe not found")
        return
    text = src.read_text()
    head, rest = text.split("<event>", 1)
    blocks = ("<event>" + rest).split("</event>\n")[:40]
    out = [head]
    for k, b in enumerate(blocks):
        if k + 1 >= 13:
            b += f'<rwgt>\n<wgt id="muR2"> {0.5 + k} </wgt>\n</rwgt>\n'
        out.append(b + "</event>\n")
    out.append("</LesHouchesEvents>\n")
    lhe = tmp / "grown_names.lhe"
    lhe.write_text("".join(out))
    for fmt in ("hepmc2", "hepmc3"):
        dst = tmp / f"grown_names.{fmt}"
        ok, why = convert(bindir, lhe, dst, fmt, None, timeout)
        if not ok:
            rep.line("FAIL", name, f"quirk-convert -> {fmt}", why)
            continue
        problems = []
        count = 0
        with pyhepmc.open(str(dst), "r", format=fmt) as reader:
            for k, ev in enumerate(reader):
                count += 1
                names = list(ev.run_info.weight_names) if ev.run_info is not None else []
                want = ["Weight", "muR2"] if k + 1 >= 13 else ["Weight"]
                if names != want or len(ev.weights) != len(want):
                    problems.append(f"event {k + 1}: names {names}, {len(ev.weights)} weights, expected {want}")
                elif k + 1 >= 13 and not close(ev.weights[1], 0.5 + k):
                    problems.append(f"event {k + 1}: muR2 = {ev.weights[1]}, expected {0.5 + k}")
        if count != 40:
            problems.append(f"pyhepmc read {count} events of 40")
        if problems:
            rep.line("FAIL", name, f"pyhepmc reads our {fmt}", "; ".join(problems[:MAX_DIFFS]))
        else:
            rep.line("PASS", name, f"pyhepmc reads our {fmt}: names per event")


def check_heavy_ion(bindir: Path, tmp: Path, rep: Report, timeout: float):
    """A HepMC2 H line: pyhepmc must read the same heavy-ion values from our HepMC3
    (GenHeavyIon) and from the HepMC2 we convert that back to."""
    name = "generated/hepmc2_heavy_ion"
    try:
        import pyhepmc
    except ImportError:
        rep.line("SKIP", name, "all", "pyhepmc is not installed")
        return
    h = "78 62 51 89 3 4 5 6 7 9.670873e+00 1.250000e-01 3.000000e-01 7.000000e+01"
    src = tmp / "heavy_ion.hepmc2"
    src.write_text(
        "HepMC::Version 2.06.09\nHepMC::IO_GenEvent-START_EVENT_LISTING\n"
        "E 1 -1 -1 -1 -1 0 -1 1 10001 10002 0 1 1.0\nU GEV MM\n"
        f"H {h}\nV -1 0 0 0 0 0 2 1 0\n"
        "P 10001 2212 0 0 7000 7000 0.938 4 0 0 -1 0\nP 10002 2212 0 0 -7000 7000 0.938 4 0 0 -1 0\n"
        "P 10003 25 0 0 0 125 125 1 0 0 0 0\nHepMC::IO_GenEvent-END_EVENT_LISTING\n")
    # (pyhepmc has no spectator counts or eccentricity, fields 5, 6 and 12 of the H line)
    fields = ["Ncoll_hard", "Npart_proj", "Npart_targ", "Ncoll", "N_Nwounded_collisions",
              "Nwounded_N_collisions", "Nwounded_Nwounded_collisions", "impact_parameter",
              "event_plane_angle", "sigma_inel_NN"]
    want = [float(h.split()[i]) for i in (0, 1, 2, 3, 6, 7, 8, 9, 10, 12)]
    mid = tmp / "heavy_ion.hepmc3"
    back = tmp / "heavy_ion_back.hepmc2"
    for dst, fmt, frm in ((mid, "hepmc3", src), (back, "hepmc2", mid)):
        ok, why = convert(bindir, frm, dst, fmt, None, timeout)
        if not ok:
            rep.line("FAIL", name, f"quirk-convert -> {fmt}", why)
            return
        with pyhepmc.open(str(dst), "r", format=fmt) as reader:
            hi = reader.read().heavy_ion
        got = None if hi is None else [float(getattr(hi, f)) for f in fields]
        if got is None or not all(close(a, b) for a, b in zip(got, want)):
            rep.line("FAIL", name, f"pyhepmc reads our {fmt}", f"heavy_ion {got}, expected {want}")
        else:
            rep.line("PASS", name, f"pyhepmc reads our {fmt}: heavy-ion values")


def check_lhe_pdf(bindir: Path, tmp: Path, rep: Report, timeout: float):
    """Pythia 8's LHE `#pdf id1 id2 x1 x2 Q xf1 xf2` lines: pyhepmc must read those numbers as
    the pdf_info of our HepMC2 and HepMC3 output, with the init's PDFSUP as pdf ids, and the LHE
    we write from that HepMC must carry the same `#pdf` numbers again."""
    name = "generated/lhe_pythia_pdf_lines"
    try:
        import pyhepmc
    except ImportError:
        rep.line("SKIP", name, "all", "pyhepmc is not installed")
        return
    src = REPO / "fixtures" / "quirk_pairs_m1000.lhe"
    if not src.is_file():
        rep.line("SKIP", name, "all", "fixtures/quirk_pairs_m1000.lhe not found")
        return
    head, rest = src.read_text().split("<event>", 1)
    init = re.search(r"<init>\s*\n(.*)\n", head)
    beam = init.group(1).split()
    beam[6:8] = ["247000", "21100"]  # PDFSUP of each beam
    head = head.replace(init.group(1), " " + " ".join(beam), 1)
    blocks = ("<event>" + rest).split("</event>\n")[:20]
    want = []
    out = [head]
    for k, b in enumerate(blocks):
        pdf = [21, 2 - k % 3, 0.01 * (k + 1), 0.3 / (k + 1), 91.1876 + k, 1.5 + k, 0.25 * k]
        want.append(pdf + [247000, 21100])
        out.append(b + "#pdf " + "  ".join(f"{v:.6e}" if isinstance(v, float) else str(v) for v in pdf) + "\n</event>\n")
    out.append("</LesHouchesEvents>\n")
    lhe = tmp / "pythia_pdf.lhe"
    lhe.write_text("".join(out))
    want = [[float(f"{v:.6e}") if isinstance(v, float) else v for v in w] for w in want]
    for fmt in ("hepmc2", "hepmc3"):
        dst = tmp / f"pythia_pdf.{fmt}"
        ok, why = convert(bindir, lhe, dst, fmt, None, timeout)
        if not ok:
            rep.line("FAIL", name, f"quirk-convert -> {fmt}", why)
            continue
        problems = []
        with pyhepmc.open(str(dst), "r", format=fmt) as reader:
            got = []
            for ev in reader:
                p = ev.pdf_info
                got.append(None if p is None else [p.parton_id1, p.parton_id2, p.x1, p.x2, p.scale, p.xf1, p.xf2, p.pdf_id1, p.pdf_id2])
        if len(got) != len(want):
            problems.append(f"pyhepmc read {len(got)} events of {len(want)}")
        for k, (g, w) in enumerate(zip(got, want)):
            if g is None or not all(close(a, b) for a, b in zip(g, w)):
                problems.append(f"event {k + 1}: pdf_info {g}, expected {w}")
        back = tmp / f"pythia_pdf_back_{fmt}.lhe"
        ok, why = convert(bindir, dst, back, "lhe", None, timeout)
        if not ok:
            problems.append(f"-> lhe: {why}")
        else:
            lines = [l.split()[1:] for l in back.read_text().splitlines() if l.startswith("#pdf")]
            again = [[int(x) for x in l[:2]] + [float(x) for x in l[2:]] for l in lines]
            if len(again) != len(want) or not all(close(a, b) for g, w in zip(again, want) for a, b in zip(g, w[:7])):
                problems.append(f"LHE written from it: #pdf lines {again[:2]}.., expected {[w[:7] for w in want[:2]]}..")
            if " 247000 21100 " not in back.read_text():
                problems.append("LHE written from it: PDFSUP is not 247000 21100")
        if problems:
            rep.line("FAIL", name, f"pyhepmc reads our {fmt}", "; ".join(problems[:MAX_DIFFS]))
        else:
            rep.line("PASS", name, f"pyhepmc reads our {fmt}: pdf_info of the #pdf lines, and back to LHE")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--dump", nargs=3, metavar=("MODE", "FILE", "OUT"), help=argparse.SUPPRESS)
    ap.add_argument("-n", type=int, default=None, help=argparse.SUPPRESS)
    ap.add_argument("-k", default=None, help="only files whose name contains this")
    ap.add_argument("--timeout", type=float, default=float(os.environ.get("CROSSCHECK_TIMEOUT", 180)), help="seconds per consumer read or conversion (default 180)")
    ap.add_argument("--keep", type=Path, default=None, help="keep converted files in this directory")
    ap.add_argument("-v", "--verbose", action="store_true")
    args = ap.parse_args(argv)

    if args.dump:
        mode, file, out = args.dump
        if mode == "pylhe":
            data = dump_pylhe(file, args.n)
        else:
            data = dump_pyhepmc(file, "hepmc2" if mode == "pyhepmc2" else "hepmc3", args.n)
        with open(out, "w") as f:
            json.dump(data, f)
        return 0

    corpus = corpus_dir()
    if corpus is None:
        print("crosscheck: corpus not found (set QUIRK_CORPUS or put it at ../shared/corpus), skipping it")
    bindir = bin_dir()
    if bindir is None:
        print("crosscheck: quirk-convert not found (set QUIRK_BIN_DIR or cargo build --release); only the consumers' reads of the inputs are tried")
    rep = Report(args.verbose)
    start = time.time()
    tmp = Path(tempfile.mkdtemp(prefix="crosscheck-")) if args.keep is None else args.keep
    tmp.mkdir(parents=True, exist_ok=True)
    try:
        for name, path in inputs(corpus):
            if args.k and args.k not in name:
                continue
            check_file(name, path, bindir, tmp, rep, args.timeout)
        if bindir is not None and (not args.k or args.k in "generated/lhe_weight_id_from_event_13"):
            check_grown_names(bindir, tmp, rep, args.timeout)
        if bindir is not None and (not args.k or args.k in "generated/hepmc2_heavy_ion"):
            check_heavy_ion(bindir, tmp, rep, args.timeout)
        if bindir is not None and (not args.k or args.k in "generated/lhe_pythia_pdf_lines"):
            check_lhe_pdf(bindir, tmp, rep, args.timeout)
    finally:
        if args.keep is None:
            shutil.rmtree(tmp, ignore_errors=True)
    if args.verbose:
        print(f"crosscheck took {time.time() - start:.1f} s")
    print(f"crosscheck: {rep.passed} passed, {rep.failed} failed, {rep.skipped} skipped")
    return 1 if rep.failed else 0


if __name__ == "__main__":
    try:
        sys.exit(main())
    except BrokenPipeError:  # `crosscheck.py | head`: stop quietly
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        sys.exit(1)
