//! Tests of the observables, the anti-kt clustering, the selection arithmetic,
//! the model numbers, and `quirk-observe` end to end.

mod common;

use quirk_merge::event::{Event, MomentumUnit, Particle};
use quirk_merge::observe::antikt::{rapidity_phi, AntiKt};
use quirk_merge::observe::csv::{ObservablesReader, ObservablesWriter};
use quirk_merge::observe::model::{
    alpha_dark, alpha_s, br_jj, glueballs_open, pion_multiplicity, ModelPoint,
};
use quirk_merge::observe::observables::{
    mean_abs_dtheta, mean_delta_r2, transverse_sphericity, transverse_sphericity_quadratic,
};
use quirk_merge::observe::particle_table::ParticleTableReader;
use quirk_merge::observe::selection::{
    ntracks_threshold, significance, window_68, yield_column, ColumnInputs, Preselection,
    SignalSample, TrackCounts, Window,
};
use quirk_merge::observe::{EventInputs, Observables, ObserveOptions, Observer, Track};
use quirk_merge::FourVector;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::f64::consts::PI;
use std::io::Write;
use std::path::Path;
use std::process::{Command, Stdio};

fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * a.abs().max(b.abs()).max(1e-300)
}

// ---------------------------------------------------------------- observables

#[test]
fn sphericity_of_isotropic_and_pencil_events() {
    let iso: Vec<Track> = (0..12)
        .map(|k| Track::new(2.0, 0.1 * k as f64, k as f64 * PI / 6.0))
        .collect();
    assert!(
        close(transverse_sphericity(&iso), 1.0, 1e-12),
        "{}",
        transverse_sphericity(&iso)
    );
    let three: Vec<Track> = (0..3)
        .map(|k| Track::new(5.0, 0.0, 0.4 + k as f64 * 2.0 * PI / 3.0))
        .collect();
    assert!(close(transverse_sphericity(&three), 1.0, 1e-12));
    let back_to_back = [
        Track::new(100.0, 0.5, 1.0),
        Track::new(100.0, -0.5, 1.0 - PI),
    ];
    assert!(transverse_sphericity(&back_to_back) < 1e-15);
    assert!(transverse_sphericity(&[Track::new(3.0, 0.0, 0.7)]) < 1e-15);
    // pT 3 along x and 1 along y: linearised S = diag(3, 1)/4 -> 2 * 0.25 / 1;
    // quadratic S = diag(9, 1) -> 2 * 1 / 10
    let mixed = [Track::new(3.0, 0.0, 0.0), Track::new(1.0, 0.0, PI / 2.0)];
    assert!(close(transverse_sphericity(&mixed), 0.5, 1e-12));
    assert!(close(transverse_sphericity_quadratic(&mixed), 0.2, 1e-12));
    assert!(close(transverse_sphericity_quadratic(&iso), 1.0, 1e-12));
    assert!(transverse_sphericity_quadratic(&back_to_back) < 1e-15);
    assert!(transverse_sphericity(&[]).is_nan());
}

#[test]
fn mean_delta_r2_of_three_tracks_by_hand() {
    // pairs: (1, 0.2) -> 1.04; (0.5, 2.9) -> 8.66; (0.5, 3.1) -> 9.86
    let t = [
        Track::new(1.0, 0.0, 0.1),
        Track::new(1.0, 1.0, -0.1),
        Track::new(1.0, 0.5, 3.0),
    ];
    assert!(close(
        mean_delta_r2(&t, &mut Vec::new()),
        (1.04 + 8.66 + 9.86) / 3.0,
        1e-13
    ));
    // across the seam: 3.0 and -3.0 are 2 pi - 6 apart
    let w = [
        Track::new(1.0, 0.0, 3.0),
        Track::new(1.0, 0.0, -3.0),
        Track::new(1.0, 0.0, 0.0),
    ];
    let seam = 2.0 * PI - 6.0;
    assert!(close(
        mean_delta_r2(&w, &mut Vec::new()),
        (seam * seam + 9.0 + 9.0) / 3.0,
        1e-13
    ));
    // azimuths given in [0, 2 pi) give the same
    let shifted = [
        Track::new(1.0, 0.0, 3.0),
        Track::new(1.0, 0.0, 2.0 * PI - 3.0),
        Track::new(1.0, 0.0, 0.0),
    ];
    assert!(close(
        mean_delta_r2(&shifted, &mut Vec::new()),
        (seam * seam + 18.0) / 3.0,
        1e-13
    ));
    assert!(mean_delta_r2(&t[..1], &mut Vec::new()).is_nan());
}

#[test]
fn mean_delta_r2_equals_the_pair_loop() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let mut scratch = Vec::new();
    for n in [2, 3, 10, 257, 1500] {
        let t: Vec<Track> = (0..n)
            .map(|_| Track::new(1.0, rng.random_range(-2.5..2.5), rng.random_range(-PI..PI)))
            .collect();
        let mut sum = 0.0;
        for i in 0..n {
            for j in i + 1..n {
                sum += quirk_merge::kinematics::delta_r2(t[i].eta, t[i].phi, t[j].eta, t[j].phi);
            }
        }
        let pairs = (n * (n - 1) / 2) as f64;
        let fast = mean_delta_r2(&t, &mut scratch);
        assert!(
            close(fast, sum / pairs, 1e-11),
            "n = {n}: {fast} vs {}",
            sum / pairs
        );
    }
}

#[test]
fn centrality_of_tracks() {
    // eta = -ln tan(theta/2): theta = pi/4 at eta = ln(1 + sqrt 2)
    let eta45 = (1.0 + 2f64.sqrt()).ln();
    let t = [
        Track::new(1.0, 0.0, 0.0),
        Track::new(1.0, eta45, 0.0),
        Track::new(1.0, -eta45, 2.0),
    ];
    assert!(close(
        mean_abs_dtheta(&t),
        (PI / 4.0 + PI / 4.0) / 3.0,
        1e-14
    ));
    assert!(mean_abs_dtheta(&[]).is_nan());
}

fn pion(px: f64, py: f64, pz: f64, id: i32) -> Particle {
    let m = if id == 111 { 0.1349768 } else { 0.13957039 };
    Particle::new(id, 1, FourVector::from_p3_mass(px, py, pz, m), m)
}

#[test]
fn truth_inputs_follow_the_rules() {
    let mut e = Event::new();
    e.add_particle(pion(1.0, 0.0, 0.5, 211)); // track
    e.add_particle(pion(0.3, 0.0, 0.0, -211)); // charged, below 0.5 GeV: clustered, not a track
    e.add_particle(pion(1.0, 0.0, 30.0, 211)); // |eta| > 2.5: clustered, not a track
    e.add_particle(pion(0.0, 2.0, 0.0, 111)); // neutral: clustered only
    e.add_particle(Particle::new(
        14,
        1,
        FourVector::new(5.0, 0.0, 0.0, 5.0),
        0.0,
    )); // neutrino
    e.add_particle(Particle::new(
        4900021,
        1,
        FourVector::new(0.0, 5.0, 0.0, 5.0),
        0.0,
    )); // dark gluon
    e.add_particle(Particle::new(
        5000022,
        1,
        FourVector::new(0.0, -5.0, 0.0, 5.0),
        0.0,
    )); // invisible record
    let mut decayed = pion(0.0, 0.0, 3.0, 211);
    decayed.status = 2;
    e.add_particle(decayed);
    let mut inputs = EventInputs::new();
    let options = ObserveOptions::default();
    inputs.fill_truth(&e, &options).unwrap();
    assert_eq!(inputs.particles.len(), 4);
    assert_eq!(inputs.tracks.len(), 1);
    assert!(close(inputs.tracks[0].pt, 1.0, 1e-15));

    // MeV events are converted
    e.momentum_unit = MomentumUnit::MeV;
    for p in &mut e.particles {
        p.momentum = p.momentum * 1000.0;
    }
    inputs.fill_truth(&e, &options).unwrap();
    assert_eq!(inputs.tracks.len(), 1);
    assert!(close(inputs.particles[3].py, 2.0, 1e-15));

    e.particles[0].momentum.px = f64::NAN;
    let err = inputs.fill_truth(&e, &options).unwrap_err();
    assert!(err.contains("particle 1"), "{err}");
}

#[test]
fn dijet_observables_of_a_hand_built_event() {
    let mut inputs = EventInputs::new();
    let options = ObserveOptions::default();
    // two back-to-back 500 GeV jets at y = +-0.5, plus one soft track
    let j1 = FourVector::from_p3_mass(500.0, 0.0, 500.0 * 0.5f64.sinh(), 0.0);
    let j2 = FourVector::from_p3_mass(-500.0, 0.0, -500.0 * 0.5f64.sinh(), 0.0);
    inputs.push_particle(j1, true, 0, &options);
    inputs.push_particle(j2, true, 0, &options);
    inputs.push_particle(
        FourVector::from_p3_mass(0.0, 1.0, 0.0, 0.13957039),
        true,
        3,
        &options,
    );
    let mut observer = Observer::new(options);
    let mut o = Observables::default();
    observer.compute(&inputs, &mut o);
    assert_eq!(o.n_jets, 2);
    assert!(close(o.jet1.pt, 500.0, 1e-12));
    assert!(close(o.y_star.abs(), 0.5, 1e-12));
    // massless back to back: m = 2 pT cosh(y)
    assert!(close(o.m_jj, 1000.0 * 0.5f64.cosh(), 1e-12));
    assert_eq!(o.n_tracks, Some(1));
    assert!(o.mean_dr2.is_nan());
    assert!(o.sphericity_t < 1e-15);
}

// ---------------------------------------------------------------- anti-kt

