//! HepMC3 Asciiv3 reader and writer on the corpus: the MANIFEST.md outcomes,
//! exact round trips, stable output, Delphes' rules, hostile inputs, speed.

mod common;

use quirk_merge::event::AttributeTarget;
use quirk_merge::io::hepmc3::{check_delphes_rules, write_order, Reader, Writer};
use quirk_merge::io::{FloatStyle, WriteOptions};
use quirk_merge::{Error, Event, ParticleId, RunInfo, VertexId};
use std::path::Path;

/// The Asciiv3 files of the corpus with their event counts (MANIFEST.md).
const FILES: [(&str, usize); 4] = [
    ("hepmc3-tests/example.hepmc3", 100),
    ("hepmc3-tests/inputReaderFactory5.hepmc", 10),
    ("hepmc3-tests/inputIO31.hepmc", 5),
    ("hepmc-pitfalls/h08_asciiv3_input.hepmc", 20),
];
/// inputIO30: two good events, then a malformed `P3` line on this line.
const IO30: &str = "hepmc3-tests/inputIO30.hepmc";
const IO30_BAD_LINE: u64 = 39;

/// Read every event of `text`; the events read before an error come with it.
fn read_all(text: &[u8], name: &str) -> (RunInfo, Vec<Event>, Option<Error>) {
    let mut reader = match Reader::new(text, name) {
        Ok(r) => r,
        Err(e) => return (RunInfo::default(), Vec::new(), Some(e)),
    };
    let mut events = Vec::new();
    let mut event = Event::new();
    loop {
        match reader.read_event(&mut event) {
            Ok(true) => events.push(event.clone()),
            Ok(false) => return (reader.run_info().clone(), events, None),
            Err(e) => return (reader.run_info().clone(), events, Some(e)),
        }
    }
}

fn write_all(run: &RunInfo, events: &[Event], options: WriteOptions) -> Vec<u8> {
    let mut writer = Writer::new(Vec::new(), options);
    for e in events {
        writer
            .write_event(e, run)
            .unwrap_or_else(|err| panic!("writing event {}: {err}", e.number));
    }
    writer.finish(run).unwrap()
}

fn load(corpus: &Path, file: &str) -> Vec<u8> {
    std::fs::read(corpus.join(file)).unwrap_or_else(|e| panic!("{file}: {e}"))
}

/// `event` renumbered the way the writer numbers it, so that it can be
/// compared with what reading the written text gives.
fn renumbered(event: &Event) -> Event {
    let order = write_order(event).unwrap();
    let mut new_p = vec![ParticleId(u32::MAX); event.particles.len()];
    for (k, p) in order.particles.iter().enumerate() {
        new_p[p.index()] = ParticleId(k as u32);
    }
    let mut new_v = vec![VertexId(u32::MAX); event.vertices.len()];
    for (k, v) in order.vertices.iter().enumerate() {
        new_v[v.index()] = VertexId(k as u32);
    }
    let mut out = event.clone();
    out.particles = order
        .particles
        .iter()
        .map(|&p| {
            let mut q = event.particles[p.index()].clone();
            q.production_vertex = q.production_vertex.map(|v| new_v[v.index()]);
            q.end_vertex = q.end_vertex.map(|v| new_v[v.index()]);
            q
        })
        .collect();
    out.vertices = order
        .vertices
        .iter()
        .map(|&v| {
            let mut w = event.vertices[v.index()].clone();
            w.incoming.iter_mut().for_each(|p| *p = new_p[p.index()]);
            w.outgoing.iter_mut().for_each(|p| *p = new_p[p.index()]);
            w
        })
        .collect();
    out.beams = event.beams.map(|b| b.map(|p| new_p[p.index()]));
    out.signal_vertex = event.signal_vertex.map(|v| new_v[v.index()]);
    for a in &mut out.attributes {
        a.target = match a.target {
            AttributeTarget::Event => AttributeTarget::Event,
            AttributeTarget::Particle(p) => AttributeTarget::Particle(new_p[p.index()]),
            AttributeTarget::Vertex(v) => AttributeTarget::Vertex(new_v[v.index()]),
        };
    }
    out
}

/// Exact comparison: JSON prints every double in its shortest exact form,
/// so equal JSON means bit-identical numbers (NaN aside, which JSON writes as null).
fn json<T: serde::Serialize>(x: &T) -> String {
    serde_json::to_string(x).unwrap()
}

fn same(a: &Event, b: &Event) -> Result<(), String> {
    if a.particles.len() != b.particles.len() || a.vertices.len() != b.vertices.len() {
        return Err(format!(
            "sizes {}/{} vs {}/{}",
            a.particles.len(),
            a.vertices.len(),
            b.particles.len(),
            b.vertices.len()
        ));
    }
    for (i, (p, q)) in a.particles.iter().zip(&b.particles).enumerate() {
        if json(p) != json(q) {
            return Err(format!("particle {}: {} vs {}", i + 1, json(p), json(q)));
        }
        for (x, y) in [(p.spin, q.spin), (p.lifetime, q.lifetime)] {
            if x.to_bits() != y.to_bits() {
                return Err(format!("particle {}: spin/lifetime bits differ", i + 1));
            }
        }
    }
    for (i, (v, w)) in a.vertices.iter().zip(&b.vertices).enumerate() {
        if json(v) != json(w) {
            return Err(format!("vertex -{}: {} vs {}", i + 1, json(v), json(w)));
        }
    }
    let strip = |e: &Event| {
        let mut e = e.clone();
        e.particles.clear();
        e.vertices.clear();
        json(&e)
    };
    if strip(a) != strip(b) {
        return Err(format!("event fields: {} vs {}", strip(a), strip(b)));
    }
    Ok(())
}

