//! What the fuzz targets check on every input. Every function here takes the raw bytes,
//! reads them with one reader until it says `Ok(false)` or fails, and panics only when an
//! invariant is broken; a reader error is a fine answer to a bad input, a panic never is.
//!
//! Invariants, on every event a reader hands out:
//! - event readers (LHE, HepMC2, HepMC3): [`Event::check_links`] is `Ok`, the signal vertex
//!   and the beams point into the arenas; the event written with the format's own writer
//!   (one event, then `finish`) reads back as exactly one event with the same numbers of
//!   particles and vertices (a writer may refuse an event with an error: that is fine), and
//!   after that first pass the writer's output is a fixed point (write, read, write again:
//!   the same bytes);
//! - Delphes-like readers (LHCO, object table, Scan): every object has a finite `pt >= 0`,
//!   a finite `eta` and mass, and an azimuth in (-pi, pi];
//! - detection ([`detect`]): the bytes go through `io::input::from_reader` (gzip detected and
//!   inflated), the format is detected from the head, and the matching reader is run with the
//!   checks above.
//!
//! The main crate's `tests/fuzz_regressions.rs` includes this file by path, so a minimised
//! input in `fixtures/fuzz/` is replayed through exactly these checks by `cargo test`.

use quirk_merge::io::delphes::{self, RecoEvent, RecoReader};
use quirk_merge::io::input::{self, Format};
use quirk_merge::io::{hepmc2, hepmc3, lhe, AnyReader, WriteOptions};
use quirk_merge::{Event, RunInfo};
use std::f64::consts::PI;

/// Check the links of an event a reader returned.
fn check_event(event: &Event) {
    if let Err(message) = event.check_links() {
        panic!("reader returned an event with broken links: {message}");
    }
    if let Some(v) = event.signal_vertex {
        assert!(
            v.index() < event.vertices.len(),
            "signal vertex {} of {}",
            v.0,
            event.vertices.len()
        );
    }
    for b in event.beams.iter().flatten() {
        assert!(
            b.index() < event.particles.len(),
            "beam particle {} of {}",
            b.0,
            event.particles.len()
        );
    }
}

/// One event written alone (then `finish`), or the writer's error.
type WriteFn = fn(&Event, &RunInfo) -> quirk_merge::Result<Vec<u8>>;
/// The one event of a writer's output, with the run information read with it; panics when
/// the output does not read back as exactly one event.
type ReadFn = fn(&[u8]) -> (Event, RunInfo);

/// A failed read-back, with the output that failed.
fn read_back_failed(format: &str, what: String, bytes: &[u8]) -> ! {
    panic!("{format} output {what}\n{}", String::from_utf8_lossy(bytes))
}

/// The [`WriteFn`] and [`ReadFn`] of one format module.
macro_rules! codec {
    ($write:ident, $read:ident, $fmt:ident) => {
        fn $write(event: &Event, run: &RunInfo) -> quirk_merge::Result<Vec<u8>> {
            let mut writer = $fmt::Writer::new(Vec::new(), WriteOptions::default());
            writer.write_event(event, run)?;
            writer.finish(run)
        }

        fn $read(bytes: &[u8]) -> (Event, RunInfo) {
            let name = stringify!($fmt);
            let mut reader = match $fmt::Reader::new(bytes, "round trip") {
                Ok(r) => r,
                Err(e) => read_back_failed(name, format!("does not read back: {e}"), bytes),
            };
            let mut event = Event::new();
            match reader.read_event(&mut event) {
                Ok(true) => {}
                Ok(false) => {
                    read_back_failed(name, "of one event reads back as none".into(), bytes)
                }
                Err(e) => read_back_failed(name, format!("does not read back: {e}"), bytes),
            }
            let mut after = Event::new();
            match reader.read_event(&mut after) {
                Ok(false) => {}
                Ok(true) => read_back_failed(name, "of one event reads back as two".into(), bytes),
                Err(e) => read_back_failed(name, format!("fails after its one event: {e}"), bytes),
            }
            (event, reader.run_info().clone())
        }
    };
}

codec!(write_lhe, read_lhe, lhe);
codec!(write_hepmc2, read_hepmc2, hepmc2);
codec!(write_hepmc3, read_hepmc3, hepmc3);

