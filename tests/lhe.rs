//! The LHE reader and writer on the shared corpus and on synthetic files.

mod common;

use quirk_merge::event::{Particle, RunInfo};
use quirk_merge::io::lhe::{Reader, Writer};
use quirk_merge::io::{self, WriteOptions};
use quirk_merge::{Error, Event};
use std::io::Read;
use std::path::Path;

/// Every LHE file of the corpus with its event count (MANIFEST.md).
const FILES: &[(&str, usize)] = &[
    ("hepmc3-tests/inputIO11.lhe", 59),
    ("hepmc3-tests/inputIO13.lhe", 100),
    ("hepmc3-tests/LHEF_example.lhe", 59),
    (
        "lhe-real/pylhe-testfile-madgraph5-3.5.8-pp_to_jj.lhe.gz",
        1000,
    ),
    ("lhe-real/pylhe-testfile-madgraph-2.0.0-wbj.lhe", 59),
    ("lhe-real/pylhe-testfile-madgraph-2.2.1-Z-mlm.lhe.gz", 10000),
    ("lhe-real/pylhe-testfile-powheg-box-v2-Z.lhe", 100),
    ("lhe-real/pylhe-testfile-sherpa-3.0.1-eejjj.lhe", 100),
    ("lhe-real/pylhe-testfile-pythia-8.3.14-weakbosons.lhe", 100),
    ("lhe-real/pylhe-testlhef3.lhe", 59),
    ("lhe-pitfalls/19_multi_member.lhe.gz", 1000),
];

const PITFALLS: &[&str] = &[
    "01_baseline.lhe",
    "02_fortran_D.lhe",
    "03_glued_negative.lhe",
    "04_amcatnlo_hash_rwgt.lhe",
    "05_blank_line_between_events.lhe",
    "06_leading_ws_tags.lhe",
    "07_trailing_junk_after_end.lhe",
    "08_header_cdata.lhe",
    "09_header_non_xml_amp.lhe",
    "10_event_attrs_spaces.lhe",
    "11_int_and_signed_and_noleadingzero.lhe",
    "12_crlf.lhe",
    "13_version3_weights_tag.lhe",
    "14_fortran_3digit_exp_noE.lhe",
    "15_comment_block_before_header.lhe",
    "16_missing_space_version_attr_single_quote.lhe",
    "17_no_trailing_newline.lhe",
    "18_xml_decl_first_line.lhe",
];

const PP_JJ: &str = "lhe-real/pylhe-testfile-madgraph5-3.5.8-pp_to_jj.lhe.gz";

/// Every LHE file of the corpus (MANIFEST files plus the pitfalls).
fn all_files() -> Vec<String> {
    FILES
        .iter()
        .map(|f| f.0.to_string())
        .chain(PITFALLS.iter().map(|p| format!("lhe-pitfalls/{p}")))
        .collect()
}

fn read_path(path: &Path) -> (RunInfo, Vec<Event>) {
    let name = path.to_str().unwrap();
    let mut reader = io::open_reader(name).unwrap_or_else(|e| panic!("{e}"));
    let mut events = Vec::new();
    let mut event = Event::new();
    while reader
        .read_event(&mut event)
        .unwrap_or_else(|e| panic!("{e}"))
    {
        events.push(event.clone());
    }
    (reader.run_info().clone(), events)
}

fn read_bytes(bytes: &[u8], name: &str) -> quirk_merge::Result<(RunInfo, Vec<Event>)> {
    let mut reader = Reader::new(bytes, name)?;
    let mut events = Vec::new();
    let mut event = Event::new();
    while reader.read_event(&mut event)? {
        events.push(event.clone());
    }
    Ok((reader.run_info().clone(), events))
}

/// The decompressed text of a corpus file.
fn text_of(path: &Path) -> Vec<u8> {
    let mut input = io::input::open(path.to_str().unwrap()).unwrap();
    let mut bytes = Vec::new();
    input.reader.read_to_end(&mut bytes).unwrap();
    bytes
}

fn write_lhe(run: &RunInfo, events: &[Event]) -> Vec<u8> {
    let mut writer = Writer::new(Vec::new(), WriteOptions::default());
    for e in events {
        writer.write_event(e, run).unwrap();
    }
    writer.finish(run).unwrap()
}

/// Bit-identical, with every NaN equal to every NaN.
fn same(a: f64, b: f64) -> bool {
    a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())
}

fn same_all(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| same(*x, *y))
}

fn assert_same_particle(a: &Particle, b: &Particle, what: &str) {
    assert_eq!(
        (a.pdg_id, a.status, a.barcode),
        (b.pdg_id, b.status, b.barcode),
        "{what}"
    );
    let (ma, mb) = (&a.momentum, &b.momentum);
    for (x, y, name) in [
        (ma.px, mb.px, "px"),
        (ma.py, mb.py, "py"),
        (ma.pz, mb.pz, "pz"),
        (ma.e, mb.e, "e"),
        (a.mass, b.mass, "mass"),
        (a.theta, b.theta, "theta"),
        (a.phi, b.phi, "phi"),
        (a.lifetime, b.lifetime, "lifetime"),
        (a.spin, b.spin, "spin"),
    ] {
        assert!(same(x, y), "{what} {name}: {x:?} != {y:?}");
    }
    assert_eq!(a.flows, b.flows, "{what} flows");
    assert_eq!(
        (a.production_vertex, a.end_vertex),
        (b.production_vertex, b.end_vertex),
        "{what} links"
    );
}

/// Field by field; floats bit for bit (NaN-aware).
fn assert_same_event(a: &Event, b: &Event, what: &str) {
    assert_eq!(a.number, b.number, "{what} number");
    assert_eq!(
        a.particles.len(),
        b.particles.len(),
        "{what} particle count"
    );
    for (i, (p, q)) in a.particles.iter().zip(&b.particles).enumerate() {
        assert_same_particle(p, q, &format!("{what} particle {i}"));
    }
    assert_eq!(a.vertices.len(), b.vertices.len(), "{what} vertex count");
    for (i, (v, w)) in a.vertices.iter().zip(&b.vertices).enumerate() {
        assert_eq!(
            (v.status, v.barcode),
            (w.status, w.barcode),
            "{what} vertex {i}"
        );
        assert_eq!(
            (&v.incoming, &v.outgoing),
            (&w.incoming, &w.outgoing),
            "{what} vertex {i}"
        );
        let (p, r) = (&v.position, &w.position);
        assert!(
            same_all(&[p.px, p.py, p.pz, p.e], &[r.px, r.py, r.pz, r.e]),
            "{what} vertex {i}"
        );
        assert!(
            same_all(&v.weights, &w.weights),
            "{what} vertex {i} weights"
        );
    }
    assert!(
        same_all(&a.weights, &b.weights),
        "{what} weights {:?} != {:?}",
        a.weights,
        b.weights
    );
    let opt = |x: Option<f64>, y: Option<f64>| match (x, y) {
        (Some(x), Some(y)) => same(x, y),
        (x, y) => x.is_none() && y.is_none(),
    };
    assert!(opt(a.scale, b.scale), "{what} scale");
    assert!(opt(a.alpha_qcd, b.alpha_qcd), "{what} alpha_qcd");
    assert!(opt(a.alpha_qed, b.alpha_qed), "{what} alpha_qed");
    assert_eq!(
        (a.process_id, a.mpi, a.signal_vertex, a.beams),
        (b.process_id, b.mpi, b.signal_vertex, b.beams),
        "{what}"
    );
    assert_eq!(
        (a.momentum_unit, a.length_unit),
        (b.momentum_unit, b.length_unit),
        "{what}"
    );
    assert_eq!(a.random_states, b.random_states, "{what}");
    assert_eq!(a.heavy_ion, b.heavy_ion, "{what}");
    assert_eq!(a.attributes, b.attributes, "{what}");
    assert_eq!(a.pdf, b.pdf, "{what} pdf");
    match (&a.cross_section, &b.cross_section) {
        (Some(x), Some(y)) => {
            assert!(
                same_all(&x.value, &y.value) && same_all(&x.error, &y.error),
                "{what} xs"
            );
            assert_eq!(
                (x.accepted_events, x.attempted_events),
                (y.accepted_events, y.attempted_events)
            );
        }
        (x, y) => assert!(x.is_none() && y.is_none(), "{what} xs"),
    }
    let (la, lb) = (a.lhe.as_deref(), b.lhe.as_deref());
    assert_eq!(la.is_some(), lb.is_some(), "{what} lhe");
    if let (Some(la), Some(lb)) = (la, lb) {
        assert_eq!(la.tag_attributes, lb.tag_attributes, "{what}");
        assert_eq!(la.trailer, lb.trailer, "{what} trailer");
        assert_eq!(la.leading, lb.leading, "{what} leading");
        assert_eq!(la.weight_layout, lb.weight_layout, "{what} layout");
        assert_eq!(la.mothers, lb.mothers, "{what} mothers");
        assert_eq!(
            (la.synthesized_beams, la.single_mother_zero),
            (lb.synthesized_beams, lb.single_mother_zero),
            "{what}"
        );
        assert_eq!(la.scales.len(), lb.scales.len(), "{what} scales");
        for (x, y) in la.scales.iter().zip(&lb.scales) {
            assert!(x.0 == y.0 && same(x.1, y.1), "{what} scales");
        }
    }
    // Catch-all over every field (Debug prints floats in round-trip form).
    assert_eq!(format!("{a:?}"), format!("{b:?}"), "{what}");
}

