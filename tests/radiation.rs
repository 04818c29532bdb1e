//! Physics checks of the pion radiation against `docs/physics.md`.

use quirk_merge::observe::model::pion_multiplicity;
use quirk_merge::pdg::{
    ELECTRON_MASS, PI0_FORM_FACTOR_SLOPE, PI0_MASS, PI0_TO_GAMMA_GAMMA, PI_PLUS_MASS,
};
use quirk_merge::radiation::{
    decay_pi0, decay_pi0_any, decay_pi0_dalitz, event_rng, Diquirk, Pi0Decay, Pi0Mode, Pion,
    RadiationConfig, RadiationError, Radiator, ThermalSampler,
};
use quirk_merge::FourVector;
use rand::Rng;
use std::f64::consts::PI;

/// Asymptotic Kolmogorov-Smirnov critical value at alpha = 0.001: sqrt(ln(2/alpha)/2).
const KS_CRITICAL: f64 = 1.9495;

fn radiator() -> Radiator {
    Radiator::new(RadiationConfig::default()).unwrap()
}

/// Kolmogorov-Smirnov distance of `samples` from `cdf`.
fn ks_distance(samples: &mut [f64], cdf: impl Fn(f64) -> f64) -> f64 {
    samples.sort_by(f64::total_cmp);
    let n = samples.len() as f64;
    let mut d: f64 = 0.0;
    for (i, &x) in samples.iter().enumerate() {
        let f = cdf(x);
        d = d
            .max((f - i as f64 / n).abs())
            .max(((i + 1) as f64 / n - f).abs());
    }
    d
}

fn charge(pions: &[Pion]) -> i32 {
    pions
        .iter()
        .map(|p| match p.pdg_id {
            211 => 1,
            -211 => -1,
            111 => 0,
            other => panic!("unexpected id {other}"),
        })
        .sum()
}

fn mean_sd(values: &[f64]) -> (f64, f64) {
    let n = values.len() as f64;
    let mean = values.iter().sum::<f64>() / n;
    let var = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (mean, var.sqrt())
}

#[test]
fn per_event_invariants() {
    let r = radiator();
    let mut pions = Vec::new();
    // a diquirk moving at |beta| = 0.84 in a generic direction, and a fast one along z
    let boosts = [[0.3, -0.5, 0.6], [0.0, 0.0, 0.99]];
    for (k, &e_pi) in [0.5, 5.0, 20.0, 100.0, 1000.0].iter().enumerate() {
        let events = if e_pi >= 1000.0 { 20 } else { 200 };
        let mut empty = 0;
        for i in 0..events {
            let mut rng = event_rng(11 + k as u64, i);
            r.radiate_rest_frame(&mut rng, e_pi, &mut pions).unwrap();
            if pions.is_empty() {
                empty += 1;
                continue;
            }
            assert!(pions.len() >= 2);
            let total: FourVector = pions.iter().map(|p| p.momentum).sum();
            assert!(
                total.p() < 1e-10 * e_pi,
                "e_pi {e_pi}: sum p = {}",
                total.p()
            );
            assert!(
                (total.e - e_pi).abs() < 1e-10 * e_pi,
                "e_pi {e_pi}: sum E = {}",
                total.e
            );
            for p in &pions {
                let m = if p.pdg_id == 111 {
                    PI0_MASS
                } else {
                    PI_PLUS_MASS
                };
                let q = p.momentum;
                assert!(
                    (q.e * q.e - q.p2() - m * m).abs() < 1e-12 * q.e * q.e,
                    "off shell: {q:?}"
                );
            }
            assert_eq!(charge(&pions), 0);
            let plus = pions.iter().filter(|p| p.pdg_id == 211).count();
            let minus = pions.iter().filter(|p| p.pdg_id == -211).count();
            assert_eq!(plus, minus);
            for beta in boosts {
                let lab: FourVector = pions.iter().map(|p| p.momentum.boost(beta)).sum();
                assert!(
                    (lab.mass() - e_pi).abs() < 1e-10 * e_pi,
                    "e_pi {e_pi} beta {beta:?}: mass {}",
                    lab.mass()
                );
                let gamma = 1.0 / (1.0 - beta.iter().map(|b| b * b).sum::<f64>()).sqrt();
                assert!((lab.e - gamma * e_pi).abs() < 1e-10 * gamma * e_pi);
            }
        }
        // at 0.5 GeV a drawn set can be infeasible (four pions whose masses exceed the budget),
        // but removing from the end always leaves at least two pions: no event is empty
        assert_eq!(empty, 0, "e_pi {e_pi}");
    }
}