/// Write `event`, read it back and compare the particle and vertex counts; then check that
/// the writer has reached a fixed point: the event read back, written and read again, is
/// written as the same bytes. (The first pass may normalise, e.g. the LHE writer prints the
/// placeholders `0 9` for an absent lifetime and spin, read back as the numbers 0 and 9.)
fn round_trip(event: &Event, run: &RunInfo, write: WriteFn, read: ReadFn, format: &str) {
    let Ok(first) = write(event, run) else {
        return; // a writer may refuse an event
    };
    let counts = |e: &Event| (e.particles.len(), e.vertices.len());
    // The HepMC3 writer dissolves vertices without incoming particles (HepMC3's reader
    // refuses `V id status []`): they are not written, by design.
    let expected = |e: &Event| match format {
        "hepmc3" => (
            e.particles.len(),
            e.vertices.iter().filter(|v| !v.incoming.is_empty()).count(),
        ),
        _ => counts(e),
    };
    let (again, run_again) = read(&first);
    check_event(&again);
    assert_eq!(
        expected(event),
        counts(&again),
        "{format} round trip changed the (particle, vertex) counts\n{}",
        String::from_utf8_lossy(&first)
    );
    let rewrite = |e: &Event, r: &RunInfo, bytes: &[u8]| {
        write(e, r).unwrap_or_else(|err| {
            read_back_failed(
                format,
                format!("read back is refused by its own writer: {err}"),
                bytes,
            )
        })
    };
    let second = rewrite(&again, &run_again, &first);
    let (third_event, third_run) = read(&second);
    assert_eq!(
        counts(&again),
        counts(&third_event),
        "{format} second round trip changed the (particle, vertex) counts\n{}",
        String::from_utf8_lossy(&second)
    );
    let third = rewrite(&third_event, &third_run, &second);
    assert_same_text(&second, &third, format);
}

/// Panic with the first differing line when a rewrite differs from the first write.
fn assert_same_text(first: &[u8], second: &[u8], format: &str) {
    if first == second {
        return;
    }
    let lines = |b: &[u8]| -> Vec<String> {
        b.split(|&c| c == b'\n')
            .map(|l| String::from_utf8_lossy(l).into_owned())
            .collect()
    };
    let (a, b) = (lines(first), lines(second));
    let line = a
        .iter()
        .zip(&b)
        .position(|(x, y)| x != y)
        .unwrap_or(a.len().min(b.len()));
    panic!(
        "{format} output read back, written and read again, is written differently from line {}:\n  first:  {:?}\n  second: {:?}\n--- first output ---\n{}\n--- second output ---\n{}",
        line + 1,
        a.get(line),
        b.get(line),
        String::from_utf8_lossy(first),
        String::from_utf8_lossy(second),
    );
}