/// The textbook O(N^3) anti-kt: at every step the smallest of all d_iB and d_ij.
fn naive_antikt(ps: &[FourVector], r: f64) -> Vec<(FourVector, Vec<u32>)> {
    struct Pj {
        p: FourVector,
        y: f64,
        phi: f64,
        w: f64,
        members: Vec<u32>,
    }
    let make = |p: FourVector, members: Vec<u32>| {
        let (y, phi) = rapidity_phi(&p);
        let kt2 = p.px * p.px + p.py * p.py;
        let w = if kt2 > 1e-300 { 1.0 / kt2 } else { 1e300 };
        Pj {
            p,
            y,
            phi,
            w,
            members,
        }
    };
    let mut active: Vec<Pj> = ps
        .iter()
        .enumerate()
        .map(|(i, p)| make(*p, vec![i as u32]))
        .collect();
    let mut jets = Vec::new();
    let r2 = r * r;
    while !active.is_empty() {
        let mut best = f64::INFINITY;
        let mut pick = (0, usize::MAX);
        for i in 0..active.len() {
            let d = active[i].w * r2;
            if d < best {
                best = d;
                pick = (i, usize::MAX);
            }
            for j in i + 1..active.len() {
                let dy = active[i].y - active[j].y;
                let mut dphi = (active[i].phi - active[j].phi).abs();
                if dphi > PI {
                    dphi = 2.0 * PI - dphi;
                }
                let d = active[i].w.min(active[j].w) * (dy * dy + dphi * dphi);
                if d < best {
                    best = d;
                    pick = (i, j);
                }
            }
        }
        let (i, j) = pick;
        if j == usize::MAX {
            let jet = active.swap_remove(i);
            jets.push((jet.p, jet.members));
        } else {
            let b = active.swap_remove(j);
            let a = active.swap_remove(i);
            let mut members = a.members;
            members.extend(b.members);
            active.push(make(a.p + b.p, members));
        }
    }
    jets
}

fn random_event(rng: &mut ChaCha8Rng, n_soft: usize) -> Vec<FourVector> {
    let mut ps = Vec::new();
    let from = |pt: f64, y: f64, phi: f64, m: f64| {
        let mt = (pt * pt + m * m).sqrt();
        FourVector::new(pt * phi.cos(), pt * phi.sin(), mt * y.sinh(), mt * y.cosh())
    };
    for _ in 0..rng.random_range(2..5) {
        let (y0, phi0, pt) = (
            rng.random_range(-2.5..2.5),
            rng.random_range(0.0..2.0 * PI),
            rng.random_range(100.0..1000.0),
        );
        let width = rng.random_range(0.05..0.5);
        for _ in 0..rng.random_range(10..60) {
            let f: f64 = rng.random_range(0.0..1.0);
            ps.push(from(
                pt * f * f * 0.1,
                y0 + width * rng.random_range(-1.0..1.0),
                phi0 + width * rng.random_range(-1.0..1.0),
                0.14,
            ));
        }
    }
    for _ in 0..n_soft {
        let pt = -0.7 * (1.0 - rng.random_range(0.0..1.0f64)).ln() + 0.05;
        ps.push(from(
            pt,
            rng.random_range(-5.0..5.0),
            rng.random_range(-PI..PI),
            0.14,
        ));
    }
    // the seam, and a particle along the beam
    ps.push(from(40.0, 0.1, 0.0, 0.0));
    ps.push(from(30.0, 0.2, 2.0 * PI - 1e-9, 0.0));
    ps.push(FourVector::new(0.0, 0.0, 50.0, 50.0));
    ps
}

fn sorted_jets(mut jets: Vec<(FourVector, Vec<u32>)>) -> Vec<(FourVector, Vec<u32>)> {
    for j in &mut jets {
        j.1.sort_unstable();
    }
    jets.sort_by(|a, b| a.1.cmp(&b.1));
    jets
}

#[test]
fn antikt_agrees_with_the_naive_algorithm() {
    let mut rng = ChaCha8Rng::seed_from_u64(42);
    for (k, &r) in [1.0, 0.4, 1.0, 1.7, 3.5, 0.05].iter().enumerate() {
        let ps = random_event(&mut rng, 150 + 40 * k);
        let reference = sorted_jets(naive_antikt(&ps, r));
        let mut antikt = AntiKt::new(r);
        antikt.cluster(&ps);
        let fast = sorted_jets(
            antikt
                .jets()
                .iter()
                .map(|j| (j.momentum, antikt.constituents_of(j).to_vec()))
                .collect(),
        );
        assert_eq!(fast.len(), reference.len(), "R = {r}");
        for (a, b) in fast.iter().zip(&reference) {
            assert_eq!(a.1, b.1, "R = {r}: constituents differ");
            assert!(
                (a.0 - b.0).max_abs() <= 1e-12 * b.0.e,
                "R = {r}: {:?} vs {:?}",
                a.0,
                b.0
            );
        }
        // jets come hardest first
        assert!(antikt
            .jets()
            .windows(2)
            .all(|w| w[0].momentum.pt2() >= w[1].momentum.pt2()));
        // every particle in exactly one jet
        let mut all: Vec<u32> = antikt
            .jets()
            .iter()
            .flat_map(|j| antikt.constituents_of(j).to_vec())
            .collect();
        all.sort_unstable();
        assert_eq!(all, (0..ps.len() as u32).collect::<Vec<_>>());
    }
}

#[test]
fn antikt_reuses_buffers_across_events_of_different_sizes() {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let mut antikt = AntiKt::new(1.0);
    for n in [300, 0, 1, 40, 250] {
        let ps: Vec<FourVector> = random_event(&mut rng, n)
            .into_iter()
            .take(n.max(1) + 3)
            .collect();
        antikt.cluster(&ps);
        let reference = sorted_jets(naive_antikt(&ps, 1.0));
        let fast = sorted_jets(
            antikt
                .jets()
                .iter()
                .map(|j| (j.momentum, antikt.constituents_of(j).to_vec()))
                .collect(),
        );
        assert_eq!(
            fast.iter().map(|j| j.1.clone()).collect::<Vec<_>>(),
            reference.iter().map(|j| j.1.clone()).collect::<Vec<_>>()
        );
    }
    antikt.cluster(&[]);
    assert!(antikt.jets().is_empty());
}

/// A merged quirk event: two hard jets, an underlying event and ~2000 soft pions.
fn merged_event(rng: &mut ChaCha8Rng) -> Vec<(FourVector, i32)> {
    let mut ps = Vec::new();
    let from = |pt: f64, y: f64, phi: f64, m: f64| {
        let mt = (pt * pt + m * m).sqrt();
        FourVector::new(pt * phi.cos(), pt * phi.sin(), mt * y.sinh(), mt * y.cosh())
    };
    for (y0, phi0) in [(0.3, 0.5), (-0.2, 0.5 + PI)] {
        for _ in 0..150 {
            let f: f64 = rng.random_range(0.0..1.0);
            ps.push((
                from(
                    1400.0 * f.powi(6) / 20.0,
                    y0 + 0.3 * rng.random_range(-1.0..1.0),
                    phi0 + 0.3 * rng.random_range(-1.0..1.0),
                    0.14,
                ),
                211,
            ));
        }
    }
    for _ in 0..600 {
        ps.push((
            from(
                rng.random_range(0.1..2.0),
                rng.random_range(-5.0..5.0),
                rng.random_range(-PI..PI),
                0.14,
            ),
            211,
        ));
    }
    for k in 0..2000 {
        let id = [211, -211, 111][k % 3];
        ps.push((
            from(
                rng.random_range(0.05..0.8),
                rng.random_range(-3.0..3.0),
                rng.random_range(-PI..PI),
                0.14,
            ),
            id,
        ));
    }
    ps
}

/// Speed of the observables (jets included) on merged events; run with
/// `cargo test --release --test observe -- --ignored --nocapture`.
#[test]
#[ignore]
fn bench_observables_of_merged_events() {
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    let options = ObserveOptions::default();
    let events: Vec<EventInputs> = (0..50)
        .map(|_| {
            let mut inputs = EventInputs::new();
            for (p, id) in merged_event(&mut rng) {
                inputs.push_particle(p, true, if id == 111 { 0 } else { 3 }, &options);
            }
            inputs
        })
        .collect();
    let mut observer = Observer::new(options);
    let mut o = Observables::default();
    let rounds = 20;
    let start = std::time::Instant::now();
    let mut tracks = 0u64;
    for _ in 0..rounds {
        for e in &events {
            observer.compute(e, &mut o);
            tracks += o.n_tracks.unwrap_or(0) as u64;
        }
    }
    let per_event = start.elapsed().as_secs_f64() / (rounds * events.len()) as f64;
    let mut antikt = AntiKt::new(1.0);
    let start = std::time::Instant::now();
    for _ in 0..rounds {
        for e in &events {
            antikt.cluster(&e.particles);
        }
    }
    let per_cluster = start.elapsed().as_secs_f64() / (rounds * events.len()) as f64;
    eprintln!(
        "observables of a merged event ({} particles, {} tracks): {:.3} ms ({:.0} events/s); anti-kt alone {:.3} ms",
        events[0].particles.len(),
        tracks / (rounds * events.len()) as u64,
        per_event * 1e3,
        1.0 / per_event,
        per_cluster * 1e3
    );
}

// ---------------------------------------------------------------- tables in and out

#[test]
fn particle_table_reads_events_and_reports_positions() {
    let text = "# made by hand\nevent,px,py,pz,e,pdg_id,weight\n1,10,0,0,10,211,0.5\n1,0,5,0,5,22,0.5\n1,0,1,0,1,12,0.5\n2,1,1,1,2,4900021,2\n3,1,0,0,1,-211,1\n";
    let mut r = ParticleTableReader::new(text.as_bytes(), "t.csv").unwrap();
    let options = ObserveOptions::default();
    let mut inputs = EventInputs::new();
    let e1 = r.read_event(&mut inputs, &options).unwrap().unwrap();
    assert_eq!((e1.number, e1.weight), (1, 0.5));
    assert_eq!((inputs.particles.len(), inputs.tracks.len()), (2, 1));
    let e2 = r.read_event(&mut inputs, &options).unwrap().unwrap();
    assert_eq!((e2.number, inputs.particles.len()), (2, 0));
    let e3 = r.read_event(&mut inputs, &options).unwrap().unwrap();
    assert_eq!((e3.number, inputs.tracks.len()), (3, 1));
    assert!(r.read_event(&mut inputs, &options).unwrap().is_none());

    let bad = "event,px,py,pz,e\n1,1,2,3,4\n1,1,x2,3,4\n";
    let mut r = ParticleTableReader::new(bad.as_bytes(), "bad.csv").unwrap();
    let err = r.read_event(&mut inputs, &options).unwrap_err().to_string();
    assert!(
        err.contains("bad.csv:3") && err.contains("py") && err.contains("x2"),
        "{err}"
    );
    let err = ParticleTableReader::new("a,b\n".as_bytes(), "h.csv")
        .err()
        .unwrap()
        .to_string();
    assert!(err.contains("h.csv:1") && err.contains("event"), "{err}");
}

