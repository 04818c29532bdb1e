//! Robustness of the readers: truncation sweeps over real files (plain and
//! gzip), and hostile inputs, each a test. The binaries' side (exit codes,
//! outputs, pipes, accounting) is in tests/cli.rs.
//!
//! # Behaviour on hostile input (what these tests pin down)
//!
//! - **Truncation.** A file cut anywhere reads every complete event before
//!   the cut, then fails with [`Error::Truncated`] or [`Error::Parse`] naming
//!   the file and line; or, when the cut falls between events, reads to the
//!   end without error (LHE also when only the `>` of `</event>` is missing,
//!   since every line of the event is there). No event returned differs from
//!   the whole file's event at its place. A reader may hold back the last
//!   complete event when the line after it is broken (a cut HepMC footer):
//!   it fails then, so nothing is lost silently. Two cuts cannot be seen, by
//!   the nature of the formats: a HepMC stream without footer and final
//!   newline whose last number is cut short (documented in the HepMC2
//!   module; the files swept here end in one-digit fields), and an object
//!   table cut exactly between two rows of its last event (tables have no
//!   counts; a last row without its newline is a truncation).
//! - **gzip.** A gzip stream cut anywhere (header, deflate data, CRC/size
//!   trailer, a later member's header) or damaged is an error, never a short
//!   read passed off as the whole file: flate2's decoder reports it and the
//!   readers turn it into a positioned [`Error::Parse`] ("read error: ..."),
//!   also when the damage is in the first bytes. A cut exactly between two
//!   complete members is a valid, shorter gzip file. Damaged deflate data may
//!   first decode into text the reader rejects as such.
//! - **Pipes.** Format detection reads until the format's marker shows (or
//!   4 KiB): an input whose first read is one line or one byte is recognised.
//! - **Counts larger than the data** (LHE NUP and NPRUP; HepMC2 E n_vtx,
//!   n_rnd, n_weights, N n_names, V n_out and n_weights, P n_flow; HepMC3 E
//!   counts): an error at the end of the data or at the next record, with no
//!   allocation sized by the count (the binary runs under `ulimit -v`).
//! - **Dangling and self references** (a HepMC2 end vertex that does not
//!   exist or is the production vertex, an orphan naming another vertex; a
//!   HepMC3 parent not defined yet, a vertex or incoming particle that does
//!   not exist, a particle its own parent, ids out of order; an LHE mother
//!   outside 1..NUP): an error naming the line. An LHE particle that is its
//!   own mother, or two that are each other's, are kept (the raw MOTHUP
//!   pairs are written back); HepMC2 cannot write the first, HepMC3 the
//!   second (an event error, exit 3). **Cycles** in HepMC3 are an error unless
//!   declared (`A 0 cycles 1`, as Sherpa writes); declared ones are read and
//!   written. A HepMC2 cycle is read (the format has no rule against it) and
//!   refused only by the HepMC3 writer. Chains of 100 000 generations are
//!   read and written in every format without recursion.
//! - **NaN and infinities** in momenta, masses and weights are passed
//!   through by the LHE, HepMC2 and HepMC3 readers and writers (`nan`, `inf`,
//!   `-inf`, as C's `strtod` and HepMC3 read them; `1e999` reads as inf): the
//!   formats allow any C double. Delphes-like text rejects a non-finite pt,
//!   eta, phi or mass with its line. quirk-merge refuses (exit 3, or a listed skip
//!   with `--skip-bad`) quirks whose momenta are not finite or not those of
//!   massive particles, and jets events whose scalar or decay products carry
//!   non-finite momenta.
//! - **Long lines** up to 64 MiB are read (header and comment lines,
//!   attribute values, 300 000 colour flows, megabytes of blanks) in linear
//!   time; a longer line is an error naming it; 280 000 glued Fortran numbers
//!   are an error, not a hang. Delphes-like rows are limited to 1 MiB.
//! - **Non-UTF-8 bytes**: in numeric fields an error naming the line and the
//!   field; in free text (LHE header and comments, HepMC weight names, tools,
//!   attributes) they are kept as text with each invalid sequence replaced
//!   by U+FFFD, the rest verbatim. Error messages escape control characters
//!   of the input they quote (no terminal escapes from a hostile file).
//! - **XML entities** in an LHE header (`<!DOCTYPE [<!ENTITY ..>]>`, the
//!   billion laughs, an external `SYSTEM` entity) are never expanded or
//!   resolved: preamble and header are kept verbatim, and attribute values
//!   such as `&lol9;` stay those six characters (only the five predefined
//!   entities are decoded).
//! - **An LHE header or init that never ends** (an unclosed `<!--` or
//!   CDATA section, a missing `</init>`): an error saying so, at the first
//!   `<event>` for the init block, at the end of the input or after 64 MiB
//!   for the header, instead of the whole file read into the header.
//! - **Empty file, directory, missing file**: [`Error::UnknownFormat`]
//!   ("the input is empty", exit 2) for an empty or blank file, [`Error::Io`]
//!   naming the path (exit 4) for a directory or a missing file.

mod common;

use common::{corpus_file, fixtures_dir, same_event};
use quirk_merge::io::delphes::{self, RecoEvent};
use quirk_merge::io::{Format, WriteOptions};
use quirk_merge::{io, Error, Event, RunInfo};
use std::io::Write;
use std::path::{Path, PathBuf};

// ---------------------------------------------------------------------------
// Reading helpers

/// What reading a whole input gave: the events before the first error, and the error.
struct Outcome {
    events: Vec<Event>,
    error: Option<Error>,
    /// The run information when the reader could be opened.
    run: Option<RunInfo>,
}

fn read_path(path: &Path) -> Outcome {
    let name = path.to_str().expect("utf-8 temp path");
    let mut events = Vec::new();
    let mut reader = match io::open_reader(name) {
        Ok(r) => r,
        Err(e) => {
            return Outcome {
                events,
                error: Some(e),
                run: None,
            }
        }
    };
    loop {
        let mut event = Event::new();
        let error = match reader.read_event(&mut event) {
            Ok(true) => {
                events.push(event);
                assert!(events.len() < 1_000_000, "{name}: endless events");
                continue;
            }
            Ok(false) => None,
            Err(e) => Some(e),
        };
        return Outcome {
            events,
            error,
            run: Some(reader.run_info().clone()),
        };
    }
}

/// Write `bytes` to `dir/name` and read them back with [`io::open_reader`].
fn read_bytes(dir: &Path, name: &str, bytes: &[u8]) -> Outcome {
    let path = dir.join(name);
    std::fs::write(&path, bytes).expect("write temp file");
    read_path(&path)
}

/// The error of reading `bytes`, which must fail before any event.
fn read_error(dir: &Path, name: &str, bytes: &[u8]) -> Error {
    let out = read_bytes(dir, name, bytes);
    match out.error {
        Some(e) => {
            assert!(out.events.is_empty(), "{name}: events before {e}");
            e
        }
        None => panic!("{name}: read {} events without error", out.events.len()),
    }
}

/// The events of `bytes`, which must read without error.
fn read_ok(dir: &Path, name: &str, bytes: &[u8]) -> (RunInfo, Vec<Event>) {
    let out = read_bytes(dir, name, bytes);
    if let Some(e) = out.error {
        panic!("{name}: {e}");
    }
    (out.run.expect("opened"), out.events)
}

fn gzip(bytes: &[u8]) -> Vec<u8> {
    let mut enc = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::default());
    enc.write_all(bytes).expect("gzip in memory");
    enc.finish().expect("gzip in memory")
}

fn tempdir() -> tempfile::TempDir {
    tempfile::tempdir().expect("temp dir")
}

fn corpus_bytes(rel: &str) -> Option<Vec<u8>> {
    let path = corpus_file(rel)?;
    Some(std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display())))
}

// ---------------------------------------------------------------------------
// Truncation sweeps

/// What a sweep saw.
#[derive(Debug, Default)]
struct Sweep {
    /// Cuts that read without error: (offset, events read).
    clean: Vec<(usize, usize)>,
    /// Cuts that gave an error.
    errors: usize,
}

/// Read every event of a file: the events before the first error, and the error.
type ReadAll<T> = fn(&Path) -> (Vec<T>, Option<Error>);

fn read_events(path: &Path) -> (Vec<Event>, Option<Error>) {
    let out = read_path(path);
    (out.events, out.error)
}

fn read_reco(path: &Path) -> (Vec<RecoEvent>, Option<Error>) {
    let mut events = Vec::new();
    let mut reader = match delphes::open_reco(path.to_str().expect("utf-8 path")) {
        Ok(r) => r,
        Err(e) => return (events, Some(e)),
    };
    loop {
        let mut event = RecoEvent::default();
        match reader.read_event(&mut event) {
            Ok(true) => events.push(event),
            Ok(false) => return (events, None),
            Err(e) => return (events, Some(e)),
        }
    }
}

/// Delphes-like events equal (by their Debug text, NaN included). A table has
/// no object counts: the last event of a clean cut may hold only the first of
/// the whole event's objects (`last_of_clean_cut`); LHCO and Scan dumps end
/// every event with a row or frame of their own, so their events must be whole.
fn same_reco(a: &RecoEvent, b: &RecoEvent, last_of_clean_cut: bool) -> Result<(), String> {
    let (x, y) = (format!("{a:?}"), format!("{b:?}"));
    if x == y {
        return Ok(());
    }
    let prefix = a.number == b.number
        && a.weight.to_bits() == b.weight.to_bits()
        && b.objects.len() < a.objects.len()
        && format!("{:?}", &a.objects[..b.objects.len()]) == format!("{:?}", b.objects);
    if last_of_clean_cut && prefix {
        return Err(format!("SHORT TABLE EVENT {x} != {y}"));
    }
    Err(format!("{x} != {y}"))
}

