//! Thermal pion radiation of a de-exciting quirk pair (`docs/physics.md`, items 1-8).
//!
//! A quirk pair of invariant mass `M` and quirk mass `m` has the kinetic energy
//! `E_kin = M - 2m` ([`Diquirk`]); the share `E_pi = E_frac * E_kin` becomes pions, the rest
//! leaves invisibly. In the diquirk rest frame [`Radiator::radiate_rest_frame`] emits pions
//! until `E_pi` is spent, with net charge zero and momentum balanced exactly; the merge then
//! boosts them with the diquirk velocity ([`Diquirk::boost`]) and carries the annihilation jets
//! along with [`annihilation_frame`]. Neutral pions can be decayed with [`decay_pi0_any`]
//! (gamma gamma, [`decay_pi0`], or the Dalitz decay gamma e+ e-, [`decay_pi0_dalitz`]).
//!
//! # The event recipe (in this order)
//! 1. **Draw.** Each pion is neutral with probability 1/3 and charged with probability 2/3;
//!    its `|p|` comes from the [`ThermalSampler`] of its own mass, its direction is isotropic
//!    (`cos theta` uniform in [-1, 1), `phi` uniform), `E = sqrt(p^2 + m^2)`. Pions are drawn
//!    until the summed energy reaches `E_pi` *and* at least two pions exist (a single pion
//!    cannot be at rest with energy `E_pi != m`; the second condition only matters for
//!    `E_pi` below about 1 GeV).
//! 2. **Charge parity.** Net charge 0 needs an even number of charged pions. When it is odd the
//!    last pion changes class (charged <-> neutral) keeping its momentum; its energy is
//!    recomputed with the new mass. This is the paper's "fix the last pion", applied to the
//!    neutral/charged pattern only: it moves one pion per event in half of the events, so the
//!    pi0 fraction shifts by about +1/(6N) (an exact conditioning of the whole event on zero
//!    charge would shift the charged count by about the same amount, -1/6 per event).
//! 3. **Feasibility.** Balancing needs `sum m_i < E_pi` and a non-zero momentum left after
//!    the net momentum is removed. While that fails, the last pion is removed, and when it was
//!    charged the last remaining charged pion with it (the parity stays even). Fewer than two
//!    pions left means no pions at all; this happens only for `E_pi` below about 0.42 GeV (three
//!    pion masses), and always below `2 m(pi0) = 0.27 GeV`.
//! 4. **Signs.** The charged pions get signs uniformly among the assignments with as many pi+
//!    as pi-: exactly the distribution of independent fair signs conditioned on zero net
//!    charge. pi+ and pi- have the same mass, so this leaves every `|p|` spectrum thermal for its
//!    own mass.
//! 5. **Balance.** The mean momentum is subtracted from every pion, then every momentum is
//!    scaled by one factor `a` solving `sum_i sqrt(a^2 |p_i|^2 + m_i^2) = E_pi`, and energies
//!    are recomputed from momentum and mass (every pion on shell). The root lies in
//!    `[(E_pi - sum m)/sum|p|, E_pi/sum|p|]` (from `a|p| <= E <= a|p| + m`), so no fixed bracket
//!    is ever used; Newton's method from the upper end converges monotonically because the
//!    function is convex, and runs to machine precision.
//!
//! Edge cases: `E_pi = 0` gives no pions; a negative, NaN or infinite `E_pi`, or one above
//! [`MAX_PION_BUDGET`] (which would need millions of pions: a corrupt input, not physics), is an
//! error ([`RadiationError::Budget`]).
//!
//! # Random streams
//! [`event_rng`] gives every event its own ChaCha12 stream derived from the run seed and the
//! event's position in the input, so results do not depend on threads or chunking.

use crate::kinematics::{FourVector, Reframe};
use crate::pdg::{PI0, PI0_MASS, PI_PLUS, PI_PLUS_MASS};
use rand::{Rng, SeedableRng};
use rand_distr::{Distribution, Exp1, StandardNormal};
use std::f64::consts::PI;

/// The largest pion budget accepted, in GeV: 1000 TeV, about 2 million pions (80 MB).
pub const MAX_PION_BUDGET: f64 = 1e6;

/// The lowest pion temperature [`Radiator::new`] accepts, in GeV (1 MeV: pions all but at
/// rest). Far below it `m/T` overflows (T below about 1e-309 GeV), and no thermal spectrum of
/// pions is meant there.
pub const MIN_TEMPERATURE: f64 = 1e-3;

/// The highest pion temperature [`Radiator::new`] accepts, in GeV: well above any hadronic
/// scale (the default is the Hagedorn temperature, 0.150 GeV); above it a quirk pair's budget
/// gives a handful of pions, not a thermal spectrum.
pub const MAX_TEMPERATURE: f64 = 10.0;

/// The random generator of one event.
pub type EventRng = rand_chacha::ChaCha12Rng;

/// The random stream of event `index` (0-based position in the input) for `seed`,
/// independent of threads and chunking.
///
/// Derivation: the 32-byte ChaCha key is `seed` in little-endian in its first 8 bytes and zeros
/// after; the ChaCha stream number is `index`. Streams of different indices never overlap.
///
/// ```
/// use quirk_merge::radiation::event_rng;
/// use rand::Rng;
/// let a: u64 = event_rng(7, 3).random();
/// let b: u64 = event_rng(7, 3).random();
/// let c: u64 = event_rng(7, 4).random();
/// assert_eq!(a, b);
/// assert_ne!(a, c);
/// ```
pub fn event_rng(seed: u64, index: u64) -> EventRng {
    let mut key = [0u8; 32];
    key[..8].copy_from_slice(&seed.to_le_bytes());
    let mut rng = EventRng::from_seed(key);
    rng.set_stream(index);
    rng
}

/// What becomes of the neutral pions in the output.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Pi0Mode {
    /// Each pi0 is written as decayed (status 2) with its products ([`decay_pi0_any`]).
    Decay,
    /// Each pi0 is written as a final-state particle (status 1), left to the detector
    /// simulation.
    Stable,
}

/// Parameters of the pion radiation.
#[derive(Debug, Clone, Copy)]
pub struct RadiationConfig {
    /// Temperature of the thermal spectrum in GeV (default `T_H = 0.150`).
    pub temperature: f64,
    /// What becomes of the neutral pions (default [`Pi0Mode::Decay`]).
    pub pi0: Pi0Mode,
}

