//! The merge of quirk-pair production, pion radiation and annihilation jets
//! (physics.md, "Per event").
//!
//! For each production event:
//! 1. the quirk pair is found (`quirk_pid`, or detected: the heavy
//!    non-Standard-Model `+id/-id` pair; the last copy of each when a shower
//!    made several); P = p(q') + p(q'bar), M = sqrt(P^2), m = the mean of the two
//!    quirks' invariant masses, E_kin = M - 2m; a quirk that decays (ends in
//!    a vertex with outgoing particles) is an error for the event: quirks are
//!    stable, and its daughters would carry its energy a second time;
//! 2. pions for E_pi = efrac * E_kin are radiated in the diquirk rest frame
//!    ([`crate::radiation`]) and boosted with beta = P/P_E;
//! 3. the annihilation: the next event of the jets sample supplies a heavy
//!    scalar and its whole decay tree, carried from the scalar's rest frame to
//!    rest in the diquirk frame and then boosted with the same beta (vertex
//!    positions transform with it, relative to the scalar's production point);
//!    without a jets sample the scalar (mass 2m, at rest in the diquirk frame)
//!    decays isotropically into two colour-connected gluons (unshowered);
//! 4. the rest of the production event is kept (beams, ISR, remnants); the
//!    quirks become status 2 and end in one new vertex whose outgoing particles
//!    are the pions, the scalar (status 2) and one invisible particle
//!    ([`INVISIBLE_PID`], status 1) carrying the remaining four-momentum
//!    (the dark radiation, (1 - efrac) E_kin + 2m - M_scalar in the rest frame),
//!    so that the vertex conserves four-momentum.
//!
//! Energy is conserved with every particle physical ([`energy_budget`]): when
//! the jets sample's scalar is heavier than `M - efrac E_kin` allows, the pion
//! budget is reduced to `M - M_scalar` (the event is counted, and is an error
//! under `--strict`) and the invisible particle, whose energy is then zero, is
//! left out; a pair lighter than the scalar cannot be merged (an error for the
//! event). The invisible particle is never space-like and never has negative
//! energy.
//!
//! pi0s decay (status 2 pi0 with a decay vertex) to two photons or, in 1.18%
//! of decays, to gamma e- e+ ([`radiation::decay_pi0_any`]) unless
//! [`Pi0Mode::Stable`] keeps them as status 1. Copied particles lose their
//! HepMC2 barcodes (writers renumber) and copied colour-flow values are
//! shifted above the production event's largest tag so that they never clash.

use crate::cli::{check_number, Bounds};
use crate::error::{Error, Result};
use crate::event::{Event, Particle, ParticleId, Vertex, VertexId};
use crate::kinematics::{FourVector, Reframe};
use crate::pdg;
use crate::radiation::{
    self, Pi0Decay, Pi0Mode, Pion, RadiationConfig, Radiator, MAX_TEMPERATURE, MIN_TEMPERATURE,
};
use rand::Rng;
use std::collections::HashMap;

/// PDG id of the invisible record: the Hidden-Valley dark gluon of Pythia,
/// standing for the dark glueballs. Detector simulations do not know it and
/// leave it out, so it shows up as missing energy.
pub const INVISIBLE_PID: i32 = 4_900_021;

/// Default scalar id of the unshowered mode (the heavy neutral Higgs H0 of Pythia).
pub const DEFAULT_SCALAR_PID: i32 = 35;

/// Status of the vertex where the quirk pair annihilates.
pub const ANNIHILATION_VERTEX_STATUS: i32 = 0;

/// Settings of the merge.
#[derive(Debug, Clone, Copy)]
pub struct MergeConfig {
    /// Fraction of the pair's kinetic energy given to pions, in [0, 1].
    pub efrac: f64,
    /// Radiation settings (temperature, pi0 treatment).
    pub radiation: RadiationConfig,
    /// Quirk id (positive); `None`: detect.
    pub quirk_pid: Option<i32>,
    /// Scalar id in the jets sample (or of the unshowered scalar); `None`: detect / [`DEFAULT_SCALAR_PID`].
    pub scalar_pid: Option<i32>,
    /// Write the invisible record (default true).
    pub invisible: bool,
    /// Seed of the per-event random streams.
    pub seed: u64,
    /// Relative tolerance on |M_scalar - 2m| / 2m before a warning is counted.
    pub mass_tolerance: f64,
    /// The merged events are written as LHE: the jets event's tree is copied
    /// as quirk-convert writes a showered event to LHE (README "HepMC to
    /// LHE"), only the scalar, the resonances (status 22) and the final state
    /// (status 1), each produced by its nearest kept ancestors; the shower and
    /// hadronisation history between them, whose statuses (Pythia's 23, 51,
    /// 71, ...) LHE has no code for, is left out. The pipeline sets it for
    /// LHE output.
    pub lhe_output: bool,
}

impl Default for MergeConfig {
    fn default() -> Self {
        MergeConfig {
            efrac: 1.0,
            radiation: RadiationConfig::default(),
            quirk_pid: None,
            scalar_pid: None,
            invisible: true,
            seed: 1,
            mass_tolerance: 0.05,
            lhe_output: false,
        }
    }
}

impl MergeConfig {
    /// Check the values of the settings.
    pub fn validate(&self) -> Result<()> {
        check_number("--efrac", self.efrac, Bounds::Closed(0.0, 1.0), "")?;
        check_number(
            "--temperature",
            self.radiation.temperature,
            Bounds::Closed(MIN_TEMPERATURE, MAX_TEMPERATURE),
            "GeV",
        )?;
        if let Some(q) = self.quirk_pid {
            if q == 0 {
                return Err(Error::Usage("--quirk-pid must be a nonzero PDG id".into()));
            }
            // the quirk is +|id| and the antiquirk -|id|: i32::MIN has no positive
            // counterpart (its absolute value wraps to itself)
            if q == i32::MIN {
                return Err(Error::Usage(format!(
                    "--quirk-pid {q} has no antiparticle id (+2147483648 is beyond the 32-bit PDG ids); give the quirk's id"
                )));
            }
        }
        if let Some(s) = self.scalar_pid {
            if s == 0 {
                return Err(Error::Usage("--scalar-pid must be a nonzero PDG id".into()));
            }
        }
        check_number(
            "--mass-tolerance",
            self.mass_tolerance,
            Bounds::NonNegative,
            "",
        )?;
        Ok(())
    }
}

/// Running mean and spread.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Running {
    /// Entries.
    pub n: u64,
    sum: f64,
    sum2: f64,
}