fn same_table(a: &RecoEvent, b: &RecoEvent, last_of_clean_cut: bool) -> Result<(), String> {
    match same_reco(a, b, last_of_clean_cut) {
        Err(m) if m.starts_with("SHORT TABLE EVENT") => Ok(()),
        other => other,
    }
}

fn same_model(a: &Event, b: &Event, _last_of_clean_cut: bool) -> Result<(), String> {
    same_event(a, b)
}

/// Cut `full` at each offset of `cuts`, read each prefix from a file, and
/// check: no panic; the events returned equal the whole file's at their
/// place; their number never decreases as the cut moves on; an error is a
/// truncation or a parse error naming the file and a line (an unrecognised
/// format only before any event); for gzip, every cut short of the end of a member
/// file is an error (`gzip_ends`: the offsets where a gzip member ends, the
/// only cuts that may read without error).
fn sweep_with<T>(
    name: &str,
    full: &[u8],
    cuts: impl IntoIterator<Item = usize>,
    gzip_ends: Option<&[usize]>,
    read: ReadAll<T>,
    same: fn(&T, &T, bool) -> Result<(), String>,
) -> Sweep {
    let dir = tempdir();
    let path = dir.path().join(name);
    std::fs::write(&path, full).expect("write");
    let (reference, _) = read(&path);
    let mut seen = Sweep::default();
    let mut last_count: usize = 0;
    for cut in cuts {
        // A new file per cut: truncating and rewriting one file makes ext4 flush it each time.
        let path = dir.path().join(format!("{cut}-{name}"));
        std::fs::write(&path, &full[..cut]).expect("write");
        let (events, error) = std::panic::catch_unwind(|| read(&path))
            .unwrap_or_else(|_| panic!("{name} cut at {cut}: the reader panicked"));
        std::fs::remove_file(&path).expect("remove");
        assert!(
            events.len() <= reference.len(),
            "{name} cut at {cut}: {} events, more than the whole file's {}",
            events.len(),
            reference.len()
        );
        for (k, (got, want)) in events.iter().zip(&reference).enumerate() {
            let last_of_clean_cut = error.is_none() && k + 1 == events.len();
            same(want, got, last_of_clean_cut)
                .unwrap_or_else(|m| panic!("{name} cut at {cut}, event {k}: {m}"));
        }
        // A reader may hold back the last complete event when the line after it
        // is broken (HepMC: a cut footer); it then fails, so nothing is lost silently.
        let floor = if error.is_some() {
            last_count.saturating_sub(1)
        } else {
            last_count
        };
        assert!(
            events.len() >= floor,
            "{name} cut at {cut}: {} events, fewer than a shorter cut gave ({last_count})",
            events.len()
        );
        last_count = last_count.max(events.len());
        match error {
            None => {
                assert!(
                    gzip_ends.is_none_or(|ends| ends.contains(&cut)),
                    "{name} cut at {cut} of {}: a truncated gzip stream read as complete ({} events)",
                    full.len(),
                    events.len()
                );
                seen.clean.push((cut, events.len()));
            }
            Some(e) => {
                check_error(&e, name, cut, events.is_empty());
                seen.errors += 1;
            }
        }
    }
    seen
}

fn sweep(
    name: &str,
    full: &[u8],
    cuts: impl IntoIterator<Item = usize>,
    gzip_ends: Option<&[usize]>,
) -> Sweep {
    sweep_with(name, full, cuts, gzip_ends, read_events, same_model)
}

fn check_error(e: &Error, name: &str, cut: usize, no_events: bool) {
    let text = e.to_string();
    assert!(text.contains(name), "{name} cut at {cut}: {text}");
    match e {
        Error::Truncated { pos, .. } | Error::Parse { pos, .. } => {
            assert!(pos.line > 0, "{name} cut at {cut}: no line in '{text}'");
        }
        Error::UnknownFormat { .. } => {
            assert!(no_events, "{name} cut at {cut}: {text}");
        }
        other => panic!("{name} cut at {cut}: unexpected error {other:?}"),
    }
}

fn every(n: usize) -> std::ops::RangeInclusive<usize> {
    0..=n
}

/// Every `step`-th offset, plus the bytes around every line end (where
/// clean and unclean cuts meet) and the whole file.
fn sampled(text: &[u8], step: usize) -> Vec<usize> {
    let mut cuts: Vec<usize> = (0..text.len()).step_by(step).collect();
    for e in memchr::memchr_iter(b'\n', text) {
        cuts.extend([e.saturating_sub(1), e, e + 1]);
    }
    cuts.push(text.len());
    cuts.retain(|&c| c <= text.len());
    cuts.sort_unstable();
    cuts.dedup();
    cuts
}

/// The first `n` events of an LHE file with its header and the end tag.
fn lhe_head(text: &[u8], n: usize) -> Vec<u8> {
    let ends: Vec<usize> = memchr::memmem::find_iter(text, b"</event>").collect();
    let end = ends[n - 1] + b"</event>\n".len();
    let mut out = text[..end].to_vec();
    out.extend_from_slice(b"</LesHouchesEvents>\n");
    out
}

/// How many events begin in `text`, by the line that starts each: `<event`
/// (LHE), `E ` (HepMC), `0` (LHCO), a new first cell (an object table whose
/// first column is the event number).
fn events_begun(text: &[u8], kind: &str) -> usize {
    let lines = text.split(|&b| b == b'\n').map(|l| l.trim_ascii());
    match kind {
        "lhe" => lines
            .filter(|l| {
                l.strip_prefix(b"<event").is_some_and(|r| {
                    r.first()
                        .is_none_or(|&b| b == b'>' || b.is_ascii_whitespace())
                })
            })
            .count(),
        "hepmc" => lines.filter(|l| l.starts_with(b"E ")).count(),
        "lhco" => lines
            .filter(|l| l.split(|b| b.is_ascii_whitespace()).next() == Some(b"0"))
            .count(),
        "table" => {
            // Untrimmed: a leading delimiter (an unnamed index column) counts.
            let mut rows = text
                .split(|&b| b == b'\n')
                .filter(|l| !l.trim_ascii().is_empty() && !l.starts_with(b"#"));
            let Some(header) = rows.next() else {
                return 0;
            };
            let delimiter = if header.contains(&b'\t') { b'\t' } else { b',' };
            let cells = |l: &[u8]| -> Vec<Vec<u8>> {
                l.split(|&b| b == delimiter)
                    .map(|c| c.trim_ascii().to_vec())
                    .collect()
            };
            let column = cells(header)
                .iter()
                .position(|c| c == b"event")
                .expect("event column");
            let mut numbers: Vec<Vec<u8>> =
                rows.filter_map(|l| cells(l).get(column).cloned()).collect();
            numbers.dedup();
            numbers.len()
        }
        other => panic!("no rule for {other}"),
    }
}

/// Every clean cut read exactly the events that begin before it (none
/// dropped; none partial, which the sweep's comparison already excludes).
fn assert_clean_cuts_read_every_begun_event(name: &str, text: &[u8], s: &Sweep, kind: &str) {
    for &(cut, n) in &s.clean {
        assert_eq!(n, events_begun(&text[..cut], kind), "{name} cut at {cut}");
    }
}

#[test]
fn truncation_sweep_lhe_baseline_at_every_byte() {
    let Some(text) = corpus_bytes("lhe-pitfalls/01_baseline.lhe") else {
        return;
    };
    let s = sweep("01_baseline.lhe", &text, every(text.len()), None);
    // Clean: after `</init`, `</init>`, `</init>\n` (no event), the same after each
    // `</event>` (the tag's last `>` is not needed to close an event whose lines are
    // all there), and the end tag without its `>` or newline, or whole.
    assert_eq!(
        s.clean,
        [
            (122, 0),
            (123, 0),
            (124, 0),
            (477, 1),
            (478, 1),
            (479, 1),
            (832, 2),
            (833, 2),
            (834, 2),
            (852, 2),
            (853, 2),
            (854, 2)
        ]
    );
    assert_eq!(s.errors, text.len() + 1 - 12);
}

#[test]
fn truncation_sweep_every_lhe_pitfall_at_every_byte() {
    let Some(dir) = common::corpus_dir() else {
        return;
    };
    let mut names: Vec<PathBuf> = std::fs::read_dir(dir.join("lhe-pitfalls"))
        .expect("lhe-pitfalls")
        .map(|e| e.expect("entry").path())
        .filter(|p| p.extension().is_some_and(|x| x == "lhe"))
        .collect();
    names.sort();
    assert_eq!(names.len(), 18);
    for path in names {
        let text = std::fs::read(&path).expect("read");
        let name = path.file_name().unwrap().to_str().unwrap();
        let s = sweep(name, &text, every(text.len()), None);
        assert_clean_cuts_read_every_begun_event(name, &text, &s, "lhe");
        assert_eq!(s.clean.last(), Some(&(text.len(), 2)), "{name}");
        // Clean cuts sit at the ends of `</init>` and of the events, or after the events
        // (a junk epilogue is kept as read).
        // (3 or 4 offsets each: `</tag`, `</tag>`, `</tag>\n`, and `\r` or a blank line).
        let end_tag = memchr::memmem::find(&text, b"</LesHouchesEvents").expect("end tag");
        let before_end = s.clean.iter().filter(|&&(c, _)| c <= end_tag).count();
        assert!((9..=13).contains(&before_end), "{name}: {:?}", s.clean);
    }
}