#[test]
fn radiate_boosts_with_the_diquirk_velocity() {
    let r = radiator();
    let q = FourVector::from_p3_mass(250.0, -40.0, 900.0, 1000.0);
    let qbar = FourVector::from_p3_mass(-100.0, 60.0, -300.0, 1000.0);
    let d = Diquirk::new(&q, &qbar, 1000.0).unwrap();
    let e_pi = d.pion_budget(0.6).unwrap();
    let mut pions = Vec::new();
    r.radiate(&mut event_rng(3, 0), e_pi, d.boost(), &mut pions)
        .unwrap();
    let lab: FourVector = pions.iter().map(|p| p.momentum).sum();
    assert!((lab.mass() - e_pi).abs() < 1e-10 * e_pi);
    // the pion system moves with the diquirk: same velocity
    let (bp, bd) = (lab.beta(), d.boost());
    for i in 0..3 {
        assert!((bp[i] - bd[i]).abs() < 1e-12);
    }
    // bookkeeping of item 8
    let invisible = d.invisible_energy(0.6).unwrap();
    assert!((2000.0 + e_pi + invisible - d.mass).abs() < 1e-9 * d.mass);
}

#[test]
fn edge_cases() {
    let r = radiator();
    let mut pions = vec![Pion {
        pdg_id: 111,
        momentum: FourVector::ZERO,
    }];
    let mut rng = event_rng(1, 0);
    r.radiate_rest_frame(&mut rng, 0.0, &mut pions).unwrap();
    assert!(pions.is_empty());
    for bad in [-1.0, f64::NAN, f64::INFINITY, 2e6] {
        assert!(matches!(
            r.radiate_rest_frame(&mut rng, bad, &mut pions),
            Err(RadiationError::Budget(_))
        ));
    }
    // below 2 m(pi0) nothing can be balanced
    for i in 0..200 {
        r.radiate_rest_frame(&mut event_rng(2, i), 0.269, &mut pions)
            .unwrap();
        assert!(pions.is_empty());
    }
    // just above: only pi0 pi0 (0.26995) fits, or nothing; never a charged pair (0.27914)
    let mut pairs = 0;
    for i in 0..2000 {
        r.radiate_rest_frame(&mut event_rng(3, i), 0.275, &mut pions)
            .unwrap();
        if !pions.is_empty() {
            assert_eq!(pions.len(), 2);
            assert!(pions.iter().all(|p| p.pdg_id == 111));
            let total: FourVector = pions.iter().map(|p| p.momentum).sum();
            assert!(total.p() < 1e-12 && (total.e - 0.275).abs() < 1e-12);
            pairs += 1;
        }
    }
    // first two draws neutral (1/9), plus parity flips that leave two neutrals
    assert!(pairs > 100, "{pairs} pairs");
    for bad in [0.0, -0.1, f64::NAN, f64::INFINITY, 1e-315, 1e-4, 11.0] {
        assert!(matches!(
            Radiator::new(RadiationConfig {
                temperature: bad,
                pi0: Pi0Mode::Stable
            }),
            Err(RadiationError::Temperature(_))
        ));
    }
    let light = FourVector::from_p3_mass(0.0, 0.0, 10.0, 990.0);
    assert!(matches!(
        Diquirk::new(&light, &light, 1000.0),
        Err(RadiationError::BelowThreshold { .. })
    ));
    let rest = FourVector::new(0.0, 0.0, 0.0, 1000.0);
    let d = Diquirk::new(&rest, &rest, 1000.0).unwrap();
    assert_eq!(d.kinetic_energy, 0.0);
    assert!(matches!(d.pion_budget(1.5), Err(RadiationError::Efrac(_))));
}

