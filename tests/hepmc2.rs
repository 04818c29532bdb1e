//! HepMC2 reader and writer on the shared corpus: event counts and outcomes as
//! MANIFEST.md states, exact round trips, Delphes rules, truncation at every
//! offset, and a speed measurement (`cargo test --release --test hepmc2 -- --ignored --nocapture`).

mod common;

use common::{corpus_dir, same_event};
use quirk_merge::event::{LengthUnit, MomentumUnit};
use quirk_merge::io::hepmc2::{check_delphes_rules, Reader, Writer};
use quirk_merge::io::input::{detect, Format};
use quirk_merge::io::{FloatStyle, WriteOptions};
use quirk_merge::{Error, Event, FourVector, Particle, ParticleId, RunInfo, Vertex, VertexId};
use std::path::Path;

/// Every HepMC2 file of the corpus with its event count (MANIFEST.md).
const HEPMC2_FILES: &[(&str, usize)] = &[
    ("hepmc3-tests/inputIO1.hepmc", 100),
    ("hepmc3-tests/inputIO6.hepmc", 9),
    ("hepmc3-tests/inputIO8.hepmc", 100),
    ("hepmc3-tests/inputSherpa140Crash.hepmc", 1),
    ("hepmc3-tests/inputSingleVertexHepMC2.hepmc", 1),
    ("hepmc3-tests/inputMultipleCopies2.hepmc", 1),
    ("hepmc3-tests/inputConvert1.hepmc", 6),
    ("hepmc-pitfalls/h01_baseline.hepmc", 2),
    ("hepmc-pitfalls/h02_no_footer_no_newline.hepmc", 2),
    ("hepmc-pitfalls/h04_crlf.hepmc", 2),
    ("hepmc-pitfalls/h05_F_line_7_fields.hepmc", 2),
    ("hepmc-pitfalls/h06_tabs.hepmc", 2),
    ("hepmc-pitfalls/h07_double_space.hepmc", 2),
];

/// Events with the run information as it stood after each one.
type Read = (Vec<(Event, RunInfo)>, Option<Error>);

fn read_text(text: &[u8], name: &str) -> Read {
    let mut reader = match Reader::new(text, name) {
        Ok(r) => r,
        Err(e) => return (Vec::new(), Some(e)),
    };
    let mut out = Vec::new();
    let mut event = Event::new();
    loop {
        match reader.read_event(&mut event) {
            Ok(true) => out.push((event.clone(), reader.run_info().clone())),
            Ok(false) => return (out, None),
            Err(e) => return (out, Some(e)),
        }
    }
}

fn read_ok(text: &[u8], name: &str) -> Vec<(Event, RunInfo)> {
    let (events, err) = read_text(text, name);
    if let Some(e) = err {
        panic!("{name}: {e}");
    }
    events
}

fn load(dir: &Path, rel: &str) -> Vec<u8> {
    std::fs::read(dir.join(rel)).unwrap_or_else(|e| panic!("{rel}: {e}"))
}

fn write_all(events: &[(Event, RunInfo)], options: WriteOptions) -> Result<Vec<u8>, Error> {
    let mut writer = Writer::new(Vec::new(), options);
    for (event, run) in events {
        writer.write_event(event, run)?;
    }
    let empty = RunInfo::default();
    writer.finish(events.last().map_or(&empty, |(_, r)| r))
}

#[test]
fn corpus_files_read_with_the_manifest_counts() {
    let Some(dir) = corpus_dir() else { return };
    for &(rel, count) in HEPMC2_FILES {
        let text = load(&dir, rel);
        assert_eq!(detect(&text), Some(Format::HepMC2), "{rel}");
        let events = read_ok(&text, rel);
        assert_eq!(events.len(), count, "{rel}");
        for (e, _) in &events {
            e.check_links().unwrap_or_else(|m| panic!("{rel}: {m}"));
        }
    }
}

#[test]
fn open_reader_detects_and_reads_hepmc2() {
    let Some(dir) = corpus_dir() else { return };
    let path = dir.join("hepmc-pitfalls/h02_no_footer_no_newline.hepmc");
    let mut reader = quirk_merge::io::open_reader(path.to_str().unwrap()).unwrap();
    assert_eq!(reader.format(), Format::HepMC2);
    let mut event = Event::new();
    let mut n = 0;
    while reader.read_event(&mut event).unwrap() {
        n += 1;
    }
    assert_eq!(n, 2);
    assert_eq!(reader.run_info().weight_names, vec!["0"]);
}

