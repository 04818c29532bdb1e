//! Inputs the fuzzers found (minimised, in `fixtures/fuzz/<target>/`), replayed through the
//! fuzz targets' own checks (`fuzz/src/harness.rs`, included here by path), plus what each
//! reader must now answer for them.

#[path = "../fuzz/src/harness.rs"]
#[allow(dead_code)]
mod harness;

use quirk_merge::io::{hepmc3, lhe};
use quirk_merge::Event;
use std::path::PathBuf;

fn fixtures() -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/fuzz"))
}

/// The bytes of `fixtures/fuzz/<target>/<name>`.
fn fixture(target: &str, name: &str) -> Vec<u8> {
    let path = fixtures().join(target).join(name);
    std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// Every fixture, through the harness of the target named by its directory.
#[test]
fn every_fixture_passes_its_target() {
    let mut seen = 0;
    let mut dirs: Vec<_> = std::fs::read_dir(fixtures())
        .expect("fixtures/fuzz")
        .map(|e| e.expect("entry").path())
        .collect();
    dirs.sort();
    for dir in dirs.into_iter().filter(|d| d.is_dir()) {
        let target = dir.file_name().unwrap().to_string_lossy().into_owned();
        let run = target_fn(&target);
        let mut files: Vec<_> = std::fs::read_dir(&dir)
            .expect("target dir")
            .map(|e| e.expect("entry").path())
            .collect();
        files.sort();
        for file in files {
            let data = std::fs::read(&file).expect("fixture");
            eprintln!("replaying {}", file.display());
            run(&data);
            seen += 1;
        }
    }
    assert_eq!(seen, FIXTURES, "fixtures/fuzz holds {seen} inputs");
}

/// LHE header lines ending in `\r\r\r\n` (the fuzzer made them from CRLF lines): the line
/// reader stripped one `\r`, the header was kept with the others and written back with `\n`,
/// so each read and write lost one more `\r` and the output never settled. Now every `\r`
/// before the `\n` is part of the line end.
#[test]
fn lhe_header_line_ending_in_several_crs() {
    let data = fixture("lhe", "header_line_ends_in_crs.lhe");
    let reader = lhe::Reader::new(&data[..], "t").expect("reads");
    let header = &reader.run_info().lhe.as_ref().expect("LHE run").header;
    assert_eq!(header, "<!-- CRs before the line end -->\n");
    harness::lhe(&data);
}

/// Text before `</init>` on the line that closes the init block (`  <event</init>`, found by
/// the fuzzer in CI; `x</init></init>`): it was kept as a line of the block and written on a
/// line of its own, then `</init>` on the next, so the second read met an `<event` tag inside
/// the block (an error) or a stray `</init>` after it. Now the closing line keeps its `</init>`
/// and the writer closes the block on that same line: the bytes come back as they were.
#[test]
fn lhe_text_before_init_close_on_its_line() {
    for (name, line) in [
        ("event_tag_start_before_init_close.lhe", "  <event</init>"),
        ("init_closed_twice_on_a_line.lhe", "x</init></init>"),
    ] {
        let data = fixture("lhe", name);
        let mut r = lhe::Reader::new(&data[..], "t").expect("reads");
        let mut events = Vec::new();
        let mut e = Event::new();
        while r.read_event(&mut e).expect("reads") {
            events.push(e.clone());
        }
        let run = r.run_info().clone();
        let mut w = lhe::Writer::new(Vec::new(), quirk_merge::io::WriteOptions::default());
        for e in &events {
            w.write_event(e, &run).expect("writes");
        }
        let out = w.finish(&run).expect("finishes");
        let text = String::from_utf8(out).expect("UTF-8");
        assert!(
            text.lines().any(|l| l == line)
                && text.matches("</init>").count() == line.matches("</init>").count(),
            "{name}: the closing line is not kept:\n{text}"
        );
        harness::lhe(&data);
    }
}

/// `<init<init>` and `  <event n <init>` (found by the fuzzer in session 9): the text before
/// the `<init>` tag became a header line of its own, which read back differently. Ending in
/// `<init` (the first `<init` is no tag: a `<` follows it), it opened the block one line early
/// (an unclosed `<init>` tag); `<header<init>` would have opened a header around the block; an
/// `<event` tag is an event before `<init>`. Such lines are now refused on the first read,
/// with the line and the text in the message, as the second read refused them.
#[test]
fn lhe_tag_cut_off_by_the_init_tag_is_refused() {
    let data = fixture("lhe", "init_tag_cut_off_by_init.lhe");
    let err = lhe::Reader::new(&data[..], "t").err().expect("refused");
    assert_eq!(
        err.to_string(),
        "t:2: a broken tag before the <init> tag: '<init'"
    );
    let text = String::from_utf8(data.clone()).unwrap();
    let header = text.replace("<init<init>", "<header<init>");
    let err = lhe::Reader::new(header.as_bytes(), "t")
        .err()
        .expect("refused");
    assert!(err.to_string().contains("'<header'"), "{err}");
    let data2 = fixture("lhe", "event_tag_before_init_on_its_line.lhe");
    let err = lhe::Reader::new(&data2[..], "t").err().expect("refused");
    assert_eq!(err.to_string(), "t:2: expected <init> before '<event n'");
    harness::lhe(&data2);
    // text before the tag that reads back the same is kept, as before
    let fine = text.replace("<init<init>", "<!-- a comment --> <init>");
    let r = lhe::Reader::new(fine.as_bytes(), "t").expect("reads");
    let header = &r.run_info().lhe.as_ref().expect("LHE run").header;
    assert_eq!(header, "<!-- a comment --> \n");
    harness::lhe(&data);
}

/// `<rwgt</event>` (found by the fuzz smoke in CI, session 16): `<rwgt` is no tag there (a `<`
/// follows it), so the reader kept it as a trailer line and the writer put it on a line of its
/// own, where it read back as an unclosed `<rwgt>` tag. Such a line is now refused on the first
/// read, as the second read refused it; other text before `</event>` is kept as before.
#[test]
fn lhe_tag_cut_off_by_the_event_close_is_refused() {
    let data = fixture("lhe", "rwgt_tag_cut_off_by_event_close.lhe");
    let read_all = |bytes: &[u8]| -> Result<usize, String> {
        let mut r = lhe::Reader::new(bytes, "t").map_err(|e| e.to_string())?;
        let mut e = Event::new();
        let mut n = 0;
        while r.read_event(&mut e).map_err(|e| e.to_string())? {
            n += 1;
        }
        Ok(n)
    };
    let err = read_all(&data).expect_err("refused");
    assert_eq!(
        err,
        "t:13 (event 1): a tag is cut off by </event> (expected `>` before it)"
    );
    let text = String::from_utf8(data.clone()).unwrap();
    for cut in ["<weights</event>", "</event</event>", "  <event</event>"] {
        let bad = text.replace("<rwgt</event>", cut);
        assert!(read_all(bad.as_bytes()).is_err(), "{cut} is read");
    }
    for fine in ["<rwgt/></event>", "<rwgtx</event>", "text</event>"] {
        let ok = text.replace("<rwgt</event>", fine);
        assert_eq!(read_all(ok.as_bytes()), Ok(1), "{fine}");
    }
    harness::lhe(&data);
}

/// HepMC3 attributes repeated on one vertex (`A -5 weights`, twice) or particle: the reader
/// understood the first copy and kept the second verbatim, the writer put verbatim attributes
/// before the understood ones, so the two values swapped on every read and write. Now the last
/// copy is the understood one (as in HepMC3) and the earlier copies are dropped (HepMC3 keeps
/// one value per name and object; see the next test for why they are not kept verbatim).
#[test]
fn hepmc3_repeated_vertex_and_particle_attributes() {
    let data = fixture("hepmc3", "repeated_vertex_and_particle_attributes.hepmc3");
    let mut reader = hepmc3::Reader::new(&data[..], "t").expect("header");
    let mut event = Event::new();
    assert!(reader.read_event(&mut event).expect("event"));
    assert_eq!(event.vertices[0].weights, vec![10.0]);
    assert_eq!(event.particles[0].theta, 0.25);
    assert!(event.attributes.is_empty(), "{:?}", event.attributes);
    harness::hepmc3(&data);
}

/// `A 1 theta 0` twice, then `A 1 theta .0`: the last copy was understood (theta 0, the
/// default, which the writer does not write) and the two before it kept verbatim; read back,
/// the last verbatim copy became the understood one and vanished from the output, so every
/// read and write lost one copy and the output never settled. Superseded copies are now
/// dropped on reading, and the event is written the same way every time.
#[test]
fn hepmc3_repeated_attribute_with_the_default_value() {
    let data = fixture("hepmc3", "repeated_theta_with_the_default_value.hepmc3");
    let mut reader = hepmc3::Reader::new(&data[..], "t").expect("header");
    let mut event = Event::new();
    assert!(reader.read_event(&mut event).expect("event"));
    assert_eq!(event.particles[0].theta, 0.0);
    assert!(event.attributes.is_empty(), "{:?}", event.attributes);
    harness::hepmc3(&data);
}

/// A HepMC3 vertex whose incoming list is empty (`[\f]`: only blanks inside): the reader
/// takes it, the writer dissolves it by design (HepMC3's reader refuses `V id status []`), so
/// the round trip has one vertex fewer; the harness asserted equal counts and reported a crash.
/// Now it expects the dissolved vertices to be missing, and the particles to be all there.
#[test]
fn hepmc3_vertex_without_incoming_particles_is_dissolved() {
    use quirk_merge::io::WriteOptions;
    let data = fixture("hepmc3", "vertex_without_incoming_particles.hepmc3");
    let mut reader = hepmc3::Reader::new(&data[..], "t").expect("header");
    let mut event = Event::new();
    assert!(reader.read_event(&mut event).expect("event"));
    assert_eq!((event.particles.len(), event.vertices.len()), (2, 1));
    assert!(event.vertices[0].incoming.is_empty());
    let mut writer = hepmc3::Writer::new(Vec::new(), WriteOptions::default());
    writer
        .write_event(&event, reader.run_info())
        .expect("write");
    let out = writer.finish(reader.run_info()).expect("finish");
    let text = String::from_utf8(out).unwrap();
    assert!(!text.lines().any(|l| l.starts_with("V ")), "{text}");
    assert!(text.lines().any(|l| l.starts_with("P 2 0 21 ")), "{text}");
    harness::hepmc3(&data);
}

/// Replay a whole corpus directory without cargo-fuzz (triage aid, not run by default):
/// `FUZZ_TARGET=lhe FUZZ_DIR=fuzz/corpus/lhe cargo test --test fuzz_regressions -- --ignored`.
#[test]
#[ignore]
fn replay_corpus_directory() {
    let target = std::env::var("FUZZ_TARGET").expect("FUZZ_TARGET=<target>");
    let dir = std::env::var("FUZZ_DIR").expect("FUZZ_DIR=<directory>");
    let run = target_fn(&target);
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .expect("FUZZ_DIR")
        .map(|e| e.expect("entry").path())
        .collect();
    files.sort();
    assert!(!files.is_empty(), "{dir} is empty");
    let mut failed = 0;
    std::panic::set_hook(Box::new(|_| {}));
    for file in &files {
        let data = std::fs::read(file).expect("input");
        if let Err(e) = std::panic::catch_unwind(|| run(&data)) {
            let message = e
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| e.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_default();
            let first = message.lines().next().unwrap_or("");
            println!("FAILED {}: {first}", file.display());
            failed += 1;
        }
    }
    let _ = std::panic::take_hook();
    assert_eq!(
        failed,
        0,
        "{failed} of {} inputs of {dir} fail",
        files.len()
    );
    eprintln!("{} inputs of {dir} pass the {target} checks", files.len());
}

/// The harness function of a fuzz target.
fn target_fn(target: &str) -> fn(&[u8]) {
    match target {
        "lhe" => harness::lhe,
        "hepmc2" => harness::hepmc2,
        "hepmc3" => harness::hepmc3,
        "lhco" => harness::lhco,
        "table" => harness::table,
        "scan" => harness::scan,
        "detect" => harness::detect,
        "pieces" => harness::pieces,
        other => panic!("{other}: no such fuzz target"),
    }
}

/// Number of minimised inputs in `fixtures/fuzz/` (update when adding one).
const FIXTURES: usize = 10;
