//! The parallel paths write the bytes of the sequential run, for every
//! thread count and every chunking (issue: deterministic chunks and threads).

mod common;

use quirk_merge::convert::{self, ConvertOptions};
use quirk_merge::io::Format;
use quirk_merge::merge::MergeConfig;
use quirk_merge::pipeline::{run_merge, MergeJob};
use std::path::Path;

fn read(p: &Path) -> Vec<u8> {
    std::fs::read(p).unwrap()
}

/// A small production LHE: g g -> 8 -8 at m = 1000 GeV with balanced momenta.
fn production_lhe(dir: &Path, n: usize) -> String {
    let mut s = String::from(
        "<LesHouchesEvents version=\"3.0\">\n<header>\n</header>\n<init>\n 2212 2212 6500.0 6500.0 0 0 247000 247000 3 1\n 0.01 0.0001 0.01 1\n</init>\n",
    );
    let m = 1000.0f64;
    for i in 0..n {
        let big_m = 2.0 * m + 50.0 + 37.0 * i as f64;
        let p = ((big_m / 2.0).powi(2) - m * m).sqrt();
        let (c, ph) = ((i as f64 * 0.37).sin(), i as f64 * 1.3);
        let sn = (1.0 - c * c).sqrt();
        let q = [p * sn * ph.cos(), p * sn * ph.sin(), p * c, big_m / 2.0];
        let e1 = big_m / 2.0;
        s.push_str(&format!(
            "<event>\n 4 1 0.01 1000.0 0.0078 0.1\n 21 -1 0 0 501 502 0.0 0.0 {e1} {e1} 0.0 0.0 9.0\n 21 -1 0 0 502 503 0.0 0.0 {} {e1} 0.0 0.0 9.0\n 8 1 1 2 501 0 {} {} {} {} 1000.0 0.0 9.0\n -8 1 1 2 0 503 {} {} {} {} 1000.0 0.0 9.0\n</event>\n",
            -e1, q[0], q[1], q[2], q[3], -q[0], -q[1], -q[2], q[3]
        ));
    }
    s.push_str("</LesHouchesEvents>\n");
    let path = dir.join("pairs.lhe");
    std::fs::write(&path, s).unwrap();
    path.to_str().unwrap().to_string()
}

fn job(
    production: &str,
    output: &str,
    format: Format,
    threads: usize,
    chunk: Option<(u64, u64)>,
) -> MergeJob {
    MergeJob {
        production: production.into(),
        jets: None,
        recycle_jets: false,
        jets_cache_particles: quirk_merge::pipeline::JETS_CACHE_PARTICLES,
        output: output.into(),
        format,
        write: Default::default(),
        config: MergeConfig {
            efrac: 0.7,
            seed: 99,
            ..Default::default()
        },
        skip: 0,
        max_events: None,
        chunk,
        skip_bad: false,
        strict: false,
        progress: false,
        verbose: false,
        threads,
    }
}

#[test]
fn merge_output_is_the_same_for_every_thread_count_and_chunking() {
    let dir = tempfile::tempdir().unwrap();
    let prod = production_lhe(dir.path(), 37);
    for format in [Format::HepMC2, Format::HepMC3, Format::Lhe] {
        let single = dir.path().join(format!("single.{}", format.name()));
        let stats = run_merge(&job(&prod, single.to_str().unwrap(), format, 1, None)).unwrap();
        assert_eq!(stats.events_out, 37);
        let reference = read(&single);
        for threads in [2, 3, 5, 8, 12] {
            let p = dir.path().join(format!("t{threads}.{}", format.name()));
            let s = run_merge(&job(&prod, p.to_str().unwrap(), format, threads, None)).unwrap();
            assert_eq!(s.events_out, 37);
            assert_eq!(s.pions.mean(), stats.pions.mean());
            assert!(
                read(&p) == reference,
                "{format} with {threads} threads differs"
            );
        }
        for n in [2u64, 4, 7] {
            let mut parts = Vec::new();
            for i in 1..=n {
                let p = dir.path().join(format!("c{i}of{n}.{}", format.name()));
                run_merge(&job(
                    &prod,
                    p.to_str().unwrap(),
                    format,
                    1 + (i as usize % 2),
                    Some((i, n)),
                ))
                .unwrap();
                parts.push(p.to_str().unwrap().to_string());
            }
            let joined = dir.path().join(format!("joined{n}.{}", format.name()));
            convert::convert(
                &parts,
                joined.to_str().unwrap(),
                &ConvertOptions {
                    to: Some(format),
                    ..Default::default()
                },
            )
            .unwrap();
            assert!(
                read(&joined) == reference,
                "{format}: {n} chunks joined differ from the single run"
            );
        }
    }
}

/// A HepMC3 production run (its cross section each event's own `GenCrossSection`, running)
/// merged into LHE: the init is synthesised at the run's first production event, as
/// quirk-convert makes it, so every chunk writes the single run's init and the chunks
/// joined are the single run (each chunk took its own first event's cross section, and the
/// join combined the differing processes); a chunk that selects no event writes it too (it
/// wrote beams 0 and a process of cross section 0).
#[test]
fn merge_chunks_of_a_hepmc3_production_into_lhe_join_into_the_single_run() {
    let dir = tempfile::tempdir().unwrap();
    let lhe = production_lhe(dir.path(), 23);
    let h3 = dir.path().join("prod.hepmc3");
    convert::convert(&[lhe], h3.to_str().unwrap(), &ConvertOptions::default()).unwrap();
    // a running cross section: event k has 100 + k pb
    let mut k = 0;
    let text: String = String::from_utf8(read(&h3))
        .unwrap()
        .lines()
        .map(|l| {
            if let Some(rest) = l.strip_prefix("A 0 GenCrossSection ") {
                k += 1;
                let tail: Vec<&str> = rest.split(' ').skip(1).collect();
                format!("A 0 GenCrossSection {}.5 {}\n", 100 + k, tail.join(" "))
            } else {
                format!("{l}\n")
            }
        })
        .collect();
    assert_eq!(k, 23, "the production has a cross section per event");
    std::fs::write(&h3, text).unwrap();
    let prod = h3.to_str().unwrap().to_string();
    let single = dir.path().join("single.lhe");
    run_merge(&job(&prod, single.to_str().unwrap(), Format::Lhe, 1, None)).unwrap();
    let reference = read(&single);
    assert!(
        String::from_utf8_lossy(&reference).contains(" 101.5 "),
        "the init has the first event's cross section"
    );
    for threads in [1, 2] {
        let mut parts = Vec::new();
        // 30 chunks of 23 events: some select none
        for (i, n) in [(1, 3), (2, 3), (3, 3), (1, 30), (2, 30), (30, 30)] {
            let p = dir.path().join(format!("c{i}of{n}t{threads}.lhe"));
            run_merge(&job(
                &prod,
                p.to_str().unwrap(),
                Format::Lhe,
                threads,
                Some((i, n)),
            ))
            .unwrap();
            assert_eq!(
                read(&p)
                    .split(|&b| b == b'\n')
                    .take_while(|l| l != b"</init>")
                    .map(String::from_utf8_lossy)
                    .collect::<Vec<_>>(),
                reference
                    .split(|&b| b == b'\n')
                    .take_while(|l| l != b"</init>")
                    .map(String::from_utf8_lossy)
                    .collect::<Vec<_>>(),
                "chunk {i} of {n} on {threads} threads: another init"
            );
            if n == 3 {
                parts.push(p.to_str().unwrap().to_string());
            }
        }
        let joined = dir.path().join(format!("joined{threads}.lhe"));
        convert::convert(
            &parts,
            joined.to_str().unwrap(),
            &ConvertOptions {
                to: Some(Format::Lhe),
                ..Default::default()
            },
        )
        .unwrap();
        assert!(
            read(&joined) == reference,
            "{threads} threads: 3 chunks joined differ from the single run"
        );
    }
}

/// Every event read back from `path` (our reader) carries one weight per
/// name in force; the names each event was read with.
fn names_read_back(path: &Path) -> Vec<Vec<String>> {
    let mut reader = quirk_merge::io::open_reader(path.to_str().unwrap()).unwrap();
    let mut event = quirk_merge::Event::new();
    let mut names = Vec::new();
    while reader
        .read_event(&mut event)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
    {
        let run = reader.run_info();
        assert_eq!(
            event.weights.len(),
            run.weight_names.len(),
            "{}",
            path.display()
        );
        names.push(run.weight_names.clone());
    }
    names
}

/// Weight names first met in the middle of the input (an LHE weight id from
/// event `from` on) name those weights in the output: HepMC2 in the `N`
/// lines, HepMC3 with a `W` line of all the names right before the event
/// where they grew, as HepMC3 writes run information that changed. The same
/// bytes on every thread count, where the names grow inside a batch of the
/// pipeline (event 3) or at its first event (event 5: batches of 4), and
/// for chunks joined. (HepMC3 declared the names of the first event only,
/// a file our reader refused; HepMC2 named the new weight `w1`.)
#[test]
fn weight_names_that_grow_are_declared_where_they_grow() {
    let dir = tempfile::tempdir().unwrap();
    let plain = std::fs::read_to_string(production_lhe(dir.path(), 13)).unwrap();
    for from in [3usize, 5] {
        let mut text = String::new();
        for (k, block) in plain.split_inclusive("</event>\n").enumerate() {
            match block.strip_suffix("</event>\n") {
                Some(b) if k + 1 >= from => text.push_str(&format!(
                    "{b}<rwgt>\n<wgt id=\"muR2\"> {} </wgt>\n</rwgt>\n</event>\n",
                    0.02 + k as f64
                )),
                _ => text.push_str(block),
            }
        }
        let prod = dir.path().join(format!("grow{from}.lhe"));
        std::fs::write(&prod, &text).unwrap();
        let prod = prod.to_str().unwrap();
        for format in [Format::HepMC2, Format::HepMC3] {
            let single = dir.path().join(format!("single{from}.{}", format.name()));
            run_merge(&job(prod, single.to_str().unwrap(), format, 1, None)).unwrap();
            let reference = read(&single);
            let out = String::from_utf8(reference.clone()).unwrap();
            let names = names_read_back(&single);
            assert_eq!(names.len(), 13);
            for (k, n) in names.iter().enumerate() {
                let want: &[&str] = if k + 1 >= from {
                    &["Weight", "muR2"]
                } else {
                    &["Weight"]
                };
                assert_eq!(n, want, "{format}, event {}", k + 1);
            }
            if format == Format::HepMC3 {
                let grown = out
                    .find("\nW Weight\\|muR2\n")
                    .expect("no W line of the names");
                assert!(out[grown + 1..].starts_with(&format!("W Weight\\|muR2\nE {from} ")));
                assert_eq!(out.matches("\nW Weight").count(), 2);
            } else {
                assert!(!out.contains("\"w1\""), "a weight named w1");
            }
            for threads in [2, 3] {
                let p = dir.path().join(format!("t{threads}.{}", format.name()));
                run_merge(&job(prod, p.to_str().unwrap(), format, threads, None)).unwrap();
                assert!(
                    read(&p) == reference,
                    "{format}, names from event {from}, {threads} threads differ"
                );
            }
            for n in [2u64, 3] {
                let mut parts = Vec::new();
                for i in 1..=n {
                    let p = dir.path().join(format!("c{i}of{n}.{}", format.name()));
                    run_merge(&job(prod, p.to_str().unwrap(), format, 2, Some((i, n)))).unwrap();
                    parts.push(p.to_str().unwrap().to_string());
                }
                let opts = ConvertOptions {
                    to: Some(format),
                    ..Default::default()
                };
                convert_in_pieces(dir.path(), &parts, "joined", &opts).unwrap();
                assert!(
                    read(&dir.path().join("one.joined")) == reference,
                    "{format}, names from event {from}: {n} chunks joined differ"
                );
            }
        }
    }
    // conversion: LHE with an id from event 130 to HepMC3, in pieces, and that
    // HepMC3 file (its W line between events) converted again gives itself
    let lhe = dir.path().join("grown.lhe");
    std::fs::write(
        &lhe,
        edited_lhe(|k, block| {
            if k >= 130 {
                block.replace(
                    "</event>",
                    "<rwgt>\n<wgt id=\"alt\"> 1.5e-3 </wgt>\n</rwgt>\n</event>",
                )
            } else {
                block.to_string()
            }
        }),
    )
    .unwrap();
    let opts = ConvertOptions {
        to: Some(Format::HepMC3),
        ..Default::default()
    };
    let inputs = [lhe.to_str().unwrap().to_string()];
    convert_in_pieces(dir.path(), &inputs, "h3", &opts).unwrap();
    let first = dir.path().join("first.hepmc3");
    std::fs::rename(dir.path().join("one.h3"), &first).unwrap();
    let names = names_read_back(&first);
    assert_eq!(names.len(), 300);
    assert_eq!(names[128].len() + 1, names[129].len());
    let again = [first.to_str().unwrap().to_string()];
    convert_in_pieces(dir.path(), &again, "h3", &opts).unwrap();
    assert!(
        read(&dir.path().join("one.h3")) == read(&first),
        "HepMC3 to HepMC3 changed the file"
    );
}