#[test]
fn corpus_totals_and_values() {
    let Some(dir) = corpus_dir() else { return };
    // (file, vertices, particles) summed over events, from grep -c '^V' / '^P'.
    for (rel, nv, np) in [
        ("hepmc3-tests/inputIO1.hepmc", 700, 1200),
        ("hepmc3-tests/inputIO6.hepmc", 2232, 4135),
        ("hepmc3-tests/inputSherpa140Crash.hepmc", 51, 120),
        ("hepmc3-tests/inputMultipleCopies2.hepmc", 357, 1046),
        ("hepmc3-tests/inputConvert1.hepmc", 1640, 4654),
    ] {
        let events = read_ok(&load(&dir, rel), rel);
        let v: usize = events.iter().map(|(e, _)| e.vertices.len()).sum();
        let p: usize = events.iter().map(|(e, _)| e.particles.len()).sum();
        assert_eq!((v, p), (nv, np), "{rel}");
    }

    let h01 = read_ok(&load(&dir, "hepmc-pitfalls/h01_baseline.hepmc"), "h01");
    let (e, run) = &h01[0];
    assert_eq!(run.format_version, "3.02.01");
    assert_eq!(run.weight_names, vec!["0"]);
    assert_eq!(e.number, 0);
    assert_eq!(e.mpi, Some(0));
    assert_eq!(e.scale, Some(91.88128));
    assert_eq!(e.alpha_qcd, Some(0.129844));
    assert_eq!(e.alpha_qed, Some(0.007818181));
    assert_eq!(e.process_id, Some(221));
    assert_eq!(e.signal_vertex, None); // barcode 0
    assert_eq!(e.vertices.len(), 7);
    assert_eq!(e.particles.len(), 12);
    assert_eq!(e.beams, [Some(ParticleId(0)), Some(ParticleId(3))]); // 10001, 10004
    assert_eq!(e.weights, vec![1.0]);
    assert_eq!(
        (e.momentum_unit, e.length_unit),
        (MomentumUnit::GeV, LengthUnit::Mm)
    );
    let xs = e.cross_section.as_ref().unwrap();
    assert_eq!(
        (xs.value.as_slice(), xs.error.as_slice()),
        (&[2644.22551][..], &[2644.22551][..])
    );
    assert_eq!((xs.accepted_events, xs.attempted_events), (-1, -1));
    assert_eq!(
        e.heavy_ion.as_deref(),
        Some("78 62 51 89 0 0 0 0 0 9.670873e+00 0.000000e+00 0.000000e+00 0.000000e+00")
    );
    let pdf = e.pdf.as_ref().unwrap();
    assert_eq!(pdf.parton_id, [11, -11]);
    assert_eq!(pdf.x, [0.997420767, 0.999999975]);
    assert_eq!(pdf.pdf_id, Some([0, 0]));
    let p1 = &e.particles[1]; // P 10002 11 0 0 4.5881355265109356e+01 .. 61 0 0 -3 0
    assert_eq!((p1.barcode, p1.pdg_id, p1.status), (10002, 11, 61));
    assert_eq!(p1.momentum.pz, 45.881355265109356);
    assert_eq!(p1.production_vertex, Some(VertexId(0)));
    assert_eq!(e.vertices[p1.end_vertex.unwrap().index()].barcode, -3);
    assert_eq!(e.vertices[0].incoming.as_slice(), &[ParticleId(0)]);
    assert_eq!(
        e.vertices[0].outgoing.as_slice(),
        &[ParticleId(1), ParticleId(2)]
    );

    // The pitfall variants hold the same events as the baseline.
    for rel in [
        "hepmc-pitfalls/h02_no_footer_no_newline.hepmc",
        "hepmc-pitfalls/h04_crlf.hepmc",
        "hepmc-pitfalls/h06_tabs.hepmc",
        "hepmc-pitfalls/h07_double_space.hepmc",
        "hepmc-pitfalls/h05_F_line_7_fields.hepmc",
    ] {
        let other = read_ok(&load(&dir, rel), rel);
        assert_eq!(other.len(), h01.len());
        for (k, ((a, _), (b, _))) in h01.iter().zip(&other).enumerate() {
            let mut a = a.clone();
            if rel.contains("h05") && k == 0 {
                // only the first event's F line has 7 fields
                assert_eq!(b.pdf.as_ref().unwrap().pdf_id, None);
                a.pdf.as_mut().unwrap().pdf_id = None;
            }
            same_event(&a, b).unwrap_or_else(|m| panic!("{rel} event {k}: {m}"));
        }
    }

    let io6 = read_ok(&load(&dir, "hepmc3-tests/inputIO6.hepmc"), "io6");
    assert_eq!(io6[0].1.format_version, "2.06.09");
    assert_eq!(io6[0].1.weight_names, vec!["Default"]);
    assert_eq!(io6[0].0.vertices.len(), 283);
    assert_eq!(
        io6[0].0.particles[0].flows.as_slice(),
        &[(1, 501), (2, 504)]
    );

    let conv = read_ok(&load(&dir, "hepmc3-tests/inputConvert1.hepmc"), "convert1");
    let names = &conv[0].1.weight_names;
    assert_eq!(names.len(), 146);
    assert_eq!(conv[0].0.weights.len(), 146);
    assert_eq!(
        names[3],
        "MUR1_MUF1_PDF13000 absolutely nasty( weight name  "
    );

    let mc2 = read_ok(
        &load(&dir, "hepmc3-tests/inputMultipleCopies2.hepmc"),
        "mc2",
    );
    let (e, run) = &mc2[0];
    assert_eq!(run.format_version, "2.01.04");
    assert_eq!(e.mpi, Some(65));
    assert_eq!(e.weights, vec![0.3456, 0.98563, 0.98596]);
    assert_eq!(e.pdf.as_ref().unwrap().pdf_id, None);
    assert_eq!(e.beams, [Some(ParticleId(0)), Some(ParticleId(4))]); // barcodes 1 and 2
    assert_eq!(e.heavy_ion.as_deref(), Some("0 0 0 0 0 0 0 0 0 0 0 0 0"));

    let sherpa = read_ok(
        &load(&dir, "hepmc3-tests/inputSherpa140Crash.hepmc"),
        "sherpa",
    );
    let e = &sherpa[0].0;
    assert_eq!(e.vertices[0].weights, vec![1.0]);
    assert_eq!(e.vertices[0].status, 6);
    assert_eq!(e.vertices[e.signal_vertex.unwrap().index()].barcode, -5);

    let single = read_ok(
        &load(&dir, "hepmc3-tests/inputSingleVertexHepMC2.hepmc"),
        "single",
    );
    let e = &single[0].0;
    assert_eq!(e.vertices.len(), 1);
    assert_eq!(e.vertices[0].outgoing.len(), 120);
    assert_eq!(e.length_unit, LengthUnit::Cm);
    assert_eq!(e.particles[0].flows.as_slice(), &[(0, -193671248), (1, -1)]);
}

