//! The merge on hand-built events: quirk detection, conservation at every
//! vertex written, charge, the scalar tree following the diquirk, determinism.

use quirk_merge::event::{Event, Particle, Vertex};
use quirk_merge::kinematics::FourVector;
use quirk_merge::merge::{
    find_quirk_pair, find_scalar, vertex_violation, JetsEvent, MergeConfig, Merger, INVISIBLE_PID,
};
use quirk_merge::pdg;
use quirk_merge::pipeline::{run_merge, MergeJob};
use quirk_merge::radiation::{Pi0Mode, RadiationConfig};

/// g g -> q' q'bar (id 8, m = 1000) with a boost along z and some pT.
fn production(m: f64, p: [f64; 3]) -> Event {
    let mut ev = Event::new();
    let q = FourVector::from_p3_mass(p[0], p[1], p[2], m);
    let qb = FourVector::from_p3_mass(-p[0] + 30.0, -p[1], p[2] * 0.3, m);
    let tot = q + qb;
    // incoming gluons with the total momentum (massless, along z only approximately)
    let e1 = 0.5 * (tot.e + tot.pz);
    let e2 = 0.5 * (tot.e - tot.pz);
    let mut g1 = Particle::new(21, 21, FourVector::new(0.0, 0.0, e1, e1), 0.0);
    g1.flows.push((1, 501));
    g1.flows.push((2, 502));
    let mut g2 = Particle::new(
        21,
        21,
        FourVector::new(tot.px, tot.py, -e2, e2 + tot.pt2() / (2.0 * e2)),
        0.0,
    );
    g2.flows.push((1, 502));
    g2.flows.push((2, 503));
    let g1 = ev.add_particle(g1);
    let g2 = ev.add_particle(g2);
    let v = ev.add_vertex(Vertex::default());
    ev.add_incoming(v, g1);
    ev.add_incoming(v, g2);
    let mut pq = Particle::new(8, 1, q, m);
    pq.flows.push((1, 501));
    let mut pqb = Particle::new(-8, 1, qb, m);
    pqb.flows.push((2, 503));
    let a = ev.add_particle(pq);
    let b = ev.add_particle(pqb);
    ev.add_outgoing(v, a);
    ev.add_outgoing(v, b);
    ev.weights.push(1.5);
    ev
}

/// A scalar of mass ms moving along x decaying to g g, each gluon to two hadrons.
fn jets_event(ms: f64) -> Event {
    let mut ev = Event::new();
    let s = FourVector::from_p3_mass(200.0, 0.0, -500.0, ms);
    let sid = ev.add_particle(Particle::new(35, 22, s, ms));
    let v0 = ev.add_vertex(Vertex::default());
    ev.add_outgoing(v0, sid);
    // a beam-like incoming for v0 so the tree has a parent
    let b = ev.add_particle(Particle::new(2212, 4, s, ms));
    ev.add_incoming(v0, b);
    let vd = ev.add_vertex(Vertex {
        position: FourVector::new(0.0, 0.0, 0.0, 0.0),
        ..Default::default()
    });
    ev.add_incoming(vd, sid);
    let half = 0.5 * ms;
    let g_rest = [
        FourVector::new(half * 0.6, half * 0.8, 0.0, half),
        FourVector::new(-half * 0.6, -half * 0.8, 0.0, half),
    ];
    for g in g_rest {
        let glab = g.boost(s.boost_to_lab());
        let gid = ev.add_particle(Particle::new(21, 2, glab, 0.0));
        ev.add_outgoing(vd, gid);
        let vh = ev.add_vertex(Vertex {
            position: FourVector::new(0.1, 0.0, 0.2, 0.3),
            ..Default::default()
        });
        ev.add_incoming(vh, gid);
        // a collinear split into two photons conserves four-momentum exactly
        for frac in [0.3, 0.7] {
            let hid = ev.add_particle(Particle::new(22, 1, glab * frac, 0.0));
            ev.add_outgoing(vh, hid);
        }
    }
    ev
}

fn config(efrac: f64) -> MergeConfig {
    MergeConfig {
        efrac,
        radiation: RadiationConfig {
            temperature: 0.150,
            pi0: Pi0Mode::Decay,
        },
        seed: 42,
        ..Default::default()
    }
}

#[test]
fn detects_the_quirk_pair_and_the_scalar() {
    let ev = production(1000.0, [100.0, 50.0, 300.0]);
    let pair = find_quirk_pair(&ev, None).expect("pair");
    assert_eq!(pair.pid, 8);
    assert_eq!(ev.particle(pair.quirk).pdg_id, 8);
    assert_eq!(ev.particle(pair.antiquirk).pdg_id, -8);
    assert!(find_quirk_pair(&ev, Some(6)).is_err());
    let j = jets_event(2000.0);
    let s = find_scalar(&j, None).expect("scalar");
    assert_eq!(j.particle(s).pdg_id, 35);
}

#[test]
fn no_quirk_pair_is_an_error_naming_the_event() {
    let mut ev = production(1000.0, [100.0, 50.0, 300.0]);
    ev.particles[3].pdg_id = 8; // two quirks, no antiquirk
    let mut m = Merger::new(config(0.5)).unwrap();
    let mut out = Event::new();
    let e = m
        .merge_event(0, &ev, None, &mut out, "file.lhe (event 7)")
        .unwrap_err();
    let msg = e.to_string();
    assert!(
        msg.contains("file.lhe (event 7)") && msg.contains("pair"),
        "{msg}"
    );
}

/// A quirk that decays (its last copy ends in a vertex with outgoing
/// particles) is not merged: its daughters carry its energy already, and the
/// annihilation would count it twice in the final state. The error names the
/// event, the particle, its id and its daughters, and doubts the quirk id.
#[test]
fn a_quirk_that_decays_is_an_error_naming_the_event_and_the_particle() {
    let mut ev = production(1000.0, [100.0, 50.0, 300.0]);
    let q = ev.particles[2].momentum;
    ev.particles[2].status = 2;
    let vd = ev.add_vertex(Vertex::default());
    ev.add_incoming(vd, quirk_merge::event::ParticleId(2));
    for frac in [0.4, 0.6] {
        let d = ev.add_particle(Particle::new(6, 1, q * frac, 0.0));
        ev.add_outgoing(vd, d);
    }
    for (pid, says) in [
        (None, "(is it a quirk? give --quirk-pid)"),
        (Some(8), "(is --quirk-pid 8 the quirk's id?)"),
    ] {
        let mut m = Merger::new(MergeConfig {
            quirk_pid: pid,
            ..config(0.5)
        })
        .unwrap();
        let mut out = Event::new();
        let e = m
            .merge_event(0, &ev, None, &mut out, "file.hepmc (event 3)")
            .unwrap_err();
        assert!(
            matches!(e, quirk_merge::Error::Event { .. }),
            "not an event error: {e:?}"
        );
        let msg = e.to_string();
        assert!(
            msg.contains("file.hepmc (event 3): particle 3 (id 8), taken for the quirk, decays into 2 particles")
                && msg.contains(says),
            "{msg}"
        );
    }
}