impl Default for RadiationConfig {
    fn default() -> Self {
        RadiationConfig {
            temperature: 0.150,
            pi0: Pi0Mode::Decay,
        }
    }
}

/// Errors of the radiation step.
#[derive(Debug, thiserror::Error)]
pub enum RadiationError {
    /// The temperature is outside [[`MIN_TEMPERATURE`], [`MAX_TEMPERATURE`]].
    #[error("pion temperature must be in [{MIN_TEMPERATURE}, {MAX_TEMPERATURE}] GeV, got {0} GeV")]
    Temperature(f64),
    /// The pion energy budget is negative, NaN, infinite or above [`MAX_PION_BUDGET`].
    #[error("pion energy budget must be in [0, 1e6] GeV, got {0} GeV")]
    Budget(f64),
    /// `E_frac` is outside [0, 1].
    #[error("E_frac must be in [0, 1], got {0}")]
    Efrac(f64),
    /// The quirk mass is not a positive finite number.
    #[error("quirk mass must be positive and finite, got {0} GeV")]
    QuirkMass(f64),
    /// The quirk pair is lighter than twice the quirk mass (or not time-like).
    #[error(
        "quirk pair invariant mass {pair_mass} GeV is below twice the quirk mass {quirk_mass} GeV"
    )]
    BelowThreshold {
        /// Invariant mass of the pair.
        pair_mass: f64,
        /// The quirk mass used.
        quirk_mass: f64,
    },
}

/// Which of the two analytic envelopes the rejection sampler uses (the one with the higher
/// acceptance for the sampler's `m/T`).
#[derive(Debug, Clone, Copy)]
enum Envelope {
    /// Mass or temperature out of range: every sample is NaN.
    Invalid,
    /// `p^2 dp exp(-E/T) = p E dE exp(-E/T) <= E^2 dE exp(-E/T)`: the kinetic energy
    /// `K = E - m` is a mixture of Gamma(3), Gamma(2), Gamma(1) (from `(K+m)^2 = K^2 + 2mK + m^2`),
    /// accepted with probability `p/E`. Acceptance 0.89 at `m/T = 0.93`, 1 for `m = 0`.
    Relativistic {
        /// Cumulative probabilities of the Gamma(3) and Gamma(2) components.
        cumulative: [f64; 2],
    },
    /// `sqrt(K(K+2m)) (K+m) <= (K + sqrt(2mK)) (K+m)`: a mixture of Gamma(3), Gamma(2),
    /// Gamma(5/2), Gamma(3/2) in `K`, accepted with probability
    /// `sqrt(K+2m)/(sqrt K + sqrt 2m) >= 1/sqrt 2`. Used when `m >> T`.
    NonRelativistic {
        /// Cumulative probabilities of the first three components.
        cumulative: [f64; 3],
        /// `sqrt(2m)`.
        sqrt_2m: f64,
    },
}

/// Nodes on [-1, 1] and weights of the Gauss-Legendre rule used by [`ThermalSampler::cdf`].
const GAUSS_POINTS: usize = 16;

/// Thermal momentum-magnitude sampler for one species:
/// `f(p) ~ p^2 exp(-sqrt(p^2 + m^2)/T)`, sampled exactly by rejection from an analytic envelope
/// (no approximate shape, no table).
///
/// ```
/// use quirk_merge::radiation::{event_rng, ThermalSampler};
/// let s = ThermalSampler::new(0.13957039, 0.150);
/// assert!((s.mean_energy() - 0.499228).abs() < 1e-6);
/// let p = s.sample(&mut event_rng(1, 0));
/// assert!(p > 0.0 && s.cdf(p) > 0.0 && s.cdf(p) < 1.0);
/// ```
#[derive(Debug, Clone)]
pub struct ThermalSampler {
    mass: f64,
    temperature: f64,
    envelope: Envelope,
    mean_energy: f64,
    mean_momentum: f64,
    /// Panel width of the cdf table.
    panel: f64,
    /// `cumulative[k]` = integral of the unnormalised density over `[0, k * panel]`.
    cumulative: Vec<f64>,
    nodes: [f64; GAUSS_POINTS],
    weights: [f64; GAUSS_POINTS],
}

impl ThermalSampler {
    /// The sampler for a particle of `mass` (GeV, >= 0) at `temperature` (GeV, > 0).
    ///
    /// Both must be finite, the temperature positive, and `m/T` finite (a subnormal `T`
    /// overflows it); [`Radiator::new`] checks a narrower range for the pions. Other values
    /// give a sampler whose samples, cdf and means are all NaN.
    pub fn new(mass: f64, temperature: f64) -> Self {
        let (m, t) = (mass, temperature);
        if !(m.is_finite() && m >= 0.0 && t.is_finite() && t > 0.0 && (m / t).is_finite()) {
            return ThermalSampler {
                mass: m,
                temperature: t,
                envelope: Envelope::Invalid,
                mean_energy: f64::NAN,
                mean_momentum: f64::NAN,
                panel: f64::NAN,
                cumulative: vec![0.0, f64::NAN],
                nodes: [0.0; GAUSS_POINTS],
                weights: [0.0; GAUSS_POINTS],
            };
        }
        let x = m / t;
        // x^2 e^x K2(x) and e^x K1(x), with the m = 0 limits (x^2 K2 -> 2, x K1 -> 1)
        let (x2k2, mk1_over_k2) = if x > 0.0 {
            let k1 = scaled_bessel_k(1, x);
            let k2 = scaled_bessel_k(2, x);
            (x * x * k2, m * k1 / k2)
        } else {
            (2.0, 0.0)
        };
        let mean_energy = mk1_over_k2 + 3.0 * t;
        // <|p|> = 2 T e^-x (m^2 + 3mT + 3T^2) / (m^2 K2(x)), with m^2 K2 = T^2 x^2 K2
        let mean_momentum = 2.0 * t * (m * m + 3.0 * m * t + 3.0 * t * t) / (t * t * x2k2);
        // integrals of the envelopes in K with weight e^-K/T; the density itself integrates to
        // z = m^2 T e^x K2(x)
        let relativistic = [2.0 * t * t * t, 2.0 * m * t * t, m * m * t];
        let sqrt_pi = PI.sqrt();
        let sqrt_2m = (2.0 * m).sqrt();
        let nonrelativistic = [
            2.0 * t * t * t,
            m * t * t,
            sqrt_2m * 0.75 * sqrt_pi * t * t * t.sqrt(),
            m * sqrt_2m * 0.5 * sqrt_pi * t * t.sqrt(),
        ];
        let sum_r: f64 = relativistic.iter().sum();
        let sum_n: f64 = nonrelativistic.iter().sum();
        let envelope = if sum_r <= sum_n {
            Envelope::Relativistic {
                cumulative: [
                    relativistic[0] / sum_r,
                    (relativistic[0] + relativistic[1]) / sum_r,
                ],
            }
        } else {
            let c0 = nonrelativistic[0] / sum_n;
            let c1 = c0 + nonrelativistic[1] / sum_n;
            let c2 = c1 + nonrelativistic[2] / sum_n;
            Envelope::NonRelativistic {
                cumulative: [c0, c1, c2],
                sqrt_2m,
            }
        };
        let (nodes, weights) = gauss_legendre();
        let mut sampler = ThermalSampler {
            mass: m,
            temperature: t,
            envelope,
            mean_energy,
            mean_momentum,
            // the density varies on the scale T (relativistic) or sqrt(mT) (non-relativistic)
            panel: t.max((m * t).sqrt()) / 4.0,
            cumulative: Vec::new(),
            nodes,
            weights,
        };
        sampler.cumulative = sampler.cdf_table();
        sampler
    }