#[test]
fn h03_reads_the_complete_event_then_fails_clearly() {
    let Some(dir) = corpus_dir() else { return };
    let rel = "hepmc-pitfalls/h03_truncated_last_event.hepmc";
    let (events, err) = read_text(&load(&dir, rel), rel);
    assert_eq!(events.len(), 1);
    let h01 = read_ok(&load(&dir, "hepmc-pitfalls/h01_baseline.hepmc"), "h01");
    same_event(&h01[0].0, &events[0].0).unwrap();
    match err {
        Some(Error::Truncated { pos, message }) => {
            assert!(pos.source.contains("h03"));
            assert_eq!((pos.line, pos.event), (35, 2));
            assert!(
                message.contains("incomplete event (E line 28)"),
                "{message}"
            );
        }
        other => panic!("expected a truncation error, got {other:?}"),
    }
}

#[test]
fn h08_is_hepmc3_and_rejected_clearly() {
    let Some(dir) = corpus_dir() else { return };
    let rel = "hepmc-pitfalls/h08_asciiv3_input.hepmc";
    let text = load(&dir, rel);
    assert_eq!(detect(&text), Some(Format::HepMC3));
    match Reader::new(&text[..], rel) {
        Err(Error::Parse { pos, message }) => {
            assert_eq!(pos.line, 2);
            assert!(message.contains("HepMC3 (Asciiv3)"), "{message}");
        }
        Err(e) => panic!("unexpected error {e}"),
        Ok(_) => panic!("HepMC3 file accepted by the HepMC2 reader"),
    }
}

#[test]
fn round_trip_is_exact_and_obeys_delphes_rules() {
    let Some(dir) = corpus_dir() else { return };
    for &(rel, count) in HEPMC2_FILES {
        let events = read_ok(&load(&dir, rel), rel);
        for style in [FloatStyle::Shortest, FloatStyle::Scientific(16)] {
            let options = WriteOptions {
                float_style: style,
                ..Default::default()
            };
            let text = write_all(&events, options).unwrap_or_else(|e| panic!("{rel}: {e}"));
            check_delphes_rules(&text).unwrap_or_else(|m| panic!("{rel} ({style:?}): {m}"));
            assert_eq!(
                write_all(&events, options).unwrap(),
                text,
                "{rel}: writing twice differs"
            );
            let back = read_ok(&text, "written");
            assert_eq!(back.len(), count, "{rel}");
            for (k, ((a, ra), (b, rb))) in events.iter().zip(&back).enumerate() {
                same_event(a, b).unwrap_or_else(|m| panic!("{rel} ({style:?}) event {k}: {m}"));
                assert_eq!(ra.weight_names, rb.weight_names, "{rel} event {k}");
            }
            assert_eq!(back[0].1.format_version, "2.06.09");
        }
    }
}