/// `--recycle-jets` keeps the jets events in memory up to a number of particles
/// (`MergeJob::jets_cache_particles`); a jets file with more is read again from the start
/// each time it runs out. Both ways give the same bytes, on any thread count and chunking:
/// here 5 jets events of 779 particles each for 23 production events (4 wraps), kept
/// whole, dropped after 2 events, or never kept.
#[test]
fn recycled_jets_give_the_same_bytes_cached_or_read_again() {
    let dir = tempfile::tempdir().unwrap();
    let prod = production_lhe(dir.path(), 23);
    let mut jets_text = String::new();
    let mut events = 0;
    for line in fixture_text("scalar_m2000_gg.hepmc2.gz").lines() {
        if line.starts_with("E ") {
            events += 1;
        }
        if events <= 5 || line.starts_with("HepMC::IO_GenEvent-END") {
            jets_text.push_str(line);
            jets_text.push('\n');
        }
    }
    let jets = dir.path().join("jets.hepmc2");
    std::fs::write(&jets, jets_text).unwrap();
    let run = |name: &str, cache: usize, threads: usize, chunk: Option<(u64, u64)>| {
        let out = dir.path().join(name);
        let mut j = job(&prod, out.to_str().unwrap(), Format::HepMC2, threads, chunk);
        j.jets = Some(jets.to_str().unwrap().into());
        j.recycle_jets = true;
        j.jets_cache_particles = cache;
        run_merge(&j).unwrap();
        out.to_str().unwrap().to_string()
    };
    let reference = read(Path::new(&run("cached.hepmc2", 1_000_000, 1, None)));
    for (cache, threads) in [(0, 1), (1500, 1), (0, 2), (1500, 3)] {
        let p = run(&format!("c{cache}t{threads}.hepmc2"), cache, threads, None);
        assert!(
            read(Path::new(&p)) == reference,
            "a cache of {cache} particles on {threads} threads differs from the whole cache"
        );
    }
    // chunks start past the end of the jets file before its length is known
    let parts: Vec<String> = (1..=3)
        .map(|i| run(&format!("part{i}.hepmc2"), 0, 1, Some((i, 3))))
        .collect();
    let joined = dir.path().join("joined.hepmc2");
    convert::convert(
        &parts,
        joined.to_str().unwrap(),
        &ConvertOptions {
            to: Some(Format::HepMC2),
            ..Default::default()
        },
    )
    .unwrap();
    assert!(
        read(&joined) == reference,
        "chunks without the cache differ"
    );
}

/// An error found while reading (a jets file that runs out, a truncated production file)
/// comes after the events read before it: when one of those cannot be merged, its error is
/// the one reported, on every thread count, as on one thread. The parallel merge stopped at
/// the read error and reported it instead, its earlier events never merged.
#[test]
fn an_event_error_before_a_read_error_is_the_one_reported_on_every_thread_count() {
    let dir = tempfile::tempdir().unwrap();
    let prod = production_lhe(dir.path(), 12);
    let text = std::fs::read_to_string(&prod).unwrap();
    // event 3 loses its quirk pair (6 -6: no pair to detect)
    let mut events: Vec<String> = text.split("<event>").map(str::to_string).collect();
    events[3] = events[3]
        .replace(" 8 1 1 2 ", " 6 1 1 2 ")
        .replace(" -8 1 1 2 ", " -6 1 1 2 ");
    let broken = dir.path().join("broken.lhe");
    std::fs::write(&broken, events.join("<event>")).unwrap();
    // ... and the file ends inside event 4; the jets file has 3 events: both read errors come
    // while the batch of events 1-4 is read, before a worker has seen event 3
    let joined = events.join("<event>");
    let cut = &joined[..joined.match_indices("<event>").nth(3).unwrap().0 + 30];
    let truncated = dir.path().join("truncated.lhe");
    std::fs::write(&truncated, cut).unwrap();
    let mut jets_text = String::new();
    let mut n = 0;
    for line in fixture_text("scalar_m2000_gg.hepmc2.gz").lines() {
        n += usize::from(line.starts_with("E "));
        if n <= 3 || line.starts_with("HepMC::IO_GenEvent-END") {
            jets_text.push_str(line);
            jets_text.push('\n');
        }
    }
    let jets = dir.path().join("jets.hepmc2");
    std::fs::write(&jets, jets_text).unwrap();
    let out = dir.path().join("out.hepmc2");
    for (production, with_jets) in [(&broken, true), (&truncated, false)] {
        let mut first: Option<String> = None;
        for threads in [1, 2, 3, 5] {
            let mut j = job(
                production.to_str().unwrap(),
                out.to_str().unwrap(),
                Format::HepMC2,
                threads,
                None,
            );
            if with_jets {
                j.jets = Some(jets.to_str().unwrap().into());
            }
            let e = run_merge(&j).unwrap_err();
            let msg = e.to_string();
            assert_eq!(e.exit_code(), 3, "{threads} threads: {msg}");
            assert!(
                msg.contains("(event 3, number 3)"),
                "{threads} threads: {msg}"
            );
            match &first {
                None => first = Some(msg),
                Some(m) => assert_eq!(&msg, m, "{threads} threads"),
            }
            assert!(!out.exists());
        }
    }
}

/// Convert `input` to `to` on one thread and on each of `threads`, asserting
/// that every parallel output has the sequential one's bytes; the summaries
/// (sequential, then one per thread count).
fn convert_with_threads(
    dir: &Path,
    input: &str,
    to: Format,
    ext: &str,
    threads: &[usize],
) -> (convert::ConvertSummary, Vec<convert::ConvertSummary>) {
    let run = |name: &str, threads: usize| {
        let out = dir.join(format!("{name}.{ext}"));
        let opts = ConvertOptions {
            to: Some(to),
            threads,
            ..Default::default()
        };
        let s = convert::convert(&[input.to_string()], out.to_str().unwrap(), &opts).unwrap();
        (s, read(&out))
    };
    let (one, bytes) = run("one", 0); // the default: sequential
    let many = threads
        .iter()
        .map(|&t| {
            let (s, b) = run("many", t);
            assert!(b == bytes, "{input} to {to} with {t} threads differs");
            s
        })
        .collect();
    (one, many)
}

/// Inputs of many batches (a batch closes at 8192 input particles): the
/// shipped fixtures and an LHE file of 5000 events, to every format (12 threads:
/// smaller pieces and one written buffer kept per thread, others' taken).
#[test]
fn convert_output_of_many_batches_is_the_same_for_every_thread_count() {
    let dir = tempfile::tempdir().unwrap();
    let fixtures = Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures");
    let lhe = std::fs::read_to_string(fixtures.join("quirk_pairs_m1000.lhe")).unwrap();
    let (a, b) = (
        lhe.find("<event>").unwrap(),
        lhe.rfind("</event>").unwrap() + 9,
    );
    let long = dir.path().join("pairs_5000.lhe");
    std::fs::write(
        &long,
        format!("{}{}{}", &lhe[..a], lhe[a..b].repeat(5), &lhe[b..]),
    )
    .unwrap();
    let inputs = [
        fixtures.join("qcd_dijet.hepmc2.gz"),
        fixtures.join("scalar_m2000_gg.hepmc2.gz"),
        long,
    ];
    for input in &inputs {
        let input = input.to_str().unwrap().to_string();
        for to in [Format::HepMC2, Format::HepMC3, Format::Lhe] {
            let (one, many) = convert_with_threads(dir.path(), &input, to, "out", &[2, 3, 12]);
            for s in many {
                assert_eq!(s.written, one.written);
            }
        }
    }
}

#[test]
fn convert_output_is_the_same_for_every_thread_count() {
    let Some(corpus) = common::corpus_dir() else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    for rel in [
        "hepmc3-tests/inputIO6.hepmc",
        "hepmc3-tests/example.hepmc3",
        "lhe-real/pylhe-testfile-madgraph-2.2.1-Z-mlm.lhe.gz",
        "hepmc3-tests/inputIO11.lhe",
    ] {
        let input = corpus.join(rel).to_str().unwrap().to_string();
        for to in [Format::HepMC2, Format::HepMC3, Format::Lhe, Format::Jsonl] {
            let (_, many) = convert_with_threads(dir.path(), &input, to, "out.gz", &[2, 4]);
            for s in many {
                assert!(s.written > 0);
            }
        }
    }
}

/// Pythia's `#pdf` lines become PDF info (HepMC2 `F`, HepMC3 `GenPdfInfo`) and come back as
/// `#pdf` lines in LHE output alike with one thread and several (the pieces' readers take the
/// init's PDFSUP from the snapshot); every fifth line is not Pythia's form and gives none.
#[test]
fn lhe_pdf_lines_convert_alike_for_every_thread_count() {
    let dir = tempfile::tempdir().unwrap();
    let plain = std::fs::read_to_string(production_lhe(dir.path(), 3000)).unwrap();
    let mut k = 0;
    let text = plain
        .split_inclusive("</event>\n")
        .map(|block| {
            k += 1;
            let line = if k % 5 == 0 {
                "#pdf 21 21 0.1 0.2".to_string()
            } else {
                format!(
                    "#pdf 21 21 {} 0.2 {}.5 0.25 0.75",
                    0.01 * (k % 90 + 1) as f64,
                    k
                )
            };
            block.replacen("</event>\n", &format!("{line}\n</event>\n"), 1)
        })
        .collect::<String>();
    let input = dir.path().join("pdf.lhe");
    std::fs::write(&input, text).unwrap();
    let input = input.to_str().unwrap().to_string();
    for (to, ext, tag) in [
        (Format::HepMC2, "hepmc2", "\nF 21 21 "),
        (Format::HepMC3, "hepmc3", "\nA 0 GenPdfInfo 21 21 "),
    ] {
        convert_with_threads(dir.path(), &input, to, ext, &[2, 3]);
        let out = dir.path().join(format!("one.{ext}"));
        let bytes = String::from_utf8(read(&out)).unwrap();
        assert_eq!(bytes.matches(tag).count(), 2400, "{to}");
        assert!(bytes.contains(&format!("{tag}0.02 0.2 1.5 0.25 0.75 247000 247000\n")));
        // and back to LHE
        let back_in = dir.path().join(format!("pdf_in.{ext}"));
        std::fs::rename(&out, &back_in).unwrap();
        convert_with_threads(
            dir.path(),
            back_in.to_str().unwrap(),
            Format::Lhe,
            "lhe",
            &[2, 3],
        );
        let back = String::from_utf8(read(&dir.path().join("one.lhe"))).unwrap();
        assert_eq!(back.matches("\n#pdf 21 21 ").count(), 2400, "{to}");
        assert!(back.contains(" 0 0 247000 247000 3 1\n"), "{to}");
    }
}

#[test]
fn chunks_cover_every_event_once_in_order() {
    for total in [0u64, 1, 5, 37, 1000] {
        for n in 1..=9u64 {
            let mut next = 0;
            for i in 1..=n {
                let (a, b) = quirk_merge::io::input::chunk_range(i, n, total);
                assert_eq!(a, next);
                assert!(b >= a);
                next = b;
            }
            assert_eq!(next, total);
        }
    }
}