#[test]
fn every_written_vertex_conserves_four_momentum() {
    for efrac in [0.0, 0.2, 1.0] {
        let prod = production(1000.0, [120.0, -40.0, 800.0]);
        let jets = jets_event(2000.0);
        let mut m = Merger::new(config(efrac)).unwrap();
        let mut out = Event::new();
        let r = m
            .merge_event(
                3,
                &prod,
                Some(JetsEvent::new(&jets, "jets.hepmc", 1)),
                &mut out,
                "t",
            )
            .unwrap();
        out.check_links().unwrap();
        assert!(
            r.max_violation < 1e-12,
            "efrac {efrac}: violation {}",
            r.max_violation
        );
        for v in 0..out.vertices.len() {
            if out.vertices[v].incoming.is_empty() {
                continue;
            }
            let viol = vertex_violation(&out, quirk_merge::VertexId(v as u32));
            // the production vertex of the hand-built event conserves only approximately
            if v == 0 {
                continue;
            }
            assert!(viol < 1e-11, "efrac {efrac} vertex {v}: {viol}");
        }
        // quirks are status 2 and end in the same vertex
        let pair = find_quirk_pair(&prod, None).unwrap();
        let vq = out.particle(pair.quirk).end_vertex.unwrap();
        assert_eq!(out.particle(pair.antiquirk).end_vertex, Some(vq));
        assert_eq!(out.particle(pair.quirk).status, 2);
        // net charge of the pions is zero
        let charge: i32 = out
            .vertex(vq)
            .outgoing
            .iter()
            .map(|&p| out.particle(p))
            .filter(|p| p.pdg_id.abs() == 211 || p.pdg_id == 111)
            .map(|p| pdg::charge3(p.pdg_id).unwrap())
            .sum();
        assert_eq!(charge, 0);
        // one invisible record; at E_frac = 1 with a scalar of mass 2m its energy is
        // zero (or the rounding of the scalar's mass) and it may be left out
        let inv: Vec<_> = out
            .vertex(vq)
            .outgoing
            .iter()
            .filter(|&&p| out.particle(p).pdg_id == INVISIBLE_PID)
            .collect();
        if efrac < 1.0 {
            assert_eq!(inv.len(), 1);
        } else {
            assert!(inv.len() <= 1);
        }
        assert!(!r.budget_reduced, "a scalar of mass 2m reduces no budget");
        for &&p in &inv {
            let q = out.particle(p).momentum;
            assert!(q.e > 0.0 && q.m2() >= 0.0, "efrac {efrac}: invisible {q:?}");
        }
        // every particle on shell against its generated mass
        for p in &out.particles[4..] {
            if p.pdg_id == INVISIBLE_PID {
                continue;
            }
            // compare m^2 relative to E^2: the precision a boosted four-vector keeps
            let rel = (p.momentum.m2() - p.mass * p.mass).abs() / (p.momentum.e * p.momentum.e);
            assert!(
                rel < 1e-12,
                "pdg {} mass {} vs {}",
                p.pdg_id,
                p.momentum.mass(),
                p.mass
            );
        }
    }
}

#[test]
fn the_scalar_rests_in_the_diquirk_frame() {
    let prod = production(1000.0, [300.0, 10.0, -900.0]);
    let jets = jets_event(2000.0);
    let mut m = Merger::new(config(0.6)).unwrap();
    let mut out = Event::new();
    m.merge_event(
        0,
        &prod,
        Some(JetsEvent::new(&jets, "jets.hepmc", 1)),
        &mut out,
        "t",
    )
    .unwrap();
    let pair = find_quirk_pair(&prod, None).unwrap();
    let p_pair = prod.particle(pair.quirk).momentum + prod.particle(pair.antiquirk).momentum;
    let vq = out.particle(pair.quirk).end_vertex.unwrap();
    let s = out
        .vertex(vq)
        .outgoing
        .iter()
        .map(|&p| out.particle(p))
        .find(|p| p.pdg_id == 35)
        .unwrap();
    assert_eq!(s.status, 2);
    let s_rest = s.momentum.boost(p_pair.boost_to_rest());
    assert!(
        s_rest.p() < 1e-9 * s_rest.e,
        "scalar moves in the pair frame: {:?}",
        s_rest
    );
    assert!((s_rest.e - 2000.0).abs() < 1e-9 * 2000.0);
    // the decay products follow: their sum equals the scalar
    let final_from_tree: FourVector = out
        .particles
        .iter()
        .filter(|p| {
            p.status == 1
                && p.production_vertex.is_some_and(|v| {
                    out.vertex(v)
                        .incoming
                        .iter()
                        .any(|&i| out.particle(i).pdg_id == 21)
                })
        })
        .map(|p| p.momentum)
        .sum();
    assert!((final_from_tree - s.momentum).max_abs() < 1e-9 * s.momentum.e);
}

#[test]
fn unshowered_gluons_are_colour_connected_and_back_to_back_in_the_pair_frame() {
    let prod = production(1000.0, [50.0, 0.0, 100.0]);
    let mut m = Merger::new(config(0.3)).unwrap();
    let mut out = Event::new();
    m.merge_event(5, &prod, None, &mut out, "t").unwrap();
    let gluons: Vec<&Particle> = out.particles[4..]
        .iter()
        .filter(|p| p.pdg_id == 21)
        .collect();
    assert_eq!(gluons.len(), 2);
    assert_eq!(gluons[0].flow(1), gluons[1].flow(2));
    assert_eq!(gluons[0].flow(2), gluons[1].flow(1));
    assert!(
        gluons[0].flow(1).unwrap() > 503,
        "new colour tags above the event's"
    );
    let p_pair = out.particles[2].momentum + out.particles[3].momentum;
    let sum = (gluons[0].momentum + gluons[1].momentum).boost(p_pair.boost_to_rest());
    assert!(sum.p() < 1e-9 * sum.e);
    assert!((sum.e - 2000.0).abs() < 1e-9 * 2000.0);
}