/// The rows of one event must be contiguous and event numbers increase, as in the Delphes
/// object table: event 0, 1, then 0 again was read as two events numbered 0 (exit 0).
#[test]
fn particle_table_refuses_an_event_number_that_goes_back() {
    let options = ObserveOptions::default();
    let mut inputs = EventInputs::new();
    for (text, line, number, previous) in [
        (
            "event,px,py,pz,e\n0,100,0,0,100\n1,-100,0,0,100\n0,50,0,0,50\n",
            4,
            0,
            1,
        ),
        (
            "event,px,py,pz,e\n3,1,0,0,1\n# c\n3,1,0,0,1\n2,1,0,0,1\n",
            5,
            2,
            3,
        ),
    ] {
        let mut r = ParticleTableReader::new(text.as_bytes(), "p.csv").unwrap();
        let mut err = None;
        for _ in 0..3 {
            match r.read_event(&mut inputs, &options) {
                Ok(Some(_)) => {}
                Ok(None) => break,
                Err(e) => {
                    err = Some(e);
                    break;
                }
            }
        }
        let err = err.expect(text);
        assert_eq!(err.exit_code(), 2);
        let msg = err.to_string();
        assert!(
            msg.contains(&format!("p.csv:{line}"))
                && msg.contains(&format!("event number {number} after event {previous}"))
                && msg.contains("contiguous"),
            "{msg}"
        );
    }
    // and through the binary: exit 2, nothing written
    let dir = tempfile::tempdir().unwrap();
    let (input, out) = (dir.path().join("p.csv"), dir.path().join("o.csv"));
    std::fs::write(
        &input,
        "event,px,py,pz,e,pdg_id\n0,100,0,0,100,211\n1,-100,0,0,100,211\n0,50,0,0,50,211\n",
    )
    .unwrap();
    let o = bin()
        .arg("observe")
        .arg(&input)
        .arg("-o")
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("p.csv:4"));
    assert!(!out.exists());
}

#[test]
fn observables_csv_round_trips() {
    let mut o = Observables {
        event: 17,
        weight: 0.25,
        cross_section_pb: 1.5e-3,
        n_jets: 3,
        m_jj: 2999.5,
        y_star: -0.1,
        n_tracks: Some(412),
        mean_abs_dtheta: 0.61,
        sphericity_t: 0.93,
        mean_dr2: 4.4,
        ..Observables::default()
    };
    o.jet1.pt = 1400.0;
    o.jet2.pt = 1300.25;
    let missing = Observables {
        event: 18,
        ..Observables::default()
    };
    let mut w = ObservablesWriter::new(Vec::new(), "mem");
    w.write(&o).unwrap();
    w.write(&missing).unwrap();
    let bytes = w.finish().unwrap();
    let text = String::from_utf8(bytes.clone()).unwrap();
    assert!(text.starts_with("event,weight,xsec_pb,n_jets,jet1_pt"));
    assert_eq!(text.lines().count(), 3);
    let mut r = ObservablesReader::new(&bytes[..], "mem").unwrap();
    let mut back = Observables::default();
    assert!(r.read(&mut back).unwrap());
    assert_eq!(
        (
            back.event,
            back.weight,
            back.m_jj,
            back.n_tracks,
            back.jet2.pt
        ),
        (17, 0.25, 2999.5, Some(412), 1300.25)
    );
    assert!(back.jet1.eta.is_nan());
    assert!(r.read(&mut back).unwrap());
    assert_eq!((back.event, back.n_tracks), (18, None));
    assert!(back.m_jj.is_nan());
    assert!(!r.read(&mut back).unwrap());
}

/// Counts in an observables CSV are integers >= 0: `n_tracks = -3` was read as "no tracks",
/// `12.7` as 12, `n_jets = -2` as 0, and a row with an extra field was accepted (join dropped
/// the field). Each is an error naming the file, line, column and value; `nan` (what `observe`
/// writes without tracks), an empty field and `12.0` are still read.
#[test]
fn observables_csv_refuses_bad_counts_and_extra_fields() {
    let header = "event,weight,xsec_pb,n_jets,jet1_pt,jet1_eta,jet1_y,jet1_phi,jet1_m,jet2_pt,jet2_eta,jet2_y,jet2_phi,jet2_m,m_jj,y_star,n_tracks,mean_abs_dtheta,sphericity_t,mean_dr2";
    let row = |n_jets: &str, n_tracks: &str| {
        format!(
            "1,1.0,1,{n_jets},500,0.1,0.1,0,50,400,-0.1,-0.1,3,40,2000,0.1,{n_tracks},0.5,0.3,4"
        )
    };
    let read = |rows: &[String]| -> quirk_merge::Result<Vec<(u32, Option<u32>)>> {
        let text = format!("{header}\n{}\n", rows.join("\n"));
        let mut r = ObservablesReader::new(text.as_bytes(), "obs.csv")?;
        let mut o = Observables::default();
        let mut out = Vec::new();
        while r.read(&mut o)? {
            out.push((o.n_jets, o.n_tracks));
        }
        Ok(out)
    };
    assert_eq!(
        read(&[
            row("2", "12"),
            row("3", "nan"),
            row("2.0", ""),
            row("0", "12.0")
        ])
        .unwrap(),
        [(2, Some(12)), (3, None), (2, None), (0, Some(12))]
    );
    for (rows, line, expected) in [
        (
            vec![row("2", "5"), row("2", "-3")],
            3,
            "expected n_tracks (a count: an integer >= 0, or nan), found '-3'",
        ),
        (
            vec![row("2", "12.7")],
            2,
            "expected n_tracks (a count: an integer >= 0, or nan), found '12.7'",
        ),
        (vec![row("2", "inf")], 2, "found 'inf'"),
        (
            vec![row("-2", "5")],
            2,
            "expected n_jets (a count: an integer >= 0), found '-2'",
        ),
        (
            vec![row("nan", "5")],
            2,
            "expected n_jets (a count: an integer >= 0), found 'nan'",
        ),
        (
            vec![row("2", "5"), format!("{},999", row("2", "5"))],
            3,
            "expected 20 fields as in the header, found 21",
        ),
    ] {
        let e = read(&rows).unwrap_err();
        assert_eq!(e.exit_code(), 2);
        let msg = e.to_string();
        assert!(
            msg.contains(&format!("obs.csv:{line}")) && msg.contains(expected),
            "{msg}"
        );
    }
}

// ---------------------------------------------------------------- selection

fn event(m_jj: f64, n_tracks: u32, weight: f64) -> Observables {
    let mut o = Observables {
        weight,
        n_jets: 2,
        m_jj,
        y_star: 0.1,
        n_tracks: Some(n_tracks),
        ..Observables::default()
    };
    o.jet1.pt = 900.0;
    o.jet2.pt = 800.0;
    o
}

#[test]
fn preselection_cuts_each_variable() {
    let p = Preselection::default();
    assert!(p.passes(&event(2000.0, 10, 1.0)));
    assert!(!p.passes(&event(1299.0, 10, 1.0)));
    let mut o = event(2000.0, 10, 1.0);
    o.y_star = -0.61;
    assert!(!p.passes(&o));
    let mut o = event(2000.0, 10, 1.0);
    o.jet2.pt = 149.0;
    assert!(!p.passes(&o));
    let mut o = event(2000.0, 10, 1.0);
    o.n_jets = 1;
    o.jet2.pt = f64::NAN;
    assert!(!p.passes(&o));
}

#[test]
fn the_68_percent_window() {
    // weights 1..=4 at 3000..3300 GeV, total 10: 68% reached at 3200 (1 + 2 + 3 = 6 < 6.8 -> 3300)
    let ev = [(3000.0, 1.0), (3100.0, 2.0), (3200.0, 3.0), (3300.0, 4.0)];
    let w = window_68(&ev, 1500.0, 0.68).unwrap();
    assert_eq!((w.lo, w.hi), (3000.0 - 150.0, 3300.0));
    // the paper's example: m = 1.5 TeV, upper edge 3.36 TeV -> lower 2.82 TeV
    let ev: Vec<(f64, f64)> = (0..100)
        .map(|k| (3000.0 + k as f64 * (360.0 / 67.0), 1.0))
        .collect();
    let w = window_68(&ev, 1500.0, 0.68).unwrap();
    assert!(
        close(w.hi, 3360.0, 1e-12) && close(w.lo, 2820.0, 1e-12),
        "{w:?}"
    );
    assert!(window_68(&[(2900.0, 1.0)], 1500.0, 0.68).is_err());
    // a mass far below the signal (m_jj above 6m) would give a negative lower edge
    let err = window_68(&ev, 400.0, 0.68).unwrap_err();
    assert!(err.contains("negative lower edge"), "{err}");
    assert!(window_68(&[], 1500.0, 0.68).is_err());
    assert_eq!(
        Window::parse("2820:3360"),
        Some(Window {
            lo: 2820.0,
            hi: 3360.0
        })
    );
    assert_eq!(Window::parse("3360:2820"), None);
}

#[test]
fn ntracks_cut_at_a_background_efficiency() {
    let mut b = TrackCounts::default();
    for n in 0..1000u32 {
        b.add(Some(n % 100), 1.0); // flat in 0..99, 10 events each
    }
    assert_eq!(ntracks_threshold(&b, 0.02), Some((98, 0.02)));
    assert_eq!(ntracks_threshold(&b, 0.025), Some((98, 0.02)));
    // below one bin: cut above every background event
    assert_eq!(ntracks_threshold(&b, 0.0005), Some((100, 0.0)));
    assert_eq!(b.at_least(98), (20.0, 20));
    assert_eq!(ntracks_threshold(&TrackCounts::default(), 0.02), None);
}