/// The dijet events with their `E` lines written as the readers take them
/// besides `E `: HepMC2 with the last `E` line indented, with every one
/// indented, with far indentation and tabs; HepMC3 with a tab after the `E`.
fn e_line_variants(dir: &Path) -> Vec<String> {
    let write = |name: &str, text: &str| {
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        p.to_str().unwrap().to_string()
    };
    let plain = edited_hepmc2(|_, l| Some(l.to_string()));
    let last = plain.rfind("\nE ").unwrap() + 1;
    let h3 = dir.join("plain.hepmc3");
    convert::convert(
        &[write("plain.hepmc2", &plain)],
        h3.to_str().unwrap(),
        &ConvertOptions::default(),
    )
    .unwrap();
    let h3 = std::fs::read_to_string(&h3).unwrap();
    vec![
        write(
            "last_indented.hepmc2",
            &format!("{} {}", &plain[..last], &plain[last..]),
        ),
        write("indented.hepmc2", &plain.replace("\nE ", "\n  E ")),
        write(
            "far_and_tabs.hepmc2",
            &edited_hepmc2(|e, l| {
                Some(match l.strip_prefix("E ") {
                    Some(rest) if e % 2 == 0 => format!("{}E {rest}", " ".repeat(40)),
                    Some(rest) => format!("\t E\t{rest}"),
                    None => l.to_string(),
                })
            }),
        ),
        write("tabs.hepmc3", &h3.replace("\nE ", "\nE\t")),
    ]
}

/// `--chunk` counts the events the readers read ([`e_line_variants`]): the
/// chunks hold every event once, in order, and joined they are the single
/// run (the counter took only lines starting with `E ` and lost the events
/// of the others).
#[test]
fn chunks_hold_every_event_however_the_e_lines_are_written() {
    let dir = tempfile::tempdir().unwrap();
    let to = |name: &str| dir.path().join(name).to_str().unwrap().to_string();
    for input in &e_line_variants(dir.path()) {
        let opts = ConvertOptions {
            to: Some(Format::HepMC3),
            ..Default::default()
        };
        let whole = convert::convert(std::slice::from_ref(input), &to("whole.hepmc3"), &opts)
            .unwrap_or_else(|e| panic!("{input}: {e}"));
        assert_eq!(whole.read, 50, "{input}");
        assert_eq!(
            quirk_merge::io::input::count_events(input).unwrap(),
            whole.read,
            "{input}"
        );
        for n in [2u64, 3] {
            let parts: Vec<String> = (1..=n)
                .map(|i| {
                    let part = to(&format!("part{i}.hepmc3"));
                    let chunk = ConvertOptions {
                        chunk: Some((i, n)),
                        ..opts.clone()
                    };
                    convert::convert(std::slice::from_ref(input), &part, &chunk).unwrap();
                    part
                })
                .collect();
            let joined = convert::convert(&parts, &to("joined.hepmc3"), &opts).unwrap();
            assert_eq!(joined.read, 50, "{input}: {n} chunks");
            assert!(
                read(&dir.path().join("joined.hepmc3")) == read(&dir.path().join("whole.hepmc3")),
                "{input}: {n} chunks joined differ from the single run"
            );
        }
    }
}

/// HepMC2 whose `C` lines are a running estimate (one per event, each
/// other): every chunk writes the run of the whole conversion (the one at the
/// first event selected, not at the chunk's first), so the chunks converted to
/// LHE have the <init> of the single run, and joined are byte-identical to it
/// (their <init> cross sections differed and were combined). The same for
/// HepMC3, whose cross sections are the events' (`GenCrossSection`): the
/// synthesised <init> is the first event selected's (it was each chunk's
/// own first event's).
#[test]
fn chunks_of_running_cross_sections_join_into_the_single_run() {
    let dir = tempfile::tempdir().unwrap();
    let to = |name: &str| dir.path().join(name).to_str().unwrap().to_string();
    let (hepmc2, hepmc3) = dijet_hepmc2_and_hepmc3(dir.path());
    for (input, format, skip) in [
        (&hepmc2, Format::Lhe, 0),
        (&hepmc2, Format::Lhe, 5),
        (&hepmc2, Format::HepMC3, 5),
        (&hepmc3, Format::Lhe, 0),
        (&hepmc3, Format::Lhe, 5),
    ] {
        let ext = format.name();
        let opts = ConvertOptions {
            to: Some(format),
            skip,
            ..Default::default()
        };
        let whole = to(&format!("whole.{ext}"));
        convert::convert(std::slice::from_ref(input), &whole, &opts).unwrap();
        for n in [2u64, 3] {
            let parts: Vec<String> = (1..=n)
                .map(|i| {
                    let part = to(&format!("part{i}.{ext}"));
                    let chunk = ConvertOptions {
                        chunk: Some((i, n)),
                        threads: 1 + (i as usize % 2),
                        ..opts.clone()
                    };
                    convert::convert(std::slice::from_ref(input), &part, &chunk).unwrap();
                    part
                })
                .collect();
            let joined = to(&format!("joined.{ext}"));
            let join = ConvertOptions {
                to: Some(format),
                ..Default::default()
            };
            convert::convert(&parts, &joined, &join).unwrap();
            assert!(
                read(Path::new(&joined)) == read(Path::new(&whole)),
                "{input} to {format}, --skip {skip}: {n} chunks joined differ from the single run"
            );
        }
    }
}

/// A chunk that selects no event (more chunks than events) wrote to LHE an `<init>` made
/// without an event (beams 0, a process of cross section 0), and a join of the chunks was
/// refused ("its processes [..] differ"): it writes the init of the others, made at the first
/// event selected (read and passed over), also when that is in a later input; with the
/// accounting of `--strict`, on one thread and two.
#[test]
fn chunks_that_select_no_event_write_the_init_of_the_others() {
    let dir = tempfile::tempdir().unwrap();
    let to = |name: &str| dir.path().join(name).to_str().unwrap().to_string();
    let (hepmc2, hepmc3) = dijet_hepmc2_and_hepmc3(dir.path());
    let head = |path: &str| {
        let text = read_string(path);
        let end = text.find("</init>").unwrap();
        text[..end].to_string()
    };
    // 3 events selected of 50, of 100 (the first selected in the second input: the run
    // written is taken at the first input's end, and the chunks with events wrote to LHE
    // from HepMC3 their own first event's cross section), 40 of 100
    for (inputs, skip) in [
        (vec![hepmc2.clone()], 47),
        (vec![hepmc3.clone()], 47),
        (vec![hepmc2.clone(), hepmc2.clone()], 97),
        (vec![hepmc3.clone(), hepmc3.clone()], 97),
        (vec![hepmc3.clone(), hepmc3.clone()], 60),
    ] {
        let opts = ConvertOptions {
            to: Some(Format::Lhe),
            skip,
            any_order: true,
            strict: true,
            ..Default::default()
        };
        let whole = to("whole.lhe");
        convert::convert(&inputs, &whole, &opts).unwrap();
        for threads in [1, 2] {
            let n = 7u64;
            let parts: Vec<String> = (1..=n)
                .map(|i| {
                    let part = to(&format!("part{i}.lhe"));
                    let chunk = ConvertOptions {
                        chunk: Some((i, n)),
                        threads,
                        ..opts.clone()
                    };
                    convert::convert(&inputs, &part, &chunk).unwrap();
                    assert!(
                        head(&part) == head(&whole),
                        "{inputs:?}, --skip {skip}, chunk {i} of {n} on {threads} threads: {}",
                        head(&part)
                    );
                    part
                })
                .collect();
            let joined = to("joined.lhe");
            convert::convert(&parts, &joined, &ConvertOptions::default())
                .unwrap_or_else(|e| panic!("{inputs:?} on {threads} threads: {e}"));
            assert!(
                read(Path::new(&joined)) == read(Path::new(&whole)),
                "{inputs:?}, --skip {skip}: chunks on {threads} threads joined differ from the single run"
            );
        }
    }
}

/// The same inputs in pieces: the bytes of one thread (HepMC2 pieces start
/// at indented `E` lines too, as its reader takes them), and an indented
/// HepMC3 `E` line, which its reader refuses, the same error.
#[test]
fn convert_in_pieces_takes_the_e_lines_the_readers_take() {
    let dir = tempfile::tempdir().unwrap();
    let mut inputs = e_line_variants(dir.path());
    let h3 = std::fs::read_to_string(dir.path().join("plain.hepmc3")).unwrap();
    let at = h3.match_indices("\nE ").nth(30).unwrap().0 + 1;
    let indented = dir.path().join("indented.hepmc3");
    std::fs::write(&indented, format!("{} {}", &h3[..at], &h3[at..])).unwrap();
    inputs.push(indented.to_str().unwrap().to_string());
    for input in &inputs {
        for opts in [
            ConvertOptions::default(),
            ConvertOptions {
                skip: 7,
                renumber: true,
                ..Default::default()
            },
        ] {
            let opts = ConvertOptions {
                to: Some(Format::HepMC3),
                ..opts
            };
            let r = convert_in_pieces(dir.path(), std::slice::from_ref(input), "out", &opts);
            if input.ends_with("indented.hepmc3") {
                let e = r.expect_err(input);
                assert!(e.contains("(event 30): malformed line"), "{e}");
            } else {
                assert_eq!(r.unwrap_or_else(|e| panic!("{input}: {e}")).read, 50);
            }
        }
    }
}

/// Convert `inputs` with `opts` on one thread, then with 2 and 3 threads and
/// pieces of several sizes (one event each, a few, the default): the same
/// bytes and summary, or the same error and no output. Returns what the
/// sequential run gave.
fn convert_in_pieces(
    dir: &Path,
    inputs: &[String],
    ext: &str,
    opts: &ConvertOptions,
) -> Result<convert::ConvertSummary, String> {
    convert_in_pieces_of(dir, inputs, ext, opts, &[2, 3], &[1, 700, 20_000, 0])
}

/// [`convert_in_pieces`] with these thread counts and piece sizes.
fn convert_in_pieces_of(
    dir: &Path,
    inputs: &[String],
    ext: &str,
    opts: &ConvertOptions,
    thread_counts: &[usize],
    piece_sizes: &[usize],
) -> Result<convert::ConvertSummary, String> {
    let run = |name: &str, threads: usize, piece_bytes: usize| {
        let out = dir.join(format!("{name}.{ext}"));
        let _ = std::fs::remove_file(&out);
        let opts = ConvertOptions {
            threads,
            piece_bytes,
            ..opts.clone()
        };
        let r = convert::convert(inputs, out.to_str().unwrap(), &opts);
        match r {
            Ok(s) => Ok((s, read(&out))),
            Err(e) => {
                assert!(!out.exists(), "{name}: output left after the error {e}");
                Err(e.to_string())
            }
        }
    };
    let one = run("one", 1, 0);
    for &threads in thread_counts {
        for &piece_bytes in piece_sizes {
            let many = run("many", threads, piece_bytes);
            match (&one, &many) {
                (Ok((s1, b1)), Ok((s2, b2))) => {
                    assert_eq!(s1, s2, "{threads} threads, pieces of {piece_bytes}");
                    assert!(
                        b1 == b2,
                        "{threads} threads, pieces of {piece_bytes}: bytes differ"
                    );
                }
                (Err(e1), Err(e2)) => {
                    assert_eq!(e1, e2, "{threads} threads, pieces of {piece_bytes}")
                }
                _ => panic!(
                    "{threads} threads, pieces of {piece_bytes}: {:?} against {:?}",
                    one.as_ref().map(|x| &x.0),
                    many.as_ref().map(|x| &x.0)
                ),
            }
        }
    }
    one.map(|(s, _)| s)
}

/// The dijet fixture in `dir` as HepMC2 (`dijet.hepmc2`) and converted to HepMC3
/// (`dijet.hepmc3`): their paths.
fn dijet_hepmc2_and_hepmc3(dir: &Path) -> (String, String) {
    let to = |name: &str| dir.join(name).to_str().unwrap().to_string();
    let hepmc2 = to("dijet.hepmc2");
    std::fs::write(&hepmc2, fixture_text("qcd_dijet.hepmc2.gz")).unwrap();
    let hepmc3 = to("dijet.hepmc3");
    convert::convert(
        std::slice::from_ref(&hepmc2),
        &hepmc3,
        &ConvertOptions::default(),
    )
    .unwrap();
    (hepmc2, hepmc3)
}

fn fixture_text(name: &str) -> String {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("fixtures")
        .join(name);
    let raw = std::fs::read(&path).unwrap();
    if name.ends_with(".gz") {
        use std::io::Read;
        let mut s = String::new();
        flate2::read::MultiGzDecoder::new(&raw[..])
            .read_to_string(&mut s)
            .unwrap();
        s
    } else {
        String::from_utf8(raw).unwrap()
    }
}