#[test]
fn same_seed_same_event_different_position_different_event() {
    let prod = production(1000.0, [120.0, -40.0, 800.0]);
    let jets = jets_event(2000.0);
    let mut m = Merger::new(config(1.0)).unwrap();
    let (mut a, mut b, mut c) = (Event::new(), Event::new(), Event::new());
    m.merge_event(
        11,
        &prod,
        Some(JetsEvent::new(&jets, "jets.hepmc", 1)),
        &mut a,
        "t",
    )
    .unwrap();
    m.merge_event(
        11,
        &prod,
        Some(JetsEvent::new(&jets, "jets.hepmc", 1)),
        &mut b,
        "t",
    )
    .unwrap();
    m.merge_event(
        12,
        &prod,
        Some(JetsEvent::new(&jets, "jets.hepmc", 1)),
        &mut c,
        "t",
    )
    .unwrap();
    // Debug text compares NaN fields (unset LHE lifetimes) as equal
    assert!(
        format!("{a:?}") == format!("{b:?}"),
        "same seed and position must give the same event"
    );
    assert!(
        format!("{a:?}") != format!("{c:?}"),
        "another position must give another event"
    );
}

#[test]
fn bad_flags_are_refused() {
    for (efrac, t) in [
        (-0.1, 0.15),
        (1.01, 0.15),
        (f64::NAN, 0.15),
        (0.5, 0.0),
        (0.5, -1.0),
        (0.5, f64::INFINITY),
    ] {
        let mut c = config(efrac);
        c.radiation.temperature = t;
        assert!(Merger::new(c).is_err(), "efrac {efrac} T {t}");
    }
}

/// The merged output obeys Delphes' rules in both HepMC formats and reads back.
#[test]
fn merged_output_obeys_the_delphes_rules() {
    use quirk_merge::io::{hepmc2, hepmc3, WriteOptions};
    let prod = production(1000.0, [120.0, -40.0, 800.0]);
    let jets = jets_event(2000.0);
    let mut m = Merger::new(config(1.0)).unwrap();
    let mut out = Event::new();
    m.merge_event(
        0,
        &prod,
        Some(JetsEvent::new(&jets, "jets.hepmc", 1)),
        &mut out,
        "t",
    )
    .unwrap();
    let run = quirk_merge::RunInfo::default();
    let mut w2 = hepmc2::Writer::new(Vec::new(), WriteOptions::default());
    w2.write_event(&out, &run).unwrap();
    let text2 = w2.finish(&run).unwrap();
    hepmc2::check_delphes_rules(&text2).unwrap();
    let mut w3 = hepmc3::Writer::new(Vec::new(), WriteOptions::default());
    w3.write_event(&out, &run).unwrap();
    let text3 = w3.finish(&run).unwrap();
    hepmc3::check_delphes_rules(&text3).unwrap();
    let mut r = hepmc2::Reader::new(&text2[..], "t").unwrap();
    let mut back = Event::new();
    assert!(r.read_event(&mut back).unwrap());
    assert_eq!(back.particles.len(), out.particles.len());
    assert_eq!(back.vertices.len(), out.vertices.len());
}

/// The pair's four-momentum, mass and E_kin (m = 1000) of a production event.
fn pair_of(prod: &Event) -> (FourVector, f64, f64) {
    let pair = find_quirk_pair(prod, None).unwrap();
    let p = prod.particle(pair.quirk).momentum + prod.particle(pair.antiquirk).momentum;
    let m_pair = p.mass();
    (p, m_pair, m_pair - 2000.0)
}

/// The particles leaving the annihilation vertex (the one the quirks end in).
fn annihilation_products<'a>(prod: &Event, out: &'a Event) -> Vec<&'a Particle> {
    let pair = find_quirk_pair(prod, None).unwrap();
    let v = out.particle(pair.quirk).end_vertex.unwrap();
    out.vertex(v)
        .outgoing
        .iter()
        .map(|&p| out.particle(p))
        .collect()
}

/// A jets sample's scalar heavier than 2m (the tail of its Breit-Wigner) at
/// E_frac = 1: the invisible particle used to get E = 2m - M_scalar < 0 in the
/// pair frame (E = -2.49 GeV in the audit). Now the pions get what the scalar
/// leaves, M - M_scalar, the event is counted as reduced, and the invisible
/// particle, with no energy left, is not written.
#[test]
fn a_jets_scalar_heavier_than_2m_at_efrac_1_reduces_the_pion_budget() {
    let prod = production(1000.0, [120.0, -40.0, 800.0]);
    let (p_pair, m_pair, e_kin) = pair_of(&prod);
    assert!(e_kin > 20.0, "E_kin {e_kin}");
    let ms = 2000.0 + 0.5 * e_kin; // within the 5% mass tolerance: no mass warning
    let jets = jets_event(ms);
    let mut m = Merger::new(config(1.0)).unwrap();
    let mut out = Event::new();
    let r = m
        .merge_event(
            3,
            &prod,
            Some(JetsEvent::new(&jets, "jets.hepmc", 1)),
            &mut out,
            "t",
        )
        .unwrap();
    for p in &out.particles {
        assert!(
            p.momentum.e >= 0.0,
            "id {} has negative energy {:?}",
            p.pdg_id,
            p.momentum
        );
    }
    assert!(!r.mass_warning);
    assert!(r.budget_reduced);
    assert!((r.e_pi_requested - e_kin).abs() < 1e-9 * m_pair);
    assert!((r.e_pi - (m_pair - ms)).abs() < 1e-9 * m_pair, "{r:?}");
    let products = annihilation_products(&prod, &out);
    assert!(
        products.iter().all(|p| p.pdg_id != INVISIBLE_PID),
        "no energy is left for the invisible particle"
    );
    let pions: FourVector = products
        .iter()
        .filter(|p| p.pdg_id.abs() == 211 || p.pdg_id == 111)
        .map(|p| p.momentum)
        .sum();
    assert!((pions.mass() - (m_pair - ms)).abs() < 1e-9 * m_pair);
    let all: FourVector = products.iter().map(|p| p.momentum).sum();
    assert!((all - p_pair).max_abs() < 1e-11 * p_pair.e);
    assert!(r.max_violation < 1e-11, "{}", r.max_violation);
    // counted in the summary, and what --strict refuses
    let mut stats = quirk_merge::merge::MergeStats::default();
    stats.add(&r);
    assert_eq!(stats.budget_reductions, 1);
    let text = stats.to_string();
    assert!(
        text.contains("warning: 1 events had a jets scalar heavier than M - E_frac E_kin")
            && text.contains(&format!(
                "production event 4, jets event 1 (number 0): id 35, m = {ms:.4} GeV"
            )),
        "{text}"
    );
    assert!(r
        .strict_problem(0.05)
        .is_some_and(|s| s.contains("(--strict)")));
    // E_frac = 0.4 leaves room for this scalar: nothing reduced, a physical invisible particle
    let mut m = Merger::new(config(0.4)).unwrap();
    let r = m
        .merge_event(
            3,
            &prod,
            Some(JetsEvent::new(&jets, "jets.hepmc", 1)),
            &mut out,
            "t",
        )
        .unwrap();
    assert!(!r.budget_reduced && r.strict_problem(0.05).is_none());
    let inv: Vec<_> = annihilation_products(&prod, &out)
        .into_iter()
        .filter(|p| p.pdg_id == INVISIBLE_PID)
        .collect();
    assert_eq!(inv.len(), 1);
    let rest = inv[0].momentum.boost(p_pair.boost_to_rest());
    let want = 0.6 * e_kin + 2000.0 - ms;
    assert!((rest.e - want).abs() < 1e-9 * m_pair, "{rest:?} vs {want}");
}