#[test]
fn written_text_of_a_file_is_stable_through_a_second_round() {
    let Some(dir) = corpus_dir() else { return };
    let rel = "hepmc3-tests/inputIO6.hepmc";
    let events = read_ok(&load(&dir, rel), rel);
    let once = write_all(&events, WriteOptions::default()).unwrap();
    let twice = write_all(&read_ok(&once, "once"), WriteOptions::default()).unwrap();
    assert_eq!(once, twice);
}

/// Read a prefix of `text`: no panic; every event returned before an error (or
/// the end) equals the full file's event at that place.
fn check_prefix(text: &[u8], cut: usize, full: &[(Event, RunInfo)], name: &str) {
    let (events, err) = read_text(&text[..cut], name);
    assert!(
        events.len() <= full.len(),
        "{name} cut at {cut}: more events than the file"
    );
    for (k, ((a, _), (b, _))) in full.iter().zip(&events).enumerate() {
        same_event(a, b).unwrap_or_else(|m| panic!("{name} cut at {cut}, event {k}: {m}"));
    }
    if let Some(e) = err {
        assert!(
            matches!(e, Error::Truncated { .. } | Error::Parse { .. }),
            "{name} cut at {cut}: {e:?}"
        );
        assert!(e.to_string().starts_with(name), "{e}");
    }
}

#[test]
fn truncation_at_every_offset_of_h01() {
    let Some(dir) = corpus_dir() else { return };
    let text = load(&dir, "hepmc-pitfalls/h01_baseline.hepmc");
    let full = read_ok(&text, "h01");
    let mut errors = 0;
    let mut complete_runs = 0;
    for cut in 0..=text.len() {
        check_prefix(&text, cut, &full, "h01");
        let (events, err) = read_text(&text[..cut], "h01");
        if err.is_some() {
            errors += 1;
        } else {
            complete_runs += 1;
            assert!(events.len() <= 2);
        }
    }
    // Clean cuts, each with and without its newline: after the START line (0 events),
    // after each event's last P line (1 and 2 events), after the footer: 8 offsets.
    assert_eq!(complete_runs, 8, "cuts that read without error");
    assert_eq!(errors, text.len() + 1 - 8);
}

#[test]
fn truncation_at_many_offsets_of_input_io1() {
    let Some(dir) = corpus_dir() else { return };
    let text = load(&dir, "hepmc3-tests/inputIO1.hepmc");
    let full = read_ok(&text, "inputIO1");
    let mut cuts: Vec<usize> = (0..text.len()).step_by(97).collect();
    // Around every line end of the first 300 lines and of the last 30.
    let ends: Vec<usize> = memchr::memchr_iter(b'\n', &text).collect();
    for &e in ends.iter().take(300).chain(ends.iter().rev().take(30)) {
        cuts.extend([e.saturating_sub(1), e, e + 1, e + 2]);
    }
    cuts.retain(|&c| c <= text.len());
    for cut in cuts {
        check_prefix(&text, cut, &full, "inputIO1");
    }
}

fn two_body_event() -> Event {
    // Built by hand: no barcodes; the incoming particle has no production vertex.
    let mut e = Event::new();
    e.number = 42;
    let v1 = e.add_vertex(Vertex::default());
    let v2 = e.add_vertex(Vertex {
        position: FourVector::new(0.1, 0.2, 0.3, 0.4),
        ..Default::default()
    });
    let z = e.add_particle(Particle::new(
        23,
        2,
        FourVector::new(0.0, 0.0, 10.0, 91.7),
        91.1876,
    ));
    let mu1 = e.add_particle(Particle::new(
        13,
        1,
        FourVector::new(40.0, 0.0, 5.0, 45.0),
        0.105,
    ));
    let beam = e.add_particle(Particle::new(
        2212,
        4,
        FourVector::new(0.0, 0.0, 6500.0, 6500.0),
        0.938,
    ));
    let mu2 = e.add_particle(Particle::new(
        -13,
        1,
        FourVector::new(-40.0, 0.0, 5.0, 45.0),
        0.105,
    ));
    e.add_incoming(v1, beam);
    e.add_outgoing(v1, z);
    e.add_incoming(v2, z);
    e.add_outgoing(v2, mu1);
    e.add_outgoing(v2, mu2);
    e.signal_vertex = Some(v2);
    e.beams = [Some(beam), None];
    e.weights = vec![1.0, 0.5, 2.0];
    e
}