/// The 50 HepMC2 events of the dijet fixture, with `edit(event number, line)`
/// applied to every line of every event.
fn edited_hepmc2(edit: impl Fn(usize, &str) -> Option<String>) -> String {
    let mut out = String::new();
    let mut event = 0;
    for line in fixture_text("qcd_dijet.hepmc2.gz").lines() {
        if line.starts_with("E ") {
            event += 1;
        }
        if let Some(l) = edit(event, line) {
            out.push_str(&l);
            out.push('\n');
        }
    }
    out
}

/// 300 events of the LHE fixture, with `edit(event number, block)` applied to each event block.
fn edited_lhe(edit: impl Fn(usize, &str) -> String) -> String {
    let text = fixture_text("quirk_pairs_m1000.lhe");
    let first = text.find("<event>").unwrap();
    let mut out = text[..first].to_string();
    for (k, block) in text[first..]
        .split_inclusive("</event>\n")
        .take(300)
        .enumerate()
    {
        out.push_str(&edit(k + 1, block));
    }
    out.push_str("</LesHouchesEvents>\n");
    out
}

/// Pieces parsed in parallel, where the prediction is right and where it is
/// not: weight names that change in the middle of the input (later pieces
/// must know them), indented `E` lines, event tags the splitter counts and
/// the reader does not (in an LHE comment: wrong event counts, which matter
/// for --skip and --renumber), joins.
#[test]
fn convert_in_pieces_is_the_sequential_conversion() {
    let dir = tempfile::tempdir().unwrap();
    let write = |name: &str, text: &str| {
        let p = dir.path().join(name);
        std::fs::write(&p, text).unwrap();
        p.to_str().unwrap().to_string()
    };
    // HepMC2: a second weight from event 21 on, indented E lines in events 30-35
    let hepmc2 = write(
        "names.hepmc2",
        &edited_hepmc2(|e, line| {
            let mut l = line.to_string();
            if e >= 21 && line.starts_with("E ") {
                assert!(l.ends_with(" 1 1"));
                l = format!("{} 2 1 0.5", &l[..l.len() - 4]);
            }
            if e >= 21 && line.starts_with("N ") {
                l = "N 2 \"0\" \"extra\"".into();
            }
            if (30..=35).contains(&e) && line.starts_with("E ") {
                l = format!("  {l}");
            }
            Some(l)
        }),
    );
    // LHE: weights met for the first time in events 100 and 200
    let lhe = write(
        "names.lhe",
        &edited_lhe(|e, block| {
            let mut rwgt = String::new();
            if e >= 100 {
                rwgt.push_str("<wgt id='a'> 0.5 </wgt>\n");
            }
            if e >= 200 {
                rwgt.push_str("<wgt id='b'> 0.25 </wgt>\n");
            }
            if rwgt.is_empty() {
                block.to_string()
            } else {
                block.replace("</event>", &format!("<rwgt>\n{rwgt}</rwgt>\n</event>"))
            }
        }),
    );
    // HepMC2 listings one after the other (`cat a.hepmc2 b.hepmc2`), with blank
    // lines before the events of the second: lines between a piece's last event
    // and the next piece
    let listing = edited_hepmc2(|_, l| Some(l.to_string()));
    let cat = write(
        "cat.hepmc2",
        &format!("{listing}{}", listing.replace("\nE ", "\n\nE ")),
    );
    // LHE: a comment between events 10 and 11 that holds event-like lines, and
    // an epilogue that does: the splitter cuts inside them, the readers must not
    let commented = edited_lhe(|e, block| {
        if e == 10 {
            format!(
                "{block}<!-- a commented event\n</event>\n<event>\n{}-->\n",
                block.split_once('\n').unwrap().1
            )
        } else {
            block.to_string()
        }
    });
    let commented = commented.replace(
        "</LesHouchesEvents>\n",
        &format!(
            "</LesHouchesEvents>\n{}",
            edited_lhe(|_, b| b.to_string())
                .split_once("<event>")
                .unwrap()
                .1
        ),
    );
    let commented = write("commented.lhe", &commented);
    // HepMC3 (the HepMC2 one converted): a tool line between events 20 and 21,
    // and two listings one after the other
    let h3 = dir.path().join("names.hepmc3");
    convert::convert(
        std::slice::from_ref(&hepmc2),
        h3.to_str().unwrap(),
        &ConvertOptions::default(),
    )
    .unwrap();
    let h3 = std::fs::read_to_string(&h3).unwrap();
    let e21 = h3.match_indices("\nE ").nth(20).unwrap().0;
    let h3 = format!("{}\nT extra\\|1.0\\|a tool{}", &h3[..e21], &h3[e21..]);
    let hepmc3 = write("names.hepmc3", &format!("{h3}{h3}"));
    let plain = ConvertOptions::default();
    let skip_renumber = ConvertOptions {
        skip: 7,
        renumber: true,
        ..Default::default()
    };
    for (inputs, to, events) in [
        (vec![hepmc2.clone()], Format::HepMC3, 50),
        (vec![hepmc2.clone()], Format::HepMC2, 50),
        (vec![lhe.clone()], Format::HepMC2, 300),
        (vec![lhe.clone()], Format::Lhe, 300),
        (vec![lhe.clone(), lhe.clone()], Format::HepMC3, 600),
        (vec![hepmc2.clone(), hepmc2.clone()], Format::HepMC2, 100),
        (vec![cat.clone()], Format::HepMC3, 100),
        (vec![hepmc3.clone()], Format::HepMC2, 100),
        (vec![hepmc3.clone()], Format::HepMC3, 100),
        (vec![commented.clone()], Format::HepMC3, 300),
        (vec![commented.clone()], Format::Lhe, 300),
    ] {
        for opts in [&plain, &skip_renumber] {
            // (a file joined to itself: its numbers restart)
            let opts = ConvertOptions {
                to: Some(to),
                any_order: inputs.len() > 1,
                ..opts.clone()
            };
            let s = convert_in_pieces(dir.path(), &inputs, "out", &opts)
                .unwrap_or_else(|e| panic!("{inputs:?}: {e}"));
            assert_eq!(s.read, events);
            assert_eq!(s.written, s.read - opts.skip);
        }
    }
    // HepMC2 cross sections only in events 1 and 3 (the run written takes the
    // latest C line read): written to LHE, whose <init> shows them
    let sparse_xs = write(
        "sparse_xs.hepmc2",
        &edited_hepmc2(|e, line| match (e, line.starts_with("C ")) {
            (3, true) => Some("C 2.5 0.5".into()),
            (1, true) | (_, false) => Some(line.to_string()),
            _ => None,
        }),
    );
    for skip in [0, 2, 4, 49, 10_000] {
        let opts = ConvertOptions {
            skip,
            to: Some(Format::Lhe),
            ..Default::default()
        };
        convert_in_pieces(dir.path(), std::slice::from_ref(&sparse_xs), "out", &opts)
            .unwrap_or_else(|e| panic!("skip {skip}: {e}"));
    }
    // every event skipped: the run of the input's end is written
    let all = ConvertOptions {
        skip: 10_000,
        to: Some(Format::Lhe),
        ..Default::default()
    };
    let s = convert_in_pieces(dir.path(), &[lhe], "out", &all).unwrap();
    assert_eq!((s.read, s.written), (300, 0));
}

/// Joins whose run is known only from the events (HepMC2: the cross section
/// of a `C` line, a running estimate that changes from event to event) or is
/// combined from the inputs' (LHE cross sections that differ): the run
/// written is that of one thread whatever the threads and pieces, with
/// `--skip` within the first input, into the second and past both; and a
/// join writes the run its first input converted alone writes (the run is
/// the first input's).
#[test]
fn joins_write_the_run_of_one_thread() {
    let dir = tempfile::tempdir().unwrap();
    let write = |name: &str, text: &str| {
        let p = dir.path().join(name);
        std::fs::write(&p, text).unwrap();
        p.to_str().unwrap().to_string()
    };
    let h2 = write("dijet.hepmc2", &fixture_text("qcd_dijet.hepmc2.gz"));
    let lhe = edited_lhe(|_, b| b.to_string());
    let process = "3.448803e-02 6.367534e-04 3.448803e-02 1\n";
    assert!(lhe.contains(process));
    let lhe_a = write("a.lhe", &lhe);
    let lhe_b = write(
        "b.lhe",
        &lhe.replace(process, "4.0e-02 1.0e-03 3.448803e-02 1\n"),
    );
    let init = |path: &Path| {
        let text = String::from_utf8(read(path)).unwrap();
        let (a, b) = (text.find("<init>").unwrap(), text.find("</init>").unwrap());
        text[a..b].to_string()
    };
    for (inputs, events) in [
        (vec![h2.clone(), h2.clone()], 50),
        (vec![lhe_a, lhe_b], 300),
    ] {
        for to in [Format::Lhe, Format::HepMC3] {
            for skip in [0, 3, events, events + 3, 2 * events] {
                // (the same file twice: its numbers restart)
                let opts = ConvertOptions {
                    to: Some(to),
                    skip,
                    any_order: true,
                    ..Default::default()
                };
                let s = convert_in_pieces_of(dir.path(), &inputs, "out", &opts, &[2], &[1, 700, 0])
                    .unwrap_or_else(|e| panic!("{inputs:?} to {to}, skip {skip}: {e}"));
                assert_eq!(s.read, 2 * events);
            }
        }
    }
    // the <init> of the HepMC2 join is that of its first input alone
    let lhe_opts = ConvertOptions {
        to: Some(Format::Lhe),
        any_order: true,
        ..Default::default()
    };
    let alone = dir.path().join("alone.lhe");
    convert::convert(
        std::slice::from_ref(&h2),
        alone.to_str().unwrap(),
        &lhe_opts,
    )
    .unwrap();
    let joined = dir.path().join("joined.lhe");
    convert::convert(&[h2.clone(), h2], joined.to_str().unwrap(), &lhe_opts).unwrap();
    assert_eq!(init(&joined), init(&alone));
}