/// Many events, scalar masses around and above 2m, E_frac 0, 0.6 and 1, with
/// and without jets: energy conserved with every particle physical; the
/// invisible particle is never space-like nor of negative energy; the budget
/// is min(E_frac E_kin, M - M_scalar); a pair lighter than the scalar is an
/// error naming both events.
#[test]
fn the_invisible_particle_is_never_space_like_or_of_negative_energy() {
    use rand::Rng;
    let mut rng = quirk_merge::radiation::event_rng(2024, 0);
    let mut out = Event::new();
    for efrac in [0.0, 0.6, 1.0] {
        let mut m = Merger::new(config(efrac)).unwrap();
        let (mut reduced, mut invisible, mut refused) = (0, 0, 0);
        for k in 0..240u64 {
            let p = [
                rng.random_range(-400.0..400.0),
                rng.random_range(-400.0..400.0),
                rng.random_range(-1500.0..1500.0),
            ];
            let prod = production(1000.0, p);
            let (p_pair, m_pair, e_kin) = pair_of(&prod);
            let ms = match k % 5 {
                0 | 1 => rng.random_range(1990.0..2010.0), // the fixture's Breit-Wigner
                2 => 2000.0 + rng.random_range(0.0..1.0) * e_kin, // heavier, below M
                3 => 2000.0,
                _ => 0.0, // unshowered
            };
            let jets = jets_event(ms);
            let named = (ms > 0.0).then(|| JetsEvent::new(&jets, "j.hepmc", k + 1));
            let result = m.merge_event(k, &prod, named, &mut out, "p.lhe (event 1)");
            // the scalar mass as the merge sees it (from the four-vector)
            let ms = if ms > 0.0 {
                jets.particles[0].momentum.mass()
            } else {
                2000.0_f64.min(m_pair)
            };
            let r = match result {
                Ok(r) => r,
                Err(e) => {
                    assert!(ms > m_pair, "k {k}: {e}");
                    let msg = e.to_string();
                    assert!(
                        msg.starts_with(&format!(
                            "p.lhe (event 1), jets event from j.hepmc (event {}, number 0): the quirk pair's invariant mass M = ",
                            k + 1
                        )) && msg.contains("is below the scalar's mass"),
                        "{msg}"
                    );
                    refused += 1;
                    continue;
                }
            };
            let budget = (efrac * e_kin).min(m_pair - ms);
            assert!((r.e_pi - budget).abs() < 1e-9 * m_pair, "k {k}: {r:?}");
            assert_eq!(
                r.budget_reduced,
                efrac * e_kin - (m_pair - ms) > 1e-7 * m_pair,
                "k {k}"
            );
            reduced += u32::from(r.budget_reduced);
            let products = annihilation_products(&prod, &out);
            let all: FourVector = products.iter().map(|p| p.momentum).sum();
            assert!((all - p_pair).max_abs() < 1e-10 * p_pair.e, "k {k}");
            let to_rest = p_pair.boost_to_rest();
            let pions: f64 = products
                .iter()
                .filter(|p| p.pdg_id.abs() == 211 || p.pdg_id == 111)
                .map(|p| p.momentum.boost(to_rest).e)
                .sum();
            if r.n_pions > 0 {
                assert!((pions - r.e_pi).abs() < 1e-9 * m_pair, "k {k}");
            }
            let inv: Vec<_> = products
                .iter()
                .filter(|p| p.pdg_id == INVISIBLE_PID)
                .collect();
            assert!(inv.len() <= 1);
            let left = m_pair - ms - pions;
            match inv.first() {
                Some(p) => {
                    invisible += 1;
                    let q = p.momentum;
                    assert!(
                        q.e > 0.0 && q.m2() >= 0.0 && p.mass >= 0.0,
                        "efrac {efrac} k {k}: invisible {q:?}, mass {}",
                        p.mass
                    );
                    assert!((q.boost(to_rest).e - left).abs() < 1e-9 * m_pair);
                }
                None => assert!(left.abs() < 1e-9 * m_pair, "k {k}: {left} GeV lost"),
            }
            for p in &out.particles {
                assert!(p.momentum.e >= 0.0, "k {k}: {:?}", p);
            }
        }
        assert!(invisible > 0, "efrac {efrac}");
        if efrac > 0.0 {
            assert!(reduced > 10, "efrac {efrac}: {reduced} reduced");
        } else {
            assert_eq!(reduced, 0);
        }
        assert!(refused < 60, "efrac {efrac}: {refused} refused");
    }
}

/// An error in the jets event's tree names the jets file and event (position and
/// number) besides the production event, and the ids the jets file gives:
/// HepMC2 barcodes, HepMC3 ids (vertex -k).
#[test]
fn a_jets_tree_error_names_the_jets_event_and_the_ids_in_its_file() {
    let prod = production(1000.0, [120.0, -40.0, 800.0]);
    let mut jets = jets_event(2000.0);
    jets.number = 77;
    // a particle from outside the scalar's tree enters one of its vertices (index 2)
    let outside = jets.add_particle(Particle::new(
        22,
        2,
        FourVector::new(0.0, 0.0, 1.0, 1.0),
        0.0,
    ));
    jets.add_outgoing(quirk_merge::VertexId(0), outside);
    jets.add_incoming(quirk_merge::VertexId(2), outside);
    let mut m = Merger::new(config(0.5)).unwrap();
    let mut out = Event::new();
    let context = "prod.lhe (event 5, number 5)";
    let e = m
        .merge_event(
            4,
            &prod,
            Some(JetsEvent::new(&jets, "jets.hepmc3", 2)),
            &mut out,
            context,
        )
        .unwrap_err();
    assert_eq!(
        e.to_string(),
        format!(
            "prod.lhe (event 5, number 5), jets event from jets.hepmc3 (event 2, number 77): the scalar's decay tree is not self-contained: vertex -3 also takes particle {} from outside the tree",
            outside.0 + 1
        )
    );
    // read from HepMC2: the barcodes
    for (i, p) in jets.particles.iter_mut().enumerate() {
        p.barcode = 10001 + i as i32;
    }
    for (i, v) in jets.vertices.iter_mut().enumerate() {
        v.barcode = -51 - i as i32;
    }
    let e = m
        .merge_event(
            4,
            &prod,
            Some(JetsEvent::new(&jets, "jets.hepmc2", 2)),
            &mut out,
            context,
        )
        .unwrap_err();
    assert!(
        e.to_string().ends_with(&format!(
            "jets.hepmc2 (event 2, number 77): the scalar's decay tree is not self-contained: vertex -53 also takes particle {} from outside the tree",
            10001 + outside.0
        )),
        "{e}"
    );
    // errors of the production event name it alone
    let mut bad = prod.clone();
    bad.particles[3].pdg_id = 8;
    let e = m
        .merge_event(
            4,
            &bad,
            Some(JetsEvent::new(&jets, "jets.hepmc2", 2)),
            &mut out,
            context,
        )
        .unwrap_err();
    assert!(
        e.to_string()
            .starts_with("prod.lhe (event 5, number 5): no heavy"),
        "{e}"
    );
}