impl Running {
    /// Add a value.
    pub fn push(&mut self, x: f64) {
        self.n += 1;
        self.sum += x;
        self.sum2 += x * x;
    }
    /// Mean (0 when empty).
    pub fn mean(&self) -> f64 {
        if self.n == 0 {
            0.0
        } else {
            self.sum / self.n as f64
        }
    }
    /// Standard deviation (0 with fewer than two entries).
    pub fn std(&self) -> f64 {
        if self.n < 2 {
            return 0.0;
        }
        let m = self.mean();
        ((self.sum2 / self.n as f64 - m * m).max(0.0) * self.n as f64 / (self.n - 1) as f64).sqrt()
    }
    /// Combine with another accumulator.
    pub fn merge(&mut self, o: &Running) {
        self.n += o.n;
        self.sum += o.sum;
        self.sum2 += o.sum2;
    }
}

/// What the merge of one event found.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct EventReport {
    /// 0-based position of the production event in its file.
    pub index: u64,
    /// Pions radiated.
    pub n_pions: usize,
    /// Charged pions radiated.
    pub n_charged: usize,
    /// Quirk id used.
    pub quirk_pid: i32,
    /// Quirk mass m (GeV).
    pub quirk_mass: f64,
    /// Pair invariant mass M (GeV).
    pub pair_mass: f64,
    /// Pion budget asked for, E_frac E_kin (GeV).
    pub e_pi_requested: f64,
    /// Pion budget given, E_pi (GeV): `e_pi_requested`, or less when the scalar
    /// is too heavy for it ([`energy_budget`]).
    pub e_pi: f64,
    /// Id of the scalar (from the jets event, or of the unshowered scalar).
    pub scalar_pid: i32,
    /// Scalar mass of the jets event (GeV), 2m in the unshowered mode.
    pub scalar_mass: f64,
    /// 1-based position of the jets event in the jets file (0: no jets file).
    pub jets_position: u64,
    /// Event number the jets event carries.
    pub jets_number: i64,
    /// Largest relative four-momentum violation over the vertices the merge wrote.
    pub max_violation: f64,
    /// The scalar mass differed from 2m beyond the tolerance.
    pub mass_warning: bool,
    /// Radiated pi0s that decayed to gamma e+ e- (with `--pi0 decay`).
    pub n_dalitz: usize,
    /// The scalar was too heavy for the pion budget asked for: `e_pi` is below
    /// `e_pi_requested` by more than rounding ([`Budget::reduced`]).
    pub budget_reduced: bool,
}

impl EventReport {
    /// Relative deviation of the scalar mass from 2m, (M_scalar - 2m) / 2m.
    pub fn mass_deviation(&self) -> f64 {
        (self.scalar_mass - 2.0 * self.quirk_mass) / (2.0 * self.quirk_mass)
    }

    /// Where the scalar came from and what it is, for messages:
    /// `jets event 2 (number 2): id 35, m = 2005.1234 GeV`.
    fn scalar_origin(&self) -> String {
        let from = if self.jets_position > 0 {
            format!(
                "jets event {} (number {})",
                self.jets_position, self.jets_number
            )
        } else {
            "unshowered".to_string()
        };
        format!(
            "{from}: id {}, m = {:.4} GeV",
            self.scalar_pid, self.scalar_mass
        )
    }

    /// What `--strict` refuses in a merged event: a scalar mass off 2m by more
    /// than `tolerance` (relative), or a pion budget reduced by a heavy scalar.
    pub fn strict_problem(&self, tolerance: f64) -> Option<String> {
        if self.mass_warning {
            return Some(format!(
                "the jets scalar (id {}) has mass {:.3} GeV, not 2m = {:.3} GeV within {} ({:+.2}%) (--strict)",
                self.scalar_pid,
                self.scalar_mass,
                2.0 * self.quirk_mass,
                tolerance,
                100.0 * self.mass_deviation()
            ));
        }
        if self.budget_reduced {
            return Some(format!(
                "the jets scalar (id {}, m = {:.4} GeV) leaves M - M_scalar = {:.4} GeV, less than the pion budget E_frac E_kin = {:.4} GeV (M = {:.4} GeV, 2m = {:.4} GeV) (--strict)",
                self.scalar_pid,
                self.scalar_mass,
                self.e_pi,
                self.e_pi_requested,
                self.pair_mass,
                2.0 * self.quirk_mass
            ));
        }
        None
    }
}

/// The context of an event's messages with its jets event named too:
/// `PRODUCTION CONTEXT, jets event from FILE (event 2, number 2)`.
pub fn jets_context(context: &str, jets_path: &str, position: u64, number: i64) -> String {
    format!("{context}, jets event from {jets_path} (event {position}, number {number})")
}

/// A jets event and where it comes from, for the messages that concern it.
#[derive(Debug, Clone, Copy)]
pub struct JetsEvent<'a> {
    /// The event.
    pub event: &'a Event,
    /// The jets file as the user gave it (`-`: standard input).
    pub path: &'a str,
    /// 1-based position of the event in the jets file (with `--recycle-jets`
    /// the position of the event reused, not the production position).
    pub position: u64,
}

impl<'a> JetsEvent<'a> {
    /// A jets event read at 1-based `position` of `path`.
    pub fn new(event: &'a Event, path: &'a str, position: u64) -> Self {
        JetsEvent {
            event,
            path,
            position,
        }
    }
}

/// The rest-frame energy bookkeeping of one annihilation (physics.md, items 2
/// and 8): `M = M_scalar + E_pi + E_invisible`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Budget {
    /// The pion budget asked for, E_frac E_kin.
    pub requested: f64,
    /// The pion budget given: `min(requested, M - M_scalar)`, never negative.
    pub e_pi: f64,
    /// `M - M_scalar - e_pi`, never negative: the invisible energy when the pions take `e_pi`.
    pub invisible: f64,
    /// The scalar was too heavy for the budget asked for: `e_pi` is below
    /// `requested` by more than the rounding of the inputs ([`SCALAR_ROUNDING`] M).
    /// A scalar of mass 2m read from a file (to ~11 digits) at E_frac = 1 is not.
    pub reduced: bool,
}

/// Relative tolerance below which a pair mass under 2m is taken as rounding
/// of the input (E_kin = 0).
const MASS_ROUNDING: f64 = 1e-9;

/// Relative tolerance (of M) for the scalar mass read from the jets file,
/// whose momenta are printed to ~11 significant digits: a pair below the
/// scalar by less is taken as at its mass, and a pion budget reduced by less
/// is not counted as reduced.
pub const SCALAR_ROUNDING: f64 = 1e-7;