/// With negative weights the tail W(N >= t) need not fall as t rises; the threshold is the
/// smallest t such that W(N >= t') <= eff W_total for every t' >= t (scanned from the top, it
/// stops at the first t that fails), not the smallest t with W(N >= t) alone within eff: here
/// W(N >= t) is 2 (2% of 100) for t <= 80, 1 for 81..90 and 3 for 91..100, so the cut at 2% is
/// N_tracks >= 101, not >= 0.
#[test]
fn ntracks_cut_with_negative_weights_needs_every_tighter_cut_within_eff() {
    let mut b = TrackCounts::default();
    for _ in 0..98 {
        b.add(Some(0), 1.0);
    }
    b.add(Some(100), 3.0);
    b.add(Some(90), -2.0);
    b.add(Some(80), 1.0);
    assert_eq!(b.at_least(0).0, 100.0);
    assert_eq!(b.at_least(80).0, 2.0);
    assert_eq!(ntracks_threshold(&b, 0.02), Some((101, 0.0)));
    // without the +3 at 100 every tail from 80 up is within 2%: the cut goes down to 1
    let mut b = TrackCounts::default();
    for _ in 0..98 {
        b.add(Some(0), 1.0);
    }
    b.add(Some(90), -2.0);
    b.add(Some(80), 1.0);
    b.add(Some(70), 1.0);
    assert_eq!(ntracks_threshold(&b, 0.02), Some((1, 0.0)));
}

#[test]
fn yields_and_significance_arithmetic() {
    let presel = Preselection::default();
    // signal: 10 events of weight 1, sigma 2 pb; 6 in the window, of which 3 with many tracks
    let mut sig = SignalSample::new("sig");
    for k in 0..10 {
        let m = if k < 6 { 3000.0 } else { 1000.0 };
        sig.add(&event(m, if k < 3 { 500 } else { 50 }, 1.0), &presel);
    }
    sig.totals.cross_section_pb = 2.0;
    // background already scaled to expected events: 1000 in the window, flat N_tracks 0..99
    let mut bkg = TrackCounts::default();
    for n in 0..1000u32 {
        bkg.add(Some(n % 100), 1.0);
    }
    let window = Window {
        lo: 2900.0,
        hi: 3100.0,
    };
    let col = yield_column(
        &ColumnInputs {
            signal: &sig,
            mass: 1500.0,
            window,
            window_rule: "given",
            background: &bkg,
        },
        140.0,
        &[0.02],
    );
    // S = 140 fb^-1 * 1000 fb/pb * 2 pb * 6/10
    let s0 = 140.0 * 1000.0 * 2.0 * 0.6;
    assert!(close(col.stages[0].s, s0, 1e-12));
    assert_eq!(col.stages[0].b, 1000.0);
    assert!(close(col.stages[0].z, s0 / 1000f64.sqrt(), 1e-12));
    let cut = &col.stages[1];
    assert_eq!(cut.ntracks_min, Some(98));
    assert_eq!((cut.b, cut.b_events), (20.0, 20));
    assert!(close(cut.s, 140.0 * 1000.0 * 2.0 * 0.3, 1e-12));
    assert_eq!(cut.s_events, 3);
    assert_eq!(significance(1.0, 0.0), f64::INFINITY);
    assert!(significance(0.0, 0.0).is_nan());
}

// ---------------------------------------------------------------- model

#[test]
fn model_numbers() {
    assert!(close(alpha_s(91.1876), 0.118, 1e-14));
    // one loop by hand: n_f = 5 to m_t, 6 above
    let inv_t = 1.0 / 0.118 + (23.0 / 3.0) / (2.0 * PI) * (172.69f64 / 91.1876).ln();
    let inv_1000 = inv_t + 7.0 / (2.0 * PI) * (1000.0f64 / 172.69).ln();
    assert!(close(alpha_s(1000.0), 1.0 / inv_1000, 1e-14));
    assert!(close(alpha_s(1000.0), 0.0892, 2e-3));
    assert!(close(
        alpha_dark(1000.0, 10.0),
        1.0 / (11.0 / (2.0 * PI) * 100f64.ln()),
        1e-14
    ));
    assert!(alpha_dark(10.0, 10.0).is_nan());
    // glueball threshold: 6 Lambda' > m closes the channel
    assert!(glueballs_open(1000.0, 166.0) && !glueballs_open(1000.0, 167.0));
    assert_eq!(br_jj(1000.0, 167.0), 1.0);
    assert_eq!(br_jj(750.0, 200.0), 1.0);
    let br = br_jj(1000.0, 10.0);
    let (a, d) = (alpha_s(1000.0), alpha_dark(1000.0, 10.0));
    assert!(close(br, a * a / (a * a + d * d), 1e-14));
    assert!(br > 0.3 && br < 0.4, "{br}");
    // monotonic: falls with Lambda' (stronger dark coupling), rises with m
    let lambdas = [1.0, 5.0, 10.0, 50.0, 100.0, 166.0];
    assert!(lambdas
        .windows(2)
        .all(|l| br_jj(1000.0, l[0]) > br_jj(1000.0, l[1])));
    let masses = [500.0, 750.0, 1000.0, 1500.0, 3000.0];
    assert!(masses
        .windows(2)
        .all(|m| br_jj(m[0], 10.0) < br_jj(m[1], 10.0)));
    // multiplicity: 2.00673 E_pi + 0.62578 (the generator's, tests/radiation.rs)
    assert!(close(pion_multiplicity(100.0).0, 201.29878, 1e-12));
    assert!(close(
        pion_multiplicity(20.0).1,
        0.7105 * 20f64.sqrt(),
        1e-15
    ));
    // below two pion masses no pions fit the budget: none, as the generator radiates
    assert_eq!(pion_multiplicity(0.26), (0.0, 0.0));
    assert!(close(
        pion_multiplicity(0.27).0,
        2.00673 * 0.27 + 0.62578,
        1e-15
    ));
    let p = ModelPoint::new(1500.0, 10.0, 450.0, 0.2);
    assert!(close(p.e_pi, 90.0, 1e-15) && close(p.n_pions, 2.00673 * 90.0 + 0.62578, 1e-15));
}

/// `model` says where its formulas stop holding instead of printing what reads as numbers:
/// a mass at or below the Landau pole of the one-loop alpha_s (alpha_s = nan) is a usage
/// error; a pion budget below two pion masses gives no pions (the formula said 0.93 for
/// E_pi = 0.15 GeV, where quirk-merge radiates none), with a warning; a budget where the
/// formula is rough, m <= Lambda' (alpha_D = nan) and m below m_c are warnings on stderr.
#[test]
fn binary_model_warns_where_its_formulas_stop_holding() {
    let model = |args: &[&str]| {
        let out = bin()
            .arg("model")
            .args(args)
            .args(["--csv", "-"])
            .output()
            .unwrap();
        let text = String::from_utf8_lossy(&out.stdout).into_owned();
        let err = String::from_utf8_lossy(&out.stderr).into_owned();
        (out.status.code(), text, err)
    };
    for m in ["0.05", "0.1425"] {
        let (code, text, err) = model(&["--masses", &format!("1000,{m}"), "--lambdas", "10"]);
        assert_eq!(code, Some(1), "{m}: {err}");
        assert_eq!(
            err,
            format!("quirk-observe: --masses must be above the Landau pole of the one-loop alpha_s, 0.1425 GeV (alpha_s has no value below it), found {m}\n")
        );
        assert!(text.is_empty(), "{text}");
    }
    let column = |text: &str, name: &str| -> Vec<String> {
        let mut lines = text.lines();
        let k = lines
            .next()
            .unwrap()
            .split(',')
            .position(|c| c == name)
            .unwrap();
        lines
            .map(|l| l.split(',').nth(k).unwrap().to_string())
            .collect()
    };
    // E_pi = 0.15 GeV: no pions; 0.6 GeV: the formula, rough
    let (code, text, err) = model(&[
        "--masses",
        "1000",
        "--lambdas",
        "10",
        "--efrac",
        "0.0005,0.002",
    ]);
    assert_eq!(code, Some(0), "{err}");
    assert_eq!(column(&text, "n_pions"), ["0.0", "1.829818"]);
    assert_eq!(column(&text, "n_charged")[0], "0.0");
    assert_eq!(
        err,
        "quirk-observe: warning: E_pi = 0.15 GeV (m = 1000 GeV, E_frac = 5.000e-4) is less than two pion masses (0.27 GeV): no pions are radiated, n_pions is 0\n\
         quirk-observe: warning: E_pi = 0.6 GeV (m = 1000 GeV, E_frac = 0.002): n_pions = 2.00673 E_pi + 0.62578 holds for E_pi >= 1.5 GeV; below, it is rough (quirk-merge radiates at least two pions: 2.04 on average at 0.5 GeV, against 1.63)\n"
    );
    // the paper's points: no warning
    let (code, _, err) = model(&[
        "--masses",
        "750,1500",
        "--lambdas",
        "10,100",
        "--efrac",
        "0.2,1",
    ]);
    assert_eq!((code, err.as_str()), (Some(0), ""));
    // m <= Lambda' (alpha_D has no value), once for both E_frac; m below m_c
    let (code, text, err) = model(&["--masses", "5,0.5", "--lambdas", "10,0.01", "--efrac", "1"]);
    assert_eq!(code, Some(0), "{err}");
    assert_eq!(column(&text, "alpha_d")[0], "nan");
    assert_eq!(
        err.matches("warning: m = 5 GeV is not above Lambda' = 10 GeV: alpha_D(m) has no value (nan in the table)").count(),
        1,
        "{err}"
    );
    assert!(
        err.contains("warning: m = 0.5 GeV is below m_c = 1.27 GeV: alpha_s(m) = 0.5562 is the one-loop running near its Landau pole (0.1425 GeV), not a perturbative coupling\n"),
        "{err}"
    );
    assert!(
        !column(&text, "alpha_s").iter().any(|a| a == "nan"),
        "{text}"
    );
    assert!(!column(&text, "br_jj").iter().any(|a| a == "nan"), "{text}");
}