/// Without --scalar-pid no hadron (nor parton, nor generator record) is taken for
/// the scalar: a QCD sample has none and is refused instead of merged with a
/// 1.6 GeV "scalar". With --scalar-pid any id is taken, and its mass checked.
#[test]
fn a_hadron_is_never_detected_as_the_scalar() {
    for id in [310, 130, 111, 421, 3122, 92] {
        let mut j = jets_event(1.6);
        j.particles[0].pdg_id = id;
        let e = find_scalar(&j, None).unwrap_err();
        assert!(e.contains("other than partons and hadrons"), "{id}: {e}");
        let s = find_scalar(&j, Some(id)).unwrap();
        assert_eq!(j.particle(s).pdg_id, id);
    }
    for id in [35, 25, 9_000_006, 5_000_001, 32, 1_000_022] {
        let mut j = jets_event(2000.0);
        j.particles[0].pdg_id = id;
        let s = find_scalar(&j, None).unwrap();
        assert_eq!(j.particle(s).pdg_id, id);
    }
}

/// The scalar-mass warning says which particle was taken and how far off it is.
#[test]
fn the_mass_warning_names_the_scalar_taken_and_its_deviation() {
    let prod = production(1000.0, [120.0, -40.0, 800.0]);
    let mut stats = quirk_merge::merge::MergeStats::default();
    let mut m = Merger::new(config(0.5)).unwrap();
    let mut out = Event::new();
    for (k, ms) in [(0, 1890.0), (1, 1500.0), (2, 1850.0)] {
        let mut jets = jets_event(ms);
        jets.number = 40 + k as i64;
        let r = m
            .merge_event(
                k,
                &prod,
                Some(JetsEvent::new(&jets, "j", k + 1)),
                &mut out,
                "t",
            )
            .unwrap();
        assert!(r.mass_warning);
        stats.add(&r);
    }
    let text = stats.to_string();
    assert!(
        text.contains("warning: 3 events had a jets scalar whose mass is not 2m within the tolerance (--mass-tolerance); the furthest off, production event 2, jets event 2 (number 41): id 35, m = 1500.0000 GeV, against 2m = 2000.0000 GeV (-25.00%)"),
        "{text}"
    );
}

/// With `--pi0 decay` about 1.18% of the radiated pi0s decay to gamma e- e+ at a vertex of
/// their own (status 2 pi0, three status-1 products conserving its four-momentum); the rest to
/// two photons. The charge of the event stays zero.
#[test]
fn radiated_pi0s_decay_in_both_channels() {
    let prod = production(1000.0, [120.0, -40.0, 800.0]);
    let jets = jets_event(2000.0);
    let mut m = Merger::new(config(1.0)).unwrap();
    let mut out = Event::new();
    let (mut pi0s, mut dalitz, mut reported) = (0usize, 0usize, 0usize);
    for i in 0..40 {
        let r = m
            .merge_event(
                i,
                &prod,
                Some(JetsEvent::new(&jets, "j", i + 1)),
                &mut out,
                "t",
            )
            .unwrap();
        reported += r.n_dalitz;
        assert!(r.max_violation < 1e-12, "violation {}", r.max_violation);
        let mut charge3 = 0;
        for p in out.particles.iter().filter(|p| p.status == 1) {
            charge3 += quirk_merge::pdg::charge3(p.pdg_id).unwrap_or(0);
        }
        assert_eq!(charge3, 0, "event {i}: net charge");
        for p in out.particles.iter().filter(|p| p.pdg_id == 111) {
            pi0s += 1;
            assert_eq!(p.status, 2);
            let v = &out.vertices[p.end_vertex.expect("decayed").index()];
            let ids: Vec<i32> = v.outgoing.iter().map(|&k| out.particle(k).pdg_id).collect();
            let sum = v
                .outgoing
                .iter()
                .fold(FourVector::ZERO, |a, &k| a + out.particle(k).momentum);
            assert!((sum - p.momentum).max_abs() < 1e-12 * p.momentum.e);
            match ids.as_slice() {
                [22, 22] => {}
                [22, 11, -11] => dalitz += 1,
                other => panic!("pi0 decay products {other:?}"),
            }
        }
    }
    assert_eq!(dalitz, reported);
    let expected = pi0s as f64 * (1.0 - quirk_merge::pdg::PI0_TO_GAMMA_GAMMA);
    assert!(
        (dalitz as f64 - expected).abs() < 5.0 * expected.sqrt(),
        "{dalitz} Dalitz decays of {pi0s} pi0s"
    );
}

/// `ev` (in GeV and mm) written in MeV and/or cm: the numbers scaled and the
/// units set, as a generator writing in those units would.
fn in_units(ev: &Event, mev: bool, cm: bool) -> Event {
    use quirk_merge::event::{LengthUnit, MomentumUnit};
    let mut e = ev.clone();
    if mev {
        for p in e.particles.iter_mut() {
            p.momentum = p.momentum * 1000.0;
            p.mass *= 1000.0;
        }
        e.momentum_unit = MomentumUnit::MeV;
    }
    if cm {
        for v in e.vertices.iter_mut() {
            v.position = v.position * 0.1;
        }
        e.length_unit = LengthUnit::Cm;
    }
    e
}

fn write_events(path: &std::path::Path, format: quirk_merge::io::Format, events: &[Event]) {
    let run = quirk_merge::RunInfo::default();
    let mut w =
        quirk_merge::io::create_writer(path.to_str().unwrap(), format, Default::default()).unwrap();
    for e in events {
        w.write_event(e, &run).unwrap();
    }
    w.finish(&run).unwrap();
}