/// The energy budget of an annihilation in the pair's rest frame: pair mass
/// `pair_mass` (M), kinetic energy `kinetic_energy` (E_kin = M - 2m), scalar
/// mass `scalar_mass` (the jets sample's, which may differ from 2m).
///
/// Energy is conserved with every particle physical: the pions get
/// `E_frac E_kin`, or only what the scalar leaves, `M - M_scalar`, when the
/// scalar is heavier than `M - E_frac E_kin`; the invisible particle gets the
/// rest, `M - M_scalar - E_pi >= 0` (zero when the budget was reduced). A pair
/// lighter than the scalar cannot decay into it: an error (a shortfall below
/// [`SCALAR_ROUNDING`] M is rounding and is taken as zero).
///
/// ```
/// use quirk_merge::merge::energy_budget;
/// // M = 2010, 2m = 2000, E_frac = 1: the scalar of a jets sample at 2005 GeV leaves 5 GeV
/// let b = energy_budget(2010.0, 10.0, 1.0, 2005.0).unwrap();
/// assert_eq!((b.requested, b.e_pi, b.invisible), (10.0, 5.0, 0.0));
/// assert!(b.reduced);
/// // E_frac = 0.6 and a scalar at 1998 GeV: nothing to reduce
/// let b = energy_budget(2010.0, 10.0, 0.6, 1998.0).unwrap();
/// assert!(!b.reduced && (b.invisible - 6.0).abs() < 1e-9);
/// assert!(energy_budget(2010.0, 10.0, 0.6, 2011.0).is_err());
/// ```
pub fn energy_budget(
    pair_mass: f64,
    kinetic_energy: f64,
    efrac: f64,
    scalar_mass: f64,
) -> std::result::Result<Budget, String> {
    let requested = efrac * kinetic_energy;
    let mut left = pair_mass - scalar_mass;
    if left.is_nan() || left < 0.0 {
        if left >= -SCALAR_ROUNDING * pair_mass {
            left = 0.0;
        } else {
            return Err(format!(
                "the quirk pair's invariant mass M = {pair_mass} GeV is below the scalar's mass {scalar_mass} GeV: the pair cannot annihilate into it"
            ));
        }
    }
    let e_pi = requested.min(left).max(0.0);
    // left >= e_pi, so the difference is >= 0 in floating point too (and exactly 0 when reduced)
    Ok(Budget {
        requested,
        e_pi,
        invisible: left - e_pi,
        reduced: requested - e_pi > SCALAR_ROUNDING * pair_mass,
    })
}

/// Totals over a run, printed as the summary.
#[derive(Debug, Clone, Default)]
pub struct MergeStats {
    /// Production events read.
    pub events_in: u64,
    /// Merged events written.
    pub events_out: u64,
    /// Events skipped by `--skip-bad`: (event number, reason); at most 100 listed, all counted.
    pub skipped: Vec<(u64, String)>,
    /// Number skipped.
    pub n_skipped: u64,
    /// Pion multiplicity.
    pub pions: Running,
    /// Charged pion multiplicity.
    pub charged: Running,
    /// Largest relative four-momentum violation at any vertex written.
    pub max_violation: f64,
    /// Events whose jets scalar mass differed from 2m beyond the tolerance.
    pub mass_warnings: u64,
    /// Radiated pi0s decayed to gamma e+ e-.
    pub dalitz: u64,
    /// Of those, the event whose scalar mass was furthest from 2m (the first of equals).
    pub worst_mass: Option<EventReport>,
    /// Events whose pion budget was reduced because the jets scalar was too heavy.
    pub budget_reductions: u64,
    /// Of those, the event with the largest reduction (the first of equals).
    pub worst_budget: Option<EventReport>,
    /// Quirk ids found, with counts.
    pub quirk_ids: Vec<(i32, u64)>,
    /// Events of the production file, when it was read to its end (`None` when `-n` or the
    /// chunk's end stopped the reading first): what [`MergeStats::skip_past_end`] names.
    pub production_events: Option<u64>,
    /// The warning for a production run whose XWGTUP got another name than `Weight`
    /// ([`crate::io::lhe::xwgtup_warning`]), for the tool to print.
    pub xwgtup_warning: Option<String>,
}

/// Keep in `worst` whichever of it and `new` has the larger `key`; at equal
/// keys the one of the earlier production event, so the choice does not
/// depend on the order of accounting (chunks, threads).
fn keep_worst(worst: &mut Option<EventReport>, new: &EventReport, key: fn(&EventReport) -> f64) {
    let replace = match worst {
        None => true,
        Some(w) => {
            let (a, b) = (key(new), key(w));
            a > b || (a == b && new.index < w.index)
        }
    };
    if replace {
        *worst = Some(*new);
    }
}

fn mass_key(r: &EventReport) -> f64 {
    r.mass_deviation().abs()
}

fn budget_key(r: &EventReport) -> f64 {
    r.e_pi_requested - r.e_pi
}

impl MergeStats {
    /// Account one merged event.
    pub fn add(&mut self, r: &EventReport) {
        self.events_out += 1;
        self.pions.push(r.n_pions as f64);
        self.charged.push(r.n_charged as f64);
        self.dalitz += r.n_dalitz as u64;
        self.max_violation = self.max_violation.max(r.max_violation);
        if r.mass_warning {
            self.mass_warnings += 1;
            keep_worst(&mut self.worst_mass, r, mass_key);
        }
        if r.budget_reduced {
            self.budget_reductions += 1;
            keep_worst(&mut self.worst_budget, r, budget_key);
        }
        match self.quirk_ids.iter_mut().find(|(id, _)| *id == r.quirk_pid) {
            Some((_, n)) => *n += 1,
            None => self.quirk_ids.push((r.quirk_pid, 1)),
        }
    }

    /// Account a skipped event.
    pub fn skip(&mut self, number: u64, reason: String) {
        self.n_skipped += 1;
        if self.skipped.len() < 100 {
            self.skipped.push((number, reason));
        }
    }

    /// The warning for a `--skip` that passes over every event of the production file
    /// (`--skip 2000` of 1000 events): nothing is merged and the output has no event, which
    /// the counts alone (`0 in, 0 out`) do not explain. `None` otherwise.
    pub fn skip_past_end(&self, skip: u64) -> Option<String> {
        let events = self.production_events.filter(|&n| skip > 0 && n <= skip)?;
        Some(format!(
            "warning: --skip {skip} passes over all {events} events of the production file: 0 events merged"
        ))
    }