    /// The particle mass in GeV.
    pub fn mass(&self) -> f64 {
        self.mass
    }

    /// The temperature in GeV.
    pub fn temperature(&self) -> f64 {
        self.temperature
    }

    /// One momentum magnitude `|p|` in GeV.
    pub fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> f64 {
        let (m, t) = (self.mass, self.temperature);
        match self.envelope {
            Envelope::Invalid => f64::NAN,
            Envelope::Relativistic { cumulative } => loop {
                let u: f64 = rng.random();
                let shape = if u < cumulative[0] {
                    3
                } else if u < cumulative[1] {
                    2
                } else {
                    1
                };
                let k = t * exponential_sum(rng, shape);
                let p = (k * (k + 2.0 * m)).sqrt();
                let accept: f64 = rng.random();
                if accept * (k + m) < p {
                    return p;
                }
            },
            Envelope::NonRelativistic {
                cumulative,
                sqrt_2m,
            } => loop {
                let u: f64 = rng.random();
                let k = t * if u < cumulative[0] {
                    exponential_sum(rng, 3)
                } else if u < cumulative[1] {
                    exponential_sum(rng, 2)
                } else if u < cumulative[2] {
                    exponential_sum(rng, 2) + half_gamma(rng)
                } else {
                    exponential_sum(rng, 1) + half_gamma(rng)
                };
                let accept: f64 = rng.random();
                if accept * (k.sqrt() + sqrt_2m) < (k + 2.0 * m).sqrt() {
                    return (k * (k + 2.0 * m)).sqrt();
                }
            },
        }
    }

    /// The exact cumulative distribution of `|p|`, by 16-point Gauss-Legendre integration on
    /// panels (relative accuracy ~1e-15); for goodness-of-fit tests.
    pub fn cdf(&self, p: f64) -> f64 {
        if p.is_nan() || matches!(self.envelope, Envelope::Invalid) {
            return f64::NAN;
        }
        if p <= 0.0 {
            return 0.0;
        }
        let total = self.cumulative[self.cumulative.len() - 1];
        let k = (p / self.panel).floor();
        if k >= (self.cumulative.len() - 1) as f64 {
            return 1.0;
        }
        let k = k as usize;
        let lo = k as f64 * self.panel;
        ((self.cumulative[k] + self.integrate(lo, p)) / total).min(1.0)
    }

    /// `<E> = m K1(m/T)/K2(m/T) + 3T` in GeV.
    pub fn mean_energy(&self) -> f64 {
        self.mean_energy
    }

    /// `<|p|> = 2T e^(-m/T) (m^2 + 3mT + 3T^2) / (m^2 K2(m/T))` in GeV.
    pub fn mean_momentum(&self) -> f64 {
        self.mean_momentum
    }

    /// The unnormalised density `p^2 exp(-(E - m)/T)` (the factor `exp(-m/T)` dropped so that
    /// nothing underflows for small T).
    fn density(&self, p: f64) -> f64 {
        let m = self.mass;
        let e = (p * p + m * m).sqrt();
        p * p * (-(p * p / (e + m)) / self.temperature).exp()
    }

    fn integrate(&self, lo: f64, hi: f64) -> f64 {
        let half = 0.5 * (hi - lo);
        let mid = 0.5 * (hi + lo);
        let mut sum = 0.0;
        for (x, w) in self.nodes.iter().zip(&self.weights) {
            sum += w * self.density(mid + half * x);
        }
        sum * half
    }

    /// Cumulative integrals at the panel edges, out to where the tail is below 1e-20 of the
    /// total.
    fn cdf_table(&self) -> Vec<f64> {
        let h = self.panel;
        // beyond the mode of the density (2T relativistic, sqrt(2mT) non-relativistic)
        let past_mode = 2.0 * self.temperature + (2.0 * self.mass * self.temperature).sqrt();
        let mut cumulative = vec![0.0];
        let mut total = 0.0;
        for k in 0..1_000_000u32 {
            let lo = f64::from(k) * h;
            let piece = self.integrate(lo, lo + h);
            total += piece;
            cumulative.push(total);
            if lo > past_mode && piece <= 1e-20 * total {
                break;
            }
        }
        cumulative
    }
}

/// Sum of `n` standard exponential variates: a Gamma(n, 1) variate.
fn exponential_sum<R: Rng + ?Sized>(rng: &mut R, n: u32) -> f64 {
    let mut s = 0.0;
    for _ in 0..n {
        let e: f64 = Exp1.sample(rng);
        s += e;
    }
    s
}

/// A Gamma(1/2, 1) variate: half the square of a standard normal.
fn half_gamma<R: Rng + ?Sized>(rng: &mut R) -> f64 {
    let z: f64 = StandardNormal.sample(rng);
    0.5 * z * z
}