fn assert_same_run(a: &RunInfo, b: &RunInfo, what: &str) {
    assert_eq!(a.beams.len(), b.beams.len(), "{what} beams");
    for (x, y) in a.beams.iter().zip(&b.beams) {
        assert!(same(x.energy, y.energy), "{what} beam energy");
        assert_eq!(
            (x.pdg_id, x.pdf_group, x.pdf_set),
            (y.pdg_id, y.pdf_group, y.pdf_set),
            "{what}"
        );
    }
    assert_eq!(a.weighting_strategy, b.weighting_strategy, "{what}");
    assert_eq!(a.processes.len(), b.processes.len(), "{what}");
    for (x, y) in a.processes.iter().zip(&b.processes) {
        assert!(
            same_all(
                &[x.cross_section, x.error, x.max_weight],
                &[y.cross_section, y.error, y.max_weight]
            ),
            "{what} process"
        );
        assert_eq!(x.id, y.id, "{what}");
    }
    assert_eq!(a.weight_names, b.weight_names, "{what}");
    assert_eq!(a.tools, b.tools, "{what}");
    assert_eq!(a.attributes, b.attributes, "{what}");
    assert_eq!(a.format_version, b.format_version, "{what}");
    assert_eq!(a.lhe, b.lhe, "{what} LHE run extra");
    assert_eq!(format!("{a:?}"), format!("{b:?}"), "{what}");
}

#[test]
fn every_corpus_file_reads_completely() {
    let Some(dir) = common::corpus_dir() else {
        return;
    };
    for &(file, n) in FILES {
        let (_, events) = read_path(&dir.join(file));
        assert_eq!(events.len(), n, "{file}");
        for e in &events {
            let nup = e.particles.len() - 2;
            assert!(nup > 0, "{file}");
            assert!(e.check_links().is_ok(), "{file}");
        }
    }
    for p in PITFALLS {
        let path = dir.join("lhe-pitfalls").join(p);
        // Through open_reader (format detection) and directly.
        let (_, events) = read_path(&path);
        assert_eq!(events.len(), 2, "{p}");
        let (_, direct) = read_bytes(&std::fs::read(&path).unwrap(), p).unwrap();
        assert_eq!(direct.len(), 2, "{p}");
        for (a, b) in events.iter().zip(&direct) {
            assert_same_event(a, b, p);
        }
    }
}

#[test]
fn multi_member_gzip_is_the_single_member_file() {
    let Some(dir) = common::corpus_dir() else {
        return;
    };
    let (run_a, a) = read_path(&dir.join(PP_JJ));
    let (run_b, b) = read_path(&dir.join("lhe-pitfalls/19_multi_member.lhe.gz"));
    assert_eq!(a.len(), 1000);
    assert_eq!(b.len(), 1000);
    assert_same_run(&run_a, &run_b, "19_multi_member");
    for (i, (x, y)) in a.iter().zip(&b).enumerate() {
        assert_same_event(x, y, &format!("event {}", i + 1));
    }
}

#[test]
fn madgraph_run_information() {
    let Some(dir) = common::corpus_dir() else {
        return;
    };
    let (run, events) = read_path(&dir.join(PP_JJ));
    let lhe = run.lhe.as_deref().unwrap();
    assert_eq!(run.format_version, "3.0");
    assert_eq!(run.weighting_strategy, Some(-4));
    assert_eq!(
        (
            run.beams[0].pdg_id,
            run.beams[0].energy,
            run.beams[1].pdf_set
        ),
        (2212, 6500.0, 247000)
    );
    assert_eq!(run.processes.len(), 1);
    assert_eq!(run.processes[0].cross_section, 6.996707e+08);
    assert_eq!(run.processes[0].error, 4.219275e+06);
    assert_eq!(run.tools[0].name, "MadGraph5_aMC@NLO");
    assert_eq!(run.tools[0].version, "3.5.8");
    assert_eq!(run.weight_names.len(), 146);
    assert_eq!(&run.weight_names[..3], &["Weight", "1", "2"]);
    assert_eq!(lhe.weight_groups.len(), 2);
    assert_eq!(lhe.weight_groups[0].0, "Central scale variation");
    assert_eq!(
        lhe.weight_groups[0].1.len() + lhe.weight_groups[1].1.len(),
        145
    );
    assert_eq!(
        lhe.weight_descriptions[0],
        ("1".to_string(), "MUR=0.5 MUF=0.5".to_string())
    );
    let card = |c: &str, k: &str| {
        lhe.cards
            .iter()
            .find(|x| x.0 == c && x.1 == k)
            .map(|x| x.2.as_str())
    };
    assert_eq!(card("run_card", "ebeam1"), Some("6500.0"));
    assert_eq!(card("run_card", "drjj"), Some("0.4"));
    assert_eq!(card("param_card", "MASS 6"), Some("1.730000e+02"));
    assert!(lhe.header.starts_with("<header>\n<!--\n#****"));
    assert!(lhe.header.contains("<![CDATA["));
    assert!(lhe.header.ends_with("</header>\n"));

    let e = &events[0];
    assert_eq!(e.number, 1);
    assert_eq!(events[999].number, 1000);
    assert_eq!(e.particles.len(), 2 + 4);
    assert_eq!(
        e.beams,
        [
            Some(quirk_merge::ParticleId(0)),
            Some(quirk_merge::ParticleId(1))
        ]
    );
    let beam = &e.particles[0];
    assert_eq!(
        (beam.pdg_id, beam.status, beam.momentum.e),
        (2212, 4, 6500.0)
    );
    assert_eq!(
        beam.momentum.pz,
        (6500.0f64 * 6500.0 - beam.mass * beam.mass).sqrt()
    );
    assert!(e.particles[1].momentum.pz < 0.0);
    let g = &e.particles[2];
    assert_eq!(
        (g.pdg_id, g.status, g.momentum.pz),
        (21, 21, 6.7766956178e+01)
    );
    assert_eq!(g.flows.as_slice(), &[(1, 503), (2, 501)]);
    assert_eq!(g.spin, 1.0);
    assert!(e.particles[3].momentum.px.is_sign_negative()); // -0.0000000000e+00
    assert_eq!(e.particles[4].status, 1);
    assert_eq!(e.particles[4].momentum.px, 2.3145962266e+01);
    assert_eq!(
        (e.process_id, e.scale, e.alpha_qed, e.alpha_qcd),
        (
            Some(1),
            Some(2.43874700e+01),
            Some(7.54677100e-03),
            Some(1.66995900e-01)
        )
    );
    assert_eq!(e.weights.len(), 146);
    assert_eq!(e.weights[0], 6.9967067e+08);
    assert_eq!(e.weights[1], 7.5079318e+08);
    let xs = e.cross_section.as_ref().unwrap();
    assert_eq!(
        (xs.value[0], xs.error[0], xs.accepted_events),
        (6.996707e+08, 4.219275e+06, -1)
    );
    // Beam vertices, then the hard vertex.
    assert_eq!(e.vertices.len(), 3);
    assert_eq!(
        e.vertices[0].incoming.as_slice(),
        &[quirk_merge::ParticleId(0)]
    );
    assert_eq!(
        e.vertices[0].outgoing.as_slice(),
        &[quirk_merge::ParticleId(2)]
    );
    assert_eq!(
        e.vertices[1].outgoing.as_slice(),
        &[quirk_merge::ParticleId(3)]
    );
    assert_eq!(e.signal_vertex, Some(quirk_merge::VertexId(2)));
    let lhe_event = e.lhe.as_deref().unwrap();
    assert_eq!(lhe_event.trailer.len(), 7);
    assert_eq!(lhe_event.trailer[0], "<mgrwt>");
    assert_eq!(lhe_event.weight_layout.rwgt_at, 7);
    assert_eq!(lhe_event.weight_layout.rwgt.len(), 145);
    assert!(lhe_event.mothers.is_empty());
}

#[test]
fn pitfalls_read_as_written() {
    let Some(dir) = common::corpus_dir() else {
        return;
    };
    let read = |p: &str| read_path(&dir.join("lhe-pitfalls").join(p));
    let (_, base) = read("01_baseline.lhe");
    let particle = |e: &Event, k: usize| e.particles[k + 1].clone(); // 1-based LHE index
    let m = |e: &Event, k: usize| {
        let p = &e.particles[k + 1].momentum;
        [p.px, p.py, p.pz, p.e]
    };
    assert_eq!(base[0].weights, vec![1.0]);
    assert_eq!(m(&base[0], 3), [50.0, 0.0, 0.0, 100.0]);
    assert_eq!(particle(&base[0], 1).spin, 9.0);
    assert_eq!(particle(&base[0], 1).lifetime, 0.0);
    assert_eq!(base[0].alpha_qcd, Some(1.18e-01));

    // Files that change nothing in the events.
    for p in [
        "05_blank_line_between_events.lhe",
        "06_leading_ws_tags.lhe",
        "07_trailing_junk_after_end.lhe",
        "08_header_cdata.lhe",
        "09_header_non_xml_amp.lhe",
        "12_crlf.lhe",
        "15_comment_block_before_header.lhe",
        "16_missing_space_version_attr_single_quote.lhe",
        "17_no_trailing_newline.lhe",
        "18_xml_decl_first_line.lhe",
    ] {
        let (_, events) = read(p);
        for (a, b) in base.iter().zip(&events) {
            assert_same_event(a, b, p);
        }
    }

    let (_, e) = read("02_fortran_D.lhe");
    assert_eq!((e[1].weights[0], e[1].scale), (1.0, Some(91.0)));

    let (_, e) = read("03_glued_negative.lhe");
    assert_eq!(m(&e[0], 3), [50.0, -1.0, -2.0, 100.0]);
    assert_eq!(m(&e[1], 4), [-50.0, -1.0, -2.0, 100.0]);
    assert_eq!(particle(&e[1], 4).spin, 9.0);

    let (run, e) = read("04_amcatnlo_hash_rwgt.lhe");
    assert_eq!(run.weight_names, vec!["Weight", "1001"]);
    assert_eq!(e[0].weights, vec![1.0, 0.5]);
    let x = e[1].lhe.as_deref().unwrap();
    assert_eq!(
        x.trailer,
        vec!["#aMCatNLO 1 6 2 0 0 0.0E+00 0.0E+00 9 0 0 0.1E+01"]
    );
    assert_eq!(
        (x.weight_layout.rwgt.as_slice(), x.weight_layout.rwgt_at),
        (&[1u32][..], 1)
    );

    let (run, _) = read("07_trailing_junk_after_end.lhe");
    let epilogue = &run.lhe.as_deref().unwrap().epilogue;
    assert_eq!(
        epilogue,
        " #Random number generator exit values:            1        180398             0\n"
    );

    let (run, _) = read("08_header_cdata.lhe");
    assert_eq!(
        run.lhe.as_deref().unwrap().header,
        "<header>\n<MGRunCard>\n<![CDATA[\n a < b && c\n]]>\n</MGRunCard>\n</header>\n"
    );
    let (run, _) = read("09_header_non_xml_amp.lhe");
    assert!(run
        .lhe
        .as_deref()
        .unwrap()
        .header
        .contains("\n a < b && c\n"));

    let (_, e) = read("10_event_attrs_spaces.lhe");
    assert_eq!(
        e[0].lhe.as_deref().unwrap().tag_attributes,
        "npLO=\" -1 \" npNLO=\" 1 \""
    );
    assert_eq!(e[0].particles.len(), base[0].particles.len());

    let (_, e) = read("11_int_and_signed_and_noleadingzero.lhe");
    assert_eq!((e[0].weights[0], e[0].scale), (1.0, Some(91.0)));
    assert_eq!(m(&e[0], 3)[0], 50.0);
    assert_eq!(m(&e[0], 4)[0], -50.0);
    assert_eq!(m(&e[0], 3)[1].to_bits(), (-0.0f64).to_bits());

    let (run, _) = read("12_crlf.lhe");
    assert!(!run
        .lhe
        .as_deref()
        .unwrap()
        .init_trailer
        .iter()
        .any(|l| l.contains('\r')));

    let (run, e) = read("13_version3_weights_tag.lhe");
    assert_eq!(run.weight_names, vec!["Weight", "weights_1", "weights_2"]);
    assert_eq!(e[1].weights, vec![1.0, 1.0, 2.0]);
    assert_eq!(
        e[1].lhe.as_deref().unwrap().weight_layout.weights_tag,
        vec![1, 2]
    );

    let (_, e) = read("14_fortran_3digit_exp_noE.lhe");
    assert_eq!(particle(&e[0], 1).mass, 0.1e-100);
    assert_eq!(particle(&e[1], 1).mass, 1e-101);

    let (run, _) = read("15_comment_block_before_header.lhe");
    assert_eq!(
        run.lhe.as_deref().unwrap().header,
        "<!--\n powheg input\n-->\n"
    );
    let (run, _) = read("16_missing_space_version_attr_single_quote.lhe");
    assert_eq!(run.format_version, "3.0");
    let (run, _) = read("18_xml_decl_first_line.lhe");
    assert_eq!(
        run.lhe.as_deref().unwrap().preamble,
        "<?xml version=\"1.0\"?>\n"
    );
    assert_eq!(run.format_version, "1.0");
}