#[test]
fn writer_numbers_barcodes_and_orders_orphans_first() {
    let e = two_body_event();
    let run = RunInfo {
        weight_names: vec!["nominal".into(), "mu_R\\2".into()],
        ..Default::default()
    };
    let mut w = Writer::new(Vec::new(), WriteOptions::default());
    w.write_event(&e, &run).unwrap();
    let text = String::from_utf8(w.finish(&run).unwrap()).unwrap();
    check_delphes_rules(text.as_bytes()).unwrap();
    let expected = "HepMC::Version 2.06.09\n\
        HepMC::IO_GenEvent-START_EVENT_LISTING\n\
        E 42 -1 -1.0 -1.0 -1.0 0 -2 2 10001 0 0 3 1.0 0.5 2.0\n\
        N 3 \"nominal\" \"mu_R\\2\" \"w2\"\n\
        U GEV MM\n\
        V -1 0 0.0 0.0 0.0 0.0 1 1 0\n\
        P 10001 2212 0.0 0.0 6500.0 6500.0 0.938 4 0.0 0.0 -1 0\n\
        P 10002 23 0.0 0.0 10.0 91.7 91.1876 2 0.0 0.0 -2 0\n\
        V -2 0 0.1 0.2 0.3 0.4 0 2 0\n\
        P 10003 13 40.0 0.0 5.0 45.0 0.105 1 0.0 0.0 0 0\n\
        P 10004 -13 -40.0 0.0 5.0 45.0 0.105 1 0.0 0.0 0 0\n\
        HepMC::IO_GenEvent-END_EVENT_LISTING\n";
    assert_eq!(text, expected);
    let back = read_ok(text.as_bytes(), "t");
    assert_eq!(back[0].1.weight_names, vec!["nominal", "mu_R\\2", "w2"]);
    let b = &back[0].0;
    assert_eq!(b.signal_vertex, Some(VertexId(1)));
    assert_eq!(b.beams, [Some(ParticleId(0)), None]);
    assert_eq!(b.particles[1].pdg_id, 23);
    assert_eq!(b.particles[1].end_vertex, Some(VertexId(1)));

    // max_weights caps the E line and the N line together.
    let mut w = Writer::new(
        Vec::new(),
        WriteOptions {
            max_weights: Some(1),
            ..Default::default()
        },
    );
    w.write_event(&e, &run).unwrap();
    let text = String::from_utf8(w.finish(&run).unwrap()).unwrap();
    assert!(
        text.contains(
            "\nE 42 -1 -1.0 -1.0 -1.0 0 -2 2 10001 0 0 1 1.0\nN 1 \"nominal\"\nU GEV MM\n"
        ),
        "{text}"
    );
}

/// Particles attached to no vertex (a HepMC3 root without an end vertex, an LHE particle
/// that attaches nowhere) are written first, under one vertex of their own without incoming
/// particles, at the event's position (where HepMC3's root vertex is): with fresh barcodes
/// that vertex is -1 and the others follow; with the stored ones it takes the barcode below
/// the lowest (none below: all fresh). They were refused (exit 3: "particle 5 (pdg 22,
/// status 1) is attached to no vertex: HepMC2 cannot write it").
#[test]
fn particles_attached_to_no_vertex_get_a_vertex_of_their_own() {
    let run = RunInfo::default();
    let mut e = two_body_event();
    e.add_particle(Particle::new(
        22,
        1,
        FourVector::new(1.0, 0.0, 0.0, 1.0),
        0.0,
    ));
    e.position = Some(FourVector::new(1.0, 2.0, 3.0, 4.0));
    e.weights.clear();
    let text = write_all(&[(e.clone(), run.clone())], WriteOptions::default()).unwrap();
    check_delphes_rules(&text).unwrap();
    let expected = "HepMC::Version 2.06.09\n\
        HepMC::IO_GenEvent-START_EVENT_LISTING\n\
        E 42 -1 -1.0 -1.0 -1.0 0 -3 3 10002 0 0 0\n\
        U GEV MM\n\
        V -1 0 1.0 2.0 3.0 4.0 0 1 0\n\
        P 10001 22 1.0 0.0 0.0 1.0 0.0 1 0.0 0.0 0 0\n\
        V -2 0 0.0 0.0 0.0 0.0 1 1 0\n\
        P 10002 2212 0.0 0.0 6500.0 6500.0 0.938 4 0.0 0.0 -2 0\n\
        P 10003 23 0.0 0.0 10.0 91.7 91.1876 2 0.0 0.0 -3 0\n\
        V -3 0 0.1 0.2 0.3 0.4 0 2 0\n\
        P 10004 13 40.0 0.0 5.0 45.0 0.105 1 0.0 0.0 0 0\n\
        P 10005 -13 -40.0 0.0 5.0 45.0 0.105 1 0.0 0.0 0 0\n\
        HepMC::IO_GenEvent-END_EVENT_LISTING\n";
    assert_eq!(String::from_utf8_lossy(&text), expected);
    let back = read_ok(&text, "t");
    let b = &back[0].0;
    assert_eq!(b.vertices[0].incoming.len(), 0);
    assert_eq!(b.particles[0].pdg_id, 22);
    assert_eq!(b.particles[0].production_vertex, Some(VertexId(0)));
    assert_eq!(b.signal_vertex, Some(VertexId(2)));

    // Stored barcodes: the extra vertex goes below the lowest.
    let mut stored = e.clone();
    for (i, p) in stored.particles.iter_mut().enumerate() {
        p.barcode = 7 + i as i32;
    }
    stored.vertices[0].barcode = -5;
    stored.vertices[1].barcode = -9;
    let text = write_all(&[(stored.clone(), run.clone())], WriteOptions::default()).unwrap();
    check_delphes_rules(&text).unwrap();
    let s = String::from_utf8_lossy(&text);
    assert!(
        s.contains("\nE 42 -1 -1.0 -1.0 -1.0 0 -9 3 9 0 0 0\nU GEV MM\nV -10 0 1.0 2.0 3.0 4.0 0 1 0\nP 11 22 "),
        "{s}"
    );
    assert!(
        s.contains("\nV -5 0 0.0 0.0 0.0 0.0 1 1 0\nP 9 2212 "),
        "{s}"
    );
    // none below the lowest: every barcode is fresh
    stored.vertices[1].barcode = i32::MIN;
    let text = write_all(&[(stored, run.clone())], WriteOptions::default()).unwrap();
    assert_eq!(String::from_utf8_lossy(&text), expected);
}