#[test]
fn truncation_sweep_hepmc_pitfalls() {
    let Some(dir) = common::corpus_dir() else {
        return;
    };
    let mut names: Vec<PathBuf> = std::fs::read_dir(dir.join("hepmc-pitfalls"))
        .expect("hepmc-pitfalls")
        .map(|e| e.expect("entry").path())
        .collect();
    names.sort();
    assert_eq!(names.len(), 8);
    for path in names {
        let text = std::fs::read(&path).expect("read");
        let name = path.file_name().unwrap().to_str().unwrap();
        // Every byte of h01-h03; the variants and the large h08 sampled.
        let step = match &name[..3] {
            "h01" | "h02" | "h03" => 1,
            "h08" => 23,
            _ => 5,
        };
        let s = sweep(name, &text, sampled(&text, step), None);
        assert_clean_cuts_read_every_begun_event(name, &text, &s, "hepmc");
        if name.starts_with("h01") {
            // After the START line, after each event's last P line (with and without
            // its newline) and after the footer (with and without).
            assert_eq!(
                s.clean,
                [
                    (61, 0),
                    (62, 0),
                    (2188, 1),
                    (2189, 1),
                    (4315, 2),
                    (4316, 2),
                    (4352, 2),
                    (4353, 2)
                ]
            );
        }
        if name.starts_with("h03") {
            // The file itself is cut in its last event: never clean beyond event 1.
            assert_eq!(s.clean.last(), Some(&(2189, 1)));
        }
    }
}

#[test]
fn truncation_sweep_hepmc3_tests() {
    for rel in [
        "hepmc3-tests/inputIO31.hepmc",
        "hepmc3-tests/inputIO30.hepmc",
        "hepmc3-tests/inputReaderFactory5.hepmc",
    ] {
        let Some(text) = corpus_bytes(rel) else {
            return;
        };
        let name = rel.rsplit('/').next().unwrap();
        let cuts = if text.len() < 10_000 {
            every(text.len()).collect()
        } else {
            sampled(&text, 41)
        };
        let s = sweep(name, &text, cuts, None);
        assert_clean_cuts_read_every_begun_event(name, &text, &s, "hepmc");
        if name == "inputIO31.hepmc" {
            // 5 events, each clean after its last P line with or without the newline;
            // the footer has no final newline.
            let with_events: Vec<_> = s.clean.iter().filter(|c| c.1 > 0).collect();
            assert_eq!(
                with_events,
                [
                    &(1338, 1),
                    &(1339, 1),
                    &(2614, 2),
                    &(2615, 2),
                    &(3890, 3),
                    &(3891, 3),
                    &(5166, 4),
                    &(5167, 4),
                    &(6442, 5),
                    &(6443, 5),
                    &(6475, 5)
                ]
            );
        }
        if name == "inputIO30.hepmc" {
            // Its third event has a malformed P line: never more than two events.
            assert_eq!(s.clean.last().map(|c| c.1), Some(2));
        }
    }
}

#[test]
fn truncation_sweep_real_lhe_heads() {
    // (file, events kept, step between cuts in the events)
    for (rel, n, step) in [
        ("lhe-real/pylhe-testfile-powheg-box-v2-Z.lhe", 4, 1),
        ("lhe-real/pylhe-testfile-sherpa-3.0.1-eejjj.lhe", 5, 1),
        ("lhe-real/pylhe-testfile-pythia-8.3.14-weakbosons.lhe", 3, 1),
        ("lhe-real/pylhe-testlhef3.lhe", 3, 5),
        ("lhe-real/pylhe-testfile-madgraph-2.0.0-wbj.lhe", 2, 7),
        ("hepmc3-tests/inputIO11.lhe", 2, 7),
        ("hepmc3-tests/inputIO13.lhe", 3, 5),
    ] {
        let Some(text) = corpus_bytes(rel) else {
            return;
        };
        let head = lhe_head(&text, n);
        let name = rel.rsplit('/').next().unwrap();
        // The events at every byte or every few bytes; the header sampled.
        let first_event = memchr::memmem::find(&head, b"<event").expect("an event");
        let mut cuts = sampled(&head[..first_event], 53);
        cuts.extend(
            sampled(&head[first_event..], step)
                .iter()
                .map(|c| c + first_event),
        );
        let s = sweep(name, &head, cuts, None);
        assert_clean_cuts_read_every_begun_event(name, &head, &s, "lhe");
        assert_eq!(s.clean.last(), Some(&(head.len(), n)), "{name}");
    }
}

#[test]
fn truncation_sweep_delphes_text() {
    for (name, kind, events) in [
        ("events.lhco", "lhco", 5),
        ("pgs.lhco", "lhco", 2),
        ("events.csv", "table", 5),
        ("events.tsv", "table", 5),
        ("events_scan.txt", "scan", 5),
        ("scan_default.txt", "scan", 2),
    ] {
        let text = std::fs::read(fixtures_dir().join("delphes").join(name)).expect("fixture");
        let same = if kind == "table" {
            same_table
        } else {
            same_reco
        };
        let cuts = if text.len() < 4000 {
            every(text.len()).collect()
        } else {
            sampled(&text, 7)
        };
        let s = sweep_with(name, &text, cuts, None, read_reco, same);
        assert_eq!(s.clean.last(), Some(&(text.len(), events)), "{name}");
        if kind != "scan" {
            assert_clean_cuts_read_every_begun_event(name, &text, &s, kind);
        } else {
            // The closing frame ends a dump: clean cuts only in its last lines.
            assert!(
                s.clean.iter().all(|c| c.1 == events),
                "{name}: {:?}",
                s.clean
            );
        }
    }
}

#[test]
fn a_table_whose_last_row_lost_its_line_end_is_truncated() {
    // Regression: a cut inside the last field left a row of the right shape
    // (an empty weight field read as the default 1, or a shorter number).
    let dir = tempdir();
    let full =
        "event,kind,pt,eta,phi,mass,charge,btag,weight\n0,jet,88.2,1.024,-0.321,9.73,0,1,0.00125\n";
    for cut in [full.len() - 1, full.len() - 3, full.len() - 8] {
        let path = dir.path().join(format!("cut{cut}.csv"));
        std::fs::write(&path, &full[..cut]).unwrap();
        let (events, err) = read_reco(&path);
        assert!(events.is_empty(), "cut at {cut}: {events:?}");
        match err {
            Some(Error::Truncated { pos, message }) => {
                assert_eq!(pos.line, 2);
                assert!(message.contains("no line end"), "{message}");
            }
            other => panic!("cut at {cut}: {other:?}"),
        }
    }
    let path = dir.path().join("whole.csv");
    std::fs::write(&path, full).unwrap();
    let (events, err) = read_reco(&path);
    assert!(err.is_none());
    assert_eq!(events[0].weight, 0.00125);
}

/// A gzip stream cut at any byte is an error (never a shorter file read as whole).
#[test]
fn truncation_sweep_gzip_at_every_byte() {
    let mut files: Vec<(String, Vec<u8>, &str)> = Vec::new();
    for rel in [
        "lhe-pitfalls/01_baseline.lhe",
        "hepmc-pitfalls/h01_baseline.hepmc",
        "hepmc3-tests/inputIO31.hepmc",
    ] {
        let Some(text) = corpus_bytes(rel) else {
            return;
        };
        files.push((
            format!("{}.gz", rel.rsplit('/').next().unwrap()),
            text,
            "event",
        ));
    }
    let lhco = std::fs::read(fixtures_dir().join("delphes/events.lhco")).unwrap();
    files.push(("events.lhco.gz".into(), lhco, "reco"));
    for (name, text, kind) in files {
        let gz = gzip(&text);
        let ends = [gz.len()];
        let s = if kind == "reco" {
            sweep_with(
                &name,
                &gz,
                every(gz.len()),
                Some(&ends),
                read_reco,
                same_reco,
            )
        } else {
            sweep(&name, &gz, every(gz.len()), Some(&ends))
        };
        assert_eq!(s.clean.len(), 1, "{name}");
        assert_eq!(s.errors, gz.len(), "{name}");
    }
}

/// Two gzip members: a cut exactly between them is a valid (shorter) file;
/// any other cut is an error.
#[test]
fn truncation_sweep_two_gzip_members() {
    let Some(text) = corpus_bytes("hepmc-pitfalls/h01_baseline.hepmc") else {
        return;
    };
    let split = memchr::memmem::find_iter(&text, b"\nE ")
        .nth(1)
        .expect("two events")
        + 1;
    let mut gz = gzip(&text[..split]);
    let boundary = gz.len();
    gz.extend(gzip(&text[split..]));
    let s = sweep(
        "two_members.hepmc.gz",
        &gz,
        every(gz.len()),
        Some(&[boundary, gz.len()]),
    );
    assert_eq!(s.clean, [(boundary, 1), (gz.len(), 2)]);
    assert_eq!(s.errors, gz.len() - 1);
}