#[test]
fn other_generators_values() {
    let Some(dir) = common::corpus_dir() else {
        return;
    };
    // POWHEG: junk after the end tag, a resonance with its decay.
    let (run, e) = read_path(&dir.join("lhe-real/pylhe-testfile-powheg-box-v2-Z.lhe"));
    assert!(run
        .lhe
        .as_deref()
        .unwrap()
        .epilogue
        .contains("Random number generator exit values"));
    let z = &e[0].particles[4];
    assert_eq!((z.pdg_id, z.status, z.mass), (23, 22, 9.283410720E+01));
    let decay = z.end_vertex.unwrap();
    assert_eq!(e[0].vertices[decay.index()].outgoing.len(), 2);
    // Pythia: single mothers written as (m, 0).
    let (_, e) = read_path(&dir.join("lhe-real/pylhe-testfile-pythia-8.3.14-weakbosons.lhe"));
    assert!(e[0].lhe.as_deref().unwrap().single_mother_zero);
    assert_eq!(e[0].particles[9].lifetime, 0.0);
    assert_eq!(e[0].particles[4].lifetime, 1.737204e-14);
    // Sherpa: attributes in single quotes, integers for VTIMUP/SPINUP.
    let (_, e) = read_path(&dir.join("lhe-real/pylhe-testfile-sherpa-3.0.1-eejjj.lhe"));
    assert_eq!(
        e[1].lhe.as_deref().unwrap().tag_attributes,
        "trials='8' muf2='1.9360000000e+03' mur2='1.1203629759e+02'"
    );
    assert_eq!(e[1].particles[2].spin, 9.0);
    // aMC@NLO style: rwgt, undeclared <weights>, <scales>.
    let (run, e) = read_path(&dir.join("hepmc3-tests/inputIO11.lhe"));
    assert_eq!(run.weight_names.len(), 1 + 9 + 3);
    assert_eq!(run.weight_names[10], "weights_1");
    assert_eq!(e[0].weights[2], 0.45746E+02);
    assert_eq!(e[0].weights[11], 0.204);
    assert!(e[1].weights[11].is_nan()); // no <weights> in the second event
    let x = e[0].lhe.as_deref().unwrap();
    assert_eq!(x.scales[1], ("mur".to_string(), 90.2));
    assert_eq!(x.trailer.last().unwrap(), "  <scales muf=\"90.1\" mur=\"90.2\" mups=\"90.3\" newscale=\"90.4\"> random stuff </scales>");
    assert_eq!(run.tools.len(), 3);
    assert_eq!(run.tools[2].version, "+.#.@");
}

#[test]
fn lhe_round_trip_is_exact_for_every_corpus_file() {
    let Some(dir) = common::corpus_dir() else {
        return;
    };
    for file in all_files() {
        let (run, events) = read_path(&dir.join(&file));
        let bytes = write_lhe(&run, &events);
        let (run2, events2) = read_bytes(&bytes, &file).unwrap_or_else(|e| panic!("{file}: {e}"));
        assert_same_run(&run, &run2, &file);
        assert_eq!(events.len(), events2.len(), "{file}");
        for (i, (a, b)) in events.iter().zip(&events2).enumerate() {
            assert_same_event(a, b, &format!("{file} event {}", i + 1));
        }
        // And writing again gives the same bytes.
        assert_eq!(write_lhe(&run2, &events2), bytes, "{file}");
    }
}

#[test]
fn written_lhe_keeps_layout_and_verbatim_text() {
    let Some(dir) = common::corpus_dir() else {
        return;
    };
    let (run, events) = read_path(&dir.join(PP_JJ));
    let text = String::from_utf8(write_lhe(&run, &events[..1])).unwrap();
    let original = String::from_utf8(text_of(&dir.join(PP_JJ))).unwrap();
    // Everything up to the first event is the source's, but for the numbers of the init lines.
    let head = |t: &str| t[..t.find("<init>").unwrap()].to_string();
    assert_eq!(head(&text), head(&original));
    assert!(text.contains("\n<init>\n 2212 2212 6500.0 6500.0 0 0 247000 247000 -4 1\n 699670700.0 4219275.0 699670700.0 1\n<generator name='MadGraph5_aMC@NLO' version='3.5.8'>please cite 1405.0301 </generator>\n</init>\n"));
    assert!(text.contains("\n<mgrwt>\n<rscale>  2 0.24387465E+02</rscale>\n"));
    assert!(text.contains("</mgrwt>\n<rwgt>\n<wgt id=\"1\"> 750793180.0 </wgt>\n<wgt id=\"2\">"));
    assert!(
        text.contains("\n 21 -1 0 0 504 502 -0.0 -0.0 -9.5871608589 9.5871608589 0.0 0.0 1.0\n")
    );
    assert!(text.ends_with("</rwgt>\n</event>\n</LesHouchesEvents>\n"));
    // max_weights keeps the first weights only.
    let mut writer = Writer::new(
        Vec::new(),
        WriteOptions {
            max_weights: Some(3),
            ..Default::default()
        },
    );
    writer.write_event(&events[0], &run).unwrap();
    let text = String::from_utf8(writer.finish(&run).unwrap()).unwrap();
    assert_eq!(text.matches("<wgt id=").count(), 2);
}

#[test]
fn non_lhe_events_are_written_as_partons() {
    let Some(dir) = common::corpus_dir() else {
        return;
    };
    // Strip the LHE extras: the writer synthesises the header and treats events as foreign.
    let (mut run, mut events) = read_path(&dir.join("lhe-real/pylhe-testfile-powheg-box-v2-Z.lhe"));
    run.lhe = None;
    for e in &mut events {
        e.lhe = None;
    }
    let bytes = write_lhe(&run, &events);
    let (run2, back) = read_bytes(&bytes, "synthesised").unwrap();
    assert_eq!(back.len(), 100);
    assert_eq!(run2.beams, run.beams);
    assert_eq!(run2.processes, run.processes);
    assert_eq!(run2.format_version, "3.0");
    for (a, b) in events.iter().zip(&back) {
        assert_eq!(a.particles.len(), b.particles.len());
        for (p, q) in a.particles.iter().zip(&b.particles).skip(2) {
            assert_same_particle(p, q, "synthesised");
        }
        assert!(same_all(&a.weights, &b.weights));
    }
    let text = String::from_utf8(bytes).unwrap();
    assert!(text
        .starts_with("<LesHouchesEvents version=\"3.0\">\n<header>\n<!-- written by quirk-merge"));
}