#[test]
fn sampler_spectra_against_exact_cdf() {
    let r = radiator();
    let n = 100_000;
    let expected = [
        // species, <E>, sigma_E, <|p|> from physics.md
        (r.charged_sampler(), 0.499228, 0.2498, 0.472697),
        (r.neutral_sampler(), 0.496514, 0.2502, 0.471505),
    ];
    for (k, (sampler, mean_e, sigma_e, mean_p)) in expected.into_iter().enumerate() {
        let m = sampler.mass();
        assert!((sampler.mean_energy() - mean_e).abs() < 1e-6);
        assert!((sampler.mean_momentum() - mean_p).abs() < 1e-6);
        let mut rng = event_rng(100 + k as u64, 0);
        let mut p: Vec<f64> = (0..n).map(|_| sampler.sample(&mut rng)).collect();
        let e: Vec<f64> = p.iter().map(|p| (p * p + m * m).sqrt()).collect();
        let (me, se) = mean_sd(&e);
        let (mp, sp) = mean_sd(&p);
        let root_n = (n as f64).sqrt();
        assert!((me - mean_e).abs() < 4.0 * se / root_n, "m {m}: <E> {me}");
        assert!((mp - mean_p).abs() < 4.0 * sp / root_n, "m {m}: <p> {mp}");
        assert!((se - sigma_e).abs() < 0.005, "m {m}: sigma_E {se}");
        let d = ks_distance(&mut p, |x| sampler.cdf(x));
        assert!(d < KS_CRITICAL / root_n, "m {m}: KS distance {d}");
        // the median of |p| of the charged pion (physics.md: 0.4246)
        if k == 0 {
            assert!((sampler.cdf(0.4246) - 0.5).abs() < 2e-4);
        }
    }
}

#[test]
fn other_temperatures_against_exact_cdf() {
    // T = 0.01 and 0.05 use the non-relativistic envelope, 0.08 and 1.0 the relativistic one
    // (the switch is near 0.065 GeV for pions)
    let n = 50_000;
    for (k, t) in [0.01, 0.05, 0.08, 1.0].into_iter().enumerate() {
        let s = ThermalSampler::new(PI_PLUS_MASS, t);
        let mut rng = event_rng(200 + k as u64, 0);
        let mut p: Vec<f64> = (0..n).map(|_| s.sample(&mut rng)).collect();
        let (mp, sp) = mean_sd(&p);
        assert!((mp - s.mean_momentum()).abs() < 4.0 * sp / (n as f64).sqrt());
        let d = ks_distance(&mut p, |x| s.cdf(x));
        assert!(
            d < KS_CRITICAL / (n as f64).sqrt(),
            "T {t}: KS distance {d}"
        );
    }
    // a whole event at T = 0.01 balances as well
    let r = Radiator::new(RadiationConfig {
        temperature: 0.01,
        pi0: Pi0Mode::Stable,
    })
    .unwrap();
    let mut pions = Vec::new();
    r.radiate_rest_frame(&mut event_rng(210, 0), 50.0, &mut pions)
        .unwrap();
    let total: FourVector = pions.iter().map(|p| p.momentum).sum();
    assert!(total.p() < 1e-10 * 50.0 && (total.e - 50.0).abs() < 1e-10 * 50.0);
    assert_eq!(charge(&pions), 0);
}