fn same_run(a: &RunInfo, b: &RunInfo) -> Result<(), String> {
    let strip = |r: &RunInfo| {
        let mut r = r.clone();
        r.format_version.clear();
        json(&r)
    };
    if strip(a) == strip(b) {
        Ok(())
    } else {
        Err(format!("run info {} vs {}", strip(a), strip(b)))
    }
}

#[test]
fn corpus_files_give_the_manifest_counts() {
    let Some(corpus) = common::corpus_dir() else {
        return;
    };
    for (file, expected) in FILES {
        let (_, events, err) = read_all(&load(&corpus, file), file);
        assert!(err.is_none(), "{file}: {}", err.unwrap());
        assert_eq!(events.len(), expected, "{file}");
        for e in &events {
            assert_eq!(e.check_links(), Ok(()), "{file} event {}", e.number);
        }
        // The same through format detection (h08 has a .hepmc name).
        let path = corpus.join(file);
        let mut reader = quirk_merge::io::open_reader(path.to_str().unwrap()).unwrap();
        assert_eq!(reader.format(), quirk_merge::io::Format::HepMC3, "{file}");
        let mut event = Event::new();
        let mut n = 0;
        while reader.read_event(&mut event).unwrap() {
            n += 1;
        }
        assert_eq!(n, expected, "{file}");
    }
    // Numbers as written in the files.
    let (run, events, _) = read_all(&load(&corpus, FILES[0].0), FILES[0].0);
    assert_eq!(run.weight_names, ["0"]);
    assert_eq!(run.format_version, "3.01.01");
    let first = &events[0];
    assert_eq!(
        (first.number, first.vertices.len(), first.particles.len()),
        (0, 7, 12)
    );
    assert_eq!(first.alpha_qcd, Some(0.129844));
    assert_eq!(first.process_id, Some(221));
    assert_eq!(
        first.cross_section.as_ref().unwrap().value,
        [2.64422551e+03]
    );
    assert_eq!(first.pdf.as_ref().unwrap().parton_id, [11, -11]);
    // As written: -4.5999999997161737e+01.
    assert_eq!(first.particles[3].momentum.pz, -45.999_999_997_161_74);
    assert_eq!(first.beams, [Some(ParticleId(0)), Some(ParticleId(3))]);
    // P 7 2 ...: the implicit vertex of particle 2 is vertex -3 (HepMC3's numbering).
    assert_eq!(first.particles[6].production_vertex, Some(VertexId(2)));
    assert_eq!(
        first.vertices[4].incoming.as_slice(),
        [ParticleId(6), ParticleId(7)]
    );
    // signal_process_vertex 0 names no vertex: kept verbatim.
    assert_eq!(first.attributes[0].name, "signal_process_vertex");

    let (run, events, _) = read_all(&load(&corpus, FILES[1].0), FILES[1].0);
    assert_eq!(run.weight_names, ["Default"]);
    let first = &events[0];
    assert_eq!(first.signal_vertex, Some(VertexId(2)));
    // V -4 comes before V -3 and lists particles 9..11 that come after it.
    assert_eq!(
        first.vertices[3].incoming.as_slice(),
        [
            ParticleId(1),
            ParticleId(4),
            ParticleId(8),
            ParticleId(9),
            ParticleId(10)
        ]
    );
    assert_eq!(first.vertices[2].outgoing.len(), 3);
    assert_eq!(first.vertices[4].weights, [1.0]);
    let names: Vec<&str> = first.attributes.iter().map(|a| a.name.as_str()).collect();
    assert_eq!(names, ["cycles"]);
    // Its `GenHeavyIon` is what we write for these HepMC2 fields: understood, not verbatim.
    assert_eq!(
        first.heavy_ion.as_deref(),
        Some("0 0 0 0 0 0 0 0 0 0 0 0 0")
    );

    let (_, events, _) = read_all(&load(&corpus, FILES[2].0), FILES[2].0);
    assert_eq!(events[4].number, 5);
    assert_eq!(events[4].length_unit, quirk_merge::event::LengthUnit::Cm);
}

#[test]
fn malformed_particle_line_of_input_io30() {
    let Some(corpus) = common::corpus_dir() else {
        return;
    };
    let (run, events, err) = read_all(&load(&corpus, IO30), "inputIO30.hepmc");
    assert_eq!(events.len(), 2);
    assert_eq!(
        run.attributes,
        [
            ("Attr1".to_string(), "123".to_string()),
            ("Attr2".to_string(), " 321".to_string()),
            ("Attr3".to_string(), "456 ".to_string())
        ]
    );
    // Extra spacing in the second event changes nothing.
    assert_eq!(same(&events[0], &events[1]), Ok(()));
    match err {
        Some(Error::Parse { pos, message }) => {
            assert_eq!((pos.line, pos.event), (IO30_BAD_LINE, 3));
            assert!(message.contains("'P3 -2 2212"), "{message}");
        }
        other => panic!("expected a parse error, got {other:?}"),
    }
}