/// Pythia 8's `#pdf id1 id2 x1 x2 Q xf1 xf2` line after the particles gives the event's PDF
/// info (set ids from PDFSUP), which HepMC2 (`F`) and HepMC3 (`GenPdfInfo`) output carry and
/// HepMC -> LHE writes back as a `#pdf` line; other lines after `#pdf` are only kept verbatim.
#[test]
fn pythia_pdf_lines_give_pdf_info_through_hepmc_and_back() {
    use quirk_merge::event::PdfInfo;
    let particles = " 2 9999 1 91 -1 -1\n 21 -1 0 0 501 502 0 0 100 100 0 0 9\n 2 -1 0 0 502 501 0 0 -100 100 0 0 9\n";
    let odd = [
        "#pdf 21 2 0.1 0.2 91.0",                      // fields missing
        "#pdf 21 2 0.1 0.2 91.0 0.5 0.6 247000 21100", // more than Pythia's seven
        "#pdf g u 0.1 0.2 91.0 0.5 0.6",               // not numbers
        "#pdf 21.5 2 0.1 0.2 91.0 0.5 0.6",            // a parton id that is no integer
        "#pdfset NNPDF31",                             // another tag
    ];
    let mut events = format!(
        "<event>\n{particles}#pdf    21    2  1.272034e-02  8.879333e-02  8.522810e+01  2.432535e-01  5.120440e-02\n\
         <rwgt>\n<wgt id='up'> 2.0 </wgt>\n</rwgt>\n</event>\n"
    );
    for line in odd {
        events.push_str(&format!("<event>\n{particles}{line}\n</event>\n"));
    }
    // only the first #pdf line counts, as in Pythia's reader
    events.push_str(&format!(
        "<event>\n{particles}#pdf 1 2 0.1 0.2 91.0\n#pdf 21 2 0.1 0.2 91.0 0.5 0.6\n</event>\n"
    ));
    let text = format!(
        "<LesHouchesEvents version=\"3.0\">\n<init>\n 2212 2212 6500 6500 0 0 247000 21100 3 1\n 1 0.1 1 9999\n</init>\n{events}</LesHouchesEvents>\n"
    );
    let (run, lhe) = read_bytes(text.as_bytes(), "pythia.lhe").unwrap();
    let want = PdfInfo {
        parton_id: [21, 2],
        x: [1.272034e-02, 8.879333e-02],
        scale: 8.522810e+01,
        xf: [2.432535e-01, 5.120440e-02],
        pdf_id: Some([247000, 21100]),
    };
    assert_eq!(lhe[0].pdf.as_ref(), Some(&want));
    for (e, line) in lhe[1..].iter().zip(odd) {
        assert_eq!(e.pdf, None, "{line}");
        assert_eq!(e.lhe.as_ref().unwrap().trailer, [line], "kept verbatim");
    }
    assert_eq!(lhe[6].pdf, None);
    // LHE -> LHE: the line verbatim, once.
    let same = String::from_utf8(write_lhe(&run, &lhe)).unwrap();
    assert_eq!(same.matches("#pdf").count(), 8, "{same}");
    assert!(same.contains("\n#pdf    21    2  1.272034e-02  8.879333e-02  8.522810e+01  2.432535e-01  5.120440e-02\n<rwgt>\n"), "{same}");

    // PDFSUP 0 or negative: HepMC's 0, "unknown".
    let unknown = text.replace(" 247000 21100 ", " 0 -1 ");
    let (_, e) = read_bytes(unknown.as_bytes(), "pythia.lhe").unwrap();
    assert_eq!(e[0].pdf.as_ref().unwrap().pdf_id, Some([0, 0]));

    // LHE -> HepMC3 and HepMC2 -> LHE.
    let hepmc3 = {
        let mut w = io::hepmc3::Writer::new(Vec::new(), WriteOptions::default());
        for e in &lhe {
            w.write_event(e, &run).unwrap();
        }
        String::from_utf8(w.finish(&run).unwrap()).unwrap()
    };
    assert!(hepmc3.contains("\nA 0 GenPdfInfo 21 2 0.01272034 0.08879333 85.2281 0.2432535 0.0512044 247000 21100\n"), "{hepmc3}");
    assert_eq!(hepmc3.matches("GenPdfInfo").count(), 1);
    let hepmc2 = {
        let mut w = io::hepmc2::Writer::new(Vec::new(), WriteOptions::default());
        for e in &lhe {
            w.write_event(e, &run).unwrap();
        }
        String::from_utf8(w.finish(&run).unwrap()).unwrap()
    };
    assert!(
        hepmc2
            .contains("\nF 21 2 0.01272034 0.08879333 85.2281 0.2432535 0.0512044 247000 21100\n"),
        "{hepmc2}"
    );
    assert_eq!(hepmc2.matches("\nF ").count(), 1);
    macro_rules! read_all {
        ($reader:expr) => {{
            let mut reader = $reader.unwrap();
            let mut events = Vec::new();
            let mut event = Event::new();
            while reader.read_event(&mut event).unwrap() {
                events.push(event.clone());
            }
            (reader.run_info().clone(), events)
        }};
    }
    let read3 = read_all!(io::hepmc3::Reader::new(hepmc3.as_bytes(), "e.hepmc3"));
    let read2 = read_all!(io::hepmc2::Reader::new(hepmc2.as_bytes(), "e.hepmc2"));
    for (name, (hrun, hepmc)) in [("e.hepmc3", read3), ("e.hepmc2", read2)] {
        assert_eq!(hepmc[0].pdf.as_ref(), Some(&want), "{name}");
        let back = write_lhe(&hrun, &hepmc);
        let back = String::from_utf8(back).unwrap();
        assert!(
            back.contains("\n 2212 2212 6500.0 6500.0 0 0 247000 21100 3 1\n"),
            "{name}: {back}"
        );
        assert!(back.contains("\n 2 -1 0 0 502 501 0.0 0.0 -100.0 100.0 0.0 0.0 9.0\n#pdf 21 2 0.01272034 0.08879333 85.2281 0.2432535 0.0512044\n<rwgt>\n"), "{name}: {back}");
        assert_eq!(back.matches("#pdf").count(), 1, "{name}");
        let (_, again) = read_bytes(back.as_bytes(), name).unwrap();
        assert_eq!(again[0].pdf.as_ref(), Some(&want), "{name}");
        assert_eq!(again[1].pdf, None, "{name}");
    }
}

#[test]
fn truncated_file_gives_complete_events_then_an_error_naming_the_line() {
    let Some(dir) = common::corpus_dir() else {
        return;
    };
    let text = text_of(&dir.join(PP_JJ));
    let (_, all) = read_bytes(&text, "full").unwrap();
    let starts: Vec<usize> = memchr::memmem::find_iter(&text, b"<event>").collect();
    for (cut_after, n_complete) in [(60, 500), (900, 700), (4, 10)] {
        // Cut inside the particle lines, inside the rwgt block, right after the tag.
        let cut = starts[n_complete] + cut_after;
        let file = tempfile::Builder::new().suffix(".lhe").tempfile().unwrap();
        std::fs::write(file.path(), &text[..cut]).unwrap();
        let mut reader = io::open_reader(file.path().to_str().unwrap()).unwrap();
        let mut event = Event::new();
        let mut n = 0;
        let err = loop {
            match reader.read_event(&mut event) {
                Ok(true) => {
                    assert_same_event(&event, &all[n], "before the cut");
                    n += 1;
                }
                Ok(false) => panic!("a file cut inside an event must not end quietly"),
                Err(e) => break e,
            }
        };
        assert_eq!(n, n_complete);
        let lines = text[..cut].split(|&b| b == b'\n').count() as u64;
        match &err {
            Error::Truncated { pos, .. } => {
                assert_eq!(pos.line, lines, "{err}");
                // The event being read (the last complete one when the cut is inside its tag).
                assert!(pos.event == n_complete as u64 + 1 || cut_after < 7, "{err}");
            }
            other => panic!("expected a truncation error, got {other}"),
        }
        assert!(err.to_string().contains(&format!(":{lines} ")), "{err}");
    }
}

const TINY_HEAD: &str = "<LesHouchesEvents version=\"3.0\">\n<init>\n 2212 2212 6500 6500 0 0 0 0 3 1\n 1 0.1 1 1\n</init>\n";

fn tiny(events: &str) -> String {
    format!("{TINY_HEAD}{events}</LesHouchesEvents>\n")
}

#[test]
fn nup_larger_than_the_event_is_an_error_without_allocation() {
    let text = tiny(
        "<event>\n 1000000 1 1 91 -1 -1\n 21 -1 0 0 501 502 0 0 100 100 0 0 9\n 21 -1 0 0 502 501 0 0 -100 100 0 0 9\n</event>\n",
    );
    let mut reader = Reader::new(text.as_bytes(), "big_nup.lhe").unwrap();
    let mut event = Event::new();
    let err = reader.read_event(&mut event).unwrap_err();
    assert!(matches!(err, Error::Parse { .. }), "{err}");
    assert!(
        err.to_string().contains("big_nup.lhe:10 (event 1)"),
        "{err}"
    );
    assert!(
        err.to_string()
            .contains("2 particle lines but NUP = 1000000"),
        "{err}"
    );
    assert!(event.particles.capacity() < 1 << 12);
    // And at the end of the file.
    let cut = &text[..text.find("</event>").unwrap()];
    let mut reader = Reader::new(cut.as_bytes(), "big_nup.lhe").unwrap();
    let err = reader.read_event(&mut event).unwrap_err();
    assert!(matches!(err, Error::Truncated { .. }), "{err}");
}

#[test]
fn weights_by_id_positional_and_new() {
    let head = "<LesHouchesEvents version=\"3.0\">\n<header>\n<initrwgt>\n<weightgroup name='scales'>\n<weight id='a'>A</weight>\n<weight id=\"b\">B</weight>\n</weightgroup>\n</initrwgt>\n</header>\n<init>\n 2212 2212 6500 6500 0 0 0 0 3 1\n 1 0.1 1 1\n</init>\n";
    let particles = " 2 1 2 91 -1 -1\n 21 -1 0 0 501 502 0 0 100 100 0 0 9\n 21 -1 0 0 502 501 0 0 -100 100 0 0 9\n";
    let body = format!(
        "{head}<event>\n{particles}<rwgt><wgt id='b'>3</wgt><wgt id='a'>2</wgt></rwgt>\n</event>\n\
<event>\n{particles}<weights>5 6</weights>\n</event>\n\
<event>\n{particles}<rwgt>\n<wgt id='a'>7</wgt>\n<wgt id='new'>8</wgt>\n</rwgt>\n<weights> </weights>\n</event>\n\
<event>\n{particles}<weights>1 2 3</weights>\n</event>\n</LesHouchesEvents>\n"
    );
    let (run, e) = read_bytes(body.as_bytes(), "weights.lhe").unwrap();
    assert_eq!(
        run.weight_names,
        vec![
            "Weight",
            "a",
            "b",
            "new",
            "weights_1",
            "weights_2",
            "weights_3"
        ]
    );
    assert_eq!(e[0].weights, vec![2.0, 2.0, 3.0]);
    assert_eq!(e[0].lhe.as_deref().unwrap().weight_layout.rwgt, vec![2, 1]);
    // Positional with the declared count and no rwgt: named by the declared ids.
    assert_eq!(e[1].weights, vec![2.0, 5.0, 6.0]);
    assert_eq!(
        e[1].lhe.as_deref().unwrap().weight_layout.weights_tag,
        vec![1, 2]
    );
    // A new id is appended; the missing declared weight is NaN.
    assert!(same_all(&e[2].weights, &[2.0, 7.0, f64::NAN, 8.0]));
    assert!(e[2].lhe.as_deref().unwrap().weight_layout.has_weights_tag);
    assert!(same_all(
        &e[3].weights,
        &[2.0, f64::NAN, f64::NAN, f64::NAN, 1.0, 2.0, 3.0]
    ));
    let tools = &run.lhe.as_deref().unwrap().weight_groups;
    assert_eq!(
        tools,
        &vec![("scales".to_string(), vec!["a".to_string(), "b".to_string()])]
    );

    // The round trip keeps every layout.
    let bytes = write_lhe(&run, &e);
    let text = String::from_utf8(bytes.clone()).unwrap();
    assert!(
        text.contains("<rwgt>\n<wgt id=\"b\"> 3.0 </wgt>\n<wgt id=\"a\"> 2.0 </wgt>\n</rwgt>\n"),
        "{text}"
    );
    assert!(text.contains("<weights> 5.0 6.0 </weights>\n"));
    assert!(text.contains("<weights> </weights>\n"));
    let (run2, e2) = read_bytes(&bytes, "again").unwrap();
    assert_eq!(run2.weight_names, run.weight_names);
    for (a, b) in e.iter().zip(&e2) {
        assert_same_event(a, b, "weights");
    }
}