    /// Combine the totals of two runs (chunks).
    pub fn merge(&mut self, o: &MergeStats) {
        self.production_events = self.production_events.max(o.production_events);
        if self.xwgtup_warning.is_none() {
            self.xwgtup_warning.clone_from(&o.xwgtup_warning);
        }
        self.events_in += o.events_in;
        self.events_out += o.events_out;
        self.n_skipped += o.n_skipped;
        for s in &o.skipped {
            if self.skipped.len() < 100 {
                self.skipped.push(s.clone());
            }
        }
        self.pions.merge(&o.pions);
        self.charged.merge(&o.charged);
        self.max_violation = self.max_violation.max(o.max_violation);
        self.mass_warnings += o.mass_warnings;
        self.dalitz += o.dalitz;
        if let Some(w) = &o.worst_mass {
            keep_worst(&mut self.worst_mass, w, mass_key);
        }
        self.budget_reductions += o.budget_reductions;
        if let Some(w) = &o.worst_budget {
            keep_worst(&mut self.worst_budget, w, budget_key);
        }
        for &(id, n) in &o.quirk_ids {
            match self.quirk_ids.iter_mut().find(|(i, _)| *i == id) {
                Some((_, m)) => *m += n,
                None => self.quirk_ids.push((id, n)),
            }
        }
    }
}

impl std::fmt::Display for MergeStats {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(
            f,
            "events: {} in, {} out, {} skipped",
            self.events_in, self.events_out, self.n_skipped
        )?;
        for (n, why) in &self.skipped {
            writeln!(f, "  skipped event {n}: {why}")?;
        }
        if self.n_skipped as usize > self.skipped.len() {
            writeln!(
                f,
                "  ... and {} more",
                self.n_skipped as usize - self.skipped.len()
            )?;
        }
        let ids: Vec<String> = self
            .quirk_ids
            .iter()
            .map(|(id, n)| format!("{id} ({n} events)"))
            .collect();
        writeln!(
            f,
            "quirk ids: {}",
            if ids.is_empty() {
                "-".into()
            } else {
                ids.join(", ")
            }
        )?;
        writeln!(
            f,
            "pions per event: {:.2} +- {:.2} (spread); charged: {:.2} +- {:.2}",
            self.pions.mean(),
            self.pions.std(),
            self.charged.mean(),
            self.charged.std()
        )?;
        if self.dalitz > 0 {
            writeln!(f, "pi0 Dalitz decays (gamma e+ e-): {}", self.dalitz)?;
        }
        if self.mass_warnings > 0 {
            write!(
                f,
                "warning: {} events had a jets scalar whose mass is not 2m within the tolerance (--mass-tolerance)",
                self.mass_warnings
            )?;
            if let Some(w) = &self.worst_mass {
                write!(
                    f,
                    "; the furthest off, production event {}, {}, against 2m = {:.4} GeV ({:+.2}%){}",
                    w.index + 1,
                    w.scalar_origin(),
                    2.0 * w.quirk_mass,
                    100.0 * w.mass_deviation(),
                    if w.mass_deviation() < -0.5 {
                        ": is the jets file a sample of the 2m scalar?"
                    } else {
                        ""
                    }
                )?;
            }
            writeln!(f)?;
        }
        if self.budget_reductions > 0 {
            write!(
                f,
                "warning: {} events had a jets scalar heavier than M - E_frac E_kin: their pion budget was reduced to M - M_scalar, the energy the scalar leaves",
                self.budget_reductions
            )?;
            if let Some(w) = &self.worst_budget {
                write!(
                    f,
                    "; the largest reduction, production event {}, {}, M = {:.4} GeV: E_pi = {:.4} instead of {:.4} GeV",
                    w.index + 1,
                    w.scalar_origin(),
                    w.pair_mass,
                    w.e_pi,
                    w.e_pi_requested
                )?;
            }
            writeln!(f)?;
        }
        write!(
            f,
            "largest four-momentum violation at a written vertex: {:.3e} (relative)",
            self.max_violation
        )
    }
}

/// The quirk pair of an event.
#[derive(Debug, Clone, Copy)]
pub struct QuirkPair {
    /// The quirk (positive id).
    pub quirk: ParticleId,
    /// The antiquirk.
    pub antiquirk: ParticleId,
    /// The positive id.
    pub pid: i32,
}

/// True when `p` is the last copy of its id: its end vertex (if any) has no
/// outgoing particle of the same id.
fn is_last_copy(ev: &Event, id: ParticleId) -> bool {
    let p = ev.particle(id);
    match p.end_vertex {
        None => true,
        Some(v) => !ev.vertices.get(v.index()).is_some_and(|v| {
            v.outgoing.iter().any(|&o| {
                ev.particles
                    .get(o.index())
                    .is_some_and(|q| q.pdg_id == p.pdg_id)
            })
        }),
    }
}

/// Find the quirk pair: with `pid`, the last copies of +pid and -pid; without,
/// the heaviest non-Standard-Model id present as exactly one +id and one -id last copy.
pub fn find_quirk_pair(ev: &Event, pid: Option<i32>) -> std::result::Result<QuirkPair, String> {
    let lasts: Vec<ParticleId> = ev.particle_ids().filter(|&i| is_last_copy(ev, i)).collect();
    let pick = |id: i32| -> std::result::Result<QuirkPair, String> {
        let plus: Vec<ParticleId> = lasts
            .iter()
            .copied()
            .filter(|&i| ev.particle(i).pdg_id == id)
            .collect();
        let minus: Vec<ParticleId> = lasts
            .iter()
            .copied()
            .filter(|&i| ev.particle(i).pdg_id == -id)
            .collect();
        match (plus.as_slice(), minus.as_slice()) {
            ([q], [qb]) => Ok(QuirkPair {
                quirk: *q,
                antiquirk: *qb,
                pid: id,
            }),
            _ => Err(format!(
                "expected one quirk {id} and one antiquirk {}, found {} and {}",
                -id,
                plus.len(),
                minus.len()
            )),
        }
    };
    if let Some(id) = pid {
        let Some(id) = id.checked_abs() else {
            return Err(format!("quirk id {id} has no antiparticle id"));
        };
        return pick(id);
    }
    let mut best: Option<(f64, i32)> = None;
    for &i in &lasts {
        let p = ev.particle(i);
        if p.pdg_id > 0 && !pdg::is_standard_model(p.pdg_id) && p.pdg_id != INVISIBLE_PID {
            let has_anti = lasts.iter().any(|&j| ev.particle(j).pdg_id == -p.pdg_id);
            let m = p.momentum.mass();
            if has_anti && best.is_none_or(|(bm, _)| m > bm) {
                best = Some((m, p.pdg_id));
            }
        }
    }
    match best {
        Some((_, id)) => pick(id),
        None => {
            let mut non_sm: Vec<i32> = lasts
                .iter()
                .map(|&i| ev.particle(i).pdg_id)
                .filter(|&id| !pdg::is_standard_model(id) && id != INVISIBLE_PID)
                .collect();
            non_sm.sort_unstable();
            non_sm.dedup();
            Err(format!(
                "no heavy non-Standard-Model +id/-id pair (non-Standard-Model ids present: {non_sm:?}; give --quirk-pid)"
            ))
        }
    }
}