/// `e^x K_n(x)` for finite `x > 0` from `K_n(x) = int_0^inf exp(-x cosh t) cosh(n t) dt`, by
/// the trapezoidal rule (exponentially accurate for this analytic, even integrand). Other `x`
/// give NaN: for an infinite `x` the step would be 0 and the sum would never end.
fn scaled_bessel_k(n: i32, x: f64) -> f64 {
    if !(x > 0.0 && x.is_finite()) {
        return f64::NAN;
    }
    let h = 0.05 * (1.0f64).min(1.0 / x.sqrt());
    let nf = f64::from(n);
    let mut sum = 0.5; // t = 0: exp(0) cosh(0), half weight
    let mut previous = 1.0;
    let mut t = h;
    loop {
        // cosh t - 1 = 2 sinh^2(t/2) without cancellation
        let s = (0.5 * t).sinh();
        let term = (-x * 2.0 * s * s).exp() * (nf * t).cosh();
        sum += term;
        if (term < previous && term < 1e-18 * sum) || t > 1e3 {
            break;
        }
        previous = term;
        t += h;
    }
    sum * h
}

/// Gauss-Legendre nodes and weights on [-1, 1] by Newton's method on the Legendre polynomial.
fn gauss_legendre() -> ([f64; GAUSS_POINTS], [f64; GAUSS_POINTS]) {
    let n = GAUSS_POINTS;
    let nf = n as f64;
    let mut nodes = [0.0; GAUSS_POINTS];
    let mut weights = [0.0; GAUSS_POINTS];
    for i in 0..n {
        let mut x = (PI * (i as f64 + 0.75) / (nf + 0.5)).cos();
        let mut derivative = 1.0;
        for _ in 0..100 {
            // P_n(x) and P_{n-1}(x) by the three-term recurrence
            let (mut p0, mut p1) = (1.0, x);
            for k in 2..=n {
                let kf = k as f64;
                let p2 = ((2.0 * kf - 1.0) * x * p1 - (kf - 1.0) * p0) / kf;
                p0 = p1;
                p1 = p2;
            }
            derivative = nf * (x * p1 - p0) / (x * x - 1.0);
            let step = p1 / derivative;
            x -= step;
            if step.abs() < 1e-16 {
                break;
            }
        }
        nodes[i] = x;
        weights[i] = 2.0 / ((1.0 - x * x) * derivative * derivative);
    }
    (nodes, weights)
}

/// One radiated pion.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pion {
    /// 211, -211 or 111.
    pub pdg_id: i32,
    /// Four-momentum in GeV (on shell).
    pub momentum: crate::FourVector,
}

/// The diquirk system of one event: items 1, 2, 6 and 8 of `physics.md`.
///
/// ```
/// use quirk_merge::radiation::Diquirk;
/// use quirk_merge::FourVector;
/// let q = FourVector::from_p3_mass(300.0, 0.0, 100.0, 1000.0);
/// let qbar = FourVector::from_p3_mass(-300.0, 0.0, 400.0, 1000.0);
/// let d = Diquirk::new(&q, &qbar, 1000.0).unwrap();
/// let e_pi = d.pion_budget(0.5).unwrap();
/// assert!((e_pi - 0.5 * (d.mass - 2000.0)).abs() < 1e-9);
/// assert!((2000.0 + e_pi + d.invisible_energy(0.5).unwrap() - d.mass).abs() < 1e-9);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Diquirk {
    /// `P = p(q') + p(q'bar)`.
    pub momentum: FourVector,
    /// `M = sqrt(P^2)`.
    pub mass: f64,
    /// `E_kin = M - 2m >= 0`.
    pub kinetic_energy: f64,
}

impl Diquirk {
    /// Relative tolerance below `2m` within which `M` is taken as `2m` (`E_kin = 0`): the
    /// rounding of momenta printed with ~11 significant digits.
    pub const THRESHOLD_TOLERANCE: f64 = 1e-7;

    /// The system of a quirk and an antiquirk of mass `quirk_mass`.
    pub fn new(
        quirk: &FourVector,
        antiquirk: &FourVector,
        quirk_mass: f64,
    ) -> Result<Self, RadiationError> {
        if !(quirk_mass.is_finite() && quirk_mass > 0.0) {
            return Err(RadiationError::QuirkMass(quirk_mass));
        }
        let momentum = *quirk + *antiquirk;
        let mass = momentum.mass();
        let threshold = 2.0 * quirk_mass;
        let below = || RadiationError::BelowThreshold {
            pair_mass: mass,
            quirk_mass,
        };
        if !(mass.is_finite() && momentum.is_finite()) {
            return Err(below());
        }
        let kinetic_energy = if mass >= threshold {
            mass - threshold
        } else if threshold - mass <= Self::THRESHOLD_TOLERANCE * threshold {
            0.0
        } else {
            return Err(below());
        };
        Ok(Diquirk {
            momentum,
            mass,
            kinetic_energy,
        })
    }

    /// `E_pi = E_frac * E_kin` for `E_frac` in [0, 1].
    pub fn pion_budget(&self, efrac: f64) -> Result<f64, RadiationError> {
        if !(0.0..=1.0).contains(&efrac) {
            return Err(RadiationError::Efrac(efrac));
        }
        Ok(efrac * self.kinetic_energy)
    }

    /// `(1 - E_frac) E_kin`, the energy that leaves invisibly (dark glueballs).
    pub fn invisible_energy(&self, efrac: f64) -> Result<f64, RadiationError> {
        Ok(self.kinetic_energy - self.pion_budget(efrac)?)
    }

    /// The velocity `P_vec / P_E` that takes the rest frame to the lab: apply with
    /// [`FourVector::boost`].
    pub fn boost(&self) -> [f64; 3] {
        self.momentum.boost_to_lab()
    }
}

/// Item 7: the transformation taking the annihilation products, given in the frame where the
/// heavy scalar (mass `2m`) has `scalar` momentum, first into the scalar's rest frame -- taken as
/// the diquirk rest frame -- and then out with the diquirk velocity. The products then follow
/// the diquirk momentum.
pub fn annihilation_frame(scalar: &FourVector, diquirk: &Diquirk) -> Reframe {
    Reframe::new(scalar, &diquirk.momentum)
}

/// A reusable radiator: the thermal samplers for pi+- and pi0 are built once.
#[derive(Debug, Clone)]
pub struct Radiator {
    config: RadiationConfig,
    charged: ThermalSampler,
    neutral: ThermalSampler,
}