/// The corpus' two-member MadGraph file (1000 events), cut at a sample of offsets
/// and around the end of its first member.
#[test]
fn truncation_sweep_multi_member_corpus_file() {
    let Some(gz) = corpus_bytes("lhe-pitfalls/19_multi_member.lhe.gz") else {
        return;
    };
    let mut first = flate2::bufread::GzDecoder::new(&gz[..]);
    std::io::copy(&mut first, &mut std::io::sink()).expect("first member");
    let boundary = gz.len() - first.into_inner().len();
    assert!(boundary > 1000 && boundary < gz.len() - 1000);
    let mut cuts: Vec<usize> = (0..gz.len()).step_by(gz.len() / 11).collect();
    cuts.extend((boundary - 5..boundary + 5).chain([gz.len() - 9, gz.len() - 1, gz.len()]));
    cuts.sort_unstable();
    let s = sweep(
        "19_multi_member.lhe.gz",
        &gz,
        cuts,
        Some(&[boundary, gz.len()]),
    );
    assert_eq!(s.clean.len(), 2);
    assert_eq!(s.clean[1], (gz.len(), 1000));
}

// ---------------------------------------------------------------------------
// Hostile inputs: gzip

#[test]
fn a_cut_gzip_header_is_bad_input_at_line_1() {
    // Regression: a gzip stream cut inside its 10-byte header failed format
    // detection with an I/O error (exit 4) instead of bad input (exit 2).
    let dir = tempdir();
    let gz = gzip(b"HepMC::Version 2.06.09\nHepMC::IO_GenEvent-START_EVENT_LISTING\n");
    for cut in [2, 5, 9] {
        let e = read_error(dir.path(), &format!("cut{cut}.hepmc.gz"), &gz[..cut]);
        match &e {
            Error::Parse { pos, message } => {
                assert_eq!(pos.line, 1, "{e}");
                assert!(message.contains("corrupt or truncated gzip stream"), "{e}");
            }
            other => panic!("cut at {cut}: {other:?}"),
        }
        assert_eq!(e.exit_code(), 2);
        let path = dir.path().join(format!("cut{cut}.hepmc.gz"));
        let reco = delphes::open_reco(path.to_str().unwrap())
            .err()
            .expect("an error");
        assert!(matches!(reco, Error::Parse { .. }), "{reco:?}");
    }
}

#[test]
fn a_corrupt_gzip_stream_is_an_error_never_a_short_read() {
    let Some(text) = corpus_bytes("hepmc-pitfalls/h01_baseline.hepmc") else {
        return;
    };
    let dir = tempdir();
    let gz = gzip(&text);
    // A flipped byte in the deflate data, in the CRC, in the size; junk after the member;
    // gzip magic followed by junk.
    let mut cases: Vec<(&str, Vec<u8>)> = Vec::new();
    for (what, at) in [
        ("data", gz.len() / 2),
        ("crc", gz.len() - 7),
        ("size", gz.len() - 2),
    ] {
        let mut bad = gz.clone();
        bad[at] ^= 0x55;
        cases.push((what, bad));
    }
    let mut junk = gz.clone();
    junk.extend_from_slice(b"not gzip\n");
    cases.push(("junk", junk));
    cases.push(("magic", b"\x1f\x8bthis is not deflate data at all".to_vec()));
    for (what, bytes) in cases {
        let name = format!("{what}.hepmc.gz");
        let out = read_bytes(dir.path(), &name, &bytes);
        let e = out
            .error
            .unwrap_or_else(|| panic!("{what}: read {} events without error", out.events.len()));
        assert!(out.events.len() <= 2, "{what}");
        match &e {
            Error::Parse { pos, message } => {
                assert!(pos.line >= 1, "{what}: {e}");
                // Damaged data may first decode into text the reader rejects; the
                // rest is caught by the decoder (CRC, size, headers).
                assert!(
                    what == "data" || message.starts_with("read error"),
                    "{what}: {e}"
                );
            }
            other => panic!("{what}: {other:?}"),
        }
        assert!(e.to_string().contains(&name), "{e}");
    }
}

// ---------------------------------------------------------------------------
// Hostile inputs: empty, directory, missing

#[test]
fn an_empty_file_a_directory_and_a_missing_file_are_clear_errors() {
    let dir = tempdir();
    for (name, bytes) in [("empty.lhe", &b""[..]), ("blank.hepmc", b"\n  \n\t\n")] {
        let e = read_error(dir.path(), name, bytes);
        assert!(matches!(e, Error::UnknownFormat { .. }), "{e:?}");
        assert_eq!(e.exit_code(), 2);
        if bytes.is_empty() {
            assert!(e.to_string().ends_with("the input is empty"), "{e}");
        }
    }
    let sub = dir.path().join("events.lhe");
    std::fs::create_dir(&sub).unwrap();
    let missing = dir.path().join("missing.hepmc");
    for (path, says) in [(&sub, "is a directory"), (&missing, "No such file")] {
        let name = path.to_str().unwrap();
        for e in [
            io::open_reader(name).err().expect("an error"),
            delphes::open_reco(name).err().expect("an error"),
        ] {
            assert!(matches!(e, Error::Io { .. }), "{e:?}");
            assert_eq!(e.exit_code(), 4);
            let text = e.to_string();
            assert!(text.starts_with(name) && text.contains(says), "{text}");
        }
    }
}

// ---------------------------------------------------------------------------
// Hostile inputs: small events of each format to vary

const H2_HEAD: &str = "HepMC::Version 2.06.09\nHepMC::IO_GenEvent-START_EVENT_LISTING\n";
const H2_FOOT: &str = "HepMC::IO_GenEvent-END_EVENT_LISTING\n";
/// p p -> H -> gamma gamma in HepMC2.
const H2_EVENT: &str = "E 1 -1 -1 -1 -1 0 -1 2 10001 10002 0 1 1.5\nU GEV MM\n\
V -1 0 0 0 0 0 2 1 0\n\
P 10001 2212 0 0 6500 6500 0.938 4 0 0 -1 0\n\
P 10002 2212 0 0 -6500 6500 0.938 4 0 0 -1 0\n\
P 10003 25 0 0 0 13000 125 2 0 0 -2 0\n\
V -2 0 0 0 0 0 0 2 0\n\
P 10004 22 0 0 10 10 0 1 0 0 0 0\n\
P 10005 22 0 0 -10 10 0 1 0 0 0 0\n";

const H3_HEAD: &str = "HepMC::Version 3.02.06\nHepMC::Asciiv3-START_EVENT_LISTING\n";
const H3_FOOT: &str = "HepMC::Asciiv3-END_EVENT_LISTING\n";
/// The same event in HepMC3 (the H decays at an implicit vertex).
const H3_EVENT: &str = "E 1 2 5\nU GEV MM\n\
P 1 0 2212 0 0 6500 6500 0.938 4\n\
P 2 0 2212 0 0 -6500 6500 0.938 4\n\
V -1 0 [1,2]\n\
P 3 -1 25 0 0 0 13000 125 2\n\
P 4 3 22 0 0 10 10 0 1\n\
P 5 3 22 0 0 -10 10 0 1\n";

const LHE_HEAD: &str = "<LesHouchesEvents version=\"3.0\">\n<init>\n 2212 2212 6500 6500 0 0 0 0 3 1\n 1.5 0.1 1 1\n</init>\n";
const LHE_FOOT: &str = "</LesHouchesEvents>\n";
/// g g -> g g.
const LHE_PARTICLES: [&str; 4] = [
    "21 -1 0 0 501 502 0 0 100 100 0 0 9",
    "21 -1 0 0 502 503 0 0 -100 100 0 0 9",
    "21 1 1 2 501 504 50 0 0 50 0 0 9",
    "21 1 1 2 504 503 -50 0 0 50 0 0 9",
];

fn hepmc2(event: &str) -> String {
    format!("{H2_HEAD}{event}{H2_FOOT}")
}

fn hepmc3(event: &str) -> String {
    format!("{H3_HEAD}{event}{H3_FOOT}")
}

/// One LHE event of `lines` with the given NUP.
fn lhe_event(nup: &str, lines: &[&str]) -> String {
    let mut e = format!("<event>\n {nup} 1 1.5 91 0.0078 0.118\n");
    for l in lines {
        e.push(' ');
        e.push_str(l);
        e.push('\n');
    }
    e.push_str("</event>\n");
    e
}

fn lhe(events: &str) -> String {
    format!("{LHE_HEAD}{events}{LHE_FOOT}")
}

/// The error of a hostile text, which must fail before any event, as a string
/// (also checked to be bad input, exit 2).
fn hostile(dir: &Path, name: &str, text: &[u8]) -> String {
    let e = read_error(dir, name, text);
    assert!(
        matches!(e, Error::Parse { .. } | Error::Truncated { .. }),
        "{name}: {e:?}"
    );
    assert_eq!(e.exit_code(), 2, "{name}");
    e.to_string()
}

#[test]
fn the_small_events_read() {
    let dir = tempdir();
    let (_, events) = read_ok(dir.path(), "ok.hepmc", hepmc2(H2_EVENT).as_bytes());
    assert_eq!(events[0].particles.len(), 5);
    let (_, events) = read_ok(dir.path(), "ok.hepmc3", hepmc3(H3_EVENT).as_bytes());
    assert_eq!(
        (events[0].particles.len(), events[0].vertices.len()),
        (5, 2)
    );
    let (_, events) = read_ok(
        dir.path(),
        "ok.lhe",
        lhe(&lhe_event("4", &LHE_PARTICLES)).as_bytes(),
    );
    assert_eq!(events[0].particles.len(), 2 + 4);
}

// ---------------------------------------------------------------------------
// Hostile inputs: counts far larger than the data