/// True for the ids that can be taken for the scalar when `--scalar-pid` is
/// not given: electrically neutral (or unknown, as beyond-the-Standard-Model
/// ids are) and not a quark, gluon, hadron (PDG ids with quark content, 100
/// and above in the Standard-Model table: a QCD sample's K0S or D0 is never the
/// annihilation scalar), nucleus or generator-internal record (81-100:
/// strings, clusters, the system).
fn may_be_scalar(pdg_id: i32) -> bool {
    let a = pdg_id.unsigned_abs();
    pdg::charge3(pdg_id).is_none_or(|c| c == 0)
        && !(1..=8).contains(&a)
        && a != 21
        && !(81..=100).contains(&a)
        && !(a >= 100 && pdg::is_known(pdg_id))
}

/// Find the heavy scalar of a jets event: with `pid`, the last copy of it;
/// otherwise the heaviest last-copy particle that decays (has an end vertex
/// with outgoing particles), is electrically neutral and is not a parton,
/// hadron or generator-internal record (a QCD sample then has none: an error).
pub fn find_scalar(ev: &Event, pid: Option<i32>) -> std::result::Result<ParticleId, String> {
    let decays = |i: ParticleId| {
        ev.particle(i)
            .end_vertex
            .and_then(|v| ev.vertices.get(v.index()))
            .is_some_and(|v| !v.outgoing.is_empty())
    };
    let mut best: Option<(f64, ParticleId)> = None;
    for i in ev.particle_ids() {
        let p = ev.particle(i);
        let wanted = match pid {
            Some(id) => p.pdg_id == id,
            None => may_be_scalar(p.pdg_id),
        };
        if wanted && is_last_copy(ev, i) && decays(i) {
            let m = p.momentum.mass();
            if best.is_none_or(|(bm, _)| m > bm) {
                best = Some((m, i));
            }
        }
    }
    match (best, pid) {
        (Some((_, i)), _) => Ok(i),
        (None, Some(id)) => Err(format!("no decaying particle with id {id}")),
        (None, None) => Err(
            "no decaying neutral heavy particle other than partons and hadrons: not a sample of a heavy scalar decaying to jets (a QCD sample?), or give --scalar-pid"
                .into(),
        ),
    }
}

/// How the file an event was read from names particle `p`: its HepMC2
/// barcode, its line among the event's particles in LHE, its id (position + 1)
/// in HepMC3.
fn particle_label(ev: &Event, p: ParticleId) -> String {
    let i = p.index();
    if let Some(q) = ev.particles.get(i).filter(|q| q.barcode != 0) {
        return q.barcode.to_string();
    }
    match &ev.lhe {
        Some(lhe) => match i.checked_sub(lhe.synthesized_beams) {
            Some(k) => (k + 1).to_string(),
            None => {
                let side = ev.beams.iter().position(|&b| b == Some(p)).unwrap_or(i);
                format!("(beam {}, from the init block)", side + 1)
            }
        },
        _ => (i + 1).to_string(),
    }
}

/// How the file an event was read from names vertex `v`: `vertex -53` (its
/// HepMC2 barcode, or its HepMC3 id -(position + 1)); LHE has no vertex ids,
/// so there it is named by the particles that enter it.
fn vertex_label(ev: &Event, v: usize) -> String {
    let Some(vx) = ev.vertices.get(v) else {
        return format!("vertex -{}", v + 1);
    };
    if vx.barcode != 0 {
        return format!("vertex {}", vx.barcode);
    }
    if ev.lhe.is_some() {
        let mothers: Vec<String> = vx.incoming.iter().map(|&p| particle_label(ev, p)).collect();
        return format!("the vertex of mothers {}", mothers.join(", "));
    }
    format!("vertex -{}", v + 1)
}

/// Relative four-momentum violation at a vertex: |sum in - sum out| / E_in.
pub fn vertex_violation(ev: &Event, v: VertexId) -> f64 {
    let vx = ev.vertex(v);
    let pin: FourVector = vx.incoming.iter().map(|&p| ev.particle(p).momentum).sum();
    let pout: FourVector = vx.outgoing.iter().map(|&p| ev.particle(p).momentum).sum();
    let scale = pin.e.abs().max(pout.e.abs()).max(f64::MIN_POSITIVE);
    (pin - pout).max_abs() / scale
}

/// Merges events; holds the radiator and reusable buffers.
pub struct Merger {
    config: MergeConfig,
    radiator: Radiator,
    pions: Vec<Pion>,
    map: HashMap<u32, u32>,
}

impl Merger {
    /// A merger for `config` (validated).
    pub fn new(config: MergeConfig) -> Result<Self> {
        config.validate()?;
        let radiator = Radiator::new(config.radiation).map_err(|e| Error::Usage(e.to_string()))?;
        Ok(Merger {
            config,
            radiator,
            pions: Vec::new(),
            map: HashMap::new(),
        })
    }

    /// The settings.
    pub fn config(&self) -> &MergeConfig {
        &self.config
    }