impl Radiator {
    /// A radiator for `config`; the temperature must be in [[`MIN_TEMPERATURE`],
    /// [`MAX_TEMPERATURE`]].
    pub fn new(config: RadiationConfig) -> Result<Self, RadiationError> {
        let t = config.temperature;
        if !(MIN_TEMPERATURE..=MAX_TEMPERATURE).contains(&t) {
            return Err(RadiationError::Temperature(t));
        }
        Ok(Radiator {
            config,
            charged: ThermalSampler::new(PI_PLUS_MASS, t),
            neutral: ThermalSampler::new(PI0_MASS, t),
        })
    }

    /// The configuration.
    pub fn config(&self) -> &RadiationConfig {
        &self.config
    }

    /// The sampler of the charged pions.
    pub fn charged_sampler(&self) -> &ThermalSampler {
        &self.charged
    }

    /// The sampler of the neutral pions.
    pub fn neutral_sampler(&self) -> &ThermalSampler {
        &self.neutral
    }

    /// Pions in the diquirk rest frame for a budget `e_pi` (GeV), following the recipe of the
    /// module documentation: species 1/3 each, thermal `|p|` per species, isotropic, drawn
    /// until the energy is spent; net charge exactly 0; `sum p = 0` and `sum E = e_pi` to machine
    /// precision. `out` is cleared first; it is left empty for `e_pi = 0` and for budgets too
    /// small for two pions.
    ///
    /// ```
    /// use quirk_merge::radiation::{event_rng, RadiationConfig, Radiator};
    /// use quirk_merge::FourVector;
    /// let radiator = Radiator::new(RadiationConfig::default())?;
    /// let mut pions = Vec::new();
    /// radiator.radiate_rest_frame(&mut event_rng(42, 0), 100.0, &mut pions)?;
    /// let total: FourVector = pions.iter().map(|p| p.momentum).sum();
    /// assert!(total.p() < 1e-10 && (total.e - 100.0).abs() < 1e-10);
    /// let charge: i32 = pions.iter().map(|p| p.pdg_id.signum() * (p.pdg_id != 111) as i32).sum();
    /// assert_eq!(charge, 0);
    /// # Ok::<(), quirk_merge::radiation::RadiationError>(())
    /// ```
    pub fn radiate_rest_frame<R: Rng + ?Sized>(
        &self,
        rng: &mut R,
        e_pi: f64,
        out: &mut Vec<Pion>,
    ) -> Result<(), RadiationError> {
        out.clear();
        if !(0.0..=MAX_PION_BUDGET).contains(&e_pi) {
            return Err(RadiationError::Budget(e_pi));
        }
        if e_pi == 0.0 {
            return Ok(());
        }
        // 1. draw; charged pions carry the placeholder id 211 until step 4
        let mut sum_e = 0.0;
        while sum_e < e_pi || out.len() < 2 {
            let neutral = rng.random_range(0..3u32) == 0;
            let (pdg_id, sampler) = if neutral {
                (PI0, &self.neutral)
            } else {
                (PI_PLUS, &self.charged)
            };
            let p = sampler.sample(rng);
            let momentum = isotropic(rng, p, sampler.mass);
            sum_e += momentum.e;
            out.push(Pion { pdg_id, momentum });
        }
        // 2. an even number of charged pions
        let charged = out.iter().filter(|p| p.pdg_id != PI0).count();
        if charged % 2 == 1 {
            if let Some(last) = out.last_mut() {
                last.pdg_id = if last.pdg_id == PI0 { PI_PLUS } else { PI0 };
                let q = last.momentum;
                last.momentum = FourVector::from_p3_mass(q.px, q.py, q.pz, pion_mass(last.pdg_id));
            }
        }
        // 3. remove the net momentum; drop pions from the end until balancing is possible
        let sum_q = loop {
            if out.len() < 2 {
                out.clear();
                return Ok(());
            }
            remove_net_momentum(out);
            let sum_m: f64 = out.iter().map(|p| pion_mass(p.pdg_id)).sum();
            let sum_q: f64 = out.iter().map(|p| p.momentum.p()).sum();
            if sum_m < e_pi && sum_q > 0.0 {
                break sum_q;
            }
            remove_last_keeping_parity(out);
        };
        // 4. signs, uniform among the assignments with net charge 0
        let mut remaining = out.iter().filter(|p| p.pdg_id != PI0).count() as u64;
        let mut plus = remaining / 2;
        for pion in out.iter_mut().filter(|p| p.pdg_id != PI0) {
            let positive = rng.random_range(0..remaining) < plus;
            pion.pdg_id = if positive { PI_PLUS } else { -PI_PLUS };
            plus -= u64::from(positive);
            remaining -= 1;
        }
        // 5. one scale factor for the energy
        let a = solve_scale(out, e_pi, sum_q);
        for pion in out.iter_mut() {
            let q = pion.momentum;
            pion.momentum =
                FourVector::from_p3_mass(a * q.px, a * q.py, a * q.pz, pion_mass(pion.pdg_id));
        }
        Ok(())
    }

    /// [`Radiator::radiate_rest_frame`], then every pion boosted with the velocity `beta` of the
    /// diquirk system (e.g. [`Diquirk::boost`]).
    pub fn radiate<R: Rng + ?Sized>(
        &self,
        rng: &mut R,
        e_pi: f64,
        beta: [f64; 3],
        out: &mut Vec<Pion>,
    ) -> Result<(), RadiationError> {
        self.radiate_rest_frame(rng, e_pi, out)?;
        for pion in out.iter_mut() {
            pion.momentum = pion.momentum.boost(beta);
        }
        Ok(())
    }
}

/// Mass of a pion id (211, -211, 111).
fn pion_mass(pdg_id: i32) -> f64 {
    if pdg_id == PI0 {
        PI0_MASS
    } else {
        PI_PLUS_MASS
    }
}

/// On-shell four-vector of momentum `p` in an isotropic direction.
fn isotropic<R: Rng + ?Sized>(rng: &mut R, p: f64, mass: f64) -> FourVector {
    let u: f64 = rng.random();
    let v: f64 = rng.random();
    let cos_theta = 2.0 * u - 1.0;
    let sin_theta = ((1.0 - cos_theta) * (1.0 + cos_theta)).sqrt();
    let (sin_phi, cos_phi) = (PI * (2.0 * v - 1.0)).sin_cos();
    FourVector::from_p3_mass(
        p * sin_theta * cos_phi,
        p * sin_theta * sin_phi,
        p * cos_theta,
        mass,
    )
}