/// Texts whose counts promise far more than they hold: (file name, text, what the error says).
fn lying_counts() -> Vec<(&'static str, String, &'static str)> {
    let p = &LHE_PARTICLES;
    vec![
        ("nup.lhe", lhe(&lhe_event("1000000000", p)), ":12 (event 1): event 1 (from line 6) has 4 particle lines but NUP = 1000000000"),
        ("nup_overflow.lhe", lhe(&lhe_event("99999999999999999999", p)), ":7 (event 1): expected NUP (an integer), found '99999999999999999999'"),
        ("nprup.lhe", lhe(&lhe_event("4", p)).replace(" 3 1\n", " 3 2000000000\n"), ":5: the <init> block has 1 process lines but NPRUP = 2000000000"),
        ("n_vtx.hepmc", hepmc2(&H2_EVENT.replace(" 2 10001", " 2000000000 10001")), ":12 (event 1): incomplete event (E line 3): 2 of 2000000000 vertices read"),
        ("n_rnd.hepmc", hepmc2(&H2_EVENT.replace("10002 0 1 1.5", "10002 1000000000 1 2 1 1.5")), ":3 (event 1): E line: expected a random state (as many as announced) (an integer), found '1.5'"),
        ("n_weights.hepmc", hepmc2(&H2_EVENT.replace("10002 0 1 1.5", "10002 0 1000000000 1.5 2.5")), ":3 (event 1): E line: missing field: expected a weight (as many as announced)"),
        ("n_names.hepmc", hepmc2(&H2_EVENT.replace("U GEV MM\n", "N 1000000000 \"a\" \"b\"\nU GEV MM\n")), ":4 (event 1): N line: it names 1000000000 weights, but the event has 1 (E line 3)"),
        ("n_out.hepmc", hepmc2(&H2_EVENT.replace("V -1 0 0 0 0 0 2 1 0", "V -1 0 0 0 0 0 2 1000000000 0")), ":9 (event 1): V line while vertex -1 still expects 999999999 P line(s)"),
        ("v_weights.hepmc", hepmc2(&H2_EVENT.replace("V -1 0 0 0 0 0 2 1 0", "V -1 0 0 0 0 0 2 1 1000000000 1 2")), ":5 (event 1): V line: missing field: expected a vertex weight (as many as announced)"),
        ("n_flow.hepmc", hepmc2(&H2_EVENT.replace("P 10004 22 0 0 10 10 0 1 0 0 0 0", "P 10004 22 0 0 10 10 0 1 0 0 0 1000000000 1 501")), ":10 (event 1): P line: missing field: expected a flow index (as many flows as announced)"),
        ("counts.hepmc3", hepmc3(&H3_EVENT.replace("E 1 2 5", "E 1 1000000000 1000000000")), ":11 (event 1): event 1 (E line 3) declares 1000000000 vertices and 1000000000 particles, but has 2 and 5"),
    ]
}

#[test]
fn counts_larger_than_the_data_are_errors_naming_the_line() {
    let dir = tempdir();
    for (name, text, says) in lying_counts() {
        let e = hostile(dir.path(), name, text.as_bytes());
        assert!(e.ends_with(says), "{name}: {e}");
    }
}

/// Under a 150 MB address-space limit, an allocation sized by a lying count would
/// abort the process; quirk-convert ends with the parse error instead.
#[test]
fn counts_larger_than_the_data_allocate_nothing_in_the_binary() {
    let dir = tempdir();
    for (name, text, says) in lying_counts() {
        let input = dir.path().join(name);
        std::fs::write(&input, &text).unwrap();
        let output = dir.path().join(format!("{name}.jsonl"));
        let out = std::process::Command::new("sh")
            .arg("-c")
            .arg("ulimit -v 153600 && exec \"$0\" \"$1\" \"$2\"")
            .arg(env!("CARGO_BIN_EXE_quirk-convert"))
            .arg(&input)
            .arg(&output)
            .output()
            .expect("run sh");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{name}: {stderr}");
        assert!(stderr.trim_end().ends_with(says), "{name}: {stderr}");
        assert!(!output.exists(), "{name}: an output was left");
    }
}

// ---------------------------------------------------------------------------
// Hostile inputs: references to nothing, to oneself, cycles, long chains

#[test]
fn references_to_missing_vertices_or_particles_are_errors_naming_the_line() {
    let dir = tempdir();
    let h2 = |from: &str, to: &str| hepmc2(&H2_EVENT.replace(from, to));
    let h3 = |from: &str, to: &str| hepmc3(&H3_EVENT.replace(from, to));
    let lhe_mother = |line: &str| {
        let mut p = LHE_PARTICLES.to_vec();
        p[3] = line;
        lhe(&lhe_event("4", &p))
    };
    let cases = [
        ("end_unknown.hepmc", h2("P 10003 25 0 0 0 13000 125 2 0 0 -2 0", "P 10003 25 0 0 0 13000 125 2 0 0 -99 0"),
            ":8 (event 1): end vertex barcode -99 is not a vertex of this event"),
        ("end_self.hepmc", h2("P 10003 25 0 0 0 13000 125 2 0 0 -2 0", "P 10003 25 0 0 0 13000 125 2 0 0 -1 0"),
            ":8 (event 1): particle 10003 ends at vertex -1, the vertex that produced it"),
        ("orphan_elsewhere.hepmc", h2("P 10001 2212 0 0 6500 6500 0.938 4 0 0 -1 0", "P 10001 2212 0 0 6500 6500 0.938 4 0 0 -2 0"),
            ":6 (event 1): orphan incoming particle 10001 of vertex -1 names end vertex -2 (expected -1)"),
        ("parent_later.hepmc3", h3("P 4 3 22", "P 4 9 22"),
            ":9 (event 1): parent particle 9 is not defined yet (a mother must come before its daughters)"),
        ("parent_vertex_missing.hepmc3", h3("P 3 -1 25", "P 3 -7 25"),
            ":8 (event 1): parent vertex -7 outside -1..-2 (the E line declares 2 vertices)"),
        ("incoming_missing.hepmc3", h3("V -1 0 [1,2]", "V -1 0 [1,2,9]"),
            ":7 (event 1): incoming particle '9' is not a particle id 1..5"),
        ("self_parent.hepmc3", h3("P 4 3 22", "P 4 4 22"), ":9 (event 1): particle 4 names itself as its parent"),
        ("duplicate_id.hepmc3", h3("P 4 3 22", "P 3 3 22"),
            ":9 (event 1): particle id 3 out of order: expected 4 (particles are numbered 1..n in order)"),
        ("mother_outside.lhe", lhe_mother("21 1 9 9 504 503 -50 0 0 50 0 0 9"),
            ":6 (event 1): particle 4 has mother 9 (MOTHUP 9 9), outside 1..4"),
        ("mother_negative.lhe", lhe_mother("21 1 -1 2 504 503 -50 0 0 50 0 0 9"),
            ":6 (event 1): particle 4 has mother -1 (MOTHUP -1 2), outside 1..4"),
    ];
    for (name, text, says) in cases {
        let e = hostile(dir.path(), name, text.as_bytes());
        assert!(e.ends_with(says), "{name}: {e}");
    }
}

/// Every writer on `events`: the bytes, or the error.
fn write_as(format: Format, run: &RunInfo, events: &[Event]) -> quirk_merge::Result<Vec<u8>> {
    let o = WriteOptions {
        no_line_limit: true,
        ..WriteOptions::default()
    };
    macro_rules! all {
        ($w:expr) => {{
            let mut w = $w;
            for e in events {
                w.write_event(e, run)?;
            }
            w.finish(run)
        }};
    }
    match format {
        Format::Lhe => all!(io::lhe::Writer::new(Vec::new(), o)),
        Format::HepMC2 => all!(io::hepmc2::Writer::new(Vec::new(), o)),
        Format::HepMC3 => all!(io::hepmc3::Writer::new(Vec::new(), o)),
        Format::Jsonl => all!(io::jsonl::Writer::new(Vec::new())),
        Format::Lhco => unreachable!("not an output format"),
    }
}

const OUTPUTS: [Format; 4] = [Format::Lhe, Format::HepMC2, Format::HepMC3, Format::Jsonl];

#[test]
fn self_and_cyclic_lhe_mothers_are_kept_and_written_or_refused_clearly() {
    let dir = tempdir();
    let mut p = LHE_PARTICLES.to_vec();
    p[3] = "21 1 4 4 504 503 -50 0 0 50 0 0 9"; // its own mother
    let own = lhe(&lhe_event("4", &p));
    let mut p = LHE_PARTICLES.to_vec();
    p[2] = "21 2 4 4 501 504 50 0 0 50 0 0 9"; // 3 and 4 each the other's mother
    p[3] = "21 2 3 3 504 503 -50 0 0 50 0 0 9";
    let cycle = lhe(&lhe_event("4", &p));
    for (name, text) in [("own_mother.lhe", own), ("mother_cycle.lhe", cycle)] {
        let (run, events) = read_ok(dir.path(), name, text.as_bytes());
        // The raw mother pairs are kept, so LHE out is the file's event again.
        let back = write_as(Format::Lhe, &run, &events).unwrap();
        let (_, again) = read_ok(dir.path(), &format!("again-{name}"), &back);
        same_event(&events[0], &again[0]).unwrap();
        // Written everywhere (HepMC2 puts the particle attached to no vertex under a vertex
        // of its own without incoming particles).
        for format in OUTPUTS {
            let result = write_as(format, &run, &events);
            let refused: Option<&str> = None;
            match (result, refused) {
                (Ok(bytes), None) => assert!(!bytes.is_empty()),
                (Err(e @ Error::Event { .. }), Some(says)) => {
                    assert_eq!(e.exit_code(), 3);
                    assert!(e.to_string().ends_with(says), "{name} {format}: {e}");
                }
                (other, _) => panic!("{name} {format}: {other:?}"),
            }
        }
    }
}