/// Read every event of an event reader, checking each (and its round trip).
macro_rules! event_target {
    ($(#[$doc:meta])* $name:ident, $fmt:ident, $write:ident, $read:ident) => {
        $(#[$doc])*
        pub fn $name(data: &[u8]) {
            let Ok(mut reader) = $fmt::Reader::new(data, "fuzz") else {
                return;
            };
            let mut event = Event::new();
            while let Ok(true) = reader.read_event(&mut event) {
                check_event(&event);
                round_trip(&event, reader.run_info(), $write, $read, stringify!($fmt));
            }
        }
    };
}

event_target!(
    /// LHE: `io::lhe::Reader`, links, and the LHE writer round trip.
    lhe,
    lhe,
    write_lhe,
    read_lhe
);
event_target!(
    /// HepMC2 IO_GenEvent: `io::hepmc2::Reader`, links, and the HepMC2 writer round trip.
    hepmc2,
    hepmc2,
    write_hepmc2,
    read_hepmc2
);
event_target!(
    /// HepMC3 Asciiv3: `io::hepmc3::Reader`, links, and the HepMC3 writer round trip.
    hepmc3,
    hepmc3,
    write_hepmc3,
    read_hepmc3
);

/// Check the objects of a reconstructed event.
fn check_reco(event: &RecoEvent) {
    for (i, o) in event.objects.iter().enumerate() {
        assert!(
            o.pt.is_finite() && o.pt >= 0.0,
            "object {i}: pt {} is not a finite number >= 0",
            o.pt
        );
        assert!(o.eta.is_finite(), "object {i}: eta {} not finite", o.eta);
        assert!(o.mass.is_finite(), "object {i}: mass {} not finite", o.mass);
        assert!(
            o.phi > -PI && o.phi <= PI,
            "object {i}: phi {} not in (-pi, pi]",
            o.phi
        );
    }
}

/// Read every event of a Delphes-like reader, checking each.
macro_rules! reco_target {
    ($(#[$doc:meta])* $name:ident, $fmt:ident) => {
        $(#[$doc])*
        pub fn $name(data: &[u8]) {
            let Ok(mut reader) = delphes::$fmt::Reader::new(data, "fuzz") else {
                return;
            };
            let mut event = RecoEvent::default();
            while let Ok(true) = reader.read_event(&mut event) {
                check_reco(&event);
            }
        }
    };
}

reco_target!(
    /// LHCO (root2lhco / PGS text): `io::delphes::lhco::Reader`.
    lhco,
    lhco
);
reco_target!(
    /// Object tables (CSV / TSV): `io::delphes::table::Reader`.
    table,
    table
);
reco_target!(
    /// ROOT `TTree::Scan` dumps: `io::delphes::scan::Reader`.
    scan,
    scan
);

/// Format detection and gzip: `io::input::from_reader`, [`input::detect`] (else
/// [`delphes::detect_reco`]) on the head, then [`AnyReader`] or [`RecoReader`] with the
/// checks above (no round trip here: the format targets do that).
pub fn detect(data: &[u8]) {
    let raw = Box::new(std::io::Cursor::new(data.to_vec()));
    let Ok(mut input) = input::from_reader(raw, "fuzz", None) else {
        return;
    };
    let (format, reco) = match input::fill_at_least(&mut input.reader, 4096) {
        Ok(head) => (input::detect(head), delphes::detect_reco(head)),
        Err(_) => return,
    };
    match format {
        Some(f @ (Format::Lhe | Format::HepMC2 | Format::HepMC3)) => {
            let Ok(mut reader) = AnyReader::new(input, f) else {
                return;
            };
            let mut event = Event::new();
            while let Ok(true) = reader.read_event(&mut event) {
                check_event(&event);
            }
        }
        _ => {
            let Some(r) = reco else {
                return;
            };
            let Ok(mut reader) = RecoReader::new(input, r) else {
                return;
            };
            assert_eq!(reader.format(), r);
            let mut event = RecoEvent::default();
            while let Ok(true) = reader.read_event(&mut event) {
                check_reco(&event);
            }
        }
    }
}

/// `quirk-convert --threads` in pieces ([`quirk_merge::convert`] with `piece_bytes`): an
/// event file (HepMC2, HepMC3, LHE; gzip or not) converted to HepMC3 on one thread and on
/// two, with pieces of 1-64 bytes (from the first byte of the input) and of 4 kB, gives the
/// same bytes and summary, or the same error.
pub fn pieces(data: &[u8]) {
    use quirk_merge::convert::{self, ConvertOptions};
    use std::sync::atomic::{AtomicU64, Ordering};
    static RUN: AtomicU64 = AtomicU64::new(0);
    let dir = std::env::temp_dir().join(format!(
        "quirk-fuzz-pieces-{}-{}",
        std::process::id(),
        RUN.fetch_add(1, Ordering::Relaxed)
    ));
    if std::fs::create_dir_all(&dir).is_err() {
        return;
    }
    let (input, output) = (dir.join("in"), dir.join("out.hepmc3"));
    let (input, output) = (input.to_str().unwrap(), output.to_str().unwrap());
    let detected = std::fs::write(input, data)
        .ok()
        .and_then(|()| input::open_detect(input).ok())
        .map(|(_, f)| f);
    if matches!(
        detected,
        Some(Format::HepMC2 | Format::HepMC3 | Format::Lhe)
    ) {
        let run = |threads: usize, piece_bytes: usize| {
            let _ = std::fs::remove_file(output);
            let opts = ConvertOptions {
                to: Some(Format::HepMC3),
                threads,
                piece_bytes,
                ..Default::default()
            };
            convert::convert(&[input.to_string()], output, &opts)
                .map(|s| (s, std::fs::read(output).unwrap_or_default()))
                .map_err(|e| e.to_string())
        };
        let one = run(1, 0);
        let small = 1 + usize::from(data.first().copied().unwrap_or(0) % 64);
        for piece_bytes in [small, 4096] {
            let many = run(2, piece_bytes);
            match (&one, &many) {
                (Ok(a), Ok(b)) => assert!(
                    a == b,
                    "pieces of {piece_bytes}: {:?} and {} bytes against {:?} and {} bytes",
                    b.0,
                    b.1.len(),
                    a.0,
                    a.1.len()
                ),
                (Err(a), Err(b)) => assert_eq!(a, b, "pieces of {piece_bytes}"),
                _ => panic!(
                    "pieces of {piece_bytes}: {:?} against {:?}",
                    many.as_ref().map(|x| &x.0),
                    one.as_ref().map(|x| &x.0)
                ),
            }
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}