/// Every corpus Asciiv3 file (and the readable part of inputIO30): written,
/// read back, equal to the original up to the writer's renumbering, bit for bit.
#[test]
fn round_trip_is_exact() {
    let Some(corpus) = common::corpus_dir() else {
        return;
    };
    for file in FILES.iter().map(|f| f.0).chain([IO30]) {
        let (run, events, err) = read_all(&load(&corpus, file), file);
        assert!(err.is_none() || file == IO30, "{file}: {err:?}");
        assert!(!events.is_empty(), "{file}");
        for style in [FloatStyle::Shortest, FloatStyle::Scientific(16)] {
            let options = WriteOptions {
                float_style: style,
                ..WriteOptions::default()
            };
            let text = write_all(&run, &events, options);
            let (run2, back, err) = read_all(&text, "written");
            assert!(err.is_none(), "{file}: {}", err.unwrap());
            assert_eq!(back.len(), events.len(), "{file}");
            same_run(&run, &run2).unwrap_or_else(|e| panic!("{file}: {e}"));
            for (a, b) in events.iter().zip(&back) {
                same(&renumbered(a), b)
                    .unwrap_or_else(|e| panic!("{file} event {} ({style:?}): {e}", a.number));
            }
        }
    }
}

/// Writing is deterministic, and writing what was read from our output gives the same bytes.
#[test]
fn writing_twice_gives_identical_bytes() {
    let Some(corpus) = common::corpus_dir() else {
        return;
    };
    for file in FILES.iter().map(|f| f.0).chain([IO30]) {
        let (run, events, _) = read_all(&load(&corpus, file), file);
        let once = write_all(&run, &events, WriteOptions::default());
        assert_eq!(
            once,
            write_all(&run, &events, WriteOptions::default()),
            "{file}"
        );
        let (run2, back, _) = read_all(&once, "written");
        let twice = write_all(&run2, &back, WriteOptions::default());
        assert!(once == twice, "{file}: the second generation differs");
    }
}

#[test]
fn output_follows_the_delphes_rules() {
    let Some(corpus) = common::corpus_dir() else {
        return;
    };
    for file in FILES.iter().map(|f| f.0).chain([IO30]) {
        let (run, events, _) = read_all(&load(&corpus, file), file);
        let text = write_all(&run, &events, WriteOptions::default());
        check_delphes_rules(&text).unwrap_or_else(|e| panic!("{file}: {e}"));
        // The input itself has implicit vertices (parents > 0) where Delphes needs V lines.
        if file.ends_with("example.hepmc3") {
            let err = check_delphes_rules(&load(&corpus, file)).unwrap_err();
            assert!(err.contains("parent > 0"), "{err}");
        }
    }
}

const HEAD: &str = "HepMC::Version 3.02.06\nHepMC::Asciiv3-START_EVENT_LISTING\n";

#[test]
fn hostile_cycle_is_an_error_naming_the_vertex_line() {
    // -1 takes particle 3 in, and produces 2; -2 takes 2 in and produces 3.
    let text = format!(
        "{HEAD}E 1 2 3\nU GEV MM\nP 1 0 2212 0 0 1 1 0 4\nV -1 0 [1,3]\nP 2 -1 21 0 0 1 1 0 2\nV -2 0 [2]\nP 3 -2 21 0 0 1 1 0 2\n{}\n",
        quirk_merge::io::hepmc3::END
    );
    let (_, events, err) = read_all(text.as_bytes(), "cycle.hepmc");
    assert!(events.is_empty());
    let err = err.unwrap().to_string();
    assert_eq!(
        err,
        "cycle.hepmc:6 (event 1): the particles and vertices form a cycle through vertex -1 \
         (a particle would be its own ancestor) and the event does not declare cycles ('A 0 cycles 1')"
    );
    // Declared (as Sherpa's events are), the cycle is read, and written back with a forward reference.
    let declared = text.replace("U GEV MM\n", "U GEV MM\nA 0 cycles 1\n");
    let (run, events, err) = read_all(declared.as_bytes(), "cycle.hepmc");
    assert!(err.is_none(), "{err:?}");
    assert_eq!(
        events[0].vertices[0].incoming.as_slice(),
        [ParticleId(0), ParticleId(2)]
    );
    let written = String::from_utf8(write_all(&run, &events, WriteOptions::default())).unwrap();
    assert!(
        written.contains("\nP 1 0 2212 0.0 0.0 1.0 1.0 0.0 4\nV -1 0 [1,3]\nP 2 -1 21"),
        "{written}"
    );
    // One beam only: not an event for Delphes, and the checker says so.
    let err = check_delphes_rules(written.as_bytes()).unwrap_err();
    assert!(
        err.contains("the first two particles must be the beams"),
        "{err}"
    );
}

#[test]
fn hostile_self_parent_is_an_error() {
    let text = format!("{HEAD}E 1 1 2\nP 1 0 2212 0 0 1 1 0 4\nP 2 2 21 0 0 1 1 0 1\n");
    let (_, events, err) = read_all(text.as_bytes(), "self.hepmc");
    assert!(events.is_empty());
    assert_eq!(
        err.unwrap().to_string(),
        "self.hepmc:5 (event 1): particle 2 names itself as its parent"
    );
}