/// The text after `</LesHouchesEvents>` (POWHEG's random-number state) is written back by
/// LHE output, which takes the run at the first event, before the epilogue is read (it was
/// always dropped): on one thread, in pieces (also an epilogue cut into pieces, with lines
/// the splitter takes for events), from gzip, on the reading thread (`-n`), in chunks
/// joined, in a merge. It is the last input's when the output ends with that input's end:
/// none where the reading stops before it (a chunk but the last, `-n`), so that chunks
/// joined are the single run, also when `-n` is beyond the events.
#[test]
fn lhe_epilogue_is_written_back_on_every_path() {
    let dir = tempfile::tempdir().unwrap();
    let write = |name: &str, text: &str| {
        let p = dir.path().join(name);
        std::fs::write(&p, text).unwrap();
        p.to_str().unwrap().to_string()
    };
    let to = |name: &str| dir.path().join(name).to_str().unwrap().to_string();
    let epilogue = |x: &str| format!(" #Random number generator exit values: {x}\n#second line\n");
    let lhe = edited_lhe(|_, b| b.to_string());
    let a = write("a.lhe", &format!("{lhe}{}", epilogue("1 180398 0")));
    let b = write("b.lhe", &format!("{lhe}{}", epilogue("2 7 0")));
    let none = write("none.lhe", &lhe);
    // text after the end that holds event blocks: pieces are cut inside the epilogue
    let blocks = lhe.split_once("<event>").unwrap().1;
    let long_end = format!("{}{blocks}", epilogue("9 9 9"));
    let long = write("long.lhe", &format!("{lhe}{long_end}"));
    let gz = to("a.lhe.gz");
    {
        use std::io::Write;
        let mut enc = flate2::write::GzEncoder::new(
            std::fs::File::create(&gz).unwrap(),
            flate2::Compression::fast(),
        );
        enc.write_all(&read(Path::new(&a))).unwrap();
        enc.finish().unwrap();
    }
    let lhe_opts = ConvertOptions {
        to: Some(Format::Lhe),
        ..Default::default()
    };
    // what follows the output's own </LesHouchesEvents> (the first: no event holds one)
    let tail = |path: &str| {
        let text = read_string(path);
        let at = text.find("</LesHouchesEvents>\n").unwrap();
        text[at + "</LesHouchesEvents>\n".len()..].to_string()
    };
    let convert = |inputs: &[String], out: &str, opts: &ConvertOptions| {
        convert::convert(inputs, out, opts).unwrap_or_else(|e| panic!("{inputs:?}: {e}"))
    };
    for (inputs, end) in [
        (vec![a.clone()], epilogue("1 180398 0")),
        (vec![gz.clone()], epilogue("1 180398 0")),
        (vec![long.clone()], long_end.clone()),
        (vec![a.clone(), b.clone()], epilogue("2 7 0")),
        (vec![b.clone(), long.clone()], long_end.clone()),
        // the last input's: none
        (vec![a.clone(), none.clone()], String::new()),
    ] {
        let name = format!("{inputs:?}");
        for skip in [0, 299, 10_000] {
            let opts = ConvertOptions {
                skip,
                ..lhe_opts.clone()
            };
            convert_in_pieces_of(dir.path(), &inputs, "out", &opts, &[2, 3], &[1, 700, 0])
                .unwrap_or_else(|e| panic!("{name}: {e}"));
            let got = tail(&to("one.out"));
            assert!(
                got == end,
                "{name}, --skip {skip}: {}",
                &got[..got.len().min(200)]
            );
        }
        // on the reading thread: -n beyond the events reads to the end
        for threads in [1, 2] {
            let opts = ConvertOptions {
                threads,
                max_events: Some(10_000),
                ..lhe_opts.clone()
            };
            convert(&inputs, &to("n.lhe"), &opts);
            assert!(tail(&to("n.lhe")) == end, "{name}, -n on {threads} threads");
        }
        // -n that stops before the end (also at the last event: the end is not read)
        for n in [10, 300 * inputs.len() as u64] {
            let opts = ConvertOptions {
                max_events: Some(n),
                ..lhe_opts.clone()
            };
            convert(&inputs, &to("n.lhe"), &opts);
            assert!(tail(&to("n.lhe")).is_empty(), "{name}, -n {n}");
        }
    }
    // chunks joined are the single run, with -n beyond the events or within them, with --skip
    for (input, skip, max) in [
        (&a, 0, None),
        (&gz, 0, None),
        (&long, 0, None),
        (&a, 0, Some(10_000)),
        (&a, 0, Some(300)),
        (&a, 0, Some(100)),
        (&a, 7, Some(293)),
        (&a, 7, Some(294)),
    ] {
        let opts = ConvertOptions {
            skip,
            max_events: max,
            ..lhe_opts.clone()
        };
        let single = to("single.lhe");
        let whole = convert(std::slice::from_ref(input), &single, &opts);
        for threads in [1, 2] {
            for n in [1u64, 3] {
                let mut parts = Vec::new();
                let mut stopped_early = false;
                for i in 1..=n {
                    let part = to(&format!("part{i}.lhe"));
                    let chunk = ConvertOptions {
                        threads,
                        chunk: Some((i, n)),
                        ..opts.clone()
                    };
                    let s = convert(std::slice::from_ref(input), &part, &chunk);
                    if i < n && input != &long {
                        // (the count of --chunk takes long's epilogue blocks for events:
                        // a chunk before the last may reach the end, and its epilogue)
                        assert!(
                            tail(&part).is_empty(),
                            "chunk {i} of {n} ends before the end"
                        );
                    } else if i == n {
                        stopped_early = s.stopped_early;
                    }
                    parts.push(part);
                }
                assert_eq!(stopped_early, whole.stopped_early);
                convert(&parts, &to("joined.lhe"), &lhe_opts);
                assert!(
                    read(Path::new(&to("joined.lhe"))) == read(Path::new(&single)),
                    "{input}, --skip {skip}, -n {max:?}: {n} chunks on {threads} threads joined differ from the single run"
                );
            }
        }
    }
    // a merge writes the production's, on every thread count; its chunks joined are the single run
    let prod = write(
        "prod.lhe",
        &format!(
            "{}{}",
            &read_string(&production_lhe(dir.path(), 9)),
            epilogue("3 4 5")
        ),
    );
    let merged = to("merged.lhe");
    run_merge(&job(&prod, &merged, Format::Lhe, 1, None)).unwrap();
    assert_eq!(tail(&merged), epilogue("3 4 5"));
    for threads in [1, 2] {
        let out = to("merged_t.lhe");
        run_merge(&job(&prod, &out, Format::Lhe, threads, None)).unwrap();
        assert!(read(Path::new(&out)) == read(Path::new(&merged)));
        let parts: Vec<String> = (1..=3)
            .map(|i| {
                let part = to(&format!("merged_part{i}.lhe"));
                run_merge(&job(&prod, &part, Format::Lhe, threads, Some((i, 3)))).unwrap();
                part
            })
            .collect();
        convert(&parts, &to("merged_joined.lhe"), &lhe_opts);
        assert!(
            read(Path::new(&to("merged_joined.lhe"))) == read(Path::new(&merged)),
            "merge chunks on {threads} threads joined differ from the single run"
        );
        // -n within the events: none
        let mut n = job(&prod, &out, Format::Lhe, threads, None);
        n.max_events = Some(5);
        run_merge(&n).unwrap();
        assert_eq!(tail(&out), "");
    }
}

fn read_string(path: &str) -> String {
    std::fs::read_to_string(path).unwrap()
}

/// A join of HepMC chunks given out of order (a shell glob sorts part_10
/// before part_2) or twice was written silently with its event numbers out
/// of order; it is refused, naming both files and numbers, with the same
/// error on one thread, in pieces and on the reading thread (`-n`).
/// `--any-order` joins them; LHE, which carries no event numbers, is joined.
#[test]
fn joins_refuse_chunks_out_of_order_or_twice_on_every_thread_count() {
    let dir = tempfile::tempdir().unwrap();
    let to = |name: &str| dir.path().join(name).to_str().unwrap().to_string();
    let input = to("dijet.hepmc2");
    std::fs::write(&input, fixture_text("qcd_dijet.hepmc2.gz")).unwrap();
    for format in [Format::HepMC2, Format::HepMC3, Format::Lhe] {
        let ext = format.name();
        let parts: Vec<String> = (1..=3u64)
            .map(|i| {
                let part = to(&format!("part_{i}.{ext}"));
                let chunk = ConvertOptions {
                    to: Some(format),
                    chunk: Some((i, 3)),
                    ..Default::default()
                };
                convert::convert(std::slice::from_ref(&input), &part, &chunk).unwrap();
                part
            })
            .collect();
        let [p1, p2, p3] = [&parts[0], &parts[1], &parts[2]].map(String::clone);
        for (inputs, late, early) in [
            (vec![p1.clone(), p3.clone(), p2.clone()], &p2, &p3),
            (vec![p1.clone(), p1.clone()], &p1, &p1),
            (vec![p1.clone(), p2.clone(), p2.clone()], &p2, &p2),
        ] {
            for (skip, max_events) in [(0, None), (20, None), (0, Some(45))] {
                let opts = ConvertOptions {
                    to: Some(format),
                    skip,
                    max_events,
                    ..Default::default()
                };
                let r = convert_in_pieces_of(dir.path(), &inputs, "out", &opts, &[2], &[1, 700, 0]);
                if format == Format::Lhe {
                    r.unwrap_or_else(|e| panic!("{ext}, {inputs:?}: {e}"));
                } else {
                    let e = r.expect_err(&format!("{ext}, {inputs:?}: joined"));
                    assert!(
                        e.contains(&format!("{late} (event 1): event number "))
                            && e.contains(&format!(", the last of {early}: a join takes the chunks of one run in order"))
                            && e.contains("sort -V")
                            && e.contains("--any-order"),
                        "{e}"
                    );
                }
                let any_order = ConvertOptions {
                    any_order: true,
                    ..opts
                };
                convert_in_pieces_of(dir.path(), &inputs, "out", &any_order, &[2], &[1, 700, 0])
                    .unwrap_or_else(|e| panic!("{ext}, {inputs:?}, --any-order: {e}"));
            }
        }
        let in_order = ConvertOptions {
            to: Some(format),
            ..Default::default()
        };
        let s = convert_in_pieces_of(dir.path(), &parts, "out", &in_order, &[2], &[1, 700, 0])
            .unwrap_or_else(|e| panic!("{ext} in order: {e}"));
        assert_eq!(s.read, 50);
    }
}

/// Errors in pieces are those of the sequential run: message, line, event.
/// An input whose own event numbers restart (two runs concatenated,
/// numbered 1 .. 25 1 .. 25, as quirk-merge keeps them): its chunks, in
/// order, start lower than the one before. The join is refused as chunks out
/// of order would be (the check is not weakened), but the message names this
/// case and `--any-order`, which joins them into the single run's bytes.
#[test]
fn chunks_of_an_input_whose_numbers_restart_are_joined_with_any_order() {
    let dir = tempfile::tempdir().unwrap();
    let to = |name: &str| dir.path().join(name).to_str().unwrap().to_string();
    let input = to("restarting.hepmc2");
    let text = edited_hepmc2(|event, line| {
        Some(match line.strip_prefix("E ") {
            Some(rest) => {
                let (_, tail) = rest.split_once(' ').unwrap();
                format!("E {} {tail}", (event - 1) % 25 + 1)
            }
            None => line.to_string(),
        })
    });
    std::fs::write(&input, text).unwrap();
    let whole = to("whole.hepmc2");
    convert::convert(
        std::slice::from_ref(&input),
        &whole,
        &ConvertOptions::default(),
    )
    .unwrap();
    let parts: Vec<String> = (1..=2u64)
        .map(|i| {
            let part = to(&format!("chunk_{i}.hepmc2"));
            let chunk = ConvertOptions {
                chunk: Some((i, 2)),
                ..Default::default()
            };
            convert::convert(std::slice::from_ref(&input), &part, &chunk).unwrap();
            part
        })
        .collect();
    let e = convert_in_pieces_of(
        dir.path(),
        &parts,
        "hepmc2",
        &ConvertOptions::default(),
        &[2],
        &[1, 700, 0],
    )
    .expect_err("joined");
    assert!(
        e.contains("event number 1 after event 25")
            && e.contains("restart within the input they were made from (concatenated runs")
            && e.contains("--any-order joins them"),
        "{e}"
    );
    let any_order = ConvertOptions {
        any_order: true,
        ..Default::default()
    };
    convert_in_pieces_of(dir.path(), &parts, "hepmc2", &any_order, &[2], &[1, 700, 0]).unwrap();
    assert!(read(&dir.path().join("one.hepmc2")) == read(Path::new(&whole)));
}

#[test]
fn convert_in_pieces_fails_as_the_sequential_conversion() {
    let dir = tempfile::tempdir().unwrap();
    let write = |name: &str, text: &[u8]| {
        let p = dir.path().join(name);
        std::fs::write(&p, text).unwrap();
        p.to_str().unwrap().to_string()
    };
    let mut cases = Vec::new();
    // a number that is not one, in event 37
    cases.push(write(
        "bad_number.hepmc2",
        edited_hepmc2(|e, line| {
            Some(if e == 37 && line.starts_with("P ") {
                line.replacen(" 0 0 ", " 0 x ", 1)
            } else {
                line.to_string()
            })
        })
        .as_bytes(),
    ));
    // event 41 lacks its last particle line: found at event 42's E line
    let text = edited_hepmc2(|_, l| Some(l.to_string()));
    let e42 = text.match_indices("\nE ").nth(41).unwrap().0;
    let last_p = text[..e42].rfind("\nP ").unwrap();
    cases.push(write(
        "short_event.hepmc2",
        format!("{}{}", &text[..last_p], &text[e42..]).as_bytes(),
    ));
    // the input ends inside its last event
    cases.push(write(
        "truncated.hepmc2",
        &text.as_bytes()[..text.len() - 3000],
    ));
    // gzip that ends early: a read error in the middle of a line
    let mut gz = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast());
    std::io::Write::write_all(&mut gz, text.as_bytes()).unwrap();
    let gz = gz.finish().unwrap();
    cases.push(write("cut.hepmc2.gz", &gz[..gz.len() * 2 / 3]));
    // HepMC3: a bad momentum in event 37
    let h3 = dir.path().join("good.hepmc3");
    std::fs::write(dir.path().join("good.hepmc2"), &text).unwrap();
    convert::convert(
        &[dir.path().join("good.hepmc2").to_str().unwrap().to_string()],
        h3.to_str().unwrap(),
        &ConvertOptions::default(),
    )
    .unwrap();
    let h3 = std::fs::read_to_string(&h3).unwrap();
    let e37 = h3.match_indices("\nE ").nth(36).unwrap().0;
    let p = e37 + h3[e37..].find("\nP ").unwrap() + 1;
    let end = p + h3[p..].find('\n').unwrap();
    let mut fields: Vec<&str> = h3[p..end].split(' ').collect();
    fields[4] = "1.2.3";
    cases.push(write(
        "bad_number.hepmc3",
        format!("{}{}{}", &h3[..p], fields.join(" "), &h3[end..]).as_bytes(),
    ));
    // HepMC3: an attribute target that is not an integer, and a tool line, in event 37
    let a = e37 + h3[e37..].find("\nA ").unwrap() + 1;
    cases.push(write(
        "bad_target.hepmc3",
        format!("{}A abc{}", &h3[..a], &h3[a + 3..]).as_bytes(),
    ));
    cases.push(write(
        "tool_inside.hepmc3",
        format!("{}T tool\\|1.0\\|text\n{}", &h3[..a], &h3[a..]).as_bytes(),
    ));
    // LHE: a bad particle line in event 250
    cases.push(write(
        "bad_particle.lhe",
        edited_lhe(|e, block| {
            if e == 250 {
                // the first particle's px
                let mut lines: Vec<String> = block.lines().map(String::from).collect();
                let mut f: Vec<&str> = lines[2].split_whitespace().collect();
                f[6] = "abc";
                lines[2] = f.join(" ");
                lines.join("\n") + "\n"
            } else {
                block.to_string()
            }
        })
        .as_bytes(),
    ));
    for input in cases {
        for opts in [
            ConvertOptions::default(),
            ConvertOptions {
                skip: 3,
                ..Default::default()
            },
        ] {
            let opts = ConvertOptions {
                to: Some(Format::HepMC3),
                ..opts
            };
            let e = convert_in_pieces(dir.path(), std::slice::from_ref(&input), "out", &opts)
                .expect_err(&input);
            assert!(e.contains("(event "), "{input}: {e}");
        }
    }
}