/// A weight given twice in one event (the same `<wgt id>` twice, in one `<rwgt>` or two, or
/// a positional `<weights>` value named like an id the `<rwgt>` gave) is bad input named by
/// file, line, event and id: the event holds one value per weight, and the last one was taken
/// without a word (LHE output wrote it twice, HepMC kept it alone). The same id in other
/// events is what every file does.
#[test]
fn a_weight_given_twice_in_an_event_is_an_error() {
    let head = "<LesHouchesEvents version=\"3.0\">\n<header>\n<initrwgt>\n<weightgroup name='g'>\n<weight id='a'>A</weight>\n<weight id='b'>B</weight>\n</weightgroup>\n</initrwgt>\n</header>\n<init>\n 2212 2212 6500 6500 0 0 0 0 3 1\n 1 0.1 1 1\n</init>\n";
    let particles = " 2 1 2 91 -1 -1\n 21 -1 0 0 501 502 0 0 100 100 0 0 9\n 21 -1 0 0 502 501 0 0 -100 100 0 0 9\n";
    let good = format!("<event>\n{particles}<rwgt>\n<wgt id='a'> 1 </wgt>\n<wgt id='b'> 2 </wgt>\n</rwgt>\n</event>\n");
    let cases = [
        // (the second event's weight lines, the line of the error counted from its <event> tag, the id)
        ("<rwgt>\n<wgt id=\"a\"> 7.0 </wgt>\n<wgt id=\"a\"> 8.0 </wgt>\n<wgt id=\"b\"> 3.0 </wgt>\n</rwgt>\n", 7, "'a'"),
        ("<rwgt><wgt id='b'>1</wgt><wgt id='a'>2</wgt><wgt id='b'>3</wgt></rwgt>\n", 5, "'b'"),
        ("<rwgt>\n<wgt id='new'> 1 </wgt>\n</rwgt>\n<rwgt>\n<wgt id='new'> 2 </wgt>\n</rwgt>\n", 9, "'new'"),
        // the general path (an entity in the id, another attribute)
        ("<rwgt>\n<wgt id='x&amp;y'> 1 </wgt>\n<wgt id=\"x&amp;y\" info='i'> 2 </wgt>\n</rwgt>\n", 7, "'x&amp;y'"),
        ("<rwgt>\n<wgt id='a'> 1 </wgt>\n<wgt info='i' id='a'> 2 </wgt>\n</rwgt>\n", 7, "'a'"),
    ];
    for (weights, line, id) in cases {
        let text =
            format!("{head}{good}<event>\n{particles}{weights}</event>\n</LesHouchesEvents>\n");
        let err = read_bytes(text.as_bytes(), "twice.lhe").unwrap_err();
        assert!(matches!(err, Error::Parse { .. }), "{err}");
        let msg = err.to_string();
        let want = format!(
            "twice.lhe:{} (event 2): the weight id {id} is given twice in this event",
            22 + line
        );
        assert!(msg.starts_with(&want), "{msg}\nexpected {want}");
    }
    // <weights> values named weights_1, .. (not the declared count, or with <rwgt>): an id
    // `weights_1` in the same event's <rwgt> is the same weight.
    let text = format!(
        "{head}{good}<event>\n{particles}<rwgt>\n<wgt id='weights_1'> 1 </wgt>\n</rwgt>\n<weights> 4 5 </weights>\n</event>\n</LesHouchesEvents>\n"
    );
    let msg = read_bytes(text.as_bytes(), "pos.lhe")
        .unwrap_err()
        .to_string();
    assert!(
        msg.starts_with("pos.lhe:31 (event 2): event 2 (from line 23): value 1 of <weights> is the weight 'weights_1', which this event's <rwgt> gives too"),
        "{msg}"
    );
    // Each id once per event, in any order, also after an event that gave it: read.
    let text = format!(
        "{head}{good}{good}<event>\n{particles}<rwgt><wgt id='b'>5</wgt><wgt id='a'>6</wgt></rwgt>\n<weights> 4 5 </weights>\n</event>\n</LesHouchesEvents>\n"
    );
    let (run, e) = read_bytes(text.as_bytes(), "once.lhe").unwrap();
    assert_eq!(
        run.weight_names,
        ["Weight", "a", "b", "weights_1", "weights_2"]
    );
    assert_eq!(e[2].weights, [2.0, 6.0, 5.0, 4.0, 5.0]);
}

/// An id declared twice in one `<initrwgt>` is bad input: `<wgt id>` values are placed by id,
/// so one weight would get both values or neither. The error names the file, the line of the
/// second declaration and the id (the file was read, and HepMC output got two weights of one
/// name). A later `<initrwgt>` that repeats the ids, as files repeat the header's block in
/// `<init>`, is skipped as before; and either block can hold the repeat, in the header or in
/// `<init>`.
#[test]
fn a_weight_id_declared_twice_in_one_initrwgt_is_an_error() {
    let init = "<init>\n 2212 2212 6500 6500 0 0 0 0 3 1\n 1 0.1 1 1\n";
    let event = "<event>\n 2 1 2 91 -1 -1\n 21 -1 0 0 501 502 0 0 100 100 0 0 9\n 21 -1 0 0 502 501 0 0 -100 100 0 0 9\n<rwgt>\n<wgt id='a'> 1 </wgt>\n</rwgt>\n</event>\n</LesHouchesEvents>\n";
    let block = |ids: &[&str]| {
        let weights: String = ids
            .iter()
            .map(|id| format!("<weight id=\"{id}\"> {id} </weight>\n"))
            .collect();
        format!("<initrwgt>\n<weightgroup name='g'>\n{weights}</weightgroup>\n</initrwgt>\n")
    };
    let twice = block(&["a", "b", "a"]);
    let cases = [
        // (the text, the line of the second declaration, of the first)
        (format!("<LesHouchesEvents version=\"3.0\">\n<header>\n{twice}</header>\n{init}</init>\n{event}"), 7, 5),
        (format!("<LesHouchesEvents version=\"3.0\"><header>\n<!-- c -->\n{twice}</header>\n{init}</init>\n{event}"), 7, 5),
        (format!("<LesHouchesEvents version=\"3.0\">\n{init}<!-- c -->\n{twice}</init>\n{event}"), 10, 8),
    ];
    for (text, line, first) in cases {
        let err = read_bytes(text.as_bytes(), "ids.lhe").unwrap_err();
        assert!(matches!(err, Error::Parse { .. }), "{err}");
        let want = format!("ids.lhe:{line}: the weight id 'a' is declared twice in one <initrwgt> (first at line {first})");
        assert!(err.to_string().starts_with(&want), "{err}\nexpected {want}");
    }
    // the same block in the header and in <init>: read, each id once
    let once = block(&["a", "b"]);
    let text = format!("<LesHouchesEvents version=\"3.0\">\n<header>\n{once}</header>\n{init}{once}</init>\n{event}");
    let (run, events) = read_bytes(text.as_bytes(), "ids.lhe").unwrap();
    assert_eq!(run.weight_names, ["Weight", "a", "b"]);
    assert_eq!(events[0].weights[1], 1.0);
}

/// An `<initrwgt>` id `Weight`, the name XWGTUP gets, is a valid LHE file: XWGTUP is then named
/// `XWGTUP`, or the first of `XWGTUP_2`, `XWGTUP_3`, .. that no id takes, also with blanks
/// written `_` (HepMC3 output); the values stay where they were, and LHE output is unchanged
/// (it does not name XWGTUP). Without a declared `Weight` the name stays `Weight`.
#[test]
fn a_declared_weight_id_named_weight_renames_xwgtup() {
    let file = |ids: &[&str]| {
        let weights: String = ids
            .iter()
            .map(|id| format!("<weight id='{id}'>d</weight>\n"))
            .collect();
        let wgts: String = ids
            .iter()
            .enumerate()
            .map(|(k, id)| format!("<wgt id='{id}'> {} </wgt>\n", k + 2))
            .collect();
        format!("<LesHouchesEvents version=\"3.0\">\n<header>\n<initrwgt>\n{weights}</initrwgt>\n</header>\n<init>\n 2212 2212 6500 6500 0 0 0 0 3 1\n 1 0.1 1 1\n</init>\n<event>\n 2 1 0.5 91 -1 -1\n 21 -1 0 0 501 502 0 0 100 100 0 0 9\n 21 -1 0 0 502 501 0 0 -100 100 0 0 9\n<rwgt>\n{wgts}</rwgt>\n</event>\n</LesHouchesEvents>\n")
    };
    for (ids, xwgtup) in [
        (&["Weight"][..], "XWGTUP"),
        (&["a", "Weight", "XWGTUP"][..], "XWGTUP_2"),
        (&["XWGTUP", "XWGTUP 2", "Weight"][..], "XWGTUP_3"),
        (&["XWGTUP", "a"][..], "Weight"),
    ] {
        let text = file(ids);
        let (run, events) = read_bytes(text.as_bytes(), "w.lhe").unwrap();
        let mut want = vec![xwgtup.to_string()];
        want.extend(ids.iter().map(|s| s.to_string()));
        assert_eq!(run.weight_names, want);
        let values: Vec<f64> = (0..=ids.len())
            .map(|k| if k == 0 { 0.5 } else { k as f64 + 1.0 })
            .collect();
        assert_eq!(events[0].weights, values);
        assert_eq!(
            io::lhe::xwgtup_renamed(&run),
            (xwgtup != "Weight").then_some(xwgtup)
        );
        let back = write_lhe(&run, &events);
        let (run2, events2) = read_bytes(&back, "back.lhe").unwrap();
        assert_eq!(run2.weight_names, run.weight_names);
        assert_eq!(events2[0].weights, events[0].weights);
    }
}