#[test]
fn hostile_huge_particle_count_is_a_clear_error() {
    let text = format!(
        "{HEAD}E 1 0 1000000000\nU GEV MM\nP 1 0 2212 0 0 1 1 0 4\nP 2 0 2212 0 0 -1 1 0 4\n"
    );
    let (_, events, err) = read_all(text.as_bytes(), "huge.hepmc");
    assert!(events.is_empty());
    let err = err.unwrap();
    assert!(matches!(err, Error::Truncated { .. }));
    assert_eq!(
        err.to_string(),
        "huge.hepmc:6 (event 1): unexpected end of input: event 1 (E line 3) declares 0 vertices and 1000000000 particles, but has 0 and 2"
    );
    // Followed by another event instead of the end: a parse error, not a short event.
    let text = format!("{text}E 2 0 1\nP 1 0 22 0 0 1 1 0 1\n");
    let (_, events, err) = read_all(text.as_bytes(), "huge.hepmc");
    assert!(events.is_empty());
    assert!(matches!(err, Some(Error::Parse { .. })), "{err:?}");
}

#[test]
fn truncated_event_is_never_passed_on() {
    let Some(corpus) = common::corpus_dir() else {
        return;
    };
    let text = load(&corpus, FILES[0].0);
    // Cut in the middle of the last event, at the end of a line, then inside a line.
    let mid = text.len() - 600;
    let line_end = mid + text[mid..].iter().position(|&b| b == b'\n').unwrap() + 1;
    let (_, events, err) = read_all(&text[..line_end], "cut.hepmc3");
    assert_eq!(events.len(), 99);
    match err {
        Some(Error::Truncated { pos, message }) => {
            assert_eq!(pos.event, 100);
            assert!(
                message.starts_with("event 99 (E line 2380) declares 7 vertices and 12 particles"),
                "{message}"
            );
        }
        other => panic!("expected truncation, got {other:?}"),
    }
    let (_, events, err) = read_all(&text[..mid], "cut.hepmc3");
    assert_eq!(events.len(), 99);
    assert!(err.is_some());
}

/// `cargo test --release --test hepmc3 -- --ignored --nocapture`: read and
/// write speed on >= 50 MB of example.hepmc3's events, renumbered.
#[test]
#[ignore]
fn speed() {
    let Some(corpus) = common::corpus_dir() else {
        return;
    };
    let original = load(&corpus, FILES[0].0);
    let text = String::from_utf8(original).unwrap();
    let body_start = text.find("\nE ").unwrap() + 1;
    let body_end = text.find(quirk_merge::io::hepmc3::END).unwrap();
    let (head, body) = (&text[..body_start], &text[body_start..body_end]);
    // Each event as its lines, the E line without its number.
    let mut events: Vec<Vec<&str>> = Vec::new();
    for line in body.lines() {
        match line.strip_prefix("E ") {
            Some(e) => events.push(vec![&e[e.find(' ').unwrap()..]]),
            None => events.last_mut().unwrap().push(line),
        }
    }
    let mut big = String::with_capacity(60 << 20);
    big.push_str(head);
    let mut number = 0u64;
    while big.len() < 50 << 20 {
        for lines in &events {
            big.push_str("E ");
            big.push_str(&number.to_string());
            for line in lines {
                big.push_str(line);
                big.push('\n');
            }
            number += 1;
        }
    }
    big.push_str(quirk_merge::io::hepmc3::END);
    big.push('\n');
    let mb = big.len() as f64 / 1e6;

    // Best of 5: the machine is shared, the best run is the least disturbed.
    let mut read_s = f64::INFINITY;
    let mut kept = Vec::new();
    let mut run = RunInfo::default();
    let mut n = 0u64;
    for _ in 0..5 {
        let start = std::time::Instant::now();
        let mut reader = Reader::new(big.as_bytes(), "big").unwrap();
        let mut event = Event::new();
        n = 0;
        while reader.read_event(&mut event).unwrap() {
            if kept.len() < events.len() {
                kept.push(event.clone());
            }
            n += 1;
        }
        read_s = read_s.min(start.elapsed().as_secs_f64());
        run = reader.run_info().clone();
    }
    assert_eq!(n, number);

    for style in [FloatStyle::Shortest, FloatStyle::Scientific(16)] {
        let options = WriteOptions {
            float_style: style,
            ..WriteOptions::default()
        };
        let mut write_s = f64::INFINITY;
        let mut out = Vec::new();
        let k = kept.len() as u64;
        for _ in 0..5 {
            let mut writer = Writer::new(Vec::with_capacity(big.len() * 2), options);
            let start = std::time::Instant::now();
            for i in 0..n {
                let e = &mut kept[(i % k) as usize];
                e.number = i as i64;
                writer.write_event(e, &run).unwrap();
            }
            out = writer.finish(&run).unwrap();
            write_s = write_s.min(start.elapsed().as_secs_f64());
        }
        println!(
            "write {style:?}: {n} events, {:.1} MB out in {write_s:.3} s: {:.0} MB/s",
            out.len() as f64 / 1e6,
            out.len() as f64 / 1e6 / write_s
        );
    }
    println!(
        "read: {n} events, {mb:.1} MB in {read_s:.3} s: {:.0} MB/s",
        mb / read_s
    );
}