/// quirk-observe reads every Delphes-like fixture as what it is, with all its
/// events: the ROOT prompt line in front of a pasted Scan dump
/// (`root [1] Delphes->Scan("Track.PT:..", "", "", 2)`, whose commas looked like
/// a CSV header) once sent scan_default.txt to the table reader.
#[test]
fn every_delphes_fixture_is_recognised_by_quirk_observe() {
    use quirk_merge::observe::source::{count_events, RecoFormat};
    use quirk_merge::observe::{EventSource, SourceKind};
    let dir = common::fixtures_dir().join("delphes");
    for (name, format, events) in [
        ("events.lhco", RecoFormat::Lhco, 5),
        ("pgs.lhco", RecoFormat::Lhco, 2),
        ("events.csv", RecoFormat::Table, 5),
        ("events.tsv", RecoFormat::Table, 5),
        ("events_scan.txt", RecoFormat::Scan, 5),
        ("scan_default.txt", RecoFormat::Scan, 2),
    ] {
        let path = dir.join(name);
        let path = path.to_str().unwrap();
        let source = EventSource::open(path).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(source.kind(), SourceKind::Reco(format), "{name}");
        assert_eq!(count_events(path).unwrap(), events, "{name}");
    }
}

// ---------------------------------------------------------------- the binary

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_quirk-observe"))
}

/// Write a particle table of `n` events: two back-to-back hard jets of 20
/// collinear particles each (m_jj ~ 3 TeV) plus `pions` soft charged pions.
fn write_sample(path: &Path, n: usize, pions: usize, seed: u64) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut f = std::io::BufWriter::new(std::fs::File::create(path).unwrap());
    writeln!(f, "event,px,py,pz,e,pdg_id").unwrap();
    for ev in 1..=n {
        let phi0 = rng.random_range(-PI..PI);
        let y0: f64 = rng.random_range(-0.3..0.3);
        for (sign, dy) in [(1.0, y0), (-1.0, -y0)] {
            for _ in 0..20 {
                let pt = rng.random_range(60.0..80.0);
                let y = dy + rng.random_range(-0.05..0.05);
                let phi = phi0 + if sign < 0.0 { PI } else { 0.0 } + rng.random_range(-0.05..0.05);
                let (px, py, pz, e) =
                    (pt * phi.cos(), pt * phi.sin(), pt * y.sinh(), pt * y.cosh());
                writeln!(f, "{ev},{px},{py},{pz},{e},22").unwrap();
            }
        }
        for _ in 0..pions {
            let p = FourVector::from_p3_mass(
                rng.random_range(-1.5..1.5),
                rng.random_range(-1.5..1.5),
                rng.random_range(-2.0..2.0),
                0.13957039,
            );
            writeln!(f, "{ev},{},{},{},{},211", p.px, p.py, p.pz, p.e).unwrap();
        }
    }
}

#[test]
fn binary_observe_select_plot_and_model() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    write_sample(&d.join("sig.csv"), 40, 150, 1);
    write_sample(&d.join("bkg.csv"), 60, 10, 2);

    for (name, out) in [("sig.csv", "sig_obs.csv"), ("bkg.csv", "bkg_obs.csv")] {
        let st = bin()
            .args([
                "observe",
                d.join(name).to_str().unwrap(),
                "-o",
                d.join(out).to_str().unwrap(),
            ])
            .status()
            .unwrap();
        assert!(st.success());
    }
    let sig_obs = std::fs::read_to_string(d.join("sig_obs.csv")).unwrap();
    assert_eq!(sig_obs.lines().count(), 41);
    let bkg_obs = std::fs::read_to_string(d.join("bkg_obs.csv")).unwrap();
    assert_eq!(bkg_obs.lines().count(), 61);
    // the signal has many more tracks
    let mean_tracks = |text: &str| {
        let col = text
            .lines()
            .next()
            .unwrap()
            .split(',')
            .position(|c| c == "n_tracks")
            .unwrap();
        let v: Vec<f64> = text
            .lines()
            .skip(1)
            .map(|l| l.split(',').nth(col).unwrap().parse().unwrap())
            .collect();
        v.iter().sum::<f64>() / v.len() as f64
    };
    assert!(mean_tracks(&sig_obs) > 100.0 && mean_tracks(&bkg_obs) < 15.0);

    let out = bin()
        .args([
            "select",
            "--signal",
            d.join("sig_obs.csv").to_str().unwrap(),
            "--label",
            "quirk",
            "--mass",
            "1400",
            "--signal-xsec",
            "0.01",
            "--background",
            d.join("bkg.csv").to_str().unwrap(),
            "--background-xsec",
            "100",
            "--csv",
            d.join("table.csv").to_str().unwrap(),
        ])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        text.contains("signal region m_jj [GeV]")
            && text.contains("S/sqrt(B)")
            && text.contains("quirk"),
        "{text}"
    );
    let csv = std::fs::read_to_string(d.join("table.csv")).unwrap();
    assert_eq!(csv.lines().count(), 4, "{csv}"); // header + preselection + 2 cuts
    assert!(csv.lines().nth(1).unwrap().starts_with("quirk,1400.0,"));

    let st = bin()
        .args([
            "plot",
            "--signal",
            d.join("sig_obs.csv").to_str().unwrap(),
            "--background",
            d.join("bkg_obs.csv").to_str().unwrap(),
            "-o",
            d.join("plots").to_str().unwrap(),
        ])
        .status()
        .unwrap();
    assert!(st.success());
    let svg = std::fs::read_to_string(d.join("plots/n_tracks.svg")).unwrap();
    assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
    let hist = std::fs::read_to_string(d.join("plots/histograms.csv")).unwrap();
    let frac: f64 = hist
        .lines()
        .filter(|l| l.starts_with("n_tracks,sig_obs,"))
        .map(|l| l.split(',').nth(4).unwrap().parse::<f64>().unwrap())
        .sum();
    assert!(close(frac, 1.0, 1e-12));

    let out = bin()
        .args([
            "model",
            "--masses",
            "1000",
            "--lambdas",
            "10,200",
            "--efrac",
            "1",
            "--csv",
            "-",
        ])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert_eq!(text.lines().count(), 3);
    assert!(
        text.lines().nth(2).unwrap().contains(",closed,1.0,"),
        "{text}"
    );
}

#[test]
fn binary_jets_and_window() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    write_sample(&d.join("sig.csv"), 5, 30, 3);
    let out = bin()
        .args([
            "jets",
            d.join("sig.csv").to_str().unwrap(),
            "--with-inputs",
            "--ptmin",
            "100",
        ])
        .output()
        .unwrap();
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    assert_eq!(text.lines().count(), 5);
    let first: serde_json::Value = serde_json::from_str(text.lines().next().unwrap()).unwrap();
    assert_eq!(first["inputs"].as_array().unwrap().len(), 70);
    assert_eq!(first["jets"].as_array().unwrap().len(), 2);

    let out = bin()
        .args([
            "window",
            d.join("sig.csv").to_str().unwrap(),
            "--mass",
            "1000",
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let w = Window::parse(String::from_utf8_lossy(&out.stdout).trim()).unwrap();
    assert!(w.hi > 2000.0 && w.lo < 2000.0, "{w:?}");
}

/// Write an observables CSV of preselected events at the given m_jj (50 tracks, weight 1).
fn write_observables(path: &Path, m_jj: &[f64], xsec: f64) {
    let mut w = ObservablesWriter::new(Vec::new(), "mem");
    for (k, &m) in m_jj.iter().enumerate() {
        let mut o = event(m, 50, 1.0);
        o.event = k as i64;
        o.cross_section_pb = xsec;
        w.write(&o).unwrap();
    }
    std::fs::write(path, w.finish().unwrap()).unwrap();
}

/// `select --mass M` with several signals of one mass counts all of them in one signal region,
/// the 68% window of the E_frac = 1 signal (physics.md): each signal used to get its own window,
/// so a narrow E_frac = 0.2 signal had a region of a few GeV and lost most of its yield.
#[test]
fn binary_select_one_signal_region_per_mass() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // E_frac = 1: 2000, 2010, ..., 2090: 68% below 2060 -> window 1970:2060 for m = 1000
    let s1: Vec<f64> = (0..10).map(|k| 2000.0 + 10.0 * k as f64).collect();
    // E_frac = 0.2: 2001 .. 2010, its own 68% window would be 1996.5:2007
    let s02: Vec<f64> = (0..10).map(|k| 2001.0 + k as f64).collect();
    write_observables(&d.join("s1.csv"), &s1, 1.0);
    write_observables(&d.join("s02.csv"), &s02, 1.0);
    write_observables(&d.join("b.csv"), &[1980.0, 2030.0, 2500.0], 100.0);
    let select = |signals: &[&str], extra: &[&str]| {
        let mut c = bin();
        c.args(["select", "--mass", "1000", "--csv", "-"]);
        for s in signals {
            c.arg("--signal").arg(d.join(s));
        }
        c.arg("--background").arg(d.join("b.csv")).args(extra);
        c.output().unwrap()
    };
    // the preselection row of each signal: (label, window_lo, window_hi, rule, expected S)
    let rows = |o: &std::process::Output| -> Vec<(String, String, String, String, f64)> {
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        String::from_utf8_lossy(&o.stdout)
            .lines()
            .filter(|l| l.contains(",preselection,"))
            .map(|l| {
                let f: Vec<&str> = l.split(',').collect();
                let s = f[10].parse().unwrap();
                (f[0].into(), f[2].into(), f[3].into(), f[4].into(), s)
            })
            .collect()
    };
    let all_s = 140.0 * 1000.0 * 1.0; // every signal event in the region
                                      // as the --help example: the E_frac = 1 signal first, no --efrac
    let o = select(&["s1.csv", "s02.csv"], &[]);
    let got = rows(&o);
    assert_eq!(got.len(), 2);
    for (label, lo, hi, _, s) in &got {
        assert_eq!((lo.as_str(), hi.as_str()), ("1970.0", "2060.0"), "{label}");
        assert!(
            close(*s, if label == "s1" { 0.7 * all_s } else { all_s }, 1e-12),
            "{label}: {s}"
        );
    }
    assert_eq!(
        (got[0].3.as_str(), got[1].3.as_str()),
        ("68% rule", "68% rule of s1")
    );
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("s02: signal region 1970:2060 GeV (68% rule of s1)"),
        "{err}"
    );
    // the E_frac = 1 signal second: --efrac names it
    let got = rows(&select(&["s02.csv", "s1.csv"], &["--efrac", "0.2,1"]));
    assert_eq!(
        got.iter()
            .map(|r| (r.1.as_str(), r.2.as_str(), r.3.as_str()))
            .collect::<Vec<_>>(),
        [
            ("1970.0", "2060.0", "68% rule of s1"),
            ("1970.0", "2060.0", "68% rule")
        ]
    );
    // E_frac known and none is 1: a usage error before anything is read
    let o = select(&["s02.csv", "s1.csv"], &["--efrac", "0.2,0.5"]);
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("no signal of mass 1000 GeV has E_frac = 1"),
        "{err}"
    );
    // a given window still wins, per signal
    let got = rows(&select(&["s1.csv", "s02.csv"], &["--window", "1990:2100"]));
    assert!(got
        .iter()
        .all(|r| r.1 == "1990.0" && r.2 == "2100.0" && r.3 == "given"));
}