/// An id first met in an event that is XWGTUP's name gets a slot of its own, never XWGTUP's
/// (slot 0 is in no id map, and the guess of the next slot starts at 1): the event keeps both
/// values, and the names are what the HepMC writers then refuse.
#[test]
fn an_undeclared_weight_id_named_weight_does_not_take_xwgtups_slot() {
    let event = |e: usize| {
        format!("<event>\n 2 1 0.{e} 91 -1 -1\n 21 -1 0 0 501 502 0 0 100 100 0 0 9\n 21 -1 0 0 502 501 0 0 -100 100 0 0 9\n<rwgt>\n<wgt id='Weight'> {e} </wgt>\n<wgt id='a'> 7 </wgt>\n</rwgt>\n</event>\n")
    };
    let text = format!("<LesHouchesEvents version=\"3.0\">\n<init>\n 2212 2212 6500 6500 0 0 0 0 3 1\n 1 0.1 1 1\n</init>\n{}{}</LesHouchesEvents>\n", event(1), event(2));
    let (run, events) = read_bytes(text.as_bytes(), "u.lhe").unwrap();
    assert_eq!(run.weight_names, ["Weight", "Weight", "a"]);
    assert_eq!(events[0].weights, [0.1, 1.0, 7.0]);
    assert_eq!(events[1].weights, [0.2, 2.0, 7.0]);
}

#[test]
fn inconsistent_mother_ranges_are_kept_raw() {
    // Particle 5 names 3..4 as mothers while 4 already decayed alone into 6 (seen in NLO files),
    // and particle 7 claims itself as mother.
    let text = tiny(
        "<event>\n 7 1 1 91 -1 -1\n\
 21 -1 0 0 501 502 0 0 100 100 0 0 9\n\
 21 -1 0 0 502 501 0 0 -100 100 0 0 9\n\
 6 2 1 2 501 0 0 0 50 180 173 0 9\n\
 -6 2 1 2 0 501 0 0 -50 180 173 0 9\n\
 5 1 3 4 501 0 0 0 40 50 4.7 0 9\n\
 -5 1 4 0 0 501 0 0 -40 50 4.7 0 9\n\
 21 1 7 7 0 0 1 0 0 1 0 0 9\n\
</event>\n",
    );
    let (run, e) = read_bytes(text.as_bytes(), "nlo.lhe").unwrap();
    let x = e[0].lhe.as_deref().unwrap();
    assert_eq!(
        x.mothers,
        vec![[0, 0], [0, 0], [1, 2], [1, 2], [3, 4], [4, 0], [7, 7]]
    );
    assert!(e[0].check_links().is_ok());
    let out = String::from_utf8(write_lhe(&run, &e)).unwrap();
    assert!(out.contains("\n -5 1 4 0 0 501 "), "{out}");
    assert!(out.contains("\n 21 1 7 7 0 0 "), "{out}");
    let (_, back) = read_bytes(out.as_bytes(), "again").unwrap();
    assert_same_event(&e[0], &back[0], "inconsistent");
}

/// A beam is synthesised only where an incoming parton attaches to it: an event with NUP = 0
/// has no particles, an event with its own beams (ISTUP -9, named by its partons' MOTHUP)
/// gets no more, a decay (IDBMUP `6 0`, one incoming top) begins with the top, and IDBMUP 0
/// gives no beam of pdg 0. (Unattached beams were written detached by HepMC3 and refused by
/// HepMC2.) LHE output gives every event back.
#[test]
fn beams_are_synthesised_only_where_partons_attach() {
    let pp = "<LesHouchesEvents version=\"3.0\">\n<init>\n 2212 2212 6500 6500 0 0 247000 247000 3 1\n 1.0 0.01 1.0 1\n</init>\n";
    let gg = " 21 -1 0 0 501 502 0 0 100 100 0 0 9\n 21 -1 0 0 502 501 0 0 -100 100 0 0 9\n";
    let text = format!(
        "{pp}<event>\n 0 1 1.0 91.0 0.0075 0.118\n</event>\n<event>\n 2 1 1.0 91.0 0.0075 0.118\n{gg}</event>\n\
<event>\n 5 1 1.0 91.0 0.0075 0.118\n 2212 -9 0 0 0 0 0 0 -6500 6500 0.938 0 9\n 2212 -9 0 0 0 0 0 0 6500 6500 0.938 0 9\n\
 21 -1 2 0 501 502 0 0 100 100 0 0 9\n 21 -1 1 0 502 503 0 0 -100 100 0 0 9\n 25 1 3 4 0 0 0 0 0 200 200 0 9\n</event>\n\
</LesHouchesEvents>\n"
    );
    let decay = format!(
        "<LesHouchesEvents version=\"3.0\">\n<init>\n 6 0 173.0 0.0 0 0 0 0 3 1\n 1.4 0.0 1.0 1\n</init>\n\
<event>\n 3 1 1.0 173.0 0.0075 0.118\n 6 -1 0 0 501 0 0 0 0 173 173 0 9\n 5 1 1 1 501 0 0 0 67.8 68.0 4.7 0 9\n\
 24 1 1 1 0 0 0 0 -67.8 105.0 80.4 0 9\n</event>\n<event>\n 2 1 1.0 91.0 0.0075 0.118\n{gg}</event>\n</LesHouchesEvents>\n"
    );
    let p = quirk_merge::event::ParticleId;
    let synthesised = |e: &Event| e.lhe.as_deref().unwrap().synthesized_beams;
    let attached = |e: &Event| {
        e.particles
            .iter()
            .all(|q| q.production_vertex.is_some() || q.end_vertex.is_some())
    };
    let (run, e) = read_bytes(text.as_bytes(), "beams.lhe").unwrap();
    assert!(e[0].particles.is_empty() && e[0].vertices.is_empty());
    assert_eq!((e[0].beams, synthesised(&e[0])), ([None, None], 0));
    assert_eq!(
        (e[1].beams, synthesised(&e[1])),
        ([Some(p(0)), Some(p(1))], 2)
    );
    assert_eq!(e[1].particles.len(), 4);
    // the file's beams, +z first
    assert_eq!(e[2].particles.len(), 5);
    assert_eq!(
        (e[2].beams, synthesised(&e[2])),
        ([Some(p(1)), Some(p(0))], 0)
    );
    assert_eq!(e[2].particles.iter().filter(|q| q.status == 4).count(), 2);
    let v = e[2].particles[2].production_vertex.unwrap();
    assert_eq!(e[2].vertices[v.index()].incoming.as_slice(), &[p(1)]);
    let (run_d, d) = read_bytes(decay.as_bytes(), "decay.lhe").unwrap();
    assert_eq!(d[0].particles.len(), 3);
    assert_eq!((d[0].beams, synthesised(&d[0])), ([None, None], 0));
    let top = &d[0].particles[0];
    assert_eq!((top.pdg_id, top.production_vertex), (6, None));
    assert_eq!(d[0].signal_vertex, top.end_vertex);
    // IDBMUP2 = 0: no second beam; the parton that would go with it has no production vertex
    assert_eq!((d[1].beams, synthesised(&d[1])), ([Some(p(0)), None], 1));
    assert_eq!(d[1].particles.len(), 3);
    assert_eq!(d[1].particles[0].pdg_id, 6);
    assert_eq!(d[1].particles[2].production_vertex, None);
    for (run, events, name) in [(&run, &e, "beams"), (&run_d, &d, "decay")] {
        for ev in events.iter() {
            assert!(ev.check_links().is_ok(), "{name}");
            assert!(ev.particles.iter().all(|q| q.pdg_id != 0), "{name}");
            assert!(name == "decay" || attached(ev), "{name}");
        }
        let out = write_lhe(run, events);
        let (_, back) = read_bytes(&out, name).unwrap();
        for (a, b) in events.iter().zip(&back) {
            assert_same_event(a, b, name);
        }
        let out = String::from_utf8(out).unwrap();
        let source = if name == "beams" { &text } else { &decay };
        let particle_lines = |t: &str| {
            t.lines()
                .filter(|l| l.split_whitespace().count() == 13)
                .map(|l| l.split_whitespace().take(6).collect::<Vec<_>>().join(" "))
                .collect::<Vec<_>>()
        };
        assert_eq!(particle_lines(&out), particle_lines(source), "{out}");
    }
}