/// An LHE `<event>` tag after other text on its line (valid XML: `</event><event>`) is refused
/// with the same error by the one-thread reader, by the pieces of `--threads`, and by
/// `--chunk`, whose count must reach it: before, the event was lost without a word (also the
/// last one, which the count of `--chunk` did not see either).
#[test]
fn lhe_event_tags_after_other_text_fail_alike_in_one_thread_pieces_and_chunks() {
    let dir = tempfile::tempdir().unwrap();
    type Edit = fn(usize, &str) -> String;
    let cases: [(&str, &str, Edit); 7] = [
        ("joined", "</event><event>", |e, b| {
            if e == 10 {
                b.replace("</event>\n", "</event>")
            } else {
                b.to_string()
            }
        }),
        ("comment_between", "</event><!-- c --><event>", |e, b| {
            if e == 10 {
                b.replace("</event>\n", "</event><!-- c -->")
            } else {
                b.to_string()
            }
        }),
        ("comment_first", "<!-- c --><event>", |e, b| {
            if e == 11 {
                format!("<!-- c -->{b}")
            } else {
                b.to_string()
            }
        }),
        ("comment_closed", "comment --> <event>", |e, b| {
            if e == 150 {
                format!("<!-- a\ncomment --> {b}")
            } else {
                b.to_string()
            }
        }),
        ("text_before_last", "foo <event>", |e, b| {
            if e == 300 {
                format!("foo {b}")
            } else {
                b.to_string()
            }
        }),
        (
            "text_after_close_before_last",
            "</event> x <event>",
            |e, b| {
                if e == 299 {
                    b.replace("</event>\n", "</event> x ")
                } else {
                    b.to_string()
                }
            },
        ),
        ("in_trailer", "<x/><event>", |e, b| {
            if e == 200 {
                b.replace("</event>\n", "<x/><event>\n</event>\n")
            } else {
                b.to_string()
            }
        }),
    ];
    for (name, marker, edit) in cases {
        let text = edited_lhe(edit);
        let line = text[..text.find(marker).unwrap()].matches('\n').count() + 1;
        let path = dir.path().join(format!("{name}.lhe"));
        std::fs::write(&path, &text).unwrap();
        let input = path.to_str().unwrap().to_string();
        let opts = ConvertOptions {
            to: Some(Format::HepMC3),
            ..Default::default()
        };
        let e = convert_in_pieces(dir.path(), std::slice::from_ref(&input), "out", &opts)
            .expect_err(name);
        let want = format!("{input}:{line} (event ");
        assert!(e.contains(&want), "{name}: {e}");
        assert!(
            e.contains("an <event> tag must begin its line"),
            "{name}: {e}"
        );
        // every chunking: a chunk reaches the tag and fails with the same error
        for n in [1, 2, 3, 7] {
            let mut failed = 0;
            for i in 1..=n {
                let out = dir.path().join("chunk.hepmc3");
                let chunk = ConvertOptions {
                    chunk: Some((i, n)),
                    ..opts.clone()
                };
                if let Err(err) =
                    convert::convert(std::slice::from_ref(&input), out.to_str().unwrap(), &chunk)
                {
                    let err = err.to_string();
                    assert!(err.contains(&want), "{name} chunk {i}/{n}: {err}");
                    failed += 1;
                }
            }
            assert!(failed > 0, "{name}: no chunk of {n} reached line {line}");
        }
    }
}

/// A weight id given twice in event 250 (bad input, exit 2) and a weight name HepMC2 cannot
/// hold first met at event 250 (an event the writer refuses, exit 3) fail in pieces as on
/// one thread: the same file, line and event, the same place in the output.
#[test]
fn weight_ids_given_twice_and_names_hepmc2_cannot_hold_fail_as_on_one_thread() {
    let dir = tempfile::tempdir().unwrap();
    let twice = edited_lhe(|e, block| {
        // 'a' is new at event 250 (the names grow there) and given twice
        let ids = if e == 250 { "b a a" } else { "b" };
        let wgts: String = ids
            .split(' ')
            .map(|id| format!("<wgt id='{id}'> {e} </wgt>\n"))
            .collect();
        block.replace("</event>\n", &format!("<rwgt>\n{wgts}</rwgt>\n</event>\n"))
    });
    let line = twice[..twice.find("<wgt id='a'>").unwrap()]
        .matches('\n')
        .count()
        + 2;
    let path = dir.path().join("twice.lhe");
    std::fs::write(&path, &twice).unwrap();
    let input = path.to_str().unwrap().to_string();
    let quote = edited_lhe(|e, block| {
        if e >= 250 {
            block.replace(
                "</event>\n",
                "<rwgt>\n<wgt id='mu\"R'> 1 </wgt>\n</rwgt>\n</event>\n",
            )
        } else {
            block.to_string()
        }
    });
    let quote_path = dir.path().join("quote.lhe");
    std::fs::write(&quote_path, &quote).unwrap();
    let quote_input = quote_path.to_str().unwrap().to_string();
    for skip in [0, 3] {
        for to in [Format::HepMC2, Format::HepMC3, Format::Lhe] {
            let opts = ConvertOptions {
                to: Some(to),
                skip,
                ..Default::default()
            };
            let e = convert_in_pieces(dir.path(), std::slice::from_ref(&input), "out", &opts)
                .unwrap_err();
            let want = format!(
                "{input}:{line} (event 250): the weight id 'a' is given twice in this event"
            );
            assert!(e.contains(&want), "{e}\nexpected {want}");
        }
        let opts = ConvertOptions {
            to: Some(Format::HepMC2),
            skip,
            ..Default::default()
        };
        let e = convert_in_pieces(dir.path(), std::slice::from_ref(&quote_input), "out", &opts)
            .unwrap_err();
        let want = format!(
            "HepMC2 output, event {} (number 250): weight 2 of 2 is named 'mu\"R'",
            250 - skip
        );
        assert!(e.contains(&want), "{e}\nexpected {want}");
    }
}

/// Two weights of one name, which HepMC3 (and so pyhepmc) refuses, fail in
/// pieces as on one thread: an LHE id first met at event 250 that is XWGTUP's
/// name, or one that HepMC3 output writes as an earlier id (`a b` after
/// `a_b`), is an event the HepMC writers refuse (exit 3: LHE output keeps
/// both); a HepMC2 `N` line and a HepMC3 `W` line of equal names are bad
/// input (exit 2).
#[test]
fn weight_names_given_twice_fail_as_on_one_thread() {
    let dir = tempfile::tempdir().unwrap();
    let with_ids = |name: &str, first: &str, later: &str| {
        let text = edited_lhe(|e, block| {
            let ids = if e >= 250 { later } else { first };
            let wgts: String = ids
                .split(',')
                .map(|id| format!("<wgt id='{id}'> {e} </wgt>\n"))
                .collect();
            block.replace("</event>\n", &format!("<rwgt>\n{wgts}</rwgt>\n</event>\n"))
        });
        let path = dir.path().join(name);
        std::fs::write(&path, text).unwrap();
        path.to_str().unwrap().to_string()
    };
    let xwgtup = with_ids("xwgtup.lhe", "b", "b,Weight");
    let blank = with_ids("blank.lhe", "a_b", "a_b,a b");
    for skip in [0, 3] {
        let opts = |to| ConvertOptions {
            to: Some(to),
            skip,
            ..Default::default()
        };
        for (to, input, want) in [
            (Format::HepMC2, &xwgtup, "weights 1 and 3 of 3 are both named 'Weight' (N line)"),
            (Format::HepMC3, &xwgtup, "weights 1 and 3 of 3 are both named 'Weight': HepMC3 refuses"),
            (Format::HepMC3, &blank, "weights 2 and 3 of 3 are both named 'a_b' ('a_b' and 'a b' once whitespace is written '_'"),
        ] {
            let e = convert_in_pieces(dir.path(), std::slice::from_ref(input), "out", &opts(to))
                .unwrap_err();
            let name = if to == Format::HepMC2 { "HepMC2" } else { "HepMC3" };
            let want = format!("{name} output, event {} (number 250): {want}", 250 - skip);
            assert!(e.contains(&want), "{e}\nexpected {want}");
        }
        for (to, input) in [
            (Format::Lhe, &xwgtup),
            (Format::HepMC2, &blank),
            (Format::Lhe, &blank),
        ] {
            let s = convert_in_pieces(dir.path(), std::slice::from_ref(input), "out", &opts(to));
            assert!(s.is_ok(), "{input} to {to}: {s:?}");
        }
    }
    // HepMC2: an N line of two equal names at event 30
    let mut line = 0;
    let hepmc2 = edited_hepmc2(|e, l| {
        if l.starts_with("E ") {
            let mut f: Vec<&str> = l.split(' ').collect();
            // two weights: the count after the random states
            let n_rand: usize = f[11].parse().unwrap();
            f.truncate(12 + n_rand);
            let names = if e == 30 {
                "\"x\" \"x\""
            } else {
                "\"x\" \"y\""
            };
            return Some(format!("{} 2 1.0 2.0\nN 2 {names}", f.join(" ")));
        }
        (!l.starts_with("N ")).then(|| l.to_string())
    });
    for (k, l) in hepmc2.lines().enumerate() {
        if l == "N 2 \"x\" \"x\"" {
            line = k + 1;
        }
    }
    let path = dir.path().join("names.hepmc2");
    std::fs::write(&path, &hepmc2).unwrap();
    let input = path.to_str().unwrap().to_string();
    // HepMC3: a W line of two equal names between events 20 and 21
    let one = dir.path().join("one.hepmc3");
    let opts = ConvertOptions {
        to: Some(Format::HepMC3),
        ..Default::default()
    };
    let ok = dir.path().join("ok.hepmc2");
    std::fs::write(&ok, hepmc2.replace("N 2 \"x\" \"x\"", "N 2 \"x\" \"y\"")).unwrap();
    let ok = ok.to_str().unwrap().to_string();
    convert::convert(&[ok], one.to_str().unwrap(), &opts).unwrap();
    let text = std::fs::read_to_string(&one).unwrap();
    let e21 = text.match_indices("\nE ").nth(20).unwrap().0 + 1;
    let hepmc3 = format!("{}W x\\|x\n{}", &text[..e21], &text[e21..]);
    let line3 = hepmc3[..e21].matches('\n').count() + 1;
    let path3 = dir.path().join("names.hepmc3");
    std::fs::write(&path3, &hepmc3).unwrap();
    let input3 = path3.to_str().unwrap().to_string();
    for to in [Format::HepMC2, Format::HepMC3, Format::Lhe] {
        let opts = ConvertOptions {
            to: Some(to),
            ..Default::default()
        };
        for (input, line, event) in [
            (&input, line, " (event 30): N line:"),
            (&input3, line3, " (event 20):"),
        ] {
            let e = convert_in_pieces(dir.path(), std::slice::from_ref(input), "out", &opts)
                .unwrap_err();
            let want = format!("{input}:{line}{event} weights 1 and 2 are both named 'x'");
            assert!(e.contains(&want), "{e}\nexpected {want}");
        }
    }
}