fn read_events(path: &std::path::Path) -> Vec<Event> {
    let mut r = quirk_merge::io::open_reader(path.to_str().unwrap()).unwrap();
    let mut out = Vec::new();
    let mut e = Event::new();
    while r.read_event(&mut e).unwrap() {
        out.push(std::mem::take(&mut e));
    }
    out
}

fn merge_job(production: &str, jets: Option<&str>, output: &str, threads: usize) -> MergeJob {
    MergeJob {
        production: production.into(),
        jets: jets.map(Into::into),
        recycle_jets: false,
        jets_cache_particles: quirk_merge::pipeline::JETS_CACHE_PARTICLES,
        output: output.into(),
        format: quirk_merge::io::Format::HepMC2,
        write: Default::default(),
        config: config(0.5),
        skip: 0,
        max_events: None,
        chunk: None,
        skip_bad: false,
        strict: false,
        progress: false,
        verbose: false,
        threads,
    }
}

/// `a` and `b` agree within 1e-9, relative (absolute below 1).
fn close(a: FourVector, b: FourVector) -> bool {
    [(a.px, b.px), (a.py, b.py), (a.pz, b.pz), (a.e, b.e)]
        .iter()
        .all(|&(x, y)| (x - y).abs() <= 1e-9 * x.abs().max(y.abs()).max(1.0))
}

/// Production and jets files in MeV or cm are converted to GeV and mm where
/// quirk-merge reads them: the merge (pions, scalar, invisible particle,
/// vertex positions) is that of the same events in GeV and mm, on one thread
/// and on two, and the output says GEV MM.
#[test]
fn inputs_in_mev_and_cm_merge_as_in_gev_and_mm() {
    use quirk_merge::event::{LengthUnit, MomentumUnit};
    use quirk_merge::io::Format;
    let dir = tempfile::tempdir().unwrap();
    let place = |mut e: Event, at: [f64; 4]| {
        for (k, v) in e.vertices.iter_mut().enumerate() {
            let s = 1.0 + k as f64;
            v.position = FourVector::new(at[0] * s, at[1] * s, at[2] * s, at[3] * s);
        }
        e
    };
    let prod: Vec<Event> = (0..3)
        .map(|i| {
            let p = production(
                1000.0,
                [120.0 + 10.0 * i as f64, -40.0, 800.0 - 50.0 * i as f64],
            );
            place(p, [0.1, -0.2, 3.0, 4.0])
        })
        .collect();
    let jets: Vec<Event> = (0..3)
        .map(|i| place(jets_event(2000.0 + i as f64), [1.0, 2.0, -3.0, 5.0]))
        .collect();
    let files = |name: &str, events: &[Event], mev: bool, cm: bool, format: Format| {
        let path = dir.path().join(name);
        let scaled: Vec<Event> = events.iter().map(|e| in_units(e, mev, cm)).collect();
        write_events(&path, format, &scaled);
        path.to_str().unwrap().to_string()
    };
    let prod_ref = files("prod.hepmc2", &prod, false, false, Format::HepMC2);
    let prod_mev_cm = files("prod_mev_cm.hepmc2", &prod, true, true, Format::HepMC2);
    let prod_mev = files("prod_mev.hepmc3", &prod, true, false, Format::HepMC3);
    let jets_ref = files("jets.hepmc2", &jets, false, false, Format::HepMC2);
    let jets_mev = files("jets_mev.hepmc2", &jets, true, false, Format::HepMC2);
    let jets_cm = files("jets_cm.hepmc3", &jets, false, true, Format::HepMC3);
    let jets_mev_cm = files("jets_mev_cm.hepmc2", &jets, true, true, Format::HepMC2);
    let run = |name: &str, prod: &str, jets: Option<&str>, threads: usize| {
        let out = dir.path().join(name);
        run_merge(&merge_job(prod, jets, out.to_str().unwrap(), threads)).unwrap();
        out
    };
    for jets_ref in [None, Some(jets_ref.as_str())] {
        let reference = read_events(&run("ref.hepmc2", &prod_ref, jets_ref, 1));
        assert_eq!(reference.len(), 3);
        let mut cases = vec![
            ("prod MeV cm", prod_mev_cm.as_str(), jets_ref),
            ("prod MeV (HepMC3)", prod_mev.as_str(), jets_ref),
        ];
        if jets_ref.is_some() {
            cases.extend([
                ("jets MeV", prod_ref.as_str(), Some(jets_mev.as_str())),
                (
                    "jets cm (HepMC3)",
                    prod_ref.as_str(),
                    Some(jets_cm.as_str()),
                ),
                (
                    "both MeV cm",
                    prod_mev_cm.as_str(),
                    Some(jets_mev_cm.as_str()),
                ),
            ]);
        }
        for (what, prod, jets) in cases {
            for threads in [1, 2] {
                let out = run("out.hepmc2", prod, jets, threads);
                let merged = read_events(&out);
                assert_eq!(merged.len(), reference.len(), "{what}");
                for (k, (a, b)) in merged.iter().zip(&reference).enumerate() {
                    let at = format!("{what}, {threads} threads, event {}", k + 1);
                    assert_eq!(a.particles.len(), b.particles.len(), "{at}: particles");
                    assert_eq!(a.vertices.len(), b.vertices.len(), "{at}: vertices");
                    for (i, (p, q)) in a.particles.iter().zip(&b.particles).enumerate() {
                        assert_eq!(p.pdg_id, q.pdg_id, "{at}, particle {}", i + 1);
                        let m = |x: f64| FourVector::new(x, 0.0, 0.0, 0.0);
                        assert!(
                            close(p.momentum, q.momentum) && close(m(p.mass), m(q.mass)),
                            "{at}, particle {} (id {}): {:?} m {} against {:?} m {}",
                            i + 1,
                            p.pdg_id,
                            p.momentum,
                            p.mass,
                            q.momentum,
                            q.mass
                        );
                    }
                    for (i, (v, w)) in a.vertices.iter().zip(&b.vertices).enumerate() {
                        assert!(
                            close(v.position, w.position),
                            "{at}, vertex {}: {:?} against {:?}",
                            i + 1,
                            v.position,
                            w.position
                        );
                    }
                    assert_eq!(
                        (a.momentum_unit, a.length_unit),
                        (MomentumUnit::GeV, LengthUnit::Mm),
                        "{at}"
                    );
                }
                let text = std::fs::read_to_string(&out).unwrap();
                let u_lines: Vec<&str> = text.lines().filter(|l| l.starts_with("U ")).collect();
                assert_eq!(u_lines, ["U GEV MM"; 3], "{what}, {threads} threads");
            }
        }
    }
}