#[test]
fn cycles_in_hepmc3_are_errors_unless_declared_and_never_recurse() {
    let dir = tempdir();
    // -1 -> 2 -> -2 -> 3 -> -3 -> 4 -> -1: a cycle of three vertices.
    let cycle = "E 1 3 4\nU GEV MM\nP 1 0 2212 0 0 1 1 0 4\nV -1 0 [1,4]\nP 2 -1 21 0 0 1 1 0 2\n\
V -2 0 [2]\nP 3 -2 21 0 0 1 1 0 2\nV -3 0 [3]\nP 4 -3 21 0 0 1 1 0 2\n";
    let e = hostile(dir.path(), "cycle.hepmc3", hepmc3(cycle).as_bytes());
    assert!(
        e.ends_with(
            "cycle.hepmc3:6 (event 1): the particles and vertices form a cycle through vertex -1 \
             (a particle would be its own ancestor) and the event does not declare cycles ('A 0 cycles 1')"
        ),
        "{e}"
    );
    // Declared (as Sherpa does), it is read and every writer writes it.
    let declared = cycle.replace("U GEV MM\n", "U GEV MM\nA 0 cycles 1\n");
    let (run, events) = read_ok(dir.path(), "declared.hepmc3", hepmc3(&declared).as_bytes());
    assert_eq!(events[0].vertices.len(), 3);
    for format in OUTPUTS {
        let bytes = write_as(format, &run, &events).unwrap_or_else(|e| panic!("{format}: {e}"));
        assert!(!bytes.is_empty());
    }
    let back = write_as(Format::HepMC3, &run, &events).unwrap();
    let (_, again) = read_ok(dir.path(), "declared-again.hepmc3", &back);
    same_event(&events[0], &again[0]).unwrap();
    // The last copy of a repeated `cycles` counts, as for every attribute: `cycles 1` then
    // `cycles 0` declares none (it was read as declared: any nonzero copy counted).
    let undone = cycle.replace("U GEV MM\n", "U GEV MM\nA 0 cycles 1\nA 0 cycles 0\n");
    let e = hostile(dir.path(), "undone.hepmc3", hepmc3(&undone).as_bytes());
    assert!(e.contains("does not declare cycles"), "{e}");
    let redone = cycle.replace("U GEV MM\n", "U GEV MM\nA 0 cycles 0\nA 0 cycles 1\n");
    read_ok(dir.path(), "redone.hepmc3", hepmc3(&redone).as_bytes());
    // A HepMC2 cycle (HepMC2 has no rule against one): -1 -> H -> -2 -> photon -> -1.
    // Read and written in every format; HepMC3 output declares the cycle it breaks.
    let h2 = hepmc2(&H2_EVENT.replace(
        "P 10004 22 0 0 10 10 0 1 0 0 0 0",
        "P 10004 22 0 0 10 10 0 1 0 0 -1 0",
    ));
    let (run, events) = read_ok(dir.path(), "cycle.hepmc", h2.as_bytes());
    for format in OUTPUTS {
        let bytes = write_as(format, &run, &events).unwrap_or_else(|e| panic!("{format}: {e}"));
        if format == Format::HepMC3 {
            assert!(String::from_utf8_lossy(&bytes).contains("\nA 0 cycles 1\n"));
        }
    }
}

/// 100 000 generations, each particle the only daughter of the one before:
/// read and written in every format on a test thread's small stack.
#[test]
fn chains_of_100000_generations_need_no_recursion() {
    const N: usize = 100_000;
    let dir = tempdir();
    // HepMC3: beams, their vertex, then particle k's parent is particle k-1 (implicit vertices).
    let mut h3 = format!("E 1 {} {N}\nU GEV MM\nP 1 0 2212 0 0 1 1 0 4\nP 2 0 2212 0 0 -1 1 0 4\nV -1 0 [1,2]\nP 3 -1 21 0 0 0 2 0 2\n", N - 2);
    for k in 4..=N {
        h3.push_str(&format!(
            "P {k} {} 21 0 0 0 2 0 {}\n",
            k - 1,
            if k == N { 1 } else { 2 }
        ));
    }
    // HepMC2: vertex -k takes particle k and gives particle k+1.
    let mut h2 = format!("E 1 -1 -1 -1 -1 0 -1 {} 0 0 0 0\nU GEV MM\nV -1 0 0 0 0 0 1 1 0\nP 1 2212 0 0 1 1 0 4 0 0 -1 0\n", N - 1);
    for k in 2..=N {
        if k > 2 {
            h2.push_str(&format!("V -{} 0 0 0 0 0 0 1 0\n", k - 1));
        }
        let end = if k == N { 0 } else { -(k as i64) };
        h2.push_str(&format!(
            "P {k} 21 0 0 0 2 0 {} 0 0 {end} 0\n",
            if k == N { 1 } else { 2 }
        ));
    }
    // LHE: particle k's mother is particle k-1.
    let mut lines = vec![
        "21 -1 0 0 0 0 0 0 100 100 0 0 9".to_string(),
        "21 -1 0 0 0 0 0 0 -100 100 0 0 9".to_string(),
        "21 2 1 2 0 0 0 0 0 200 200 0 9".to_string(),
    ];
    for k in 4..=N {
        lines.push(format!(
            "21 {} {} {} 0 0 0 0 0 200 200 0 9",
            if k == N { 1 } else { 2 },
            k - 1,
            k - 1
        ));
    }
    let refs: Vec<&str> = lines.iter().map(|s| s.as_str()).collect();
    let l = lhe(&lhe_event(&N.to_string(), &refs));
    for (name, text) in [
        ("chain.hepmc3", hepmc3(&h3)),
        ("chain.hepmc", hepmc2(&h2)),
        ("chain.lhe", l),
    ] {
        let (run, events) = read_ok(dir.path(), name, text.as_bytes());
        assert!(events[0].particles.len() >= N, "{name}");
        for format in OUTPUTS {
            let bytes = write_as(format, &run, &events)
                .unwrap_or_else(|e| panic!("{name} to {format}: {e}"));
            assert!(!bytes.is_empty());
        }
    }
}

// ---------------------------------------------------------------------------
// Hostile inputs: NaN and infinities

/// Bits equal, or both NaN.
fn same_value(a: f64, b: f64) -> bool {
    a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())
}

#[test]
fn nan_and_infinities_pass_through_every_event_format() {
    let dir = tempdir();
    let mut p = LHE_PARTICLES.to_vec();
    p[2] = "21 1 1 2 501 504 nan 0 0 inf 0 0 9";
    p[3] = "21 1 1 2 504 503 -inf 0 0 NaN 0 0 9";
    let l = lhe(&lhe_event("4", &p));
    let h2 = hepmc2(&H2_EVENT.replace(
        "P 10004 22 0 0 10 10 0 1",
        "P 10004 22 nan inf -inf 10 nan 1",
    ));
    let h3 = hepmc3(&H3_EVENT.replace(
        "P 4 3 22 0 0 10 10 0 1",
        "P 4 3 22 nan inf -inf 1e999 nan 1",
    ));
    // (file, text, arena index of the particle, its px py pz e)
    let nan = f64::NAN;
    let inf = f64::INFINITY;
    let cases = [
        ("nan.lhe", l, 4, [nan, 0.0, 0.0, inf]),
        ("nan.hepmc", h2, 3, [nan, inf, -inf, 10.0]),
        ("nan.hepmc3", h3, 3, [nan, inf, -inf, inf]),
    ];
    for (name, text, index, want) in cases {
        let (run, events) = read_ok(dir.path(), name, text.as_bytes());
        let m = &events[0].particles[index].momentum;
        let got = [m.px, m.py, m.pz, m.e];
        assert!(
            got.iter().zip(&want).all(|(a, b)| same_value(*a, *b)),
            "{name}: {got:?}"
        );
        // Written and read back in every event format, the values survive.
        for format in [Format::Lhe, Format::HepMC2, Format::HepMC3] {
            let bytes = write_as(format, &run, &events).unwrap_or_else(|e| panic!("{format}: {e}"));
            let (_, again) = read_ok(dir.path(), &format!("{name}.{format}"), &bytes);
            let back = |e: &Event| -> Vec<[f64; 4]> {
                e.particles
                    .iter()
                    .filter(|p| p.status == 1)
                    .map(|p| {
                        let m = &p.momentum;
                        [m.px, m.py, m.pz, m.e]
                    })
                    .collect()
            };
            let (a, b) = (back(&events[0]), back(&again[0]));
            assert_eq!(a.len(), b.len(), "{name} via {format}");
            for (x, y) in a.iter().zip(&b) {
                assert!(
                    x.iter().zip(y).all(|(u, v)| same_value(*u, *v)),
                    "{name} via {format}: {x:?} != {y:?}"
                );
            }
        }
    }
}