#[test]
fn wrong_spectrum_fails_the_ks_test() {
    // the KS test has power: the pi+ spectrum against the cdf at T = 0.155
    let s = ThermalSampler::new(PI_PLUS_MASS, 0.150);
    let wrong = ThermalSampler::new(PI_PLUS_MASS, 0.155);
    let mut rng = event_rng(9, 0);
    let n = 100_000;
    let mut p: Vec<f64> = (0..n).map(|_| s.sample(&mut rng)).collect();
    let d = ks_distance(&mut p, |x| wrong.cdf(x));
    assert!(d > KS_CRITICAL / (n as f64).sqrt());
}

#[test]
fn isotropy_and_species_fractions() {
    let r = radiator();
    let mut pions = Vec::new();
    let (mut cos, mut phi) = (Vec::new(), Vec::new());
    let (mut neutral, mut total) = (0usize, 0usize);
    for i in 0..1000 {
        r.radiate_rest_frame(&mut event_rng(21, i), 100.0, &mut pions)
            .unwrap();
        for p in &pions {
            cos.push(p.momentum.pz / p.momentum.p());
            phi.push(p.momentum.phi());
        }
        neutral += pions.iter().filter(|p| p.pdg_id == 111).count();
        total += pions.len();
    }
    let n = cos.len() as f64;
    let (mc, _) = mean_sd(&cos);
    let (mphi, _) = mean_sd(&phi);
    assert!(mc.abs() < 4.0 / (3.0 * n).sqrt(), "<cos theta> {mc}");
    assert!(mphi.abs() < 4.0 * PI / (3.0 * n).sqrt(), "<phi> {mphi}");
    let d = ks_distance(&mut cos, |x| (0.5 * (x + 1.0)).clamp(0.0, 1.0));
    assert!(d < KS_CRITICAL / n.sqrt(), "cos theta KS {d}");
    let d = ks_distance(&mut phi, |x| ((x + PI) / (2.0 * PI)).clamp(0.0, 1.0));
    assert!(d < KS_CRITICAL / n.sqrt(), "phi KS {d}");
    // pi0 fraction 1/3: binomial error, plus the parity fix's +1/6 pion per event
    let f = neutral as f64 / total as f64;
    eprintln!("pi0 fraction {f:.5} of {total}; <cos theta> {mc:.5}, <phi> {mphi:.5}");
    let err = (2.0 / 9.0 / total as f64).sqrt();
    assert!((f - 1.0 / 3.0).abs() < 4.0 * err, "pi0 fraction {f}");
}