#[test]
fn writer_rejects_what_hepmc2_cannot_hold() {
    let run = RunInfo::default();
    let mut e = two_body_event();
    e.add_incoming(VertexId(1), ParticleId(3)); // mu2 produced and ending at vertex 2
    let mut w = Writer::new(Vec::new(), WriteOptions::default());
    let msg = w.write_event(&e, &run).unwrap_err().to_string();
    assert!(msg.contains("self-loop"), "{msg}");
    // Nothing was written for the failed event.
    assert!(w.get_ref().is_empty());
}

/// Weight names are written between quotes as they are, as HepMC 2.06 and
/// HepMC3's `WriterAsciiHepMC2` write them and their readers (and pyhepmc)
/// read them, up to the next `"`: a `\` is one backslash both ways (it was
/// written `\\`, which HepMC3 read back as two). A name holding `"` has no
/// HepMC2 form (it was written `\"`, which made HepMC3 read a cut name or
/// refuse the file): an event error (exit 3) naming the weight, nothing written.
#[test]
fn weight_names_are_written_as_hepmc_reads_them() {
    let mut run = RunInfo {
        weight_names: vec!["Weight".into(), "pdf\\set".into(), "end\\".into()],
        ..RunInfo::default()
    };
    let e = two_body_event();
    let text = write_all(&[(e.clone(), run.clone())], WriteOptions::default()).unwrap();
    let s = String::from_utf8_lossy(&text);
    assert!(
        s.contains("\nN 3 \"Weight\" \"pdf\\set\" \"end\\\"\n"),
        "{s}"
    );
    check_delphes_rules(&text).unwrap();
    let back = read_ok(&text, "names.hepmc2");
    assert_eq!(back[0].1.weight_names, run.weight_names);

    run.weight_names[2] = "mu\"R".into();
    let mut w = Writer::new(Vec::new(), WriteOptions::default());
    match w.write_event(&e, &run) {
        Err(err @ Error::Event { .. }) => {
            assert_eq!(err.exit_code(), 3);
            let msg = err.to_string();
            assert!(
                msg.starts_with("HepMC2 output, event 1 (number 42): weight 3 of 3 is named 'mu\"R': a HepMC2 N line cannot hold a '\"'"),
                "{msg}"
            );
            assert!(msg.contains("write HepMC3 output (.hepmc3)"), "{msg}");
        }
        other => panic!("{other:?}"),
    }
    assert!(w.get_ref().is_empty());
    // Names beyond --max-weights are not written, so not refused.
    let options = WriteOptions {
        max_weights: Some(2),
        ..WriteOptions::default()
    };
    let text = write_all(&[(e, run)], options).unwrap();
    assert!(String::from_utf8_lossy(&text).contains("\nN 2 \"Weight\" \"pdf\\set\"\n"));
}

#[test]
fn line_limit_is_enforced_and_can_be_lifted() {
    let mut e = two_body_event();
    e.weights = (0..2000).map(|k| 1.0 + k as f64 * 1e-9).collect();
    let run = RunInfo::default();
    let mut w = Writer::new(Vec::new(), WriteOptions::default());
    match w.write_event(&e, &run) {
        Err(e @ Error::Event { .. }) => {
            let m = e.to_string();
            assert!(
                m.contains("HepMC2 output, event 1 (number 42): line 1 of the event (E line) is"),
                "{m}"
            );
            assert!(m.contains("--max-weights"), "{m}");
        }
        other => panic!("{other:?}"),
    }
    let mut w = Writer::new(
        Vec::new(),
        WriteOptions {
            max_weights: Some(100),
            ..Default::default()
        },
    );
    w.write_event(&e, &run).unwrap();
    check_delphes_rules(&w.finish(&run).unwrap()).unwrap();
    let mut w = Writer::new(
        Vec::new(),
        WriteOptions {
            no_line_limit: true,
            ..Default::default()
        },
    );
    w.write_event(&e, &run).unwrap();
    let text = w.finish(&run).unwrap();
    assert!(check_delphes_rules(&text).unwrap_err().contains("line 3:"));
    let back = read_ok(&text, "long");
    assert_eq!(back[0].0.weights, e.weights);
}