/// An `<initrwgt>` id `Weight`, the name XWGTUP gets, renames XWGTUP from the header alone:
/// every piece writes the names of one thread (the same bytes, and the same summary with its
/// warning, none for LHE output); an id declared twice in one `<initrwgt>` is the same error.
#[test]
fn a_declared_weight_id_named_weight_converts_as_on_one_thread() {
    let dir = tempfile::tempdir().unwrap();
    let declaring = |name: &str, ids: &[&str]| {
        let weights: String = ids
            .iter()
            .map(|id| format!("<weight id='{id}'>{id}</weight>\n"))
            .collect();
        let text = edited_lhe(|e, block| {
            block.replace(
                "</event>\n",
                &format!("<rwgt>\n<wgt id='b'> {e} </wgt>\n<wgt id='Weight'> 0.5 </wgt>\n</rwgt>\n</event>\n"),
            )
        })
        .replacen("</init>\n", &format!("<initrwgt>\n{weights}</initrwgt>\n</init>\n"), 1);
        let path = dir.path().join(name);
        std::fs::write(&path, text).unwrap();
        path.to_str().unwrap().to_string()
    };
    let input = declaring("w.lhe", &["b", "Weight"]);
    for to in [Format::HepMC2, Format::HepMC3, Format::Lhe] {
        for skip in [0, 3] {
            let opts = ConvertOptions {
                to: Some(to),
                skip,
                ..Default::default()
            };
            let s =
                convert_in_pieces(dir.path(), std::slice::from_ref(&input), "out", &opts).unwrap();
            assert_eq!(s.written, 300 - skip);
            let warning = s.xwgtup_warning.unwrap_or_default();
            if to == Format::Lhe {
                assert_eq!(warning, "");
            } else {
                assert!(
                    warning.contains("XWGTUP is named 'XWGTUP' instead"),
                    "{warning}"
                );
            }
        }
    }
    let out = dir.path().join("one.hepmc3");
    convert::convert(
        std::slice::from_ref(&input),
        out.to_str().unwrap(),
        &Default::default(),
    )
    .unwrap();
    assert!(std::fs::read_to_string(&out)
        .unwrap()
        .contains("\nW XWGTUP\\|b\\|Weight\n"));
    let twice = declaring("twice.lhe", &["b", "Weight", "b"]);
    let text = std::fs::read_to_string(&twice).unwrap();
    let line = text[..text.rfind("<weight id='b'>").unwrap()]
        .matches('\n')
        .count()
        + 1;
    let opts = ConvertOptions {
        to: Some(Format::HepMC3),
        ..Default::default()
    };
    let e = convert_in_pieces(dir.path(), std::slice::from_ref(&twice), "out", &opts).unwrap_err();
    let want = format!(
        "{twice}:{line}: the weight id 'b' is declared twice in one <initrwgt> (first at line {})",
        line - 2
    );
    assert!(e.contains(&want), "{e}\nexpected {want}");
}

/// Weight names that change within one input (HepMC2: an `N` line naming
/// another weight at event 3; HepMC3: a `W` line between events 20 and 21)
/// are bad input, named by file, line and event (exit 2), the same in
/// pieces; inputs whose names differ from the first input's are the usage
/// error of a join (exit 1). (A change within one input was reported as a
/// join of inputs, exit 1, without line or event.)
#[test]
fn weight_names_that_change_within_an_input_are_named_where() {
    let dir = tempfile::tempdir().unwrap();
    let write = |name: &str, text: &str| {
        let p = dir.path().join(name);
        std::fs::write(&p, text).unwrap();
        p.to_str().unwrap().to_string()
    };
    let line_of =
        |text: &str, what: &str| text[..text.find(what).unwrap()].matches('\n').count() + 1;
    let renamed = |from: usize| {
        edited_hepmc2(move |e, l| {
            Some(if e >= from && l.starts_with("N ") {
                "N 1 \"Other\"".to_string()
            } else {
                l.to_string()
            })
        })
    };
    let at3 = renamed(3);
    let h2 = write("renamed.hepmc2", &at3);
    let plain = write("plain.hepmc2", &renamed(usize::MAX));
    let h3 = dir.path().join("plain.hepmc3");
    convert::convert(
        std::slice::from_ref(&plain),
        h3.to_str().unwrap(),
        &ConvertOptions::default(),
    )
    .unwrap();
    let h3 = std::fs::read_to_string(&h3).unwrap();
    let e21 = h3.match_indices("\nE ").nth(20).unwrap().0 + 1;
    let h3 = format!("{}W Other\n{}", &h3[..e21], &h3[e21..]);
    let h3_path = write("renamed.hepmc3", &h3);
    let change = "the weight names changed from [\"0\"] to [\"Other\"] at this event: the events written before it have [\"0\"], and one output cannot name its weights both ways";
    for (input, expected) in [
        (
            &h2,
            format!(
                "{h2}:{} (event 3): {change}",
                line_of(&at3, "N 1 \"Other\"")
            ),
        ),
        (
            &h3_path,
            format!("{h3_path}:{} (event 21): {change}", line_of(&h3, "W Other")),
        ),
    ] {
        for to in [Format::HepMC2, Format::HepMC3] {
            let opts = ConvertOptions {
                to: Some(to),
                ..Default::default()
            };
            let e = convert_in_pieces(dir.path(), std::slice::from_ref(input), "out", &opts)
                .unwrap_err();
            assert!(e.ends_with(&expected), "{e}\nexpected {expected}");
            let out = dir.path().join("out");
            let e = convert::convert(std::slice::from_ref(input), out.to_str().unwrap(), &opts)
                .unwrap_err();
            assert_eq!(e.exit_code(), 2, "{e}");
        }
    }
    // two inputs, the second named otherwise from its first event on: a join refused
    let other = write("other.hepmc2", &renamed(1));
    let inputs = [plain, other.clone()];
    let opts = ConvertOptions {
        to: Some(Format::HepMC3),
        any_order: true,
        ..Default::default()
    };
    let e = convert_in_pieces(dir.path(), &inputs, "out", &opts).unwrap_err();
    assert_eq!(
        e,
        format!("{other}: its weight names [\"Other\"] differ from those of the first input [\"0\"]; cannot join them into one file")
    );
    let out = dir.path().join("out");
    assert_eq!(
        convert::convert(&inputs, out.to_str().unwrap(), &opts)
            .unwrap_err()
            .exit_code(),
        1
    );
}

/// An event the writer refuses (here a HepMC3 attribute line too long for
/// Delphes, at event 31) is named by its place in the output and its
/// number, on every thread count and piece size, in pieces and in the
/// pipeline that reads on one thread (`-n`): a worker's writer counted only
/// the events it had formatted itself ("event 22 (number 31)" on two threads).
/// The same for a HepMC2 line too long (P lines of 3000 flows), whose hint
/// does not suggest fewer weights for a line without weights.
#[test]
fn an_event_the_writer_refuses_is_named_as_on_one_thread() {
    let dir = tempfile::tempdir().unwrap();
    let plain = dir.path().join("plain.hepmc2");
    std::fs::write(&plain, fixture_text("qcd_dijet.hepmc2.gz")).unwrap();
    let h3 = dir.path().join("plain.hepmc3");
    convert::convert(
        &[plain.to_str().unwrap().to_string()],
        h3.to_str().unwrap(),
        &ConvertOptions::default(),
    )
    .unwrap();
    let text = std::fs::read_to_string(&h3).unwrap();
    let e31 = text.match_indices("\nE ").nth(30).unwrap().0 + 1;
    let u = e31 + text[e31..].find("\nU ").unwrap() + 1;
    let after_u = u + text[u..].find('\n').unwrap() + 1;
    let long = format!(
        "{}A 0 note {}\n{}",
        &text[..after_u],
        "x".repeat(20_000),
        &text[after_u..]
    );
    let input = dir.path().join("long_note.hepmc3");
    std::fs::write(&input, &long).unwrap();
    let inputs = [input.to_str().unwrap().to_string()];
    let number: i64 = text[e31 + 2..].split(' ').next().unwrap().parse().unwrap();
    let expected = format!("HepMC3 output, event 31 (number {number}): the line 'A 0 note x");
    for max_events in [None, Some(1000)] {
        let opts = ConvertOptions {
            to: Some(Format::HepMC3),
            max_events,
            ..Default::default()
        };
        let e = convert_in_pieces(dir.path(), &inputs, "out", &opts).unwrap_err();
        assert!(e.contains(&expected), "{e}\nexpected {expected}");
        // the merge of the pipeline with a skip: event 31 is the 21st written
        let opts = ConvertOptions { skip: 10, ..opts };
        let e = convert_in_pieces(dir.path(), &inputs, "out", &opts).unwrap_err();
        let expected = expected.replace("event 31 ", "event 21 ");
        assert!(e.contains(&expected), "{e}\nexpected {expected}");
    }
    // HepMC2 output: the P lines of event 31 with 3000 flows each
    let many_flows = edited_hepmc2(|e, l| {
        if e == 31 && l.starts_with("P ") {
            let t: Vec<&str> = l.split(' ').collect();
            let flows: Vec<String> = (1..=3000).map(|k| format!("{k} {}", 500 + k)).collect();
            Some(format!("{} 3000 {}", t[..12].join(" "), flows.join(" ")))
        } else {
            Some(l.to_string())
        }
    });
    let input = dir.path().join("many_flows.hepmc2");
    std::fs::write(&input, &many_flows).unwrap();
    let inputs = [input.to_str().unwrap().to_string()];
    let number = many_flows
        .lines()
        .filter(|l| l.starts_with("E "))
        .nth(30)
        .unwrap();
    let number: i64 = number.split(' ').nth(1).unwrap().parse().unwrap();
    let expected = format!("HepMC2 output, event 31 (number {number}): line ");
    for max_events in [None, Some(1000)] {
        let opts = ConvertOptions {
            to: Some(Format::HepMC2),
            max_events,
            ..Default::default()
        };
        let e = convert_in_pieces(dir.path(), &inputs, "out", &opts).unwrap_err();
        assert!(
            e.contains(&expected) && e.contains("(P line) is"),
            "{e}\nexpected {expected}"
        );
        assert!(!e.contains("--max-weights"), "{e}");
    }
}

/// Every HepMC2, HepMC3 and LHE file of the corpus, real and hostile: converted in
/// pieces of one event and of a few kB, and with pieces of at most 4 kB,
/// the bytes or the error of the sequential run.
#[test]
fn corpus_files_convert_in_pieces_as_in_one_go() {
    let Some(corpus) = common::corpus_dir() else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let mut files = Vec::new();
    for sub in std::fs::read_dir(&corpus).unwrap() {
        let sub = sub.unwrap().path();
        if sub.is_dir() {
            for f in std::fs::read_dir(&sub).unwrap() {
                files.push(f.unwrap().path());
            }
        }
    }
    files.sort();
    let (mut ok, mut failed) = (0, 0);
    for f in files {
        let path = f.to_str().unwrap().to_string();
        let Ok((_, format)) = quirk_merge::io::input::open_detect(&path) else {
            continue;
        };
        if !matches!(format, Format::HepMC2 | Format::HepMC3 | Format::Lhe) {
            continue;
        }
        let opts = ConvertOptions {
            to: Some(Format::HepMC3),
            ..Default::default()
        };
        // and with the bound of a piece lowered to 4 kB: the events larger are
        // read on the reading thread
        let small = ConvertOptions {
            max_piece_bytes: 4096,
            ..opts.clone()
        };
        let one = std::slice::from_ref(&path);
        let _ = convert_in_pieces_of(dir.path(), one, "out", &small, &[2], &[700]);
        match convert_in_pieces_of(dir.path(), &[path], "out", &opts, &[2], &[1, 4096]) {
            Ok(_) => ok += 1,
            Err(_) => failed += 1,
        }
    }
    eprintln!(
        "corpus in pieces: {ok} files converted, {failed} refused, alike with 1 and 2 threads"
    );
    assert!(ok >= 20, "{ok}");
}