#[test]
fn nan_in_a_delphes_object_is_rejected_with_its_line() {
    let dir = tempdir();
    // typ eta phi pt jmas: each non-finite in turn.
    for (row, says) in [
        (
            "1 4 0.5 1.0 nan 10.0",
            "pt = NaN is not a transverse momentum",
        ),
        ("1 4 inf 1.0 50.0 10.0", "eta = inf is not finite"),
        ("1 4 0.5 nan 50.0 10.0", "phi = NaN is not an azimuth"),
        ("1 4 0.5 1.0 50.0 -inf", "mass = -inf is not finite"),
    ] {
        let text = format!(
            "   #  typ      eta      phi      pt    jmas   ntrk   btag  had/em   dum1   dum2\n\
             0 1 0\n{row} 2.0 0.0 1.0 0.0 0.0\n2 6 0.0 1.0 10.0 0.0 0.0 0.0 0.0 0.0 0.0\n"
        );
        let path = dir.path().join("nan.lhco");
        std::fs::write(&path, text).unwrap();
        let (events, err) = read_reco(&path);
        assert!(events.is_empty());
        let err = err.expect("an error");
        assert!(matches!(err, Error::Parse { .. }), "{err:?}");
        let text = err.to_string();
        assert!(text.contains("nan.lhco:3 (event 1): "), "{text}");
        assert!(text.contains(says), "{text}");
    }
}

// ---------------------------------------------------------------------------
// Hostile inputs: long lines

#[test]
fn lines_of_megabytes_are_read_in_linear_time() {
    let dir = tempdir();
    let big = "x".repeat(8 << 20);
    // An LHE header comment of 8 MiB, kept verbatim; an 8 MiB comment line in an event.
    let text = lhe(&lhe_event("4", &LHE_PARTICLES)).replace(
        "<init>",
        &format!("<header>\n<!-- {big} -->\n</header>\n<init>"),
    );
    let text = text.replace("</event>", &format!("# {big}\n</event>"));
    let (run, events) = read_ok(dir.path(), "long.lhe", text.as_bytes());
    let header = &run.lhe.as_ref().expect("LHE run").header;
    assert!(header.contains(&format!("<!-- {big} -->")));
    let trailer = &events[0].lhe.as_ref().expect("LHE event").trailer;
    assert_eq!(trailer, &vec![format!("# {big}")]);
    // A HepMC2 particle with 300 000 colour flows (a 4 MB line), and 4 MiB of blanks
    // between two fields.
    let flows: String = (0..300_000)
        .map(|i| format!(" {} {}", 1 + i % 2, 501 + i))
        .collect();
    let line = format!("P 10004 22 0 0 10 10 0 1 0 0 0 300000{flows}");
    let blanks = " ".repeat(4 << 20);
    let h2 = hepmc2(
        &H2_EVENT
            .replace("P 10004 22 0 0 10 10 0 1 0 0 0 0", &line)
            .replace("P 10005 22 0", &format!("P 10005 22{blanks}0")),
    );
    let (_, events) = read_ok(dir.path(), "long.hepmc", h2.as_bytes());
    assert_eq!(events[0].particles[3].flows.len(), 300_000);
    assert_eq!(events[0].particles[3].flows[299_999], (2, 300_500));
    assert_eq!(events[0].particles[4].momentum.pz, -10.0);
    // A HepMC3 attribute of 8 MiB.
    let h3 = hepmc3(&H3_EVENT.replace("U GEV MM\n", &format!("U GEV MM\nA 0 note {big}\n")));
    let (_, events) = read_ok(dir.path(), "long.hepmc3", h3.as_bytes());
    let note = events[0]
        .attributes
        .iter()
        .find(|a| a.name == "note")
        .expect("note");
    assert_eq!(note.value.len(), big.len());
}

#[test]
fn a_glued_number_of_two_megabytes_is_an_error_not_a_hang() {
    // "5.0E+01-1.0E+00-1.0E+00..." (280 000 numbers): split at each sign, far too many fields.
    let dir = tempdir();
    let glued = format!("5.0E+01{}", "-1.0E+00".repeat(280_000));
    let mut p = LHE_PARTICLES.to_vec();
    let line = format!("21 1 1 2 504 503 {glued} 0 0 50 0 0 9");
    p[3] = &line;
    let e = hostile(dir.path(), "glued.lhe", lhe(&lhe_event("4", &p)).as_bytes());
    assert!(
        e.ends_with("glued.lhe:11 (event 1): particle 4: unexpected '-1.0E+00-1.0E+00-1.0E+00-1.0E+00-1.0E+00...' after SPINUP"),
        "{}",
        &e[..e.len().min(300)]
    );
    assert!(
        e.len() < 1000,
        "the message quotes the whole line: {} bytes",
        e.len()
    );
}

#[test]
fn a_line_beyond_64_mib_is_an_error_naming_it() {
    let dir = tempdir();
    let mut text = lhe(&lhe_event("4", &LHE_PARTICLES)).into_bytes();
    let at = memchr::memmem::find(&text, b"<init>").unwrap();
    let mut long = b"<!-- ".to_vec();
    long.resize(65 << 20, b'y');
    long.extend_from_slice(b" -->\n");
    text.splice(at..at, long);
    let e = hostile(dir.path(), "huge_line.lhe", &text);
    assert!(
        e.ends_with("huge_line.lhe:2: line longer than 64 MiB"),
        "{e}"
    );
}

#[test]
fn a_delphes_row_of_megabytes_is_an_error() {
    let dir = tempdir();
    let text = format!(
        "0 1 0\n1 4 0.5 1.0 50.0 10.0 2.0 0.0 1.0 0.0 0.0{}\n",
        " 0.0".repeat(600_000)
    );
    let path = dir.path().join("long.lhco");
    std::fs::write(&path, text).unwrap();
    let (events, err) = read_reco(&path);
    assert!(events.is_empty());
    let e = err.expect("an error").to_string();
    assert!(e.contains("long.lhco:2"), "{e}");
    assert!(e.contains("a line of 2400041 bytes"), "{e}");
}

// ---------------------------------------------------------------------------
// Hostile inputs: bytes that are not UTF-8

#[test]
fn non_utf8_in_free_text_and_in_numbers_is_an_error() {
    let dir = tempdir();
    let replace = |text: &str, from: &str, to: &[u8]| -> Vec<u8> {
        let at = text.find(from).expect("marker");
        let mut out = text.as_bytes()[..at].to_vec();
        out.extend_from_slice(to);
        out.extend_from_slice(&text.as_bytes()[at + from.len()..]);
        out
    };
    // Free text: an LHE header and an event comment; HepMC2 weight names; HepMC3 tools,
    // weight names and attributes. The event model holds text as UTF-8, and these bytes were
    // replaced by U+FFFD without a word: an error naming the line and the first bad byte.
    let base = lhe(&lhe_event("4", &LHE_PARTICLES))
        .replace("<init>", "<header>\nMARK\n</header>\n<init>")
        .replace("</event>", "COMMENT\n</event>");
    let h3 = format!(
        "{H3_HEAD}W NAME\nT TOOL\\|1.0\\|x\n{}{H3_FOOT}",
        H3_EVENT.replace("U GEV MM\n", "U GEV MM\nA 0 note VALUE\n")
    );
    let free: Vec<(&str, Vec<u8>)> = vec![
        (
            "header.lhe",
            replace(&base, "MARK", b"r\xe9sum\xe9 \xff\xfe ok"),
        ),
        ("comment.lhe", replace(&base, "COMMENT", b"# caf\xe9")),
        (
            "name.hepmc",
            replace(
                &hepmc2(&H2_EVENT.replace("U GEV MM\n", "N 1 \"NAME\"\nU GEV MM\n")),
                "NAME",
                b"w\xff1",
            ),
        ),
        ("name.hepmc3", replace(&h3, "NAME", b"w\xfe")),
        ("tool.hepmc3", replace(&h3, "TOOL", b"Py\xffthia")),
        ("value.hepmc3", replace(&h3, "VALUE", b"\xc3(")),
    ];
    for (name, bytes) in free {
        let at = std::str::from_utf8(&bytes).unwrap_err().valid_up_to();
        let (line, column) = common::line_and_column(&bytes, at);
        let e = read_error(dir.path(), name, &bytes);
        let msg = e.to_string();
        assert!(msg.contains(&format!("{name}:{line}")), "{name}: {msg}");
        let says = format!(
            "the line is not UTF-8 (byte 0x{:02X} at column {column})",
            bytes[at]
        );
        assert!(msg.contains(&says), "{name}: {msg}\nexpected {says}");
        assert_eq!(e.exit_code(), 2);
    }

    // In numbers: an error naming the line (and quoting the field lossily).
    let mut p = LHE_PARTICLES.to_vec();
    p[2] = "21 1 1 2 501 504 5X0 0 0 50 0 0 9";
    let cases: Vec<(&str, Vec<u8>, &str)> = vec![
        (
            "number.lhe",
            replace(&lhe(&lhe_event("4", &p)), "X", b"\xff"),
            ":10 (event 1): particle 3: expected PX (a number), found '5\u{fffd}0'",
        ),
        (
            "number.hepmc",
            replace(
                &hepmc2(H2_EVENT),
                "P 10004 22 0 0 10",
                b"P 10004 22 0 0 1\xc30",
            ),
            ":10 (event 1): P line: expected pz (a number), found '1\u{fffd}0'",
        ),
        (
            "number.hepmc3",
            replace(&hepmc3(H3_EVENT), "P 4 3 22 0 0 10", b"P 4 3 22 0 0 1\xc30"),
            ":9 (event 1): expected pz (a number), found '1\u{fffd}0'",
        ),
        // UTF-16 (with its byte-order mark): not a format we read; control characters
        // of the quoted line are escaped.
        (
            "utf16.lhe",
            b"\xff\xfe<\x00L\x00e\x00s\x00".to_vec(),
            "; the first line is '\u{fffd}\u{fffd}<\\0L\\0e\\0s\\0'",
        ),
    ];
    for (name, bytes, says) in cases {
        let e = read_error(dir.path(), name, &bytes);
        assert!(e.to_string().ends_with(says), "{name}: {e:?}");
        assert_eq!(e.exit_code(), 2);
    }
    // Delphes text: an error too.
    let path = dir.path().join("number.lhco");
    std::fs::write(
        &path,
        b"0 1 0\n1 4 0.5 1.0 5\xff.0 10.0 2.0 0.0 1.0 0.0 0.0\n2 6 0 1 10 0 0 0 0 0 0\n",
    )
    .unwrap();
    let (events, err) = read_reco(&path);
    assert!(events.is_empty());
    let e = err.expect("an error").to_string();
    assert!(
        e.ends_with("number.lhco:2 (event 1): expected pt (a number), found '5\u{fffd}.0'"),
        "{e}"
    );
}