    /// Merge production event `prod` (at 0-based input position `index`, which
    /// selects its random stream) with an optional jets event into `out`.
    /// `context` names the production event in errors; errors that concern the
    /// jets event name it too ([`jets_context`]).
    pub fn merge_event(
        &mut self,
        index: u64,
        prod: &Event,
        jets: Option<JetsEvent<'_>>,
        out: &mut Event,
        context: &str,
    ) -> Result<EventReport> {
        let err = |message: String| Error::Event {
            context: context.to_string(),
            message,
        };
        let jets_err = |message: String| match &jets {
            Some(j) => Error::Event {
                context: jets_context(context, j.path, j.position, j.event.number),
                message,
            },
            None => err(message),
        };
        let pair = find_quirk_pair(prod, self.config.quirk_pid).map_err(err)?;
        // A quirk is stable: it annihilates only after the pair has de-excited.
        // One that decays (an LHE decay chain, a HepMC last copy ending in a
        // vertex with outgoing particles) is not a quirk this model can merge:
        // its daughters already carry its energy, and the annihilation would
        // put it in the final state a second time.
        for q in [pair.quirk, pair.antiquirk] {
            let p = prod.particle(q);
            let daughters = p
                .end_vertex
                .and_then(|v| prod.vertices.get(v.index()))
                .map_or(0, |v| v.outgoing.len());
            if daughters > 0 {
                let hint = match self.config.quirk_pid {
                    Some(id) => format!("is --quirk-pid {id} the quirk's id?"),
                    None => "is it a quirk? give --quirk-pid".to_string(),
                };
                return Err(err(format!(
                    "particle {} (id {}), taken for the {}, decays into {daughters} particle{}: a quirk is stable and annihilates only after the pair de-excites, so the event cannot be merged ({hint})",
                    particle_label(prod, q),
                    p.pdg_id,
                    if q == pair.quirk { "quirk" } else { "antiquirk" },
                    if daughters == 1 { "" } else { "s" },
                )));
            }
        }
        let pq = prod.particle(pair.quirk).momentum;
        let pqb = prod.particle(pair.antiquirk).momentum;
        if !(pq.is_finite() && pqb.is_finite()) {
            return Err(err("quirk momenta are not finite".into()));
        }
        let (mq, mqb) = (pq.mass(), pqb.mass());
        // Each quirk must be a massive particle moving forward in time: a
        // space-like or negative-energy momentum (a corrupt file) would still
        // give a positive mean mass and a plausible-looking merge.
        if !(mq > 0.0 && mqb > 0.0 && pq.e > 0.0 && pqb.e > 0.0 && (mq + mqb).is_finite()) {
            return Err(err(format!(
                "the quirk momenta are not those of massive particles (invariant masses {mq} and {mqb} GeV, energies {} and {} GeV)",
                pq.e, pqb.e
            )));
        }
        let p_pair = pq + pqb;
        let m_pair = p_pair.mass();
        let m = 0.5 * (mq + mqb);
        if !(m_pair > 0.0 && m > 0.0) {
            return Err(err(format!(
                "quirk pair is not time-like (M = {m_pair}, m = {m})"
            )));
        }
        let mut e_kin = m_pair - 2.0 * m;
        if e_kin < 0.0 {
            if e_kin > -MASS_ROUNDING * m_pair {
                e_kin = 0.0;
            } else {
                return Err(err(format!(
                    "M = {m_pair} GeV is below 2m = {} GeV",
                    2.0 * m
                )));
            }
        }
        let beta = p_pair.boost_to_lab();

        // the scalar first: its mass sets what the pions may take
        let scalar = match &jets {
            Some(j) => {
                let jev = j.event;
                let s = find_scalar(jev, self.config.scalar_pid).map_err(jets_err)?;
                let sp = jev.particle(s);
                let mass = sp.momentum.mass();
                if !(sp.momentum.is_finite() && mass > 0.0) {
                    return Err(jets_err(format!(
                        "the scalar's momentum ({}, {}, {}, {}) GeV is not that of a massive particle",
                        sp.momentum.px, sp.momentum.py, sp.momentum.pz, sp.momentum.e
                    )));
                }
                Some(s)
            }
            None => None,
        };
        let (scalar_pid, scalar_mass) = match (&jets, scalar) {
            (Some(j), Some(s)) => {
                let sp = j.event.particle(s);
                (sp.pdg_id, sp.momentum.mass())
            }
            // 2m, or M when M is below 2m by rounding (E_kin taken as 0 above)
            _ => (
                self.config.scalar_pid.unwrap_or(DEFAULT_SCALAR_PID),
                (2.0 * m).min(m_pair),
            ),
        };
        let budget = energy_budget(m_pair, e_kin, self.config.efrac, scalar_mass)
            .map_err(|e| jets_err(format!("{e} (id {scalar_pid}; 2m = {} GeV)", 2.0 * m)))?;
        let e_pi = budget.e_pi;

        let mut rng = radiation::event_rng(self.config.seed, index);
        self.radiator
            .radiate_rest_frame(&mut rng, e_pi, &mut self.pions)
            .map_err(|e| err(e.to_string()))?;

        out.clone_from(prod);
        // Copies carry no barcodes: writers renumber consistently.
        for p in out.particles.iter_mut() {
            p.barcode = 0;
        }
        for v in out.vertices.iter_mut() {
            v.barcode = 0;
        }
        let max_tag = prod
            .particles
            .iter()
            .flat_map(|p| p.flows.iter().map(|f| f.1))
            .max()
            .unwrap_or(0)
            .max(0);

        // the annihilation vertex, at the point where the quirks were produced (where HepMC3
        // places their production vertex: a HepMC3 vertex without a position of its own is at
        // its ancestors', see Event::vertex_position)
        let position = prod
            .particle(pair.quirk)
            .production_vertex
            .map(|v| prod.vertex_position(v))
            .unwrap_or(prod.position.unwrap_or_default());
        for q in [pair.quirk, pair.antiquirk] {
            let old = out.particles[q.index()].end_vertex;
            if let Some(v) = old {
                // a quirk ending in a vertex with no outgoing particle (one that
                // decays was refused above): detach it
                out.vertices[v.index()].incoming.retain(|x| *x != q);
            }
            out.particles[q.index()].status = 2;
        }
        let v_ann = out.add_vertex(Vertex {
            status: ANNIHILATION_VERTEX_STATUS,
            position,
            ..Default::default()
        });
        out.add_incoming(v_ann, pair.quirk);
        out.add_incoming(v_ann, pair.antiquirk);
        let mut written_vertices = vec![v_ann];

        let mut report = EventReport {
            index,
            quirk_pid: pair.pid,
            quirk_mass: m,
            pair_mass: m_pair,
            e_pi_requested: budget.requested,
            e_pi,
            scalar_pid,
            scalar_mass,
            jets_position: jets.as_ref().map_or(0, |j| j.position),
            jets_number: jets.as_ref().map_or(0, |j| j.event.number),
            budget_reduced: budget.reduced,
            ..Default::default()
        };
        for pion in &self.pions {
            let p = pion.momentum.boost(beta);
            if pion.pdg_id != pdg::PI0 {
                report.n_charged += 1;
            }
            let decay = pion.pdg_id == pdg::PI0 && self.config.radiation.pi0 == Pi0Mode::Decay;
            let id = out.add_particle(Particle::new(
                pion.pdg_id,
                if decay { 2 } else { 1 },
                p,
                if pion.pdg_id == pdg::PI0 {
                    pdg::PI0_MASS
                } else {
                    pdg::PI_PLUS_MASS
                },
            ));
            out.add_outgoing(v_ann, id);
            if decay {
                let vd = out.add_vertex(Vertex {
                    position,
                    ..Default::default()
                });
                out.add_incoming(vd, id);
                let mut add = |pid: i32, p: FourVector, mass: f64| {
                    let pid = out.add_particle(Particle::new(pid, 1, p, mass));
                    out.add_outgoing(vd, pid);
                };
                match radiation::decay_pi0_any(&mut rng, &p) {
                    Pi0Decay::TwoPhotons(photons) => {
                        for g in photons {
                            add(pdg::PHOTON, g, 0.0);
                        }
                    }
                    Pi0Decay::Dalitz([g, em, ep]) => {
                        report.n_dalitz += 1;
                        add(pdg::PHOTON, g, 0.0);
                        add(pdg::ELECTRON, em, pdg::ELECTRON_MASS);
                        add(-pdg::ELECTRON, ep, pdg::ELECTRON_MASS);
                    }
                }
                written_vertices.push(vd);
            }
        }
        report.n_pions = self.pions.len();

        // the scalar, at rest in the diquirk frame, then boosted
        match (&jets, scalar) {
            (Some(j), Some(s)) => {
                let jev = j.event;
                let sp = jev.particle(s);
                let rest = FourVector::new(0.0, 0.0, 0.0, scalar_mass).boost(beta);
                let reframe = Reframe::new(&sp.momentum, &rest);
                let origin = sp
                    .production_vertex
                    .map(|v| jev.vertex_position(v))
                    .unwrap_or(jev.position.unwrap_or_default());
                let copied = self
                    .copy_tree(jev, s, out, &reframe, origin, position, max_tag)
                    .map_err(jets_err)?;
                out.add_outgoing(v_ann, copied.0);
                written_vertices.extend(copied.1);
            }
            _ => {
                let ps = FourVector::new(0.0, 0.0, 0.0, scalar_mass).boost(beta);
                let sid = out.add_particle(Particle::new(scalar_pid, 2, ps, scalar_mass));
                out.add_outgoing(v_ann, sid);
                let vd = out.add_vertex(Vertex {
                    position,
                    ..Default::default()
                });
                out.add_incoming(vd, sid);
                // isotropic back-to-back gluons of energy m each in the scalar frame
                let cos_t: f64 = rng.random_range(-1.0..=1.0);
                let phi: f64 = rng.random_range(0.0..std::f64::consts::TAU);
                let sin_t = (1.0 - cos_t * cos_t).max(0.0).sqrt();
                let e = 0.5 * scalar_mass;
                let dir = [e * sin_t * phi.cos(), e * sin_t * phi.sin(), e * cos_t];
                let (a, b) = (max_tag.max(500) + 1, max_tag.max(500) + 2);
                for (sign, flows) in [(1.0, [(1, a), (2, b)]), (-1.0, [(1, b), (2, a)])] {
                    let g =
                        FourVector::new(sign * dir[0], sign * dir[1], sign * dir[2], e).boost(beta);
                    let mut gp = Particle::new(pdg::GLUON, 1, g, 0.0);
                    gp.flows.extend(flows);
                    let gid = out.add_particle(gp);
                    out.add_outgoing(vd, gid);
                }
                written_vertices.push(vd);
            }
        }
        report.mass_warning = report.mass_deviation().abs() > self.config.mass_tolerance;

        // The invisible particle. Its rest-frame energy is what neither the
        // scalar nor the pions took (a budget too small for two pions makes
        // none and leaves it all here); it is zero when the budget was reduced
        // to what the scalar leaves, and the particle is then left out.
        let e_invisible = if self.pions.is_empty() {
            budget.invisible + e_pi
        } else {
            budget.invisible
        };
        if self.config.invisible && e_invisible > 0.0 {
            let used: FourVector = out
                .vertex(v_ann)
                .outgoing
                .iter()
                .map(|&p| out.particle(p).momentum)
                .sum();
            // What the vertex leaves over conserves four-momentum exactly; when
            // the invisible energy is as small as the rounding of the others
            // that can come out space-like or of negative energy, and the
            // particle is then built on shell instead (energy conserved to the
            // rounding).
            let mut rest = p_pair - used;
            let mut mass = rest.mass().max(0.0);
            if !(rest.e > 0.0 && rest.m2() >= 0.0) {
                let q = FourVector::new(0.0, 0.0, 0.0, e_invisible).boost(beta);
                rest = FourVector::from_p3_mass(q.px, q.py, q.pz, e_invisible);
                mass = e_invisible;
            }
            let inv = out.add_particle(Particle::new(INVISIBLE_PID, 1, rest, mass));
            out.add_outgoing(v_ann, inv);
        }
        // f64::max would pass over a NaN: a non-finite momentum (from the jets
        // event's tree) must stop the event instead of reaching the output.
        for &v in &written_vertices {
            let violation = vertex_violation(out, v);
            if !violation.is_finite() {
                return Err(jets_err(
                    "a vertex of the merged decay tree has a non-finite four-momentum (from the jets event)".into(),
                ));
            }
            report.max_violation = report.max_violation.max(violation);
        }
        Ok(report)
    }