/// The observables of an observables CSV were computed by `observe` with its own jet and track
/// options: `select`, `window` and `plot` took `--jet-eta-max 1` (and the others) for such a file,
/// changed nothing, and the table said `|eta| < 1`. Given explicitly they are a usage error naming
/// the file and the option; their defaults still work, and the table then says the cuts are the
/// CSVs'.
#[test]
fn binary_jet_and_track_options_are_refused_for_observables_csvs() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    write_observables(&d.join("s.csv"), &[2000.0, 2010.0, 2020.0], 1.0);
    write_observables(&d.join("b.csv"), &[1980.0, 2030.0, 2500.0], 100.0);
    write_sample(&d.join("events.csv"), 3, 5, 7);
    let (s, b, ev) = (d.join("s.csv"), d.join("b.csv"), d.join("events.csv"));
    let (s, b, ev) = (path_str(&s), path_str(&b), path_str(&ev));
    let plots = d.join("plots");
    let plots = path_str(&plots);
    let run = |args: &[&str]| bin().args(args).output().unwrap();
    let refused = |o: &std::process::Output, file: &str, option: &str| {
        assert_eq!(o.status.code(), Some(1), "{file} {option}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(
            err.contains(&format!("{file}: an observables CSV"))
                && err.contains(&format!("so {option} would change nothing"))
                && err.contains(&format!("quirk-observe observe EVENTS {option}")),
            "{err}"
        );
        assert!(o.stdout.is_empty());
    };
    let select = [
        "select",
        "--window",
        "1900:2100",
        "--signal",
        s,
        "--background",
        b,
    ];
    for (option, value) in [
        ("--jet-r", "0.4"),
        ("--jet-eta-max", "1"),
        ("--jet-pt-min", "30"),
        ("--track-pt-min", "1"),
        ("--track-eta-max", "2"),
    ] {
        let mut args = select.to_vec();
        args.extend([option, value]);
        refused(&run(&args), s, option);
    }
    // a background CSV too, in window and plot; an event file still takes the options
    let o = run(&[
        "select",
        "--window",
        "1900:2100",
        "--signal",
        ev,
        "--signal-xsec",
        "1",
        "--background",
        b,
        "--jet-eta-max",
        "1",
    ]);
    refused(&o, b, "--jet-eta-max");
    let o = run(&["window", s, "--mass", "1000", "--track-pt-min", "1"]);
    refused(&o, s, "--track-pt-min");
    let o = run(&[
        "plot",
        "--signal",
        ev,
        "--background",
        s,
        "-o",
        plots,
        "--jet-r",
        "0.4",
    ]);
    refused(&o, s, "--jet-r");
    assert!(!Path::new(plots).exists());
    let o = run(&["plot", "--signal", ev, "-o", plots, "--jet-r", "0.4"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // the defaults work with CSVs, and the table does not claim this run's |eta| cut for them
    let o = run(&select);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains("Preselection: >= 2 jets with pT > 150 GeV and |eta| as in the observables CSVs (their jet and track cuts, not this run's), |y*| < 0.6"),
        "{text}"
    );
    let o = run(&["window", s, "--mass", "1000"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

#[test]
fn binary_errors_and_exit_codes() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // malformed input: 2, naming file and line
    std::fs::write(
        d.join("bad.csv"),
        "event,px,py,pz,e\n1,1,2,3,4\n1,1,2,oops,4\n",
    )
    .unwrap();
    let out = bin()
        .args(["observe", d.join("bad.csv").to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("bad.csv:3") && err.contains("oops"), "{err}");
    // missing file: 4
    let out = bin()
        .args(["observe", d.join("nope.hepmc").to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(4));
    // bad flags: 1
    let out = bin()
        .args(["model", "--masses", "x", "--lambdas", "1"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let out = bin()
        .args(["observe", "x", "--jet-r", "-1"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let out = bin().args(["--help"]).output().unwrap();
    assert_eq!(out.status.code(), Some(0));
    assert!(String::from_utf8_lossy(&out.stdout).contains("Examples:"));
    // an unrecognised input: 2
    std::fs::write(d.join("junk.txt"), "hello world\n").unwrap();
    let out = bin()
        .args(["observe", d.join("junk.txt").to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
}

/// Every floating-point option is checked before anything is read: NaN, infinities, a
/// non-positive mass, luminosity or cross section, efficiencies and fractions outside (0, 1]
/// are usage errors naming the flag (they gave NaN or nonsense results with exit 0).
#[test]
fn binary_refuses_option_values_that_are_not_meaningful() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    write_sample(&d.join("sig.csv"), 20, 60, 21);
    write_sample(&d.join("bkg.csv"), 20, 10, 22);
    let (sig, bkg) = (d.join("sig_obs.csv"), d.join("bkg_obs.csv"));
    observe_to(&[path_str(&d.join("sig.csv")), "--xsec", "0.5"], &sig);
    observe_to(&[path_str(&d.join("bkg.csv")), "--xsec", "1000"], &bkg);
    let table = d.join("sig.csv");
    let (s, b, t) = (path_str(&sig), path_str(&bkg), path_str(&table));
    let out = d.join("o.csv");
    let o = path_str(&out);
    let select = |extra: &[&'static str]| -> Vec<String> {
        let mut v: Vec<String> = ["select", "--signal", s, "--window", "1900:3500"]
            .iter()
            .chain(&["--background", b])
            .map(|a| a.to_string())
            .collect();
        v.extend(extra.iter().map(|a| a.to_string()));
        v
    };
    let owned = |args: &[&str]| -> Vec<String> { args.iter().map(|a| a.to_string()).collect() };
    let cases: Vec<(Vec<String>, &str)> = vec![
        (
            owned(&["window", s, "--mass", "nan"]),
            "--mass must be a positive number of GeV, found NaN",
        ),
        (
            owned(&["window", s, "--mass", "0"]),
            "--mass must be a positive number of GeV, found 0",
        ),
        (
            owned(&["window", s, "--mass", "1000", "--fraction", "1.5"]),
            "--fraction must be in (0, 1], found 1.5",
        ),
        (
            owned(&["window", s, "--mass", "1000", "--ystar-max", "nan"]),
            "--ystar-max must be a positive number, found NaN",
        ),
        (
            select(&["--lumi", "nan"]),
            "--lumi must be a positive number of fb^-1, found NaN",
        ),
        (
            select(&["--lumi=-1"]),
            "--lumi must be a positive number of fb^-1, found -1",
        ),
        (
            select(&["--eff-b", "2"]),
            "--eff-b must be in (0, 1], found 2",
        ),
        (
            select(&["--eff-b", "0.02,nan"]),
            "--eff-b must be in (0, 1], found NaN",
        ),
        (
            select(&["--signal-xsec", "inf"]),
            "--signal-xsec must be a positive number of pb, found inf",
        ),
        (
            select(&["--background-xsec=-1"]),
            "--background-xsec must be a positive number of pb, found -1",
        ),
        (
            select(&["--mjj-min", "nan"]),
            "--mjj-min must be a number of GeV >= 0, found NaN",
        ),
        (
            select(&["--presel-jet-pt=-5"]),
            "--presel-jet-pt must be a number of GeV >= 0, found -5",
        ),
        (
            select(&["--jet-eta-max", "inf"]),
            "--jet-eta-max must be a positive number, found inf",
        ),
        (
            owned(&["observe", t, "--xsec", "nan", "-o", o]),
            "--xsec must be a positive number of pb, found NaN",
        ),
        (
            owned(&["observe", t, "--track-pt-min", "nan", "-o", o]),
            "--track-pt-min must be a number of GeV >= 0, found NaN",
        ),
        (
            owned(&["jets", t, "--ptmin", "nan"]),
            "--ptmin must be a number of GeV >= 0, found NaN",
        ),
        (
            owned(&[
                "plot",
                "--signal",
                s,
                "--background",
                b,
                "--background-xsec",
                "nan",
            ]),
            "--background-xsec must be a positive number of pb, found NaN",
        ),
        (
            owned(&["model", "--masses", "1000,inf", "--lambdas", "10"]),
            "--masses must be a positive number of GeV, found inf",
        ),
        (
            owned(&[
                "model",
                "--masses",
                "1000",
                "--lambdas",
                "10",
                "--ekin",
                "nan",
            ]),
            "--ekin must be a number of GeV >= 0, found NaN",
        ),
        (
            owned(&[
                "model",
                "--masses",
                "1000",
                "--lambdas",
                "10",
                "--efrac",
                "nan",
            ]),
            "--efrac must be in [0, 1], found NaN",
        ),
    ];
    for (args, says) in &cases {
        let r = bin().args(args).current_dir(d).output().unwrap();
        let err = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(1), "{args:?}: {err}");
        assert_eq!(err, format!("quirk-observe: {says}\n"), "{args:?}");
        assert!(r.stdout.is_empty(), "{args:?}");
        assert!(!out.exists(), "{args:?}");
    }
}

/// `plot --bins` outside 1..=10000 is a usage error naming the option and its range, before
/// anything is read or written: 0 was silently taken as 1.
#[test]
fn binary_plot_refuses_bins_outside_its_range() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let sample = d.join("s.csv");
    write_sample(&sample, 5, 3, 3);
    let plots = d.join("plots");
    let (s, p) = (path_str(&sample), path_str(&plots));
    for bins in ["0", "10001"] {
        let r = bin()
            .args(["plot", "--signal", s, "--bins", bins, "-o", p])
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(1), "--bins {bins}: {err}");
        assert!(
            err.contains(&format!("'--bins <BINS>': {bins} is not in 1..=10000")),
            "--bins {bins}: {err}"
        );
        assert!(!plots.exists(), "--bins {bins} wrote plots");
    }
    let r = bin()
        .args(["plot", "--signal", s, "--bins", "1", "-o", p])
        .output()
        .unwrap();
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let csv = std::fs::read_to_string(plots.join("histograms.csv")).unwrap();
    assert!(csv.lines().count() > 1, "{csv}");
}

/// One NaN event weight is refused by window, plot and select alike, naming the file and the
/// row (observables CSV) or the event (event file); it made window print a wrong region and
/// plot write empty histograms, with exit 0.
#[test]
fn binary_refuses_a_nan_event_weight_in_window_plot_and_select() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    write_sample(&d.join("sig.csv"), 12, 40, 31);
    write_sample(&d.join("bkg.csv"), 12, 10, 32);
    let (sig, bkg) = (d.join("sig_obs.csv"), d.join("bkg_obs.csv"));
    observe_to(&[path_str(&d.join("sig.csv")), "--xsec", "0.5"], &sig);
    observe_to(&[path_str(&d.join("bkg.csv")), "--xsec", "1000"], &bkg);
    // the observables CSV with the weight of its 5th row (line 6) set to nan
    let text = std::fs::read_to_string(&sig).unwrap();
    let col = text
        .lines()
        .next()
        .unwrap()
        .split(',')
        .position(|c| c == "weight")
        .unwrap();
    let mut edited = String::new();
    for (k, line) in text.lines().enumerate() {
        let mut fields: Vec<&str> = line.split(',').collect();
        if k == 5 {
            fields[col] = "nan";
        }
        edited.push_str(&fields.join(","));
        edited.push('\n');
    }
    let nan_csv = d.join("sig_nan.csv");
    std::fs::write(&nan_csv, edited).unwrap();
    // the particle table with a weight column, event 3's weight nan
    let table = std::fs::read_to_string(d.join("sig.csv")).unwrap();
    let mut weighted = String::new();
    for (k, line) in table.lines().enumerate() {
        weighted.push_str(line);
        weighted.push_str(match (k, line.split(',').next()) {
            (0, _) => ",weight\n",
            (_, Some("3")) => ",nan\n",
            _ => ",1\n",
        });
    }
    let nan_events = d.join("sig_nan_events.csv");
    std::fs::write(&nan_events, weighted).unwrap();
    let b = path_str(&bkg);
    for (input, place) in [
        (path_str(&nan_csv), ":6 (event 5)"),
        (path_str(&nan_events), " (event 3)"),
    ] {
        let says = format!(
            "quirk-observe: {input}{place}: the event weight is NaN: the sample is normalised by its sum of weights, so every weight must be a finite number\n"
        );
        let plots = d.join("plots");
        let plots = path_str(&plots);
        let runs: [Vec<&str>; 4] = [
            vec!["window", input, "--mass", "1000"],
            vec!["plot", "--signal", input, "--background", b, "-o", plots],
            vec!["plot", "--background", input, "-o", plots],
            vec![
                "select",
                "--signal",
                input,
                "--window",
                "1900:3500",
                "--background",
                b,
            ],
        ];
        for args in runs {
            let r = bin().args(&args).output().unwrap();
            let err = String::from_utf8_lossy(&r.stderr);
            assert_eq!(r.status.code(), Some(2), "{args:?}: {err}");
            assert_eq!(err, says, "{args:?}");
            assert!(r.stdout.is_empty(), "{args:?}");
        }
        assert!(!d.join("plots").join("histograms.csv").exists());
    }
}

/// Standard input given twice, in one sample or in two, is a usage error before anything is
/// read (the second reader would get the middle of the stream).
#[test]
fn binary_refuses_standard_input_given_twice() {
    let cases: [&[&str]; 7] = [
        &["observe", "-", "-"],
        &["join", "-", "-"],
        &["window", "-", "-", "--mass", "1000"],
        &[
            "select",
            "--signal",
            "-",
            "--signal",
            "-",
            "--background",
            "b.csv",
            "--mass",
            "1000",
        ],
        &[
            "select",
            "--signal",
            "-",
            "--background",
            "-",
            "--mass",
            "1000",
        ],
        &["plot", "--signal", "-", "-"],
        &["plot", "--signal", "-", "--background", "-"],
    ];
    for args in cases {
        let out = bin().args(args).stdin(Stdio::piped()).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{args:?}: {err}");
        assert_eq!(
            err, "quirk-observe: standard input ('-') is given twice: it can be read only once\n",
            "{args:?}"
        );
    }
}

/// An output that is one of the inputs (by name or through a symlink) is a usage error before
/// anything is written, for every command that writes a file; the input keeps its bytes.
#[test]
fn binary_refuses_an_output_that_is_an_input() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let sample = d.join("s.csv");
    write_sample(&sample, 5, 3, 3);
    let obs = d.join("obs.csv");
    observe_to(&[path_str(&sample)], &obs);
    let plots = d.join("plots");
    std::fs::create_dir(&plots).unwrap();
    let in_plots = plots.join("histograms.csv");
    std::fs::copy(&sample, &in_plots).unwrap();
    let link = d.join("link.csv");
    std::os::unix::fs::symlink(&sample, &link).unwrap();
    let (s, o, p) = (path_str(&sample), path_str(&obs), path_str(&in_plots));
    let l = path_str(&link);
    let cases: Vec<(Vec<&str>, &str, &str)> = vec![
        (vec!["observe", s, "-o", s], s, s),
        (vec!["observe", o, s, "-o", l], l, s),
        (vec!["join", o, "-o", o], o, o),
        (vec!["jets", s, "-o", l], l, s),
        (
            vec![
                "select",
                "--signal",
                o,
                "--background",
                s,
                "--mass",
                "1000",
                "--csv",
                s,
            ],
            s,
            s,
        ),
        (vec!["plot", "--signal", p, "-o", path_str(&plots)], p, p),
    ];
    let before: Vec<Vec<u8>> = [&sample, &obs, &in_plots]
        .iter()
        .map(|f| std::fs::read(f).unwrap())
        .collect();
    for (args, output, input) in &cases {
        let out = bin().args(args).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{args:?}: {err}");
        assert_eq!(
            err,
            format!(
                "quirk-observe: the output '{output}' is the input '{input}'; write to another file\n"
            ),
            "{args:?}"
        );
        for (f, bytes) in [&sample, &obs, &in_plots].iter().zip(&before) {
            assert_eq!(&std::fs::read(f).unwrap(), bytes, "{args:?}: {f:?} changed");
        }
        assert_eq!(
            std::fs::read_dir(&plots).unwrap().count(),
            1,
            "{args:?} wrote plots"
        );
    }
}

/// Standard error that cannot be written (`2>/dev/full`) changes no exit code: the summary
/// line of a finished run and the message of bad input are lost, the codes stay 0 and 2
/// (eprintln! panicked with 101).
#[test]
fn binary_exit_codes_do_not_depend_on_a_writable_standard_error() {
    if !Path::new("/dev/full").exists() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    write_sample(&d.join("s.csv"), 5, 3, 3);
    std::fs::write(d.join("bad.csv"), "event,px,py,pz,e\n1,1,2,oops,4\n").unwrap();
    let out = d.join("o.csv");
    for (input, code) in [("s.csv", 0), ("bad.csv", 2)] {
        let full = std::fs::OpenOptions::new()
            .write(true)
            .open("/dev/full")
            .unwrap();
        let status = bin()
            .args(["observe", path_str(&d.join(input)), "-o", path_str(&out)])
            .stderr(full)
            .status()
            .unwrap();
        assert_eq!(status.code(), Some(code), "{input}");
    }
    assert!(std::fs::read_to_string(&out).unwrap().lines().count() == 6);
}

#[test]
fn binary_ends_quietly_on_a_closed_pipe() {
    let dir = tempfile::tempdir().unwrap();
    write_sample(&dir.path().join("s.csv"), 400, 50, 4);
    let mut child = bin()
        .args(["observe", dir.path().join("s.csv").to_str().unwrap()])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take()); // the reader goes away at once
    let out = child.wait_with_output().unwrap();
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        out.stderr.is_empty(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// Truth-level HepMC from the corpus (needs the HepMC2 reader of another branch).
#[test]
fn corpus_hepmc_gives_one_row_per_event() {
    let Some(corpus) = common::corpus_dir() else {
        return;
    };
    let path = corpus.join("hepmc3-tests/inputIO6.hepmc");
    let out = bin()
        .args(["observe", path.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    assert_eq!(text.lines().count(), 1 + 9);
    // Pythia events have tracks
    assert!(text
        .lines()
        .skip(1)
        .all(|l| !l.contains(",nan,nan,nan,nan") || l.contains(",0,")));
}

fn observe_to(args: &[&str], out: &Path) -> std::process::Output {
    let o = bin()
        .arg("observe")
        .args(args)
        .arg("-o")
        .arg(out)
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "observe {args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    o
}

fn path_str(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// `observe --chunk I/N` for every I, joined by `join`, is byte for byte the
/// single run, for inputs counted by a scan (HepMC) and by a full read
/// (particle table, Delphes object table), and for N above the event count.
#[test]
fn binary_observe_chunks_join_to_the_single_run() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    write_sample(&d.join("table.csv"), 23, 30, 5);
    let fixtures = Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures");
    let inputs = [
        fixtures.join("qcd_dijet.hepmc2.gz"),
        d.join("table.csv"),
        fixtures.join("delphes/events.csv"),
    ];
    for input in &inputs {
        let single = d.join("single.csv");
        observe_to(&[path_str(input)], &single);
        let whole = std::fs::read(&single).unwrap();
        let rows = whole.iter().filter(|&&b| b == b'\n').count() - 1;
        assert!(rows > 0, "{input:?}");
        for n in [1usize, 2, 3, 7, rows + 3] {
            let mut parts = Vec::new();
            let mut counted = 0;
            for i in 1..=n {
                let part = d.join(format!("part{i}.csv"));
                let o = observe_to(&[path_str(input), "--chunk", &format!("{i}/{n}")], &part);
                let text = std::fs::read_to_string(&part).unwrap();
                let here = text.lines().count() - 1;
                // chunk i holds events floor((i-1)T/n) .. floor(iT/n)
                assert_eq!(here, i * rows / n - (i - 1) * rows / n, "{input:?} {i}/{n}");
                assert!(String::from_utf8_lossy(&o.stderr).contains(&format!("chunk {i}/{n}")));
                counted += here;
                parts.push(part);
            }
            assert_eq!(counted, rows);
            let joined = d.join("joined.csv");
            let st = bin()
                .arg("join")
                .args(&parts)
                .arg("-o")
                .arg(&joined)
                .output()
                .unwrap();
            assert!(st.status.success());
            assert_eq!(
                std::fs::read(&joined).unwrap(),
                whole,
                "{input:?}: {n} chunks joined differ from the single run"
            );
        }
    }
    // chunks after --max-events split the first M events
    let fixture = path_str(&inputs[0]);
    let first = d.join("first20.csv");
    observe_to(&[fixture, "--max-events", "20"], &first);
    let a = d.join("a.csv");
    let b = d.join("b.csv");
    observe_to(&[fixture, "--max-events", "20", "--chunk", "1/2"], &a);
    observe_to(&[fixture, "--max-events", "20", "--chunk", "2/2"], &b);
    let joined = d.join("ab.csv");
    assert!(bin()
        .args(["join", path_str(&a), path_str(&b), "-o", path_str(&joined)])
        .status()
        .unwrap()
        .success());
    assert_eq!(
        std::fs::read(&joined).unwrap(),
        std::fs::read(&first).unwrap()
    );
}

/// A sample given as several files (the chunks) gives the same yield table
/// and histograms as the single file: counts are summed, then normalised.
/// The chunks given as separate samples would each be normalised to the full
/// cross section, so that answer must differ.
#[test]
fn binary_select_and_plot_combine_chunk_files_as_one_sample() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    write_sample(&d.join("sig.csv"), 40, 150, 11);
    write_sample(&d.join("bkg.csv"), 90, 10, 12);
    let sig = d.join("sig_obs.csv");
    let bkg = d.join("bkg_obs.csv");
    observe_to(&[path_str(&d.join("sig.csv")), "--xsec", "0.5"], &sig);
    observe_to(&[path_str(&d.join("bkg.csv")), "--xsec", "1000"], &bkg);
    // `observe --chunk I/N` of `name.csv` for every I: the part files, in order
    let parts = |name: &str, xsec: &str, n: usize| -> Vec<String> {
        let input = d.join(format!("{name}.csv"));
        (1..=n)
            .map(|i| {
                let p = d.join(format!("{name}_{i}.csv"));
                let chunk = format!("{i}/{n}");
                observe_to(&[path_str(&input), "--xsec", xsec, "--chunk", &chunk], &p);
                p.to_str().unwrap().to_string()
            })
            .collect()
    };
    let sig_parts = parts("sig", "0.5", 3);
    let bkg_parts = parts("bkg", "1000", 4);
    let table = |signal: &[String], background: &[Vec<String>]| -> String {
        let mut c = bin();
        c.args([
            "select",
            "--mass",
            "1500",
            "--window",
            "2500:3500",
            "--csv",
            "-",
        ]);
        c.args(["--label", "sig"]).arg("--signal").args(signal);
        for b in background {
            c.arg("--background").args(b);
        }
        let o = c.output().unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        String::from_utf8(o.stdout).unwrap()
    };
    let single = table(
        &[sig.to_str().unwrap().into()],
        &[vec![bkg.to_str().unwrap().into()]],
    );
    let combined = table(&sig_parts, std::slice::from_ref(&bkg_parts));
    // labels of the background differ (bkg_obs vs bkg): compare with them removed
    let strip = |t: &str| t.replace("bkg_obs", "B").replace("bkg", "B");
    assert_eq!(strip(&single), strip(&combined));
    let separate: Vec<Vec<String>> = bkg_parts.iter().map(|p| vec![p.clone()]).collect();
    assert_ne!(strip(&single), strip(&table(&sig_parts, &separate)));

    let plot = |out: &str, signal: &[String], background: &[String]| -> Vec<u8> {
        let o = bin()
            .args([
                "plot",
                "--label",
                "s",
                "--background-label",
                "b",
                "--signal",
            ])
            .args(signal)
            .arg("--background")
            .args(background)
            .args(["-o", path_str(&d.join(out))])
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        std::fs::read(d.join(out).join("histograms.csv")).unwrap()
    };
    assert_eq!(
        plot(
            "p1",
            &[sig.to_str().unwrap().into()],
            &[bkg.to_str().unwrap().into()]
        ),
        plot("p2", &sig_parts, &bkg_parts)
    );
    // window: the 68% rule on the chunks is the rule on the whole
    let window = |files: &[String]| {
        let o = bin()
            .args(["window", "--mass", "1000"])
            .args(files)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        o.stdout
    };
    assert_eq!(window(&[sig.to_str().unwrap().into()]), window(&sig_parts));
}

#[test]
fn binary_chunk_and_join_errors() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    write_sample(&d.join("t.csv"), 5, 3, 3);
    // standard input cannot be counted and read again
    let mut child = bin()
        .args(["observe", "-", "--chunk", "1/2"])
        .stdin(Stdio::piped())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdin.take());
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("standard input"));
    for bad in ["0/2", "3/2", "x/2", "1/0"] {
        let o = bin()
            .args(["observe", path_str(&d.join("t.csv")), "--chunk", bad])
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(1), "--chunk {bad}");
    }
    // join takes only observables CSVs, and writes nothing on failure
    let out = d.join("j.csv");
    let o = bin()
        .args(["join", path_str(&d.join("t.csv")), "-o", path_str(&out)])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("observables CSV"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(!out.exists());
}

/// `join` of chunks out of order or given twice was accepted silently (event numbers going
/// down or repeating in the joined file): a first event number not above the last of the
/// input before is refused, naming the file and row, unless --any-order.
#[test]
fn binary_join_refuses_chunks_out_of_order_or_twice() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    write_sample(&d.join("t.csv"), 6, 3, 4); // events 1..=6
    let (p1, p2) = (d.join("p1.csv"), d.join("p2.csv"));
    observe_to(&[path_str(&d.join("t.csv")), "--chunk", "1/2"], &p1);
    observe_to(&[path_str(&d.join("t.csv")), "--chunk", "2/2"], &p2);
    let out = d.join("j.csv");
    let join = |inputs: &[&std::path::PathBuf], extra: &[&str]| {
        bin()
            .arg("join")
            .args(inputs)
            .args(["-o", path_str(&out)])
            .args(extra)
            .output()
            .unwrap()
    };
    let o = join(&[&p1, &p2], &[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    std::fs::remove_file(&out).unwrap();
    for (inputs, number, previous, file) in [
        ([&p2, &p1], 1, 6, &p2), // out of order
        ([&p1, &p1], 1, 3, &p1), // twice
    ] {
        let o = join(&inputs, &[]);
        assert_eq!(o.status.code(), Some(2));
        let err = String::from_utf8_lossy(&o.stderr);
        let expected = format!(
            "p1.csv:2 (event 1): event number {number} after event {previous}, the last of {}",
            path_str(file)
        );
        assert!(
            err.contains(&expected) && err.contains("--any-order"),
            "{err}"
        );
        assert!(!out.exists());
    }
    let o = join(&[&p2, &p1], &["--any-order"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(std::fs::read_to_string(&out).unwrap().lines().count(), 7);
}

#[test]
fn binary_plot_creates_its_directory_but_not_missing_parents() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let sample = d.join("s.csv");
    write_sample(&sample, 5, 3, 3);
    let s = path_str(&sample);
    let nested = d.join("no").join("such").join("dir");
    let r = bin()
        .args(["plot", "--signal", s, "-o", path_str(&nested)])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(4), "{err}");
    assert!(err.contains("does not exist"), "{err}");
    assert!(!d.join("no").exists(), "a missing parent was created");
    // the directory itself is made when its parent exists, and reused after
    let plots = d.join("plots");
    for _ in 0..2 {
        let r = bin()
            .args(["plot", "--signal", s, "-o", path_str(&plots)])
            .output()
            .unwrap();
        assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    }
    assert!(plots.join("n_tracks.svg").is_file());
}

#[test]
fn binary_a_gzip_input_cut_in_its_first_block_is_bad_input() {
    use std::io::Write as _;
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let sample = d.join("s.csv");
    write_sample(&sample, 40, 30, 4);
    let mut gz = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::default());
    gz.write_all(&std::fs::read(&sample).unwrap()).unwrap();
    let full = gz.finish().unwrap();
    let cut = d.join("cut.csv.gz");
    // (cut inside the first block: the type detection reads nothing whole)
    std::fs::write(&cut, &full[..60]).unwrap();
    let r = bin()
        .args(["observe", path_str(&cut), "-o", "-"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(2), "{err}");
    assert!(err.contains("cut.csv.gz"), "{err}");
    assert!(err.contains("gzip"), "{err}");
}