/// An LHE event block of the fixture with `extra` final-state pions more
/// (about 120 bytes each).
fn with_pions(block: &str, extra: usize) -> String {
    let (tag, rest) = block.split_once('\n').unwrap();
    let (head, rest) = rest.split_once('\n').unwrap();
    let (n, after) = head.trim_start().split_once(' ').unwrap();
    let mut out = format!("{tag}\n {} {after}\n", n.parse::<usize>().unwrap() + extra);
    let body = rest.strip_suffix("</event>\n").unwrap();
    out.push_str(body);
    for k in 0..extra {
        let x = k as f64 * 1e-3;
        out.push_str(&format!(
            "      211  1    1    2    0    0 {:+.10e} {:+.10e} {:+.10e} {:.10e} 1.3957000000e-01 0.0000e+00 9.0000e+00\n",
            0.1 + x,
            0.2 - x,
            0.3 + 2.0 * x,
            1.0 + x
        ));
    }
    out.push_str("</event>\n");
    out
}

/// The bound of a piece lowered from 64 MiB, so that the inputs of the
/// tests of events larger than it stay small.
const SMALL_MAX_PIECE: usize = 64 << 10;

/// Events larger than a piece may be (2000 particles, about 200 kB of text,
/// where the bound is 64 kB): the first, two in the middle one after the
/// other, and the last, in LHE and in HepMC2 and HepMC3 (converted from
/// it). With `--threads` the splitter finds no boundary there and the
/// reading thread reads on itself: the bytes and summaries are those of one
/// thread, also with --skip ending inside them and --renumber, and for a
/// join whose second input starts with one. (They were refused with "no
/// event boundary within 64 MiB ... use --threads 1".)
#[test]
fn events_larger_than_a_piece_convert_as_on_one_thread() {
    let dir = tempfile::tempdir().unwrap();
    let big = [1, 150, 151, 300];
    let lhe_text = edited_lhe(|e, block| {
        if big.contains(&e) {
            with_pions(block, 2000)
        } else {
            block.to_string()
        }
    });
    let lhe = dir.path().join("big.lhe");
    std::fs::write(&lhe, &lhe_text).unwrap();
    let lhe = lhe.to_str().unwrap().to_string();
    let mut inputs = vec![lhe.clone()];
    for to in ["hepmc2", "hepmc3"] {
        let out = dir.path().join(format!("big.{to}"));
        let out = out.to_str().unwrap().to_string();
        convert::convert(std::slice::from_ref(&lhe), &out, &ConvertOptions::default()).unwrap();
        inputs.push(out);
    }
    let plain = ConvertOptions {
        max_piece_bytes: SMALL_MAX_PIECE,
        ..Default::default()
    };
    let skip_renumber = ConvertOptions {
        skip: 150,
        renumber: true,
        ..plain.clone()
    };
    for input in &inputs {
        for opts in [&plain, &skip_renumber] {
            for to in [Format::HepMC3, Format::Lhe] {
                let opts = ConvertOptions {
                    to: Some(to),
                    ..opts.clone()
                };
                let s = convert_in_pieces(dir.path(), std::slice::from_ref(input), "out", &opts)
                    .unwrap_or_else(|e| panic!("{input} to {to}: {e}"));
                assert_eq!((s.read, s.written), (300, 300 - opts.skip), "{input}");
            }
        }
    }
    let join = [inputs[1].clone(), inputs[1].clone()];
    let opts = ConvertOptions {
        to: Some(Format::HepMC2),
        any_order: true,
        ..skip_renumber
    };
    let s = convert_in_pieces(dir.path(), &join, "out", &opts).unwrap();
    assert_eq!((s.read, s.written), (600, 450));
}

/// Inputs in which the splitter finds no event boundary within its bound
/// (lowered to 64 kB): lines that start no event after the header and after
/// 30 events, an input that ends inside an event larger than the bound, a
/// line longer than the bound (which is fine). `--threads` fails with the
/// error of one thread, or converts as it does.
/// (They were refused with "no event boundary within 64 MiB ... use
/// --threads 1", whatever one thread said.)
#[test]
fn inputs_without_a_boundary_within_a_piece_fail_as_on_one_thread() {
    let dir = tempfile::tempdir().unwrap();
    let write = |name: &str, text: &str| {
        let p = dir.path().join(name);
        std::fs::write(&p, text).unwrap();
        p.to_str().unwrap().to_string()
    };
    let junk = "x 1 2 3\n".repeat(20_000);
    let hepmc2 = edited_hepmc2(|_, l| Some(l.to_string()));
    let header_end = hepmc2.find("\nE ").unwrap() + 1;
    let e30 = hepmc2.match_indices("\nE ").nth(30).unwrap().0 + 1;
    let h3 = dir.path().join("plain.hepmc3");
    convert::convert(
        &[write("plain.hepmc2", &hepmc2)],
        h3.to_str().unwrap(),
        &ConvertOptions::default(),
    )
    .unwrap();
    let h3 = std::fs::read_to_string(&h3).unwrap();
    let h3_e30 = h3.match_indices("\nE ").nth(30).unwrap().0 + 1;
    let lhe = edited_lhe(|e, block| {
        if e == 150 {
            with_pions(block, 2000)
        } else {
            block.to_string()
        }
    });
    let lhe_e100 = lhe.match_indices("<event>").nth(99).unwrap().0;
    let big_end = lhe.match_indices("</event>").nth(149).unwrap().0;
    let e31_a = h3_e30 + h3[h3_e30..].find("\nA ").unwrap() + 1;
    let long_attribute = format!(
        "{}A 0 note {}\n{}",
        &h3[..e31_a],
        "y".repeat(100_000),
        &h3[e31_a..]
    );
    let cases = [
        write(
            "junk_first.hepmc2",
            &format!("{}{junk}{}", &hepmc2[..header_end], &hepmc2[header_end..]),
        ),
        write(
            "junk_later.hepmc2",
            &format!("{}{junk}{}", &hepmc2[..e30], &hepmc2[e30..]),
        ),
        write(
            "junk_later.hepmc3",
            &format!("{}{junk}{}", &h3[..h3_e30], &h3[h3_e30..]),
        ),
        write(
            "junk_later.lhe",
            &format!(
                "{}<event>\n{junk}</event>\n{}",
                &lhe[..lhe_e100],
                &lhe[lhe_e100..]
            ),
        ),
        write("cut_in_big_event.lhe", &lhe[..big_end - 5000]),
        write("long_attribute.hepmc3", &long_attribute),
    ];
    for input in &cases {
        let opts = ConvertOptions {
            to: Some(Format::HepMC3),
            max_piece_bytes: SMALL_MAX_PIECE,
            write: quirk_merge::io::WriteOptions {
                // (the line is too long for Delphes)
                no_line_limit: true,
                ..Default::default()
            },
            ..Default::default()
        };
        let r = convert_in_pieces(dir.path(), std::slice::from_ref(input), "out", &opts);
        if input.ends_with("long_attribute.hepmc3") {
            assert_eq!(r.unwrap().read, 50);
        } else {
            let e = r.expect_err(input);
            assert!(e.contains(&format!("{input}:")), "{e}");
        }
    }
}

/// `text` with each `§` the Latin-1 byte 0xE9 (`é`, not UTF-8).
fn latin1(text: &str) -> Vec<u8> {
    let mut out = Vec::new();
    for (i, piece) in text.split('§').enumerate() {
        if i > 0 {
            out.push(0xE9);
        }
        out.extend_from_slice(piece.as_bytes());
    }
    out
}

/// Text kept as text that is not UTF-8 (a Latin-1 comment in LHE event 250, an attribute
/// value in HepMC3 event 37, a weight name in HepMC2 event 37) fails with the same error,
/// naming the same line and event, on one thread, in the pieces of `--threads` and in every
/// `--chunk` that reaches it (it was replaced by U+FFFD without a word).
#[test]
fn text_that_is_not_utf8_fails_as_on_one_thread() {
    let dir = tempfile::tempdir().unwrap();
    let hepmc2 = edited_hepmc2(|e, line| {
        Some(if e == 37 && line.starts_with("N ") {
            "N 1 \"0§\"".to_string()
        } else {
            line.to_string()
        })
    });
    let good2 = dir.path().join("good.hepmc2");
    std::fs::write(&good2, edited_hepmc2(|_, l| Some(l.to_string()))).unwrap();
    let good3 = dir.path().join("good.hepmc3");
    convert::convert(
        &[good2.to_str().unwrap().to_string()],
        good3.to_str().unwrap(),
        &ConvertOptions::default(),
    )
    .unwrap();
    let h3 = std::fs::read_to_string(&good3).unwrap();
    let e37 = h3.match_indices("\nE ").nth(36).unwrap().0;
    let a = e37 + h3[e37..].find("\nA ").unwrap() + 1;
    let hepmc3 = format!("{}A 0 label caf§\n{}", &h3[..a], &h3[a..]);
    let lhe = edited_lhe(|e, block| {
        if e == 250 {
            block.replace("</event>\n", "# caf§\n</event>\n")
        } else {
            block.to_string()
        }
    });
    for (name, text, event) in [
        ("latin1.lhe", lhe, 250),
        ("latin1.hepmc3", hepmc3, 37),
        ("latin1.hepmc2", hepmc2, 37),
    ] {
        let line = text[..text.find('§').unwrap()].matches('\n').count() + 1;
        let path = dir.path().join(name);
        std::fs::write(&path, latin1(&text)).unwrap();
        let input = path.to_str().unwrap().to_string();
        let opts = ConvertOptions {
            to: Some(Format::HepMC3),
            ..Default::default()
        };
        let e = convert_in_pieces(dir.path(), std::slice::from_ref(&input), "out", &opts)
            .expect_err(name);
        let want = format!("{input}:{line} (event {event}): ");
        assert!(e.contains(&want), "{name}: {e}\nexpected {want}");
        assert!(
            e.contains("the line is not UTF-8 (byte 0xE9 at column "),
            "{name}: {e}"
        );
        // every chunking: a chunk reaches the line and fails with the same error
        for n in [1, 2, 3] {
            let mut failed = 0;
            for i in 1..=n {
                let out = dir.path().join("chunk.hepmc3");
                let chunk = ConvertOptions {
                    chunk: Some((i, n)),
                    ..opts.clone()
                };
                if let Err(err) =
                    convert::convert(std::slice::from_ref(&input), out.to_str().unwrap(), &chunk)
                {
                    assert_eq!(err.to_string(), e, "{name} chunk {i}/{n}");
                    failed += 1;
                }
            }
            assert!(failed > 0, "{name}: no chunk of {n} reached line {line}");
        }
    }
}

/// HepMC3 -> HepMC2 with unset vertex positions (written where HepMC3 places them) and root
/// particles attached to no vertex (written under a vertex of their own): the same bytes and
/// summary for every thread count and piece size, the places inherited in every event.
#[test]
fn hepmc3_unset_positions_and_roots_convert_to_hepmc2_alike_in_pieces() {
    let dir = tempfile::tempdir().unwrap();
    let mut text = String::from("HepMC::Version 3.02.06\nHepMC::Asciiv3-START_EVENT_LISTING\n");
    for i in 1..=60 {
        text.push_str(&format!(
            "E {i} 2 5 @ 0 0 {i} 0\nU GEV MM\nP 1 0 2212 0 0 6500 6500 0.938 4\n\
             V -1 0 [1] @ 1 2 {i} 40\nP 2 -1 21 0 0 1000 1000 0 21\nV -2 0 [2]\n\
             P 3 -2 21 0 0 1000 1000 0 1\nP 4 0 22 0 1 0 1 0 1\nP 5 0 22 0 -1 0 1 0 1\n"
        ));
    }
    text.push_str("HepMC::Asciiv3-END_EVENT_LISTING\n");
    let input = dir.path().join("unset.hepmc3");
    std::fs::write(&input, text).unwrap();
    let opts = ConvertOptions {
        to: Some(Format::HepMC2),
        ..Default::default()
    };
    let inputs = [input.to_str().unwrap().to_string()];
    let s = convert_in_pieces(dir.path(), &inputs, "hepmc2", &opts).unwrap();
    assert_eq!(s.written, 60);
    let out = std::fs::read_to_string(dir.path().join("one.hepmc2")).unwrap();
    for i in 1..=60 {
        let want = format!(
            "\nE {i} -1 -1.0 -1.0 -1.0 0 0 3 10003 10001 0 0\nU GEV MM\n\
             V -1 0 0.0 0.0 {i}.0 0.0 0 2 0\nP 10001 22 "
        );
        assert!(out.contains(&want), "event {i}: {out}");
        let want = format!("\nV -3 0 1.0 2.0 {i}.0 40.0 0 1 0\nP 10005 21 ");
        assert!(out.contains(&want), "event {i}: {out}");
    }
}