/// One HepMC2 event with the `H` line given (after the `H`).
fn hepmc2_with_h(h: &str) -> Vec<u8> {
    format!(
        "HepMC::Version 2.06.09\nHepMC::IO_GenEvent-START_EVENT_LISTING\n\
         E 1 -1 -1 -1 -1 0 -1 1 10001 10002 0 1 1.0\nU GEV MM\nC 2.5 0.1\nH {h}\n\
         F 21 21 0.1 0.2 91.2 1.5 2.5 0 0\n\
         V -1 0 0 0 0 0 2 1 0\nP 10001 2212 0 0 7000 7000 0.938 4 0 0 -1 0\n\
         P 10002 2212 0 0 -7000 7000 0.938 4 0 0 -1 0\nP 10003 25 0 0 0 125 125 1 0 0 0 0\n\
         HepMC::IO_GenEvent-END_EVENT_LISTING\n"
    )
    .into_bytes()
}

fn hepmc2_to_hepmc3(text: &[u8]) -> Vec<u8> {
    let mut reader = quirk_merge::io::hepmc2::Reader::new(text, "in.hepmc2").unwrap();
    let mut event = Event::new();
    assert!(reader.read_event(&mut event).unwrap());
    write_all(reader.run_info(), &[event], WriteOptions::default())
}

fn hepmc3_to_hepmc2(text: &[u8]) -> Vec<u8> {
    let (run, events, err) = read_all(text, "in.hepmc3");
    assert!(err.is_none(), "{err:?}");
    let mut writer = quirk_merge::io::hepmc2::Writer::new(Vec::new(), WriteOptions::default());
    for e in &events {
        writer.write_event(e, &run).unwrap();
    }
    writer.finish(&run).unwrap()
}

fn lines_starting(text: &[u8], prefix: &str) -> Vec<String> {
    String::from_utf8_lossy(text)
        .lines()
        .filter(|l| l.starts_with(prefix))
        .map(str::to_owned)
        .collect()
}

/// A HepMC2 `H` line becomes the `v0` `GenHeavyIon` HepMC3 itself writes for it (HepMC3
/// cannot parse the 13 bare fields), comes back as the same `H` line, and the HepMC3 output
/// is a fixed point: reading and writing it again (as joining `--chunk` outputs does) gives
/// the same bytes, the attribute in the same place.
#[test]
fn heavy_ion_line_round_trips_through_hepmc3() {
    let h = "78 62 51 89 0 0 0 0 0 9.670873e+00 0.000000e+00 0.000000e+00 0.000000e+00";
    let input = hepmc2_with_h(h);
    let v3 = hepmc2_to_hepmc3(&input);
    assert_eq!(
        lines_starting(&v3, "A 0 GenHeavyIon"),
        [format!("A 0 GenHeavyIon v0 {h} 0 -1 -1 -1 -1 -1 0 0")]
    );
    let (run, events, err) = read_all(&v3, "mid.hepmc3");
    assert!(err.is_none(), "{err:?}");
    assert_eq!(events[0].heavy_ion.as_deref(), Some(h));
    assert!(
        events[0].attributes.is_empty(),
        "{:?}",
        events[0].attributes
    );
    let again = write_all(&run, &events, WriteOptions::default());
    assert_eq!(
        String::from_utf8_lossy(&again),
        String::from_utf8_lossy(&v3)
    );
    let back = hepmc3_to_hepmc2(&v3);
    assert_eq!(lines_starting(&back, "H "), [format!("H {h}")]);
}

/// A `GenHeavyIon` with HepMC3-only content (centrality, spectator counts, angles) stays
/// verbatim, in its place, and still gives HepMC2 its `H` line; the old unversioned
/// 14-field form does too. The `v1` form has no spectators: no `H` line, kept verbatim.
#[test]
fn hepmc3_heavy_ion_gives_the_hepmc2_line() {
    let event = |hi: &str| {
        format!(
            "HepMC::Version 3.02.06\nHepMC::Asciiv3-START_EVENT_LISTING\nE 1 1 3\nU GEV MM\n\
             A 0 GenCrossSection 2.5 0.1 -1 -1\nA 0 GenHeavyIon {hi}\nA 0 alphaQCD 0.1\n\
             P 1 0 2212 0 0 7000 7000 0.938 4\nP 2 0 2212 0 0 -7000 7000 0.938 4\n\
             V -1 0 [1,2]\nP 3 -1 25 0 0 0 125 125 1\nHepMC::Asciiv3-END_EVENT_LISTING\n"
        )
        .into_bytes()
    };
    let v0 = "v0 5 10 12 50 3 4 20 21 22 7.5 0.3 0.1 70.0 0.25 -1 -1 -1 -1 -1 1 2 0.5 0";
    let input = event(v0);
    let back = hepmc3_to_hepmc2(&input);
    assert_eq!(
        lines_starting(&back, "H "),
        ["H 5 10 12 50 3 4 20 21 22 7.5 0.3 0.1 70.0"]
    );
    let (run, events, _) = read_all(&input, "v0.hepmc3");
    let out = write_all(&run, &events, WriteOptions::default());
    let attrs = lines_starting(&out, "A 0 ");
    assert_eq!(attrs[1], format!("A 0 GenHeavyIon {v0}"), "{attrs:?}");
    assert_eq!(attrs.len(), 3, "{attrs:?}");
    let (run, events, _) = read_all(&out, "again.hepmc3");
    assert_eq!(write_all(&run, &events, WriteOptions::default()), out);

    let old = "5 10 12 50 3 4 20 21 22 7.5 0.3 0.1 70.0 0.25";
    let back = hepmc3_to_hepmc2(&event(old));
    assert_eq!(
        lines_starting(&back, "H "),
        ["H 5 10 12 50 3 4 20 21 22 7.5 0.3 0.1 70.0"]
    );
    let v1 = "v1 5 10 12 50 20 21 22 7.5 0.3 70.0 0.25 -1 -1 -1 -1 -1 0 0";
    assert!(lines_starting(&hepmc3_to_hepmc2(&event(v1)), "H ").is_empty());
    let (_, events, _) = read_all(&event(v1), "v1.hepmc3");
    assert_eq!(events[0].attributes[0].value, v1);
}