#[test]
fn multiplicity_matches_fill_until_spent() {
    let r = radiator();
    let mut pions = Vec::new();
    // Renewal theory for fill-until-spent: <N> = E_pi/mu + <E^2>/(2 mu^2) and
    // sigma_N = sigma sqrt(E_pi/mu^3), with mu, sigma of the 1/3-each mixture of the species
    // (<E> from the samplers, sigma_E from physics.md). This is 2.0067 E_pi + 0.626 and
    // 0.7105 sqrt(E_pi): physics.md's 2.003 is 1/<E(pi+)>, not the mixture's 1/0.498323, and
    // is 3 standard errors off at E_pi = 100 GeV with 2000 events (checked with 4e4 events:
    // 201.32 +- 0.04 against 201.30 here, 200.93 from 2.003).
    let (mc, mn) = (
        r.charged_sampler().mean_energy(),
        r.neutral_sampler().mean_energy(),
    );
    let (sc, sn) = (0.2498, 0.2502);
    let mu = (2.0 * mc + mn) / 3.0;
    let e2 = (2.0 * (sc * sc + mc * mc) + (sn * sn + mn * mn)) / 3.0;
    let var = e2 - mu * mu;
    assert!((mu - 0.498323).abs() < 1e-6);
    // physics.md's simulated 10.6 +- 1.6, 40.7 +- 3.2, 200.7 +- 7.2
    for (seed, e_pi, events, sim_mean, sim_sd) in [
        (31, 5.0, 20_000, 10.6, 1.6),
        (32, 20.0, 5_000, 40.7, 3.2),
        (33, 100.0, 2_000, 200.7, 7.2),
    ] {
        let counts: Vec<f64> = (0..events)
            .map(|i| {
                r.radiate_rest_frame(&mut event_rng(seed, i), e_pi, &mut pions)
                    .unwrap();
                pions.len() as f64
            })
            .collect();
        let (mean, sd) = mean_sd(&counts);
        let n = events as f64;
        eprintln!(
            "E_pi {e_pi}: <N> = {mean:.3} +- {:.3}, sigma_N = {sd:.3}",
            sd / n.sqrt()
        );
        let predicted = e_pi / mu + e2 / (2.0 * mu * mu);
        assert!(
            (mean - predicted).abs() < 4.0 * sd / n.sqrt(),
            "E_pi {e_pi}: <N> {mean} vs {predicted}"
        );
        // the standard error of a standard deviation is sd/sqrt(2n)
        let predicted_sd = (var * e_pi / (mu * mu * mu)).sqrt();
        assert!(
            (sd - predicted_sd).abs() < 4.0 * sd / (2.0 * n).sqrt(),
            "E_pi {e_pi}: sigma_N {sd} vs {predicted_sd}"
        );
        assert!((sd - 0.708 * e_pi.sqrt()).abs() < 4.0 * sd / (2.0 * n).sqrt() + 0.01 * sd);
        // the simulation numbers of physics.md, rounded to 0.1 and up to 0.3% low against the
        // renewal prediction (which 4e4-event runs here confirm to 0.02%)
        assert!(
            (mean - sim_mean).abs() < 0.05 + 0.005 * sim_mean,
            "E_pi {e_pi}: <N> {mean}"
        );
        assert!((sd - sim_sd).abs() < 0.05 + 4.0 * sd / (2.0 * n).sqrt());
    }
    // `quirk-observe model` predicts what this generator gives (to 1e-4 of N, at budgets from
    // a few GeV to the paper's ~600 GeV)
    for e_pi in [2.0, 5.0, 20.0, 100.0, 300.0, 600.0] {
        let (n, sigma) = pion_multiplicity(e_pi);
        let predicted = e_pi / mu + e2 / (2.0 * mu * mu);
        let predicted_sd = (var * e_pi / (mu * mu * mu)).sqrt();
        assert!(
            (n - predicted).abs() < 1e-4 * predicted,
            "E_pi {e_pi}: model {n}, generator {predicted}"
        );
        assert!(
            (sigma - predicted_sd).abs() < 1e-4 * predicted_sd,
            "E_pi {e_pi}: model sigma {sigma}, generator {predicted_sd}"
        );
    }
}

#[test]
fn pi0_decay_kinematics() {
    let mut rng = event_rng(41, 0);
    // at rest: back to back, E = m/2
    let rest = FourVector::new(0.0, 0.0, 0.0, PI0_MASS);
    let [g1, g2] = decay_pi0(&mut rng, &rest);
    assert!((g1.e - PI0_MASS / 2.0).abs() < 1e-15 && (g2.e - PI0_MASS / 2.0).abs() < 1e-15);
    assert!((g1 + g2 - rest).max_abs() < 1e-15);
    // moving pions, slow to very fast: massless photons summing to the pi0
    for (k, p) in [0.01, 0.5, 20.0, 1000.0].into_iter().enumerate() {
        let dir = [0.36, -0.48, 0.8];
        let pi0 = FourVector::from_p3_mass(p * dir[0], p * dir[1], p * dir[2], PI0_MASS);
        let beta = pi0.p() / pi0.e;
        let (lo, hi) = (pi0.e * (1.0 - beta) / 2.0, pi0.e * (1.0 + beta) / 2.0);
        let mut energies = Vec::new();
        let mut rng = event_rng(42, k as u64);
        for _ in 0..20_000 {
            let [g1, g2] = decay_pi0(&mut rng, &pi0);
            assert!(((g1 + g2) - pi0).max_abs() < 1e-12 * pi0.e);
            for g in [g1, g2] {
                assert!(g.m2().abs() < 1e-12 * g.e * g.e, "p {p}: photon {g:?}");
                assert!(g.e >= lo * (1.0 - 1e-12) && g.e <= hi * (1.0 + 1e-12));
            }
            energies.push(g1.e);
        }
        let n = energies.len() as f64;
        let d = ks_distance(&mut energies, |e| ((e - lo) / (hi - lo)).clamp(0.0, 1.0));
        assert!(d < KS_CRITICAL / n.sqrt(), "p {p}: KS {d}");
    }
}