    /// Copy the decay tree of `root` from `src` into `out`, transforming
    /// momenta with `reframe` and positions relative to `origin` onto `position`.
    /// Returns the new root and the vertices written.
    #[allow(clippy::too_many_arguments)]
    fn copy_tree(
        &mut self,
        src: &Event,
        root: ParticleId,
        out: &mut Event,
        reframe: &Reframe,
        origin: FourVector,
        position: FourVector,
        tag_offset: i32,
    ) -> std::result::Result<(ParticleId, Vec<VertexId>), String> {
        self.map.clear();
        let copy_particle = |p: &Particle| {
            let mut q = p.clone();
            q.momentum = reframe.apply(&p.momentum);
            q.production_vertex = None;
            q.end_vertex = None;
            q.barcode = 0;
            for f in q.flows.iter_mut() {
                if f.1 > 0 {
                    f.1 += tag_offset;
                }
            }
            q
        };
        // 1. the tree: vertices reached through end vertices, particles going out of them
        let np = src.particles.len();
        let nv = src.vertices.len();
        let mut in_tree = vec![false; np];
        let mut vertex_in_tree = vec![false; nv];
        in_tree[root.index()] = true;
        let mut stack = vec![root];
        while let Some(pid) = stack.pop() {
            let Some(v) = src.particle(pid).end_vertex else {
                continue;
            };
            let Some(sv) = src.vertices.get(v.index()) else {
                return Err("dangling end vertex".into());
            };
            if vertex_in_tree[v.index()] {
                continue;
            }
            vertex_in_tree[v.index()] = true;
            for &o in sv.outgoing.iter() {
                let Some(flag) = in_tree.get_mut(o.index()) else {
                    return Err("dangling particle".into());
                };
                if *flag {
                    return Err("the scalar's decay tree has a cycle".into());
                }
                *flag = true;
                stack.push(o);
            }
        }
        // 2. self-contained: no vertex of the tree takes particles from outside it
        for (vi, sv) in src.vertices.iter().enumerate() {
            if vertex_in_tree[vi] {
                if let Some(&inc) = sv
                    .incoming
                    .iter()
                    .find(|p| !in_tree.get(p.index()).copied().unwrap_or(false))
                {
                    return Err(format!(
                        "the scalar's decay tree is not self-contained: {} also takes particle {} from outside the tree",
                        vertex_label(src, vi),
                        particle_label(src, inc)
                    ));
                }
            }
        }
        if self.config.lhe_output {
            return self.copy_tree_for_lhe(src, root, out, &in_tree, copy_particle);
        }
        // 3. particles in source order, root first
        let mut root_copy = copy_particle(src.particle(root));
        root_copy.status = 2;
        let new_root = out.add_particle(root_copy);
        self.map.insert(root.0, new_root.0);
        for (i, p) in src.particles.iter().enumerate() {
            if in_tree[i] && i != root.index() {
                let id = out.add_particle(copy_particle(p));
                self.map.insert(i as u32, id.0);
            }
        }
        // 4. vertices in source order
        let mut vertices = Vec::new();
        for (vi, sv) in src.vertices.iter().enumerate() {
            if !vertex_in_tree[vi] {
                continue;
            }
            // (where HepMC3 places it: an unset position is its ancestors')
            let rel = src.vertex_position(VertexId(vi as u32)) - origin;
            let nv = out.add_vertex(Vertex {
                status: sv.status,
                position: position + reframe.apply(&rel),
                weights: sv.weights.clone(),
                ..Default::default()
            });
            vertices.push(nv);
            for &inc in sv.incoming.iter() {
                out.add_incoming(nv, ParticleId(self.map[&inc.0]));
            }
            for &o in sv.outgoing.iter() {
                out.add_outgoing(nv, ParticleId(self.map[&o.0]));
            }
        }
        Ok((new_root, vertices))
    }

