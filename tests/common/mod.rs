//! Helpers shared by the integration tests: the corpus location and exact
//! (bit-for-bit) comparison of events.
#![allow(dead_code)]

use quirk_merge::Event;
use std::path::PathBuf;

/// The shared test corpus: `$QUIRK_CORPUS`, else `<crate>/../shared/corpus`,
/// else `/work/shared/corpus`; `None` (with a notice) when none exists.
pub fn corpus_dir() -> Option<PathBuf> {
    let candidates = [
        std::env::var_os("QUIRK_CORPUS").map(PathBuf::from),
        Some(PathBuf::from(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../shared/corpus"
        ))),
        Some(PathBuf::from("/work/shared/corpus")),
    ];
    let found = candidates
        .into_iter()
        .flatten()
        .find(|p| p.join("MANIFEST.md").is_file());
    if found.is_none() {
        eprintln!("corpus not found, skipping");
    }
    found
}

fn f(a: f64, b: f64, what: &str) -> Result<(), String> {
    if a.to_bits() == b.to_bits() {
        Ok(())
    } else {
        Err(format!("{what}: {a:?} != {b:?}"))
    }
}

fn fs(a: &[f64], b: &[f64], what: &str) -> Result<(), String> {
    if a.len() != b.len() {
        return Err(format!("{what}: {} values != {}", a.len(), b.len()));
    }
    for (k, (x, y)) in a.iter().zip(b).enumerate() {
        f(*x, *y, &format!("{what}[{k}]"))?;
    }
    Ok(())
}

fn of(a: Option<f64>, b: Option<f64>, what: &str) -> Result<(), String> {
    match (a, b) {
        (None, None) => Ok(()),
        (Some(x), Some(y)) => f(x, y, what),
        _ => Err(format!("{what}: {a:?} != {b:?}")),
    }
}

fn eq<T: PartialEq + std::fmt::Debug>(a: &T, b: &T, what: &str) -> Result<(), String> {
    if a == b {
        Ok(())
    } else {
        Err(format!("{what}: {a:?} != {b:?}"))
    }
}