/// An `<initrwgt>` inside an XML comment (a declaration disabled) declares no weights, as for
/// pylhe's XML parser; nor does a `<weight>` commented out in a real one. A `<!--` inside CDATA
/// opens no comment.
#[test]
fn initrwgt_in_a_comment_declares_nothing() {
    let text = "<LesHouchesEvents version=\"3.0\">\n<header>\n<MGRunCard><![CDATA[ x <!-- y ]]></MGRunCard>\n\
<!-- old declaration, disabled:\n<initrwgt>\n<weightgroup name=\"old\">\n<weight id=\"old1\"> x </weight>\n\
<weight id=\"old2\"> y </weight>\n</weightgroup>\n</initrwgt>\n-->\n\
<initrwgt>\n<weightgroup name=\"scale\">\n<weight id=\"1001\"> muR=1 </weight>\n\
<!-- <weight id=\"1002\"> muR=2 </weight> -->\n</weightgroup>\n</initrwgt>\n</header>\n\
<init>\n 2212 2212 6500 6500 0 0 247000 247000 3 1\n 1.0 0.01 1.0 1\n</init>\n\
<event>\n 2 1 1.0 91.0 0.0075 0.118\n 21 -1 0 0 501 502 0 0 100 100 0 0 9\n 21 -1 0 0 502 501 0 0 -100 100 0 0 9\n\
<rwgt>\n<wgt id=\"1001\">0.5</wgt>\n</rwgt>\n</event>\n</LesHouchesEvents>\n";
    let (run, e) = read_bytes(text.as_bytes(), "commented.lhe").unwrap();
    assert_eq!(run.weight_names, vec!["Weight", "1001"]);
    assert_eq!(e[0].weights, vec![1.0, 0.5]);
    let lhe = run.lhe.as_deref().unwrap();
    assert_eq!(
        lhe.weight_groups,
        vec![("scale".to_string(), vec!["1001".to_string()])]
    );
    // the header, comments included, is written back verbatim
    let out = String::from_utf8(write_lhe(&run, &e)).unwrap();
    assert!(out.contains("<weight id=\"old2\"> y </weight>\n"), "{out}");
}

#[test]
fn malformed_numbers_name_file_line_and_field() {
    let text = tiny("<event>\n 2 1 1 91 -1 -1\n 21 -1 0 0 501 502 0 0 1x0 100 0 0 9\n 21 -1 0 0 502 501 0 0 -100 100 0 0 9\n</event>\n");
    let mut reader = Reader::new(text.as_bytes(), "bad.lhe").unwrap();
    let err = reader
        .read_event(&mut Event::new())
        .unwrap_err()
        .to_string();
    assert!(
        err.starts_with("bad.lhe:8 (event 1): particle 1: expected PZ (a number), found '1x0'"),
        "{err}"
    );
    let text = "<LesHouchesEvents version=\"3.0\">\n<init>\n 2212 2212 6500 6500 0 0 0 0 3 2\n 1 0.1 1 1\n</init>\n";
    let err = Reader::new(text.as_bytes(), "init.lhe")
        .err()
        .unwrap()
        .to_string();
    assert!(err.contains("1 process lines but NPRUP = 2"), "{err}");
    let err = Reader::new(&b"<LesHouchesEvents>\n<header>\n"[..], "h.lhe")
        .err()
        .unwrap();
    assert!(matches!(err, Error::Truncated { .. }), "{err}");
}

/// An `<event>` tag must begin its line: one after other text (`</event><event>`, after a
/// comment, after `</init>`, in an event's free-format lines) is an error naming its line,
/// never an event lost; comments, `</LesHouchesEvents>` and other text after `</event>` are
/// read as between events. The count of `--chunk` sees every event read and every such tag.
#[test]
fn event_tags_must_begin_their_line() {
    let ev = |n: usize| {
        format!("<event>\n 2 1 1 91 -1 -1\n 21 -1 0 0 501 502 0 0 {n} {n} 0 0 9\n 21 -1 0 0 502 501 0 0 -{n} {n} 0 0 9\n</event>\n")
    };
    let dir = tempfile::tempdir().unwrap();
    let count = |text: &str| {
        let path = dir.path().join("count.lhe");
        std::fs::write(&path, text).unwrap();
        quirk_merge::io::input::count_events(path.to_str().unwrap())
    };
    let (e1, e2, e3) = (ev(100), ev(200), ev(300));
    // the line of the tag (events from line 6), after which text
    for (body, line, after) in [
        (
            format!("{e1}{e2}").replace("</event>\n<event>", "</event><event>"),
            10,
            "</event>",
        ),
        (
            format!("{e1}{e2}").replace("</event>\n<event>", "</event>  <!-- c --> <event>"),
            10,
            "</event>  <!-- c -->",
        ),
        (
            format!("{e1}<!-- c --><event>{}", &e2[7..]),
            11,
            "<!-- c -->",
        ),
        (
            format!("{e1}<!--\n<event>\n--><event>{}", &e2[7..]),
            13,
            "-->",
        ),
        (format!("{e1}{e2}text <event>{}", &e3[7..]), 16, "text"),
        (
            format!(
                "{e1}{}",
                e2.replace("</event>", "<scales a='1'/><EVENT>\n</event>")
            ),
            15,
            "<scales a='1'/>",
        ),
        (
            format!("<event> <!-- c --> <event>{}", &e1[7..]),
            6,
            "<!-- c -->",
        ),
        (
            format!(
                "{}{e2}",
                e1.replace(" 21 -1 0 0 502", "<!-- c --><event>\n 21 -1 0 0 502")
            ),
            9,
            "<!-- c -->",
        ),
    ] {
        let text = tiny(&body);
        let err = read_bytes(text.as_bytes(), "tag.lhe").err().unwrap();
        assert!(matches!(err, Error::Parse { .. }), "{err}");
        let message = err.to_string();
        assert!(
            message.starts_with(&format!("tag.lhe:{line} (event ")) && message.ends_with(&format!(
                "an <event> tag must begin its line (put it on a line of its own); found after '{after}'"
            )),
            "{body}\n{message}"
        );
        // the events read before the error, and the line of the error
        let mut reader = Reader::new(text.as_bytes(), "tag.lhe").unwrap();
        let mut read = 0;
        while reader.read_event(&mut Event::new()).is_ok_and(|more| more) {
            read += 1;
        }
        assert!(count(&text).unwrap() > read, "{body}");
    }
    // after </init>, also refused by the count
    let text = tiny(&e1).replace("</init>\n<event>", "</init><event>");
    let err = Reader::new(text.as_bytes(), "tag.lhe")
        .err()
        .unwrap()
        .to_string();
    assert!(
        err.starts_with("tag.lhe:5: an <event> tag must begin its line"),
        "{err}"
    );
    assert!(count(&text).is_err());

    // What is read: comments (one-line, or opened after </event> and spanning lines, holding
    // event tags), text, the end tag after </event>.
    for (body, events) in [
        (
            format!("{e1}{e2}").replace("</event>\n<event>", "</event> <!-- <event> -->\n<event>"),
            2,
        ),
        (
            format!("{e1}{e2}").replace(
                "</event>\n<event>",
                "</event> x <!--\n<event>\n-->\n<event>",
            ),
            2,
        ),
        (
            format!(
                "{e1}{}",
                e2.replace("</event>", "<!-- <event> --> x\n</event>")
            ),
            2,
        ),
        (
            format!("{e1}{e2}").replace("</event>\n<event>", "</event>\n <!-- c\n --> x\n<event>"),
            2,
        ),
    ] {
        let text = tiny(&body);
        let (_, e) =
            read_bytes(text.as_bytes(), "ok.lhe").unwrap_or_else(|err| panic!("{body}: {err}"));
        assert_eq!(e.len(), events, "{body}");
        assert!(count(&text).unwrap() >= events as u64);
    }
    let text = format!(
        "{TINY_HEAD}{e1}{}",
        e2.replace("</event>\n", "</event></LesHouchesEvents> after\n<event>\n")
    );
    let (run, e) = read_bytes(text.as_bytes(), "end.lhe").unwrap();
    assert_eq!(e.len(), 2);
    assert_eq!(run.lhe.as_deref().unwrap().epilogue, " after\n<event>\n");
    let text = format!("{TINY_HEAD}{e1}{e2}</LesHouchesEvents>\n");
    assert_eq!(count(&text).unwrap(), 2);
}

