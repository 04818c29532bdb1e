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
        for threads in [2, 3, 5] {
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
/// shipped fixtures and an LHE file of 5000 events, to every format.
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
            let (one, many) = convert_with_threads(dir.path(), &input, to, "out", &[2, 3]);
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