/// Compare two events field by field, floats by their bits; the first difference as text.
pub fn same_event(a: &Event, b: &Event) -> Result<(), String> {
    eq(&a.number, &b.number, "number")?;
    eq(&a.particles.len(), &b.particles.len(), "particle count")?;
    eq(&a.vertices.len(), &b.vertices.len(), "vertex count")?;
    for (i, (p, q)) in a.particles.iter().zip(&b.particles).enumerate() {
        let w = |s: &str| format!("particle {i} {s}");
        eq(&p.pdg_id, &q.pdg_id, &w("pdg"))?;
        eq(&p.status, &q.status, &w("status"))?;
        f(p.momentum.px, q.momentum.px, &w("px"))?;
        f(p.momentum.py, q.momentum.py, &w("py"))?;
        f(p.momentum.pz, q.momentum.pz, &w("pz"))?;
        f(p.momentum.e, q.momentum.e, &w("e"))?;
        f(p.mass, q.mass, &w("mass"))?;
        eq(&p.flows, &q.flows, &w("flows"))?;
        f(p.theta, q.theta, &w("theta"))?;
        f(p.phi, q.phi, &w("phi"))?;
        eq(
            &p.production_vertex,
            &q.production_vertex,
            &w("production vertex"),
        )?;
        eq(&p.end_vertex, &q.end_vertex, &w("end vertex"))?;
        eq(&p.barcode, &q.barcode, &w("barcode"))?;
        f(p.lifetime, q.lifetime, &w("lifetime"))?;
        f(p.spin, q.spin, &w("spin"))?;
    }
    for (i, (v, u)) in a.vertices.iter().zip(&b.vertices).enumerate() {
        let w = |s: &str| format!("vertex {i} {s}");
        eq(&v.status, &u.status, &w("status"))?;
        f(v.position.px, u.position.px, &w("x"))?;
        f(v.position.py, u.position.py, &w("y"))?;
        f(v.position.pz, u.position.pz, &w("z"))?;
        f(v.position.e, u.position.e, &w("t"))?;
        eq(&v.incoming, &u.incoming, &w("incoming"))?;
        eq(&v.outgoing, &u.outgoing, &w("outgoing"))?;
        fs(&v.weights, &u.weights, &w("weights"))?;
        eq(&v.barcode, &u.barcode, &w("barcode"))?;
    }
    fs(&a.weights, &b.weights, "weights")?;
    eq(&a.momentum_unit, &b.momentum_unit, "momentum unit")?;
    eq(&a.length_unit, &b.length_unit, "length unit")?;
    of(a.scale, b.scale, "scale")?;
    of(a.alpha_qcd, b.alpha_qcd, "alpha_qcd")?;
    of(a.alpha_qed, b.alpha_qed, "alpha_qed")?;
    eq(&a.process_id, &b.process_id, "process id")?;
    eq(&a.mpi, &b.mpi, "mpi")?;
    eq(&a.signal_vertex, &b.signal_vertex, "signal vertex")?;
    eq(&a.beams, &b.beams, "beams")?;
    eq(&a.random_states, &b.random_states, "random states")?;
    match (&a.pdf, &b.pdf) {
        (None, None) => {}
        (Some(p), Some(q)) => {
            eq(&p.parton_id, &q.parton_id, "pdf parton ids")?;
            fs(&p.x, &q.x, "pdf x")?;
            f(p.scale, q.scale, "pdf scale")?;
            fs(&p.xf, &q.xf, "pdf xf")?;
            eq(&p.pdf_id, &q.pdf_id, "pdf set ids")?;
        }
        _ => return Err(format!("pdf: {:?} != {:?}", a.pdf, b.pdf)),
    }
    match (&a.cross_section, &b.cross_section) {
        (None, None) => {}
        (Some(x), Some(y)) => {
            fs(&x.value, &y.value, "cross section")?;
            fs(&x.error, &y.error, "cross-section error")?;
            eq(&x.accepted_events, &y.accepted_events, "accepted events")?;
            eq(&x.attempted_events, &y.attempted_events, "attempted events")?;
        }
        _ => {
            return Err(format!(
                "cross section: {:?} != {:?}",
                a.cross_section, b.cross_section
            ))
        }
    }
    eq(&a.heavy_ion, &b.heavy_ion, "heavy ion")?;
    match (&a.position, &b.position) {
        (None, None) => {}
        (Some(p), Some(q)) => fs(
            &[p.px, p.py, p.pz, p.e],
            &[q.px, q.py, q.pz, q.e],
            "position",
        )?,
        _ => return Err(format!("position: {:?} != {:?}", a.position, b.position)),
    }
    eq(&a.attributes, &b.attributes, "attributes")?;
    eq(&a.lhe, &b.lhe, "lhe extras")?;
    Ok(())
}

/// A corpus file by its path below the corpus directory.
pub fn corpus_file(rel: &str) -> Option<PathBuf> {
    corpus_dir().map(|d| d.join(rel))
}

/// The fixtures directory of the repository.
pub fn fixtures_dir() -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures"))
}

/// The 1-based line and column (in bytes) of byte `at` of `text`.
pub fn line_and_column(text: &[u8], at: usize) -> (usize, usize) {
    let before = &text[..at];
    let line = before.iter().filter(|&&b| b == b'\n').count() + 1;
    let column = at
        - before
            .iter()
            .rposition(|&b| b == b'\n')
            .map_or(0, |n| n + 1)
        + 1;
    (line, column)
}

/// One text per `§` of `template`: that `§` is the Latin-1 byte 0xE9 (`é`, not UTF-8), the
/// others `x`; with the 1-based line and column (in bytes) of the 0xE9.
pub fn latin1_at_each_mark(template: &str) -> Vec<(Vec<u8>, u64, usize)> {
    let marks = template.matches('§').count();
    (0..marks)
        .map(|k| {
            let mut text = Vec::new();
            let mut at = 0;
            for (i, piece) in template.split('§').enumerate() {
                if i > 0 {
                    if i - 1 == k {
                        at = text.len();
                        text.push(0xE9);
                    } else {
                        text.push(b'x');
                    }
                }
                text.extend_from_slice(piece.as_bytes());
            }
            let (line, column) = line_and_column(&text, at);
            (text, line as u64, column)
        })
        .collect()
}