#[test]
fn no_events_still_make_a_valid_file() {
    let w = Writer::new(Vec::new(), WriteOptions::default());
    let text = w.finish(&RunInfo::default()).unwrap();
    assert_eq!(
        text,
        b"HepMC::Version 2.06.09\nHepMC::IO_GenEvent-START_EVENT_LISTING\nHepMC::IO_GenEvent-END_EVENT_LISTING\n"
    );
    assert!(read_ok(&text, "empty").is_empty());
}

#[test]
fn checker_catches_each_delphes_rule() {
    let good = "HepMC::Version 2.06.09\nHepMC::IO_GenEvent-START_EVENT_LISTING\n\
        E 1 -1 -1.0 -1.0 -1.0 0 -1 1 10001 0 0 1 1.0\nU GEV MM\n\
        V -1 0 0 0 0 0 1 1 0\nP 10001 2212 0 0 1 1 0 4 0 0 -1 0\nP 10002 22 0 0 1 1 0 1 0 0 0 2 1 501 2 502\n\
        HepMC::IO_GenEvent-END_EVENT_LISTING\n";
    check_delphes_rules(good.as_bytes()).unwrap();
    for (bad, needle) in [
        (good.replace("\nU GEV MM", ""), "no U line"),
        (good.replace("U GEV MM", "U GeV MM"), "upper case"),
        (good.replace("\nV -1", "\n V -1"), "whitespace"),
        (
            good.replace("V -1 0 0 0 0 0 1 1 0", "V 1 0 0 0 0 0 1 1 0"),
            "not negative",
        ),
        (
            good.replace("1 1 0\nP 10001", "1 2 0\nP 10001"),
            "line 5: fewer P lines than the 3 announced",
        ),
        (good.replace("0 4 0 0 -1 0", "0 4 0 -1 0"), "missing"),
        (
            good.replace("0 4 0 0 -1 0", "0 4.0 0 0 -1 0"),
            "not an integer",
        ),
        (good.replace("0 1 1.0\n", "0 2 1.0\n"), "missing weight"),
        (good.replace("2 1 501 2 502", "2 1 501"), "missing flow"),
        (good.replace("-1 1 10001", "-1 2 10001"), "fewer V lines"),
        (good.replace("-1 0\nP 10002", "-1 0\nP 10001"), "not unique"),
        (good.replace(" 0 0 -1 0\n", " 0 0 -7 0\n"), "orphan"),
        (good.replace("10001 0 0 1", "10009 0 0 1"), "beam 10009"),
        (
            good.replace("END_EVENT_LISTING\n", "END_EVENT_LISTING"),
            "line end",
        ),
    ] {
        let err = check_delphes_rules(bad.as_bytes()).expect_err(needle);
        assert!(err.contains(needle), "{needle}: {err}");
    }
}