#[test]
fn particle_and_process_lines_beyond_nup_and_nprup_are_errors() {
    let p = [
        " 21 -1 0 0 501 502 0 0 100 100 0 0 9\n",
        " 21 -1 0 0 502 503 0 0 -100 100 0 0 9\n",
        " 21 1 1 2 501 504 50 0 0 50 0 0 9\n",
        " 21 1 1 2 504 503 -50 0 0 50 0 0 9\n",
    ]
    .concat();
    // NUP = 3 and 0 with 4 particle lines; the 4th glued to </event>; a surplus line of 11
    // fields (VTIMUP and SPINUP may be left out).
    let glued = p.trim_end().to_string();
    let short = format!(
        "{} 21 1 1 2 0 0 1 2 3 4 0\n",
        &p[..p.rfind(" 21 1").unwrap()]
    );
    for (nup, particles) in [(3, &p), (0, &p), (3, &glued), (3, &short)] {
        let text = tiny(&format!(
            "<event>\n {nup} 1 1 91 -1 -1\n{particles}</event>\n"
        ));
        let mut reader = Reader::new(text.as_bytes(), "nup.lhe").unwrap();
        let err = reader.read_event(&mut Event::new()).unwrap_err();
        assert!(matches!(err, Error::Parse { .. }), "{err}");
        assert_eq!(
            err.to_string(),
            format!(
                "nup.lhe:{} (event 1): event 1 (from line 6) has more particle lines than NUP = {nup}",
                8 + nup
            )
        );
    }
    // Blank lines before the surplus particle line.
    let text = tiny(&format!(
        "<event>\n 3 1 1 91 -1 -1\n{}\n  \n{}</event>\n",
        &p[..p.rfind(" 21 1").unwrap()],
        &p[p.rfind(" 21 1").unwrap()..]
    ));
    let err = Reader::new(text.as_bytes(), "nup.lhe")
        .unwrap()
        .read_event(&mut Event::new())
        .unwrap_err();
    assert!(
        err.to_string().starts_with(
            "nup.lhe:13 (event 1): event 1 (from line 6) has more particle lines than NUP = 3"
        ),
        "{err}"
    );
    // What may follow the particles is not mistaken for one more: comments, tags, free text,
    // numbers that are no particle line, and particle-like lines after those.
    for after in [
        "#aMCatNLO 1 2 3 4 5 6 7 8 9 10 11 12 13\n",
        "<mgrwt>\n</mgrwt>\n 21 1 1 2 0 0 1 2 3 4 0 0 9\n",
        "some information 1 2 3\n",
        " 1 2 3 4 5 6 7 8 9 10 11 12 13 14\n",
        " 1 2 3 4 5 6.5 7 8 9 10 11 12 13\n",
    ] {
        let text = tiny(&format!("<event>\n 4 1 1 91 -1 -1\n{p}{after}</event>\n"));
        let (_, events) = read_bytes(text.as_bytes(), "free.lhe").unwrap();
        assert_eq!(events[0].particles.len(), 6, "{after}");
        let x = events[0].lhe.as_deref().unwrap();
        assert_eq!(
            x.trailer.concat().len() + x.trailer.len(),
            after.len(),
            "{after}"
        );
    }

    // <init>: a process line right after the NPRUP ones.
    for (nprup, lines, at) in [(0, 1, 4), (1, 2, 5), (2, 3, 6)] {
        let procs = " 1.5 0.1 1 1\n".repeat(lines);
        let text = format!(
            "<LesHouchesEvents version=\"3.0\">\n<init>\n 2212 2212 6500 6500 0 0 0 0 3 {nprup}\n{procs}</init>\n</LesHouchesEvents>\n"
        );
        let err = Reader::new(text.as_bytes(), "init.lhe").err().unwrap();
        assert!(matches!(err, Error::Parse { .. }), "{err}");
        assert_eq!(
            err.to_string(),
            format!("init.lhe:{at}: the <init> block has more process lines than NPRUP = {nprup}")
        );
    }
    // ... also on the closing line; text and tags after them are init text.
    let text = "<LesHouchesEvents>\n<init>\n 2212 2212 6500 6500 0 0 0 0 3 0\n\n 1.5 0.1 1 1 </init>\n</LesHouchesEvents>\n";
    let err = Reader::new(text.as_bytes(), "init.lhe").err().unwrap();
    assert!(
        err.to_string()
            .contains("init.lhe:5: the <init> block has more process lines than NPRUP = 0"),
        "{err}"
    );
    let text = "<LesHouchesEvents>\n<init>\n 2212 2212 6500 6500 0 0 0 0 3 1\n 1.5 0.1 1 1\nJust some random garbage...\n 1.5 0.1 1 2\n</init>\n</LesHouchesEvents>\n";
    let reader = Reader::new(text.as_bytes(), "init.lhe").unwrap();
    assert_eq!(reader.run_info().processes.len(), 1);
}

#[test]
fn integer_fields_written_as_underflowing_floats_are_refused() {
    // IDUP ISTUP MOTHUP1 MOTHUP2 ICOLUP1 ICOLUP2 of the second particle: `1e-400` is 0.0 as a
    // value, but not an integer (as `1e-300` is not).
    let names = ["IDUP", "ISTUP", "MOTHUP1", "MOTHUP2", "ICOLUP1", "ICOLUP2"];
    for (k, name) in names.iter().enumerate() {
        let mut fields = ["21", "-1", "0", "0", "502", "501"];
        fields[k] = "1e-400";
        let text = tiny(&format!(
            "<event>\n 2 1 1 91 -1 -1\n 21 -1 0 0 501 502 0 0 100 100 0 0 9\n {} 0 0 -100 100 0 0 9\n</event>\n",
            fields.join(" ")
        ));
        let mut reader = Reader::new(text.as_bytes(), "int.lhe").unwrap();
        let err = reader.read_event(&mut Event::new()).unwrap_err();
        assert!(matches!(err, Error::Parse { .. }), "{name}: {err}");
        assert_eq!(
            err.to_string(),
            format!(
                "int.lhe:9 (event 1): particle 2: expected {name} (an integer), found '1e-400'"
            )
        );
    }
}

/// Reading speed on ~50 MB of events held in memory: MadGraph pp -> jj (145 weights per event)
/// and MadGraph Z + jets (particle lines, no weights).
/// `cargo test --release --test lhe reading_speed -- --ignored --nocapture`
#[test]
#[ignore]
fn reading_speed() {
    let Some(dir) = common::corpus_dir() else {
        return;
    };
    for file in [PP_JJ, "lhe-real/pylhe-testfile-madgraph-2.2.1-Z-mlm.lhe.gz"] {
        let text = text_of(&dir.join(file));
        let first = memchr::memmem::find(&text, b"<event>").unwrap();
        let last = memchr::memmem::rfind(&text, b"</LesHouchesEvents>").unwrap();
        let (head, body) = (&text[..first], &text[first..last]);
        let mut big = head.to_vec();
        while big.len() < 50 << 20 {
            big.extend_from_slice(body);
        }
        big.extend_from_slice(b"</LesHouchesEvents>\n");
        let (mut best_wall, mut best_cpu) = (f64::INFINITY, f64::INFINITY);
        let mut n = 0;
        for _ in 0..5 {
            let (start, cpu_start) = (std::time::Instant::now(), thread_cpu_seconds());
            let mut reader = Reader::new(&big[..], "big").unwrap();
            let mut event = Event::new();
            n = 0;
            while reader.read_event(&mut event).unwrap() {
                n += 1;
            }
            best_wall = best_wall.min(start.elapsed().as_secs_f64());
            if let (Some(a), Some(b)) = (cpu_start, thread_cpu_seconds()) {
                best_cpu = best_cpu.min(b - a);
            }
        }
        let mb = big.len() as f64 / 1e6;
        println!(
            "{file}: {n} events, {mb:.1} MB: {:.0} MB/s wall clock, {:.0} MB/s of CPU time",
            mb / best_wall,
            mb / best_cpu
        );
    }
}

#[test]
fn blocks_sharing_lines_and_spanning_lines() {
    let particles = " 2 1 2 91 -1 -1\n 21 -1 0 0 501 502 0 0 100 100 0 0 9\n 21 -1 0 0 502 501 0 0 -100 100 0 0 9\n";
    let text = tiny(&format!(
        "<event>\n{particles}#comment\n<rwgt>\n<wgt id='a'>1</wgt></rwgt><weights>\n 4\n 5D+00 </weights></event>\n\
<event>\n{particles}<weights>6</weights>\n<mgrwt> x </mgrwt></event>\n"
    ));
    let (run, e) = read_bytes(text.as_bytes(), "blocks.lhe").unwrap();
    assert_eq!(
        run.weight_names,
        vec!["Weight", "a", "weights_1", "weights_2"]
    );
    assert_eq!(e[0].weights, vec![2.0, 1.0, 4.0, 5.0]);
    let x = e[0].lhe.as_deref().unwrap();
    assert_eq!(x.trailer, vec!["#comment"]);
    assert_eq!(
        (x.weight_layout.rwgt_at, x.weight_layout.weights_at),
        (1, 1)
    );
    assert!(!x.weight_layout.weights_before_rwgt);
    let x = e[1].lhe.as_deref().unwrap();
    assert_eq!(x.trailer, vec!["<mgrwt> x </mgrwt>"]);
    assert!(x.weight_layout.weights_before_rwgt);
    assert!(same_all(&e[1].weights, &[2.0, f64::NAN, 6.0, f64::NAN]));
    let (_, back) = read_bytes(&write_lhe(&run, &e), "again").unwrap();
    for (a, b) in e.iter().zip(&back) {
        assert_same_event(a, b, "blocks");
    }
}

/// CPU time of this thread (Linux), so that the speed check means something on a loaded machine.
fn thread_cpu_seconds() -> Option<f64> {
    let text = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    let ns: f64 = text.split_whitespace().next()?.parse().ok()?;
    Some(ns * 1e-9)
}

/// Text kept as text (the preamble, the root and init tags' attributes, the header, text
/// before `<init>` on its line, the init block's text, an event tag's attributes, comments and
/// tags among and after the particles, a `<wgt>` id met first in an event, the epilogue) that
/// is not UTF-8 (Latin-1) is bad input, refused at its line with the byte and its column: the
/// event model holds text as UTF-8, and the reader replaced such bytes by U+FFFD, so that LHE
/// output differed from its input without a word (pylhe refuses such files too). UTF-8 text in
/// the same places is kept.
#[test]
fn text_that_is_not_utf8_is_refused_at_its_line() {
    let head = "§<LesHouchesEvents version=\"3.0\" note='§'>\n<header>\n# Author: Fran§ois\n</header>§<init note='§'>\n 2212 2212 6500 6500 0 0 0 0 3 1\n 1 0.1 1 1\n# init §\n</init>\n";
    let event = "<event note='§'>\n# leading §\n 2 1 2 91 -1 -1\n 21 -1 0 0 501 502 0 0 100 100 0 0 9\n# between §\n 21 -1 0 0 502 501 0 0 -100 100 0 0 9\n#aMCatNLO §\n<scales pt_clust_1='1' §='2'>\n<rwgt>\n<wgt id='§'> 1 </wgt>\n</rwgt>\n</event>\n";
    let templates = [
        format!("{head}{event}</LesHouchesEvents> §\n§\n"),
        // the epilogue begun on the </event> line
        format!("{head}{}</LesHouchesEvents> §\n", event.trim_end()),
    ];
    for template in &templates {
        let cases = common::latin1_at_each_mark(template);
        assert_eq!(cases.len(), template.matches('§').count());
        for (text, line, column) in cases {
            let err = read_bytes(&text, "latin1.lhe").unwrap_err();
            assert!(matches!(err, Error::Parse { .. }), "{err}");
            assert_eq!(err.exit_code(), 2);
            let msg = err.to_string();
            assert!(msg.starts_with(&format!("latin1.lhe:{line}")), "{msg}");
            let want = format!("the line is not UTF-8 (byte 0xE9 at column {column})");
            assert!(msg.contains(&want), "{msg}\nexpected {want}");
        }
        // UTF-8 in the same places: read, and written back
        let text = template.replace('§', "é");
        let (run, events) = read_bytes(text.as_bytes(), "utf8.lhe").unwrap();
        let out = String::from_utf8(write_lhe(&run, &events)).unwrap();
        assert_eq!(out.matches('é').count(), text.matches('é').count(), "{out}");
    }
}