/// An attribute given twice for one object counts with its last copy, the earlier one dropped,
/// as HepMC3's reader keeps it (pyhepmc reads alphaQCD 0.2 and cross section 2.0 here, and flow1
/// 502): for the event's understood and verbatim attributes as for a particle's. It took the
/// event's first copy (HepMC2 said alphaQCD 0.1, xs 1.0), and HepMC3 output wrote both copies of
/// a particle attribute, HepMC2 output two flows of index 1.
#[test]
fn a_repeated_attribute_takes_its_last_copy() {
    let input = b"HepMC::Version 3.02.06\nHepMC::Asciiv3-START_EVENT_LISTING\nE 1 1 2\nU GEV MM\n\
        A 0 alphaQCD 0.1\nA 0 alphaQCD 0.2\nA 0 GenCrossSection 1.0 0.1 -1 -1\n\
        A 0 GenCrossSection 2.0 0.2 -1 -1\nA 0 note first\nA 0 note second\n\
        A 2 foo one\nA 2 foo two\nA 2 flow1 501\nA 2 flow1 502\nA 2 theta 0.5\nA 2 theta oops\n\
        P 1 0 2212 0 0 1 1 0 4\nV -1 0 [1]\nP 2 -1 22 0 0 1 1 0 1\n\
        HepMC::Asciiv3-END_EVENT_LISTING\n";
    let (run, events, err) = read_all(input, "in.hepmc3");
    assert!(err.is_none(), "{err:?}");
    let e = &events[0];
    assert_eq!(e.alpha_qcd, Some(0.2));
    assert_eq!(e.cross_section.as_ref().unwrap().value, [2.0]);
    let p = &e.particles[1];
    assert_eq!(p.flows.as_slice(), [(1, 502)]);
    // the last theta does not parse: it is kept verbatim, the earlier one is gone
    assert_eq!(p.theta, 0.0);
    let verbatim: Vec<_> = e
        .attributes
        .iter()
        .map(|a| (a.target, a.name.as_str(), a.value.as_str()))
        .collect();
    assert_eq!(
        verbatim,
        [
            (AttributeTarget::Event, "note", "second"),
            (AttributeTarget::Particle(ParticleId(1)), "foo", "two"),
            (AttributeTarget::Particle(ParticleId(1)), "theta", "oops"),
        ]
    );
    let v3 = write_all(&run, &events, WriteOptions::default());
    assert_eq!(lines_starting(&v3, "A 2 foo"), ["A 2 foo two"]);
    assert_eq!(lines_starting(&v3, "A 2 flow1"), ["A 2 flow1 502"]);
    assert_eq!(lines_starting(&v3, "A 0 note"), ["A 0 note second"]);
    let v2 = hepmc3_to_hepmc2(input);
    let p_line = &lines_starting(&v2, "P 10002")[0];
    assert!(p_line.ends_with(" 1 1 502"), "{p_line}");
    let e_line = &lines_starting(&v2, "E ")[0];
    assert_eq!(e_line.split(' ').nth(4), Some("0.2"), "{e_line}");
    assert_eq!(lines_starting(&v2, "C "), ["C 2.0 0.2"]);
}