/// A cm position that does not fit in mm (an f64 overflow) is an error naming
/// the file, the event and the vertex, not an infinity in the output.
#[test]
fn a_cm_position_too_large_for_mm_is_an_error_naming_the_event() {
    use quirk_merge::io::Format;
    let dir = tempfile::tempdir().unwrap();
    let mut prod = in_units(&production(1000.0, [120.0, -40.0, 800.0]), false, true);
    prod.vertices[0].position = FourVector::new(0.0, 0.0, 1e308, 0.0);
    let path = dir.path().join("prod_cm.hepmc2");
    write_events(&path, Format::HepMC2, &[prod]);
    let out = dir.path().join("out.hepmc2");
    for threads in [1, 2] {
        let job = merge_job(path.to_str().unwrap(), None, out.to_str().unwrap(), threads);
        let e = run_merge(&job).unwrap_err().to_string();
        assert!(
            e.contains("prod_cm.hepmc2 (event 1, number 0)")
                && e.contains("vertex 1")
                && e.contains("too large to convert to mm"),
            "{threads} threads: {e}"
        );
    }
}

/// Recycled jets events are converted once, when read, whether they are then
/// kept in memory or read again: a one-event jets file in MeV and cm gives
/// every production event the jets of its GeV, mm version.
#[test]
fn recycled_jets_in_mev_and_cm_are_converted_cached_or_read_again() {
    use quirk_merge::io::Format;
    let dir = tempfile::tempdir().unwrap();
    let prod: Vec<Event> = (0..3)
        .map(|i| production(1000.0, [120.0, -40.0 + 20.0 * i as f64, 800.0]))
        .collect();
    let mut jets = jets_event(2000.0);
    jets.vertices[0].position = FourVector::new(1.0, 2.0, -3.0, 5.0);
    let prod_path = dir.path().join("prod.hepmc2");
    write_events(&prod_path, Format::HepMC2, &prod);
    let jets_ref = dir.path().join("jets.hepmc2");
    write_events(&jets_ref, Format::HepMC2, std::slice::from_ref(&jets));
    let jets_mev_cm = dir.path().join("jets_mev_cm.hepmc2");
    write_events(&jets_mev_cm, Format::HepMC2, &[in_units(&jets, true, true)]);
    let run = |name: &str, jets: &std::path::Path, cache: usize| {
        let out = dir.path().join(name);
        let mut job = merge_job(
            prod_path.to_str().unwrap(),
            Some(jets.to_str().unwrap()),
            out.to_str().unwrap(),
            1,
        );
        job.recycle_jets = true;
        job.jets_cache_particles = cache;
        run_merge(&job).unwrap();
        read_events(&out)
    };
    let reference = run("ref.hepmc2", &jets_ref, 1_000_000);
    for cache in [1_000_000, 0] {
        let merged = run("out.hepmc2", &jets_mev_cm, cache);
        assert_eq!(merged.len(), reference.len());
        for (k, (a, b)) in merged.iter().zip(&reference).enumerate() {
            assert_eq!(a.particles.len(), b.particles.len(), "cache {cache}");
            let same = a
                .particles
                .iter()
                .zip(&b.particles)
                .all(|(p, q)| close(p.momentum, q.momentum))
                && a.vertices
                    .iter()
                    .zip(&b.vertices)
                    .all(|(v, w)| close(v.position, w.position));
            assert!(same, "cache {cache}, event {}", k + 1);
        }
    }
}

/// A HepMC3 production event whose quirk comes out of a vertex without a position of its own
/// (an implicit vertex, `P 7 5 ..`): HepMC3 places that vertex at its ancestors' point, (1, 2,
/// 30, 40) mm, and the annihilation vertex and the pi0 decays go there, the quirks' production
/// point (they were put at 0 0 0 0), and so does the copied quirk vertex in HepMC2 output.
/// One thread and two.
#[test]
fn an_unset_hepmc3_production_vertex_is_at_its_ancestors_point() {
    let dir = tempfile::tempdir().unwrap();
    let prod = dir.path().join("prod.hepmc3");
    std::fs::write(
        &prod,
        "HepMC::Version 3.02.06\nHepMC::Asciiv3-START_EVENT_LISTING\nE 1 4 8\nU GEV MM\n\
         P 1 0 2212 0.0 0.0 6500.0 6500.0 0.938 4\nP 2 0 2212 0.0 0.0 -6500.0 6500.0 0.938 4\n\
         V -1 0 [1] @ 1.0 2.0 30.0 40.0\nP 3 -1 21 0.0 0.0 1392.4059173111788 1392.4059173111788 0.0 21\n\
         V -2 0 [2] @ 1.0 2.0 30.0 40.0\nP 4 -2 21 0.0 0.0 -1042.4059173111786 1042.4059173111786 0.0 21\n\
         V -3 0 [3,4] @ 1.0 2.0 30.0 40.0\n\
         P 5 -3 8 300.0 75.0 400.0 1386.897238865623 1291.4561359849155 22\n\
         P 6 -3 -8 -300.0 -75.0 -50.0 1047.9145957567344 1000.0 1\n\
         P 7 5 8 300.0 -75.0 100.0 1051.4870422406546 1000.0 1\n\
         P 8 5 21 0.0 150.0 300.0 335.4101966249685 0.0 1\n\
         HepMC::Asciiv3-END_EVENT_LISTING\n",
    )
    .unwrap();
    let at = FourVector::new(1.0, 2.0, 30.0, 40.0);
    for threads in [1, 2] {
        let out = dir.path().join(format!("out{threads}.hepmc2"));
        let job = merge_job(prod.to_str().unwrap(), None, out.to_str().unwrap(), threads);
        run_merge(&job).unwrap();
        let events = read_events(&out);
        let ev = &events[0];
        let ann = ev
            .vertices
            .iter()
            .find(|v| {
                let mut ids: Vec<i32> = v.incoming.iter().map(|p| ev.particle(*p).pdg_id).collect();
                ids.sort();
                ids == [-8, 8]
            })
            .expect("the annihilation vertex");
        assert_eq!(ann.position, at, "{threads} threads");
        let n_pi0_vertices = ev
            .vertices
            .iter()
            .filter(|v| v.incoming.len() == 1 && ev.particle(v.incoming[0]).pdg_id == pdg::PI0)
            .inspect(|v| assert_eq!(v.position, at, "{threads} threads"))
            .count();
        assert!(n_pi0_vertices > 0);
        // every vertex, the quirk's implicit one too, is written at the production point
        // (the copied one was written at 0 0 0 0 beside the annihilation vertex at the
        // inherited place: HepMC2 output of HepMC3 input writes where HepMC3 places it)
        for v in &ev.vertices {
            assert_eq!(v.position, at, "{threads} threads");
        }
    }
}