/// Subtract the mean three-momentum from every pion (energies are recomputed later).
fn remove_net_momentum(pions: &mut [Pion]) {
    let n = pions.len() as f64;
    let (mut x, mut y, mut z) = (0.0, 0.0, 0.0);
    for p in pions.iter() {
        x += p.momentum.px;
        y += p.momentum.py;
        z += p.momentum.pz;
    }
    let (x, y, z) = (x / n, y / n, z / n);
    for p in pions.iter_mut() {
        p.momentum.px -= x;
        p.momentum.py -= y;
        p.momentum.pz -= z;
    }
}

/// Drop the last pion; when it was charged, drop the last remaining charged pion too, so the
/// number of charged pions stays even.
fn remove_last_keeping_parity(pions: &mut Vec<Pion>) {
    if let Some(last) = pions.pop() {
        if last.pdg_id != PI0 {
            if let Some(i) = pions.iter().rposition(|p| p.pdg_id != PI0) {
                pions.remove(i);
            }
        }
    }
}

/// Neumaier-compensated sum of the energies `sqrt(a^2 |p_i|^2 + m_i^2)` minus `e_pi`, and its
/// derivative in `a`.
fn energy_excess(pions: &[Pion], a: f64, e_pi: f64) -> (f64, f64) {
    let mut sum = -e_pi;
    let mut compensation = 0.0;
    let mut derivative = 0.0;
    for p in pions {
        let q2 = p.momentum.p2();
        let m = pion_mass(p.pdg_id);
        let e = (a * a * q2 + m * m).sqrt();
        let t = sum + e;
        compensation += if sum.abs() >= e {
            (sum - t) + e
        } else {
            (e - t) + sum
        };
        sum = t;
        if e > 0.0 {
            derivative += a * q2 / e;
        }
    }
    (sum + compensation, derivative)
}

/// The root `a` of `sum_i sqrt(a^2 |p_i|^2 + m_i^2) = e_pi`, given `sum m_i < e_pi` and
/// `sum_q = sum |p_i| > 0`.
///
/// The function is increasing and convex in `a`, so Newton's method started at the upper bound
/// `e_pi / sum_q` decreases monotonically onto the root; it stops when a step no longer lowers
/// `a` (machine precision). A step below the lower bound (only by rounding) falls back to
/// bisection.
fn solve_scale(pions: &[Pion], e_pi: f64, sum_q: f64) -> f64 {
    let sum_m: f64 = pions.iter().map(|p| pion_mass(p.pdg_id)).sum();
    let lower = ((e_pi - sum_m) / sum_q).max(0.0);
    let mut a = e_pi / sum_q;
    for _ in 0..200 {
        let (f, df) = energy_excess(pions, a, e_pi);
        if f <= 0.0 || df <= 0.0 {
            break;
        }
        let mut next = a - f / df;
        if next < lower {
            next = 0.5 * (lower + a);
        }
        if next >= a {
            break;
        }
        a = next;
    }
    a
}

/// pi0 -> gamma gamma: two photons back to back with `E = m/2` in the pi0 rest frame, isotropic
/// there, carried to the pi0 momentum. `m` is the invariant mass of `pi0` as given (not the
/// nominal mass), so the photons sum to `pi0` to rounding and are massless.
///
/// The decay angle is drawn relative to the pi0 direction and the lab momenta are written in
/// closed form (`E_1,2 = (E +- |p| cos theta*)/2`), which keeps the soft photon of a fast pi0
/// precise. A pi0 at rest decays in an isotropic direction. `pi0` must be time-like (a
/// space-like input is treated as massless).
///
/// ```
/// use quirk_merge::radiation::{decay_pi0, event_rng};
/// use quirk_merge::FourVector;
/// let pi0 = FourVector::from_p3_mass(1.0, 2.0, 3.0, 0.1349768);
/// let [g1, g2] = decay_pi0(&mut event_rng(1, 0), &pi0);
/// assert!(((g1 + g2) - pi0).max_abs() < 1e-12);
/// assert!(g1.m2().abs() < 1e-12 * g1.e * g1.e);
/// ```
pub fn decay_pi0<R: Rng + ?Sized>(rng: &mut R, pi0: &FourVector) -> [FourVector; 2] {
    let p = pi0.p();
    let e = pi0.e;
    // E - |p| directly; m^2 = (E - p)(E + p) by definition, so the identities below are exact
    let e_minus_p = (e - p).max(0.0);
    let m = (e_minus_p * (e + p)).sqrt();
    let u: f64 = rng.random();
    let v: f64 = rng.random();
    // 1 - c and 1 + c without cancellation
    let one_minus_c = 2.0 * (1.0 - u);
    let one_plus_c = 2.0 * u;
    let sin_theta = (one_minus_c * one_plus_c).sqrt();
    let (sin_phi, cos_phi) = (PI * (2.0 * v - 1.0)).sin_cos();
    let axis = if p > 0.0 {
        [pi0.px / p, pi0.py / p, pi0.pz / p]
    } else {
        [0.0, 0.0, 1.0]
    };
    let (b1, b2) = perpendicular_basis(axis);
    let half_m = 0.5 * m;
    let t = [
        half_m * sin_theta * (cos_phi * b1[0] + sin_phi * b2[0]),
        half_m * sin_theta * (cos_phi * b1[1] + sin_phi * b2[1]),
        half_m * sin_theta * (cos_phi * b1[2] + sin_phi * b2[2]),
    ];
    // longitudinal momenta (E c +- p)/2 and energies (E +- p c)/2, written as sums of
    // non-negative terms where the difference could cancel
    let long1 = 0.5 * (e * one_plus_c - e_minus_p);
    let long2 = 0.5 * (e * one_minus_c - e_minus_p);
    let e1 = 0.5 * (e_minus_p + p * one_plus_c);
    let e2 = 0.5 * (e_minus_p + p * one_minus_c);
    let photon = |sign: f64, long: f64, energy: f64| {
        FourVector::new(
            sign * t[0] + long * axis[0],
            sign * t[1] + long * axis[1],
            sign * t[2] + long * axis[2],
            energy,
        )
    };
    [photon(1.0, long1, e1), photon(-1.0, long2, e2)]
}