/// Text kept as text that is not UTF-8 (Latin-1): the version, weight names, a tool, run,
/// event, particle and vertex attributes (names and values, also once unescaped) is bad
/// input, refused at its line (for an event's attributes the `A` line, not the end of the
/// event) with the byte and its column. The event model holds text as UTF-8, and the reader
/// replaced such bytes by U+FFFD, so that HepMC3 output differed from its input without a
/// word (HepMC3 keeps the bytes; the event model cannot). UTF-8 there is kept.
#[test]
fn text_that_is_not_utf8_is_refused_at_its_line() {
    let template = "HepMC::Version 3.02.§6\nHepMC::Asciiv3-START_EVENT_LISTING\n\
        W Weight\\|w§\nT Pythia§\\|8.3\\|text §\nA mode§ run §\n\
        E 1 1 2\nU GEV MM\nW 1.0 2.0\nA 0 label caf§\nA 0 n§te x\nA 1 foo x\\§\nA -1 bar §\n\
        P 1 0 2212 0 0 1 1 0 4\nV -1 0 [1]\nP 2 -1 22 0 0 1 1 0 1\n\
        HepMC::Asciiv3-END_EVENT_LISTING\nHepMC::Version 3.§\n";
    let cases = common::latin1_at_each_mark(template);
    assert_eq!(cases.len(), 11);
    for (text, line, column) in cases {
        let (_, events, err) = read_all(&text, "latin1.hepmc3");
        let err = err.unwrap_or_else(|| panic!("line {line}: read {} events", events.len()));
        assert!(matches!(err, Error::Parse { .. }), "{err}");
        assert_eq!(err.exit_code(), 2);
        let msg = err.to_string();
        assert!(msg.starts_with(&format!("latin1.hepmc3:{line}")), "{msg}");
        let want = format!("the line is not UTF-8 (byte 0xE9 at column {column})");
        assert!(msg.contains(&want), "{msg}\nexpected {want}");
    }
    // UTF-8 in the same places (also split by a backslash): read, and written back
    let text = template.replace('§', "é");
    let (run, events, err) = read_all(text.as_bytes(), "utf8.hepmc3");
    assert!(err.is_none(), "{err:?}");
    let out = String::from_utf8(write_all(&run, &events, WriteOptions::default())).unwrap();
    assert_eq!(
        lines_starting(out.as_bytes(), "A 0 label"),
        ["A 0 label café"]
    );
    assert_eq!(lines_starting(out.as_bytes(), "A 1 foo"), ["A 1 foo xé"]);
    assert_eq!(
        lines_starting(out.as_bytes(), "W Weight"),
        ["W Weight\\|wé"]
    );
    let split = text.replace("A 1 foo x\\é", "A 1 foo x@");
    let at = split.find('@').unwrap();
    let mut split = split.into_bytes();
    split.splice(at..at + 1, [0xC3, b'\\', 0xA9]);
    let (_, events, err) = read_all(&split, "split.hepmc3");
    assert!(err.is_none(), "{err:?}");
    assert!(events[0]
        .attributes
        .iter()
        .any(|a| a.name == "foo" && a.value == "xé"));
}

/// A HepMC2 vertex without incoming particles (HepMC3's inputSingleVertexHepMC2.hepmc, Sherpa)
/// is dissolved in HepMC3, its outgoing particles written without a production vertex; those
/// with no end vertex either are attached to no vertex at all. HepMC2 output puts them under
/// one vertex of their own, without incoming particles, written first, as the HepMC2 input had
/// them (they were refused, exit 3: "particle 2 (pdg 22, status 1) is attached to no vertex:
/// HepMC2 cannot write it"; HepMC3's WriterAsciiHepMC2 drops them). The one that ends in a
/// vertex is that vertex's orphan incoming particle, and the HepMC3 reader takes the first
/// two root particles as the beams. A file of one such vertex comes back as it was.
#[test]
fn root_particles_attached_to_no_vertex_come_back_under_one_vertex_in_hepmc2() {
    let input = b"HepMC::Version 2.06.09\nHepMC::IO_GenEvent-START_EVENT_LISTING\n\
        E 1 -1 -1.0 -1.0 -1.0 0 0 2 0 0 0 0\nU GEV MM\n\
        V -1 0 0.0 0.0 0.0 0.0 0 3 0\n\
        P 10001 11 0.0 0.0 10.0 10.0 0.0 2 0.0 0.0 -2 0\n\
        P 10002 22 0.0 1.0 0.0 1.0 0.0 1 0.0 0.0 0 0\n\
        P 10003 211 1.0 0.0 0.0 1.5 0.1 1 0.0 0.0 0 0\n\
        V -2 0 0.0 0.0 0.0 0.0 0 1 0\n\
        P 10004 11 0.0 0.0 10.0 10.0 0.0 1 0.0 0.0 0 0\n\
        HepMC::IO_GenEvent-END_EVENT_LISTING\n";
    let v3 = hepmc2_to_hepmc3(input);
    assert_eq!(lines_starting(&v3, "V "), ["V -1 0 [1]"]);
    let back = hepmc3_to_hepmc2(&v3);
    quirk_merge::io::hepmc2::check_delphes_rules(&back).unwrap();
    assert_eq!(
        String::from_utf8_lossy(&back),
        "HepMC::Version 2.06.09\nHepMC::IO_GenEvent-START_EVENT_LISTING\n\
         E 1 -1 -1.0 -1.0 -1.0 0 0 2 10003 10001 0 0\nU GEV MM\n\
         V -1 0 0.0 0.0 0.0 0.0 0 2 0\n\
         P 10001 22 0.0 1.0 0.0 1.0 0.0 1 0.0 0.0 0 0\n\
         P 10002 211 1.0 0.0 0.0 1.5 0.1 1 0.0 0.0 0 0\n\
         V -2 0 0.0 0.0 0.0 0.0 1 1 0\n\
         P 10003 11 0.0 0.0 10.0 10.0 0.0 2 0.0 0.0 -2 0\n\
         P 10004 11 0.0 0.0 10.0 10.0 0.0 1 0.0 0.0 0 0\n\
         HepMC::IO_GenEvent-END_EVENT_LISTING\n"
    );

    let single = b"HepMC::Version 2.06.09\nHepMC::IO_GenEvent-START_EVENT_LISTING\n\
        E 7 -1 -1.0 -1.0 -1.0 0 0 1 10001 10002 0 0\nU GEV CM\n\
        V -1 0 0.0 0.0 0.0 0.0 0 3 0\n\
        P 10001 2212 0.0 0.0 10.0 10.0 0.938 4 0.0 0.0 0 0\n\
        P 10002 2212 0.0 0.0 -10.0 10.0 0.938 4 0.0 0.0 0 0\n\
        P 10003 211 1.0 0.0 0.0 1.5 0.1 1 0.0 0.0 0 2 1 501 2 0\n\
        HepMC::IO_GenEvent-END_EVENT_LISTING\n";
    let back = hepmc3_to_hepmc2(&hepmc2_to_hepmc3(single));
    assert_eq!(
        String::from_utf8_lossy(&back),
        String::from_utf8_lossy(single)
    );
}