/// Speed of the reader and writer on a >= 50 MB text made of inputIO6's events.
/// Run with `cargo test --release --test hepmc2 -- --ignored --nocapture`.
#[test]
#[ignore]
fn speed_on_50_mb() {
    let Some(dir) = corpus_dir() else { return };
    let text = load(&dir, "hepmc3-tests/inputIO6.hepmc");
    let start = memchr::memmem::find(&text, b"\nE ").unwrap() + 1;
    let end = memchr::memmem::find(&text, b"HepMC::IO_GenEvent-END_EVENT_LISTING").unwrap();
    let mut big = text[..start].to_vec();
    while big.len() < 50 << 20 {
        big.extend_from_slice(&text[start..end]);
    }
    big.extend_from_slice(&text[end..]);
    let mb = big.len() as f64 / 1e6;

    // Wall time and, where Linux tells it, the thread's time on a CPU (the machine may be shared).
    let cpu_ns = || -> Option<u64> {
        let s = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
        s.split_whitespace().next()?.parse().ok()
    };
    let clock = || (std::time::Instant::now(), cpu_ns());
    let since = |(t, c): (std::time::Instant, Option<u64>)| {
        let wall = t.elapsed().as_secs_f64();
        let cpu = match (c, cpu_ns()) {
            (Some(a), Some(b)) => (b - a) as f64 * 1e-9,
            _ => wall,
        };
        (wall, cpu)
    };

    let (mut read_wall, mut read_cpu) = (f64::MAX, f64::MAX);
    let mut n = 0;
    let mut events = Vec::new();
    for round in 0..5 {
        let t = clock();
        let mut reader = Reader::new(&big[..], "big").unwrap();
        let mut event = Event::new();
        n = 0;
        while reader.read_event(&mut event).unwrap() {
            n += 1;
            if round == 0 && events.len() < 9 {
                events.push(event.clone());
            }
        }
        let (w, c) = since(t);
        read_wall = read_wall.min(w);
        read_cpu = read_cpu.min(c);
    }
    let run = RunInfo {
        weight_names: vec!["Default".into()],
        ..Default::default()
    };
    let (mut write_wall, mut write_cpu) = (f64::MAX, f64::MAX);
    let mut written = 0;
    let mut out = Vec::with_capacity(big.len());
    for _ in 0..5 {
        out.clear();
        let t = clock();
        let mut w = Writer::new(out, WriteOptions::default());
        for k in 0..n {
            w.write_event(&events[k % events.len()], &run).unwrap();
        }
        out = w.finish(&run).unwrap();
        written = out.len();
        let (w, c) = since(t);
        write_wall = write_wall.min(w);
        write_cpu = write_cpu.min(c);
    }
    let out_mb = written as f64 / 1e6;
    println!(
        "HepMC2 {mb:.1} MB, {n} events: read {:.0} MB/s wall, {:.0} MB/s cpu ({:.0} events/s cpu); \
         write {out_mb:.1} MB: {:.0} MB/s wall, {:.0} MB/s cpu ({:.0} events/s cpu)",
        mb / read_wall,
        mb / read_cpu,
        n as f64 / read_cpu,
        out_mb / write_wall,
        out_mb / write_cpu,
        n as f64 / write_cpu,
    );
}

/// Text kept as text that is not UTF-8 (Latin-1): the version, weight names, the `H` line's
/// fields (kept as written) is bad input, refused at its line with the byte and its column.
/// The event model holds text as UTF-8, and the reader replaced such bytes by U+FFFD, so that
/// the output differed from the input without a word. UTF-8 there is kept.
#[test]
fn text_that_is_not_utf8_is_refused_at_its_line() {
    let event = "E 42 -1 -1.0 -1.0 -1.0 0 -2 2 10001 0 0 3 1.0 0.5 2.0\n\
        N 3 \"nomin§l\" \"mu_R\\2\" \"w§\"\n\
        U GEV MM\n\
        H 5 10 12 50 3 4 20 21 22 7.5 0.3 0.§ 70.0\n\
        V -1 0 0.0 0.0 0.0 0.0 1 1 0\n\
        P 10001 2212 0.0 0.0 6500.0 6500.0 0.938 4 0.0 0.0 -1 0\n\
        P 10002 23 0.0 0.0 10.0 91.7 91.1876 2 0.0 0.0 -2 0\n\
        V -2 0 0.1 0.2 0.3 0.4 0 2 0\n\
        P 10003 13 40.0 0.0 5.0 45.0 0.105 1 0.0 0.0 0 0\n\
        P 10004 -13 -40.0 0.0 5.0 45.0 0.105 1 0.0 0.0 0 0\n";
    let start = "HepMC::IO_GenEvent-START_EVENT_LISTING\n";
    let end = "HepMC::IO_GenEvent-END_EVENT_LISTING\n";
    let templates = [
        format!("HepMC::Version 2.06.§9\n{start}{event}{end}"),
        // a version line first met after an event (a stream without one in its header)
        format!("{start}{event}{end}HepMC::Version 2.§\n"),
    ];
    for template in &templates {
        for (text, line, column) in common::latin1_at_each_mark(template) {
            let (events, err) = read_text(&text, "latin1.hepmc2");
            let err = err.unwrap_or_else(|| panic!("line {line}: read {} events", events.len()));
            assert!(matches!(err, Error::Parse { .. }), "{err}");
            assert_eq!(err.exit_code(), 2);
            let msg = err.to_string();
            assert!(msg.starts_with(&format!("latin1.hepmc2:{line}")), "{msg}");
            let want = format!("the line is not UTF-8 (byte 0xE9 at column {column})");
            assert!(msg.contains(&want), "{msg}\nexpected {want}");
        }
        // UTF-8 in the same places: read, and written back
        let text = template.replace('§', "é");
        let events = read_ok(text.as_bytes(), "utf8.hepmc2");
        let out = String::from_utf8(write_all(&events, WriteOptions::default()).unwrap()).unwrap();
        assert!(
            out.contains("\nN 3 \"nominél\" \"mu_R\\2\" \"wé\"\n"),
            "{out}"
        );
        assert!(
            out.contains("\nH 5 10 12 50 3 4 20 21 22 7.5 0.3 0.é 70.0\n"),
            "{out}"
        );
    }
}