/// How a decayed pi0 ends: two photons, or a photon and an e+e- pair (the Dalitz decay).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Pi0Decay {
    /// pi0 -> gamma gamma ([`decay_pi0`]).
    TwoPhotons([FourVector; 2]),
    /// pi0 -> gamma e- e+ ([`decay_pi0_dalitz`]): the photon, the electron, the positron.
    Dalitz([FourVector; 3]),
}

/// A pi0 decayed in one of its two channels: gamma gamma with the PDG branching ratio
/// [`crate::pdg::PI0_TO_GAMMA_GAMMA`] (98.823%), otherwise gamma e+ e- (1.177%: the Dalitz
/// decay, 1.174%, with the 3e-5 of the rarer channels, which leave the same tracks or none).
/// The first random number chooses the channel, the rest are the decay's.
///
/// ```
/// use quirk_merge::radiation::{decay_pi0_any, event_rng, Pi0Decay};
/// use quirk_merge::FourVector;
/// let pi0 = FourVector::from_p3_mass(0.3, -0.2, 1.0, 0.1349768);
/// let mut dalitz = 0;
/// let mut rng = event_rng(3, 0);
/// for _ in 0..10_000 {
///     match decay_pi0_any(&mut rng, &pi0) {
///         Pi0Decay::TwoPhotons([a, b]) => assert!(((a + b) - pi0).max_abs() < 1e-12),
///         Pi0Decay::Dalitz([g, em, ep]) => {
///             dalitz += 1;
///             assert!(((g + em + ep) - pi0).max_abs() < 1e-12);
///         }
///     }
/// }
/// assert!((70..170).contains(&dalitz)); // 117.7 expected
/// ```
pub fn decay_pi0_any<R: Rng + ?Sized>(rng: &mut R, pi0: &FourVector) -> Pi0Decay {
    let u: f64 = rng.random();
    if u < crate::pdg::PI0_TO_GAMMA_GAMMA {
        Pi0Decay::TwoPhotons(decay_pi0(rng, pi0))
    } else {
        Pi0Decay::Dalitz(decay_pi0_dalitz(rng, pi0))
    }
}

/// pi0 -> gamma e- e+ (returned in that order), carried to the pi0 momentum.
///
/// The pair mass follows the Kroll-Wada spectrum (N. M. Kroll and W. Wada, Phys. Rev. 98 (1955)
/// 1355) with the transition form factor `F(x) = 1 + a x`: in `x = m_ee^2 / m^2` (`m` the pi0's
/// invariant mass as given),
/// `dG/dx ~ (1 - x)^3 / x * (1 + 2 eps / x) * sqrt(1 - 4 eps / x) * F(x)^2`, `eps = m_e^2 / m^2`,
/// for `4 eps <= x <= 1`; drawn as `1/x` (log-uniform) and accepted with the rest, which is at
/// most 1.5 F(1)^2. In the pi0 frame the virtual photon and the photon are back to back in an
/// isotropic direction; in the pair's frame the electron's angle `theta` to the pair's direction
/// of flight follows `1 + cos^2 theta + (1 - beta^2) sin^2 theta` (the one-photon exchange form,
/// `beta` the electron velocity there), with `phi` uniform. `pi0` must be time-like; a pi0
/// lighter than an e+e- pair (not a pi0) decays to two photons instead, with the third vector
/// zero.
pub fn decay_pi0_dalitz<R: Rng + ?Sized>(rng: &mut R, pi0: &FourVector) -> [FourVector; 3] {
    use crate::pdg::{ELECTRON_MASS, PI0_FORM_FACTOR_SLOPE};
    let m = pi0.m2().max(0.0).sqrt();
    let me = ELECTRON_MASS;
    if m.is_nan() || m <= 2.0 * me {
        let [a, b] = decay_pi0(rng, pi0);
        return [a, b, FourVector::ZERO];
    }
    let eps = (me / m) * (me / m);
    let x_min = 4.0 * eps;
    let f1 = 1.0 + PI0_FORM_FACTOR_SLOPE;
    let w_max = 1.5 * f1 * f1;
    let x = loop {
        let u: f64 = rng.random();
        let x = x_min * (1.0 / x_min).powf(u);
        let w = (1.0 - x).powi(3)
            * (1.0 + 2.0 * eps / x)
            * (1.0 - x_min / x).max(0.0).sqrt()
            * (1.0 + PI0_FORM_FACTOR_SLOPE * x).powi(2);
        if rng.random::<f64>() * w_max < w {
            break x;
        }
    };
    let m_ee = m * x.sqrt();
    // pi0 frame: photon and pair back to back
    let q = 0.5 * (m * m - m_ee * m_ee) / m;
    let photon = isotropic(rng, q, 0.0);
    let pair = FourVector::from_p3_mass(-photon.px, -photon.py, -photon.pz, m_ee);
    // pair frame: the electron at theta to the pair's flight direction
    let beta2 = (1.0 - 4.0 * me * me / (m_ee * m_ee)).max(0.0);
    let cos_t = loop {
        let c: f64 = 2.0 * rng.random::<f64>() - 1.0;
        // 1 + c^2 + (1 - beta^2)(1 - c^2) = 2 - beta^2 + beta^2 c^2, at most 2
        if 2.0 * rng.random::<f64>() < 2.0 - beta2 + beta2 * c * c {
            break c;
        }
    };
    let sin_t = (1.0 - cos_t * cos_t).max(0.0).sqrt();
    let phi = 2.0 * PI * rng.random::<f64>();
    let axis = [-photon.px / q, -photon.py / q, -photon.pz / q];
    let (b1, b2) = perpendicular_basis(axis);
    let k = 0.5 * m_ee * beta2.sqrt();
    let (sp, cp) = phi.sin_cos();
    let n: [f64; 3] = std::array::from_fn(|i| cos_t * axis[i] + sin_t * (cp * b1[i] + sp * b2[i]));
    let e_e = 0.5 * m_ee;
    let to_pi0 = pair.boost_to_lab();
    let electron = FourVector::new(k * n[0], k * n[1], k * n[2], e_e).boost(to_pi0);
    // the pi0 frame to the lab; the positron is what the pi0 leaves, so that the three sum to
    // it to rounding (two boosts of a fast pi0 lose about 1e-12 of it), and is on shell to
    // far better than its mass (tests: `dalitz_decay_kinematics`)
    let to_lab = pi0.boost_to_lab();
    let (mut photon, mut electron) = (photon.boost(to_lab), electron.boost(to_lab));
    // energies from the momenta: a soft photon or electron thrown backwards by a fast pi0 is a
    // difference of large terms, and its boosted energy alone is off shell by gamma^2 x 1e-16
    photon.e = photon.p();
    electron.e = (electron.p() * electron.p() + me * me).sqrt();
    [photon, electron, *pi0 - photon - electron]
}