/// HepMC2 has no unset vertex position: HepMC3 -> HepMC2 writes a vertex without one where
/// HepMC3 places it (GenVertex::position(): the production vertex of its first incoming
/// particle that has one, recursively, then the event's position; an explicit `@ 0 0 0 0` is
/// unset too), as HepMC3's WriterAsciiHepMC2 and pyhepmc do for this input. They were written
/// at 0 0 0 0. HepMC3 output keeps them unset (HepMC3 reads the same places back), and a
/// HepMC2 input's explicit 0 0 0 0 below a displaced vertex (Sherpa) stays 0 0 0 0.
#[test]
fn hepmc2_output_places_unset_hepmc3_vertices_where_hepmc3_does() {
    let input = b"HepMC::Version 3.02.06\nHepMC::Asciiv3-START_EVENT_LISTING\nE 1 5 8\nU GEV MM\n\
        P 1 0 2212 0 0 6500 6500 0.938 4\nP 2 0 2212 0 0 -6500 6500 0.938 4\n\
        V -1 0 [1] @ 1 2 30 40\nP 3 -1 21 0 0 1000 1000 0 21\n\
        V -2 0 [2] @ 5 6 70 80\nP 4 -2 21 0 0 -1000 1000 0 21\n\
        V -3 0 [4,3]\nP 5 -3 8 0 0 0 2000 1000 22\nP 6 -3 -8 0 0 0 0 0 1\n\
        P 7 5 8 0 0 0 2000 1000 1\nV -5 0 [7] @ 0 0 0 0\nP 8 -5 21 0 0 0 0 0 1\n\
        E 2 1 2 @ 7 8 9 10\nU GEV MM\nP 1 0 2212 0 0 1 1 0.938 4\nV -1 0 [1]\nP 2 -1 22 0 0 1 1 0 1\n\
        HepMC::Asciiv3-END_EVENT_LISTING\n";
    let v2 = hepmc3_to_hepmc2(input);
    let places: Vec<String> = lines_starting(&v2, "V ")
        .iter()
        .map(|l| l.split(' ').skip(1).take(6).collect::<Vec<_>>().join(" "))
        .collect();
    assert_eq!(
        places,
        [
            "-1 0 1.0 2.0 30.0 40.0",
            "-2 0 5.0 6.0 70.0 80.0",
            "-3 0 5.0 6.0 70.0 80.0",
            "-4 0 5.0 6.0 70.0 80.0",
            "-5 0 5.0 6.0 70.0 80.0",
            "-1 0 7.0 8.0 9.0 10.0",
        ]
    );
    let (run, events, err) = read_all(input, "in.hepmc3");
    assert!(err.is_none(), "{err:?}");
    let v3 = write_all(&run, &events, WriteOptions::default());
    assert_eq!(lines_starting(&v3, "V -3 0 "), ["V -3 0 [4,3]"]);

    let sherpa = b"HepMC::Version 2.06.09\nHepMC::IO_GenEvent-START_EVENT_LISTING\n\
        E 1 -1 -1.0 -1.0 -1.0 0 0 2 0 0 0 0\nU GEV MM\n\
        V -1 0 1.0 2.0 3.0 4.0 0 1 0\n\
        P 10001 21 0.0 0.0 10.0 10.0 0.0 2 0.0 0.0 -2 0\n\
        V -2 0 0.0 0.0 0.0 0.0 0 1 0\n\
        P 10002 21 0.0 0.0 10.0 10.0 0.0 1 0.0 0.0 0 0\n\
        HepMC::IO_GenEvent-END_EVENT_LISTING\n";
    let mut reader = quirk_merge::io::hepmc2::Reader::new(&sherpa[..], "in.hepmc2").unwrap();
    let mut event = Event::new();
    assert!(reader.read_event(&mut event).unwrap());
    let mut writer = quirk_merge::io::hepmc2::Writer::new(Vec::new(), WriteOptions::default());
    writer.write_event(&event, reader.run_info()).unwrap();
    let again = writer.finish(reader.run_info()).unwrap();
    assert_eq!(
        String::from_utf8_lossy(&again),
        String::from_utf8_lossy(sherpa)
    );
}