/// gamma e- e+: four-momentum conserved, the photon massless and the leptons on shell, for slow
/// to fast pi0s.
#[test]
fn dalitz_decay_kinematics() {
    for (k, p) in [0.0, 0.01, 0.5, 20.0, 500.0].into_iter().enumerate() {
        let dir = [0.36, -0.48, 0.8];
        let pi0 = FourVector::from_p3_mass(p * dir[0], p * dir[1], p * dir[2], PI0_MASS);
        let mut rng = event_rng(44, k as u64);
        for _ in 0..20_000 {
            let [g, em, ep] = decay_pi0_dalitz(&mut rng, &pi0);
            assert!(
                ((g + em + ep) - pi0).max_abs() < 1e-12 * pi0.e.max(1.0),
                "p {p}: {:e}",
                ((g + em + ep) - pi0).max_abs()
            );
            assert!(g.m2().abs() < 1e-12 * g.e * g.e, "p {p}: photon {g:?}");
            for l in [em, ep] {
                assert!(l.e > 0.0);
                let m = l.m2().max(0.0).sqrt();
                assert!(
                    (m - ELECTRON_MASS).abs() < 1e-3 * ELECTRON_MASS,
                    "p {p}: lepton mass {m}"
                );
            }
            let pair = em + ep;
            assert!(pair.mass() >= 2.0 * ELECTRON_MASS * (1.0 - 1e-9) && pair.mass() < PI0_MASS);
        }
    }
}

/// The pair mass follows the Kroll-Wada spectrum with the form factor (Kolmogorov-Smirnov
/// against the spectrum integrated numerically), and in the pair's frame the electron's angle to
/// the pair's direction follows 1 + cos^2 + (1 - beta^2) sin^2: <cos^2> = 0.4 for beta -> 1.
#[test]
fn dalitz_pair_mass_and_angle() {
    let eps = (ELECTRON_MASS / PI0_MASS).powi(2);
    let a = PI0_FORM_FACTOR_SLOPE;
    // density in t = ln x: x dG/dx
    let f = |t: f64| {
        let x = t.exp();
        (1.0 - x).powi(3)
            * (1.0 + 2.0 * eps / x)
            * (1.0 - 4.0 * eps / x).max(0.0).sqrt()
            * (1.0 + a * x).powi(2)
    };
    let (t0, t1) = ((4.0 * eps).ln(), 0.0);
    let n_grid = 200_000;
    let h = (t1 - t0) / n_grid as f64;
    let mut cdf = vec![0.0; n_grid + 1];
    for i in 0..n_grid {
        let (ta, tb) = (t0 + i as f64 * h, t0 + (i + 1) as f64 * h);
        cdf[i + 1] = cdf[i] + 0.5 * h * (f(ta) + f(tb));
    }
    let total = cdf[n_grid];
    let cdf_of = |x: f64| {
        let u = ((x.ln() - t0) / h).clamp(0.0, n_grid as f64);
        let i = (u as usize).min(n_grid - 1);
        (cdf[i] + (u - i as f64) * (cdf[i + 1] - cdf[i])) / total
    };
    let rest = FourVector::new(0.0, 0.0, 0.0, PI0_MASS);
    let mut rng = event_rng(45, 0);
    let mut xs = Vec::new();
    let (mut cos2, mut n_fast) = (0.0, 0.0);
    for _ in 0..40_000 {
        let [g, em, ep] = decay_pi0_dalitz(&mut rng, &rest);
        let pair = em + ep;
        let x = pair.m2() / (PI0_MASS * PI0_MASS);
        xs.push(x);
        if x > 0.05 {
            // the pair's direction in the pi0 frame is opposite the photon's
            let e = em.boost(pair.boost_to_rest());
            let c = -(e.px * g.px + e.py * g.py + e.pz * g.pz) / (e.p() * g.p());
            cos2 += c * c;
            n_fast += 1.0;
        }
    }
    let n = xs.len() as f64;
    let d = ks_distance(&mut xs, cdf_of);
    assert!(d < KS_CRITICAL / n.sqrt(), "KS {d}");
    // <cos^2> = 0.4, variance of cos^2 under 1 + c^2: 0.0838
    let mean = cos2 / n_fast;
    assert!(
        (mean - 0.4).abs() < 5.0 * (0.0838 / n_fast).sqrt(),
        "<cos^2> = {mean}"
    );
}