/// Two unit vectors completing `axis` (a unit vector) to an orthonormal basis.
fn perpendicular_basis(axis: [f64; 3]) -> ([f64; 3], [f64; 3]) {
    // cross with the coordinate axis least aligned with `axis`
    let [x, y, z] = axis;
    let helper = if x.abs() <= y.abs() && x.abs() <= z.abs() {
        [1.0, 0.0, 0.0]
    } else if y.abs() <= z.abs() {
        [0.0, 1.0, 0.0]
    } else {
        [0.0, 0.0, 1.0]
    };
    let cross = |a: [f64; 3], b: [f64; 3]| {
        [
            a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0],
        ]
    };
    let b1 = cross(axis, helper);
    let n = (b1[0] * b1[0] + b1[1] * b1[1] + b1[2] * b1[2]).sqrt();
    let b1 = [b1[0] / n, b1[1] / n, b1[2] / n];
    let b2 = cross(axis, b1);
    (b1, b2)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bessel_values() {
        // K1(1) = 0.6019072301972346, K2(1) = 1.624838898635177 (tables)
        let e = 1.0f64.exp();
        assert!((scaled_bessel_k(1, 1.0) / e - 0.6019072301972346).abs() < 1e-14);
        assert!((scaled_bessel_k(2, 1.0) / e - 1.624838898635177).abs() < 1e-14);
        assert!(scaled_bessel_k(2, f64::INFINITY).is_nan() && scaled_bessel_k(2, 0.0).is_nan());
        // K2(x) -> 2/x^2 for small x; large x: e^x K_n(x) -> sqrt(pi/(2x))
        let x = 1e-6;
        assert!((x * x * scaled_bessel_k(2, x) * (-x).exp() - 2.0).abs() < 1e-9);
        let x = 1e4;
        let asymptotic = (PI / (2.0 * x)).sqrt() * (1.0 + 15.0 / (8.0 * x));
        assert!((scaled_bessel_k(2, x) / asymptotic - 1.0).abs() < 1e-7);
    }

    #[test]
    fn gauss_legendre_integrates_polynomials() {
        let (x, w) = gauss_legendre();
        assert!((w.iter().sum::<f64>() - 2.0).abs() < 1e-14);
        // exact for degree <= 31
        let i30: f64 = x.iter().zip(&w).map(|(x, w)| w * x.powi(30)).sum();
        assert!((i30 - 2.0 / 31.0).abs() < 1e-14);
    }

    #[test]
    fn cdf_normalisation_matches_bessel() {
        for &(m, t) in &[
            (PI_PLUS_MASS, 0.150),
            (PI0_MASS, 0.05),
            (0.0, 0.2),
            (1.0, 0.001),
        ] {
            let s = ThermalSampler::new(m, t);
            let total = s.cumulative[s.cumulative.len() - 1];
            let x: f64 = m / t;
            let exact = if m > 0.0 {
                m * m * t * scaled_bessel_k(2, x)
            } else {
                2.0 * t * t * t
            };
            assert!((total / exact - 1.0).abs() < 1e-12, "m {m} T {t}");
        }
    }

    #[test]
    fn invalid_parameters_give_nan_without_hanging() {
        let mut rng = event_rng(1, 0);
        for (m, t) in [
            (0.1, 0.0),
            (0.1, f64::NAN),
            (-1.0, 0.1),
            (f64::INFINITY, 0.1),
            // m/T overflows: the Bessel sum's step was 0 and it never ended
            (0.1, 1e-315),
            (0.1, 5e-324),
        ] {
            let s = ThermalSampler::new(m, t);
            assert!(s.sample(&mut rng).is_nan());
            assert!(s.cdf(0.3).is_nan() && s.mean_energy().is_nan());
        }
    }

    #[test]
    fn envelope_choice() {
        assert!(matches!(
            ThermalSampler::new(PI_PLUS_MASS, 0.150).envelope,
            Envelope::Relativistic { .. }
        ));
        assert!(matches!(
            ThermalSampler::new(PI_PLUS_MASS, 0.01).envelope,
            Envelope::NonRelativistic { .. }
        ));
    }

    #[test]
    fn nonrelativistic_sampler_mean() {
        // m/T = 100: the non-relativistic envelope; <|p|> from the closed form
        let s = ThermalSampler::new(1.0, 0.01);
        let mut rng = event_rng(5, 0);
        let n = 20_000;
        let (mut sum, mut sum2) = (0.0, 0.0);
        for _ in 0..n {
            let p = s.sample(&mut rng);
            sum += p;
            sum2 += p * p;
        }
        let mean = sum / n as f64;
        let sd = (sum2 / n as f64 - mean * mean).sqrt();
        assert!((mean - s.mean_momentum()).abs() < 4.0 * sd / (n as f64).sqrt());
    }

    #[test]
    fn scale_solver_is_exact() {
        let mut pions: Vec<Pion> = (0..50)
            .map(|i| {
                let x = f64::from(i);
                Pion {
                    pdg_id: if i % 3 == 0 { PI0 } else { PI_PLUS },
                    momentum: FourVector::from_p3_mass(
                        (x * 0.7).sin(),
                        (x * 1.3).cos(),
                        (x * 0.4).sin() * 2.0,
                        pion_mass(if i % 3 == 0 { PI0 } else { PI_PLUS }),
                    ),
                }
            })
            .collect();
        remove_net_momentum(&mut pions);
        let sum_q: f64 = pions.iter().map(|p| p.momentum.p()).sum();
        // budgets far above and just above the mass threshold: no fixed bracket
        for e_pi in [1e4, 60.0, 7.0] {
            let a = solve_scale(&pions, e_pi, sum_q);
            let (f, _) = energy_excess(&pions, a, e_pi);
            assert!(f.abs() < 1e-14 * e_pi, "e_pi {e_pi}: residual {f}");
        }
    }
}