// ---------------------------------------------------------------------------
// Hostile inputs: XML entities in an LHE header

#[test]
fn xml_entities_in_an_lhe_header_are_never_expanded() {
    let dir = tempdir();
    let mut doctype = String::from("<!DOCTYPE LesHouchesEvents [\n<!ENTITY lol \"lol\">\n");
    for k in 1..=9 {
        let prev = if k == 1 {
            "lol".to_string()
        } else {
            format!("lol{}", k - 1)
        };
        doctype.push_str(&format!(
            "<!ENTITY lol{k} \"{}\">\n",
            format!("&{prev};").repeat(10)
        ));
    }
    doctype.push_str("<!ENTITY xxe SYSTEM \"file:///etc/passwd\">\n]>\n");
    let header = "<header>\n<laughs>&lol9; &xxe;</laughs>\n<initrwgt>\n<weightgroup name=\"&lol9;\">\n\
                  <weight id=\"&lol9;\">&lol9;</weight>\n<weight id=\"b&amp;w\">&xxe;</weight>\n</weightgroup>\n</initrwgt>\n</header>\n";
    let init_trailer = "<generator name=\"&lol9;\" version=\"&xxe;\">&lol9;</generator>\n";
    let p = LHE_PARTICLES;
    let text = format!(
        "{doctype}<LesHouchesEvents version=\"3.0\">\n{header}<init>\n 2212 2212 6500 6500 0 0 0 0 3 1\n 1.5 0.1 1 1\n{init_trailer}</init>\n{}{LHE_FOOT}",
        lhe_event("4", &p).replace("</event>", "<rwgt>\n<wgt id=\"&lol9;\">2.5</wgt>\n</rwgt>\n</event>")
    );
    let (run, events) = read_ok(dir.path(), "laughs.lhe", text.as_bytes());
    let extra = run.lhe.as_ref().unwrap();
    assert_eq!(extra.preamble, doctype);
    assert!(
        extra.header.contains("<laughs>&lol9; &xxe;</laughs>"),
        "{:?}",
        extra.header
    );
    // Attribute values: the five predefined entities decoded, any other reference kept as written.
    assert_eq!(run.weight_names, ["Weight", "&lol9;", "b&w"]);
    assert_eq!(
        extra.weight_groups,
        [(
            "&lol9;".to_string(),
            vec!["&lol9;".to_string(), "b&w".to_string()]
        )]
    );
    assert_eq!(
        (run.tools[0].name.as_str(), run.tools[0].version.as_str()),
        ("&lol9;", "&xxe;")
    );
    assert_eq!(run.tools[0].description, "&lol9;");
    assert_eq!(events[0].weights[..2], [1.5, 2.5]);
    assert!(events[0].weights[2].is_nan());
    // Written back as LHE: the same text, nothing expanded.
    let back = write_as(Format::Lhe, &run, &events).unwrap();
    let back = String::from_utf8(back).unwrap();
    assert!(back.len() < 2 * text.len(), "{} bytes", back.len());
    assert!(back.starts_with(&doctype), "{back}");
    assert!(!back.contains("root:"), "{back}");
    assert!(
        back.contains(header) && back.contains(init_trailer),
        "{back}"
    );
    let (run2, events2) = read_ok(dir.path(), "laughs-again.lhe", back.as_bytes());
    assert_eq!(run2.weight_names, run.weight_names);
    same_event(&events[0], &events2[0]).unwrap();
}

// ---------------------------------------------------------------------------
// Inputs that arrive a few bytes at a time (pipes)

/// A reader that hands out one byte per call, as a slow pipe may.
struct Trickle {
    bytes: Vec<u8>,
    at: usize,
}

impl std::io::Read for Trickle {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        if self.at == self.bytes.len() || buf.is_empty() {
            return Ok(0);
        }
        buf[0] = self.bytes[self.at];
        self.at += 1;
        Ok(1)
    }
}

#[test]
fn format_detection_sees_past_a_first_read_of_one_byte() {
    // Regression: detection looked at what the first read returned; a generator
    // writing `<?xml ...?>` or a blank line first made the input unrecognisable.
    let Some(dir) = common::corpus_dir() else {
        return;
    };
    for (rel, format) in [
        ("lhe-pitfalls/18_xml_decl_first_line.lhe", Format::Lhe),
        ("hepmc3-tests/inputIO1.hepmc", Format::HepMC2),
        ("hepmc3-tests/inputIO31.hepmc", Format::HepMC3),
    ] {
        let text = std::fs::read(dir.join(rel)).unwrap();
        let whole = read_path(&dir.join(rel));
        for (what, bytes) in [("plain", text.clone()), ("gzip", gzip(&text))] {
            let trickle = Trickle { bytes, at: 0 };
            let mut input = io::input::from_reader(Box::new(trickle), rel, None).unwrap();
            assert_eq!(input.gzip, what == "gzip");
            let head = input.peek(4096).unwrap();
            assert_eq!(head.len(), 4096.min(text.len()), "{rel} {what}");
            assert_eq!(io::input::detect(head), Some(format), "{rel} {what}");
            let mut reader = io::AnyReader::new(input, format).unwrap();
            let mut event = Event::new();
            let mut n = 0;
            while reader.read_event(&mut event).unwrap() {
                same_event(&whole.events[n], &event).unwrap();
                n += 1;
            }
            assert_eq!(n, whole.events.len(), "{rel} {what}");
        }
    }
}

// ---------------------------------------------------------------------------
// An LHE header or init block that never ends

#[test]
fn an_lhe_header_or_init_that_never_ends_is_a_clear_error() {
    // Regression: an unclosed <!-- or CDATA in the header, or a missing </init>,
    // read every event of the file into the header (all of it in memory) and
    // failed only at the end, without saying why.
    let dir = tempdir();
    let events = lhe_event("4", &LHE_PARTICLES).repeat(3);
    let whole = lhe(&events);
    let cases = [
        (
            "comment.lhe",
            whole.replace("<init>", "<header>\n<!-- not closed\n</header>\n<init>"),
            ":30: unexpected end of input: expected <init> after the header (a <!-- comment in the header is never closed)",
        ),
        (
            "cdata.lhe",
            whole.replace("<init>", "<header>\n<![CDATA[ not closed\n</header>\n<init>"),
            ":30: unexpected end of input: expected <init> after the header (a <![CDATA[ section in the header is never closed)",
        ),
        (
            "init.lhe",
            whole.replace("</init>\n", ""),
            ":5: expected </init> before the first <event>: the <init> block is not closed",
        ),
    ];
    for (name, text, says) in cases {
        let e = hostile(dir.path(), name, text.as_bytes());
        assert!(e.ends_with(says), "{name}: {e}");
    }
    // A header of more than 64 MiB (of short lines) stops at the limit.
    let mut big = String::from("<LesHouchesEvents version=\"3.0\">\n<header>\n<!--\n");
    let line = format!("{}\n", "z".repeat(1023));
    while big.len() < (65 << 20) {
        big.push_str(&line);
    }
    big.push_str(&whole["<LesHouchesEvents version=\"3.0\">\n".len()..]);
    let e = hostile(dir.path(), "big_header.lhe", big.as_bytes());
    assert!(
        e.ends_with(
            ":65540: the header is longer than 64 MiB and has no <init> (a <!-- comment in the header is never closed)"
        ),
        "{e}"
    );
}

/// A gzip bomb: 70 MiB of one line from a few hundred KB of gzip. Decompressed
/// as a stream, it stops at the 64 MiB line limit with an error.
#[test]
fn a_gzip_bomb_stops_at_the_line_limit() {
    let dir = tempdir();
    let mut enc = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast());
    enc.write_all(b"<LesHouchesEvents version=\"3.0\">\n<header>\n")
        .unwrap();
    let chunk = vec![b'x'; 1 << 20];
    for _ in 0..70 {
        enc.write_all(&chunk).unwrap();
    }
    enc.write_all(b"\n</header>\n").unwrap();
    let gz = enc.finish().unwrap();
    assert!(gz.len() < 1 << 20, "{} bytes", gz.len());
    let e = hostile(dir.path(), "bomb.lhe.gz", &gz);
    assert!(e.ends_with("bomb.lhe.gz:3: line longer than 64 MiB"), "{e}");
}