/// A jets event as Pythia writes it: the scalar (status 22) decays to two
/// gluons (23), each splitting in the shower (51); two strings each take a
/// parton of either side (the first string's two are not adjacent) and
/// hadronise into pions (1) and a pi0 (2) that decays to two photons.
fn showered_jets_event(ms: f64) -> Event {
    let mut ev = Event::new();
    let s = FourVector::from_p3_mass(200.0, 0.0, -500.0, ms);
    let b = ev.add_particle(Particle::new(2212, 4, s, ms));
    let sid = ev.add_particle(Particle::new(35, 22, s, ms));
    let v0 = ev.add_vertex(Vertex::default());
    ev.add_incoming(v0, b);
    ev.add_outgoing(v0, sid);
    let vd = ev.add_vertex(Vertex::default());
    ev.add_incoming(vd, sid);
    let half = 0.5 * ms;
    let mut partons = Vec::new();
    for sign in [1.0, -1.0] {
        let g = FourVector::new(sign * half * 0.6, sign * half * 0.8, 0.0, half)
            .boost(s.boost_to_lab());
        let gid = ev.add_particle(Particle::new(21, 23, g, 0.0));
        ev.add_outgoing(vd, gid);
        let vs = ev.add_vertex(Vertex::default());
        ev.add_incoming(vs, gid);
        for frac in [0.4, 0.6] {
            let pid = ev.add_particle(Particle::new(21, 51, g * frac, 0.0));
            ev.add_outgoing(vs, pid);
            partons.push(pid);
        }
    }
    // strings (a1, b2) and (a2, b1)
    for (x, y, hadrons) in [
        (
            partons[0],
            partons[3],
            &[(211, 1, 0.5), (-211, 1, 0.3), (111, 2, 0.2)][..],
        ),
        (partons[1], partons[2], &[(211, 1, 0.6), (-211, 1, 0.4)][..]),
    ] {
        let total = ev.particle(x).momentum + ev.particle(y).momentum;
        let vh = ev.add_vertex(Vertex::default());
        ev.add_incoming(vh, x);
        ev.add_incoming(vh, y);
        for &(id, status, frac) in hadrons {
            let h = ev.add_particle(Particle::new(id, status, total * frac, 0.0));
            ev.add_outgoing(vh, h);
            if status == 2 {
                let vp = ev.add_vertex(Vertex::default());
                ev.add_incoming(vp, h);
                for _ in 0..2 {
                    let g = ev.add_particle(Particle::new(22, 1, total * frac * 0.5, 0.0));
                    ev.add_outgoing(vp, g);
                }
            }
        }
    }
    ev
}

/// LHE output with a showered jets sample is valid LHE, as quirk-convert
/// writes a showered event: the jets tree's shower and hadronisation history
/// (statuses 23, 51, a decayed pi0) is left out, so every ISTUP is an LHE
/// code, and the hadrons' mothers are their nearest kept ancestor, the scalar
/// (a string's two non-adjacent partons gave the range between them); the
/// final state still carries exactly the quirk pair's four-momentum.
#[test]
fn lhe_output_with_jets_keeps_the_scalar_and_the_final_state() {
    use quirk_merge::io::Format;
    let dir = tempfile::tempdir().unwrap();
    let prod = dir.path().join("prod.lhe");
    let jets = dir.path().join("jets.hepmc2");
    write_events(
        &prod,
        Format::Lhe,
        &[
            production(1000.0, [100.0, 50.0, 300.0]),
            production(1000.0, [-80.0, 20.0, -100.0]),
        ],
    );
    write_events(
        &jets,
        Format::HepMC2,
        &[showered_jets_event(2000.0), showered_jets_event(1990.0)],
    );
    let mut texts = Vec::new();
    for threads in [1, 2] {
        let out = dir.path().join(format!("out{threads}.lhe"));
        let mut job = merge_job(
            prod.to_str().unwrap(),
            Some(jets.to_str().unwrap()),
            out.to_str().unwrap(),
            threads,
        );
        job.format = Format::Lhe;
        let stats = run_merge(&job).unwrap();
        assert_eq!(stats.events_out, 2);
        assert!(stats.max_violation < 1e-9, "{}", stats.max_violation);
        texts.push(std::fs::read_to_string(&out).unwrap());
    }
    assert_eq!(texts[0], texts[1]);
    for block in texts[0].split("<event>\n").skip(1) {
        let lines: Vec<&str> = block.lines().collect();
        let n: usize = lines[0].split_whitespace().next().unwrap().parse().unwrap();
        let rows: Vec<Vec<f64>> = lines[1..=n]
            .iter()
            .map(|l| l.split_whitespace().map(|x| x.parse().unwrap()).collect())
            .collect();
        let istup: Vec<i32> = rows.iter().map(|r| r[1] as i32).collect();
        assert!(
            istup.iter().all(|s| [-1, 1, -2, 2, 3, -9].contains(s)),
            "{istup:?}"
        );
        let scalar = 1 + rows.iter().position(|r| r[0] == 35.0).expect("the scalar");
        let charged: Vec<&Vec<f64>> = rows.iter().filter(|r| r[0].abs() == 211.0).collect();
        // the radiated pions' mothers are the quirks, the jets' pions' the scalar
        let from_scalar: Vec<&&Vec<f64>> =
            charged.iter().filter(|r| r[2] as usize == scalar).collect();
        assert_eq!(from_scalar.len(), 4, "{block}");
        for r in from_scalar {
            assert!(r[3] as usize == scalar || r[3] == 0.0, "{r:?}");
        }
        for r in &rows {
            let (m1, m2) = (r[2] as usize, r[3] as usize);
            assert!(
                m2 == 0 || m2 <= m1 + 1,
                "a mother range of more than two: {r:?}"
            );
        }
        // the production event's final state was the pair alone
        let sum = |keep: &dyn Fn(&Vec<f64>) -> bool, k: usize| -> f64 {
            rows.iter().filter(|r| keep(r)).map(|r| r[k]).sum()
        };
        let pair_e = sum(&|r| r[0].abs() == 8.0, 9);
        for k in 6..10 {
            let fin = sum(&|r| r[1] == 1.0, k);
            let pair = sum(&|r| r[0].abs() == 8.0, k);
            assert!(
                (fin - pair).abs() < 1e-9 * pair_e,
                "component {k}: {fin} against {pair}"
            );
        }
    }
}