    /// The tree of `root` (the particles flagged in `in_tree`, a checked
    /// self-contained tree) as LHE can hold it ([`MergeConfig::lhe_output`]):
    /// the root, then its descendants of status 1 and 22 in source order, each
    /// produced in one vertex per distinct set of nearest kept ancestors (the
    /// root's own decay vertex for most). Each such vertex conserves
    /// four-momentum when the tree's vertices did. Vertex positions are left
    /// at the origin: LHE drops them.
    fn copy_tree_for_lhe(
        &mut self,
        src: &Event,
        root: ParticleId,
        out: &mut Event,
        in_tree: &[bool],
        copy_particle: impl Fn(&Particle) -> Particle,
    ) -> std::result::Result<(ParticleId, Vec<VertexId>), String> {
        let kept = |i: usize| i == root.index() || matches!(src.particles[i].status, 1 | 22);
        let in_tree = |i: usize| in_tree.get(i).copied().unwrap_or(false);
        // The nearest kept ancestors of each vertex of the tree, memoised (a
        // final-state hadron's walk up goes through the whole shower): a
        // post-order walk up the production vertices of the particles left
        // out; a vertex met again while in progress (no cycle passed the
        // check, but never loop) adds nothing.
        let nv = src.vertices.len();
        let mut memo: Vec<Option<Vec<u32>>> = vec![None; nv];
        let mut in_progress = vec![false; nv];
        let left_out_parent = |q: usize| -> Option<usize> {
            if !in_tree(q) || kept(q) {
                return None;
            }
            src.particles[q]
                .production_vertex
                .map(|w| w.index())
                .filter(|&w| w < nv)
        };
        let mut stack: Vec<(usize, bool)> = Vec::new();
        let mut groups: Vec<(Vec<u32>, Vec<u32>)> = Vec::new();
        for i in (0..src.particles.len()).filter(|&i| in_tree(i) && kept(i) && i != root.index()) {
            let mut ancestors = match src.particles[i].production_vertex.map(|v| v.index()) {
                Some(v) if v < nv => {
                    stack.push((v, false));
                    while let Some((u, expanded)) = stack.pop() {
                        if memo[u].is_some() {
                            continue;
                        }
                        if !expanded {
                            in_progress[u] = true;
                            stack.push((u, true));
                            for &q in src.vertices[u].incoming.iter() {
                                if let Some(w) = left_out_parent(q.index()) {
                                    if memo[w].is_none() && !in_progress[w] {
                                        stack.push((w, false));
                                    }
                                }
                            }
                            continue;
                        }
                        let mut set = Vec::new();
                        for &q in src.vertices[u].incoming.iter() {
                            let q = q.index();
                            if in_tree(q) && kept(q) {
                                set.push(q as u32);
                            } else if let Some(w) = left_out_parent(q) {
                                set.extend(memo[w].iter().flatten().copied());
                            }
                        }
                        set.sort_unstable();
                        set.dedup();
                        in_progress[u] = false;
                        memo[u] = Some(set);
                    }
                    memo[v].clone().unwrap_or_default()
                }
                _ => Vec::new(),
            };
            if ancestors.is_empty() {
                ancestors.push(root.0);
            }
            match groups.iter_mut().find(|g| g.0 == ancestors) {
                Some(g) => g.1.push(i as u32),
                None => groups.push((ancestors, vec![i as u32])),
            }
        }
        let mut root_copy = copy_particle(src.particle(root));
        root_copy.status = 2;
        let new_root = out.add_particle(root_copy);
        self.map.insert(root.0, new_root.0);
        for i in (0..src.particles.len()).filter(|&i| in_tree(i) && kept(i) && i != root.index()) {
            let id = out.add_particle(copy_particle(&src.particles[i]));
            self.map.insert(i as u32, id.0);
        }
        let mut vertices = Vec::new();
        for (ancestors, children) in &groups {
            let nv = out.add_vertex(Vertex::default());
            vertices.push(nv);
            for &a in ancestors {
                out.add_incoming(nv, ParticleId(self.map[&a]));
            }
            for &c in children {
                out.add_outgoing(nv, ParticleId(self.map[&c]));
            }
        }
        Ok((new_root, vertices))
    }
}