/// The channel is chosen with the PDG branching ratio of gamma gamma.
#[test]
fn dalitz_branching_ratio() {
    let pi0 = FourVector::from_p3_mass(0.2, 0.1, 0.4, PI0_MASS);
    let mut rng = event_rng(46, 0);
    let n = 400_000;
    let dalitz = (0..n)
        .filter(|_| matches!(decay_pi0_any(&mut rng, &pi0), Pi0Decay::Dalitz(_)))
        .count() as f64;
    let br = 1.0 - PI0_TO_GAMMA_GAMMA;
    let sigma = (n as f64 * br * (1.0 - br)).sqrt();
    assert!(
        (dalitz - n as f64 * br).abs() < 5.0 * sigma,
        "{dalitz} Dalitz decays"
    );
}

#[test]
fn pi0_decay_is_isotropic_in_the_rest_frame() {
    let pi0 = FourVector::from_p3_mass(3.0, 1.0, -2.0, PI0_MASS);
    let mut rng = event_rng(43, 0);
    let mut cos = Vec::new();
    for _ in 0..20_000 {
        let [g1, _] = decay_pi0(&mut rng, &pi0);
        let g = g1.boost(pi0.boost_to_rest());
        assert!((g.e - PI0_MASS / 2.0).abs() < 1e-10);
        cos.push(g.pz / g.p());
    }
    let n = cos.len() as f64;
    let d = ks_distance(&mut cos, |x| (0.5 * (x + 1.0)).clamp(0.0, 1.0));
    assert!(d < KS_CRITICAL / n.sqrt());
}

#[test]
fn streams_are_reproducible() {
    let r = radiator();
    let (mut a, mut b, mut c, mut d) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    r.radiate_rest_frame(&mut event_rng(5, 17), 50.0, &mut a)
        .unwrap();
    r.radiate_rest_frame(&mut event_rng(5, 17), 50.0, &mut b)
        .unwrap();
    r.radiate_rest_frame(&mut event_rng(5, 18), 50.0, &mut c)
        .unwrap();
    r.radiate_rest_frame(&mut event_rng(6, 17), 50.0, &mut d)
        .unwrap();
    assert_eq!(a, b);
    assert_ne!(a, c);
    assert_ne!(a, d);
    // the stream of an index does not depend on what was drawn from other streams
    let mut other = event_rng(5, 3);
    let _: u64 = other.random();
    let mut again = Vec::new();
    r.radiate_rest_frame(&mut event_rng(5, 17), 50.0, &mut again)
        .unwrap();
    assert_eq!(a, again);
}
