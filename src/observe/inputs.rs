//! What the observables are computed from: the particles to cluster (or the
//! jets of a reconstructed event) and the tracks, chosen from truth-level or
//! reconstructed events by the rules of [`ObserveOptions`].

use crate::event::{Event, MomentumUnit};
use crate::io::delphes::{ObjectKind, RecoEvent, RecoObject};
use crate::kinematics::FourVector;
use crate::pdg;

/// The choices that turn an event into jets and tracks.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObserveOptions {
    /// Anti-kt radius (default 1.0).
    pub jet_r: f64,
    /// Jet acceptance |eta| < this (default 2.5).
    pub jet_eta_max: f64,
    /// Jets below this pT (GeV) are not counted and cannot be leading jets (default 20).
    pub jet_pt_min: f64,
    /// Tracks need pT above this, GeV (default 0.5).
    pub track_pt_min: f64,
    /// Tracks need |eta| below this (default 2.5, the tracker acceptance).
    pub track_eta_max: f64,
}

impl Default for ObserveOptions {
    fn default() -> Self {
        ObserveOptions {
            jet_r: 1.0,
            jet_eta_max: 2.5,
            jet_pt_min: 20.0,
            track_pt_min: 0.5,
            track_eta_max: 2.5,
        }
    }
}

impl ObserveOptions {
    /// Check the values (a usage error names the bad one by its quirk-observe flag): every
    /// value finite, the radius and the acceptances positive, the thresholds >= 0.
    pub fn validate(&self) -> crate::Result<()> {
        use crate::cli::{check_number, Bounds};
        check_number("--jet-r", self.jet_r, Bounds::Positive, "")?;
        check_number("--jet-eta-max", self.jet_eta_max, Bounds::Positive, "")?;
        check_number("--track-eta-max", self.track_eta_max, Bounds::Positive, "")?;
        check_number("--jet-pt-min", self.jet_pt_min, Bounds::NonNegative, "GeV")?;
        check_number(
            "--track-pt-min",
            self.track_pt_min,
            Bounds::NonNegative,
            "GeV",
        )?;
        Ok(())
    }

    /// True when a charged particle of this pT and eta is a track.
    #[inline]
    pub fn is_track(&self, pt: f64, eta: f64) -> bool {
        pt > self.track_pt_min && eta.abs() < self.track_eta_max
    }
}

/// A track: transverse momentum (GeV), pseudorapidity and azimuth.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Track {
    /// Transverse momentum in GeV.
    pub pt: f64,
    /// Pseudorapidity.
    pub eta: f64,
    /// Azimuth (any range; wrapped where it matters).
    pub phi: f64,
}

impl Track {
    /// A track from pT, eta and phi.
    pub const fn new(pt: f64, eta: f64, phi: f64) -> Track {
        Track { pt, eta, phi }
    }

    /// The track of a momentum.
    pub fn of(p: &FourVector) -> Track {
        Track {
            pt: p.pt(),
            eta: p.eta(),
            phi: p.phi(),
        }
    }
}

/// The inputs of one event's observables. Reused between events.
#[derive(Debug, Clone, Default)]
pub struct EventInputs {
    /// Visible final-state particles to cluster (GeV).
    pub particles: Vec<FourVector>,
    /// Jets given by the input (reconstructed events), used instead of clustering
    /// when `jets_given`.
    pub jets: Vec<FourVector>,
    /// True when `jets` holds the event's jets (reconstructed input).
    pub jets_given: bool,
    /// Tracks passing the track cuts.
    pub tracks: Vec<Track>,
    /// False when the input format cannot carry tracks (LHCO): the track
    /// observables are then missing rather than zero.
    pub tracks_available: bool,
}

impl EventInputs {
    /// Empty inputs (tracks available until a reader says otherwise).
    pub fn new() -> EventInputs {
        EventInputs {
            tracks_available: true,
            ..EventInputs::default()
        }
    }

    /// Empty for reuse (capacity kept).
    pub fn clear(&mut self) {
        self.particles.clear();
        self.jets.clear();
        self.jets_given = false;
        self.tracks.clear();
        self.tracks_available = true;
    }

    /// Add one final-state particle of known visibility and charge (three
    /// times the charge in e; 0 neutral): visible ones are clustered, charged
    /// ones that pass the track cuts are tracks.
    pub fn push_particle(
        &mut self,
        p: FourVector,
        visible: bool,
        charge3: i32,
        options: &ObserveOptions,
    ) {
        if visible {
            self.particles.push(p);
        }
        if charge3 != 0 {
            let t = Track::of(&p);
            if options.is_track(t.pt, t.eta) {
                self.tracks.push(t);
            }
        }
    }

    /// Truth level: from the status-1 particles of `event`. Visible particles
    /// (clustered into jets) are those with an id in the PDG table that are
    /// not neutrinos; tracks are the charged ones with pT and |eta| inside
    /// the track cuts. Momenta in MeV are converted to GeV. A non-finite
    /// momentum is an error naming the particle.
    pub fn fill_truth(&mut self, event: &Event, options: &ObserveOptions) -> Result<(), String> {
        self.clear();
        let scale = match event.momentum_unit {
            MomentumUnit::GeV => 1.0,
            MomentumUnit::MeV => 1e-3,
        };
        for (k, p) in event.particles.iter().enumerate() {
            if p.status != 1 {
                continue;
            }
            if !p.momentum.is_finite() {
                return Err(format!(
                    "particle {} (id {}) has a non-finite momentum {:?}",
                    k + 1,
                    p.pdg_id,
                    p.momentum
                ));
            }
            let Some(c3) = pdg::charge3(p.pdg_id) else {
                continue; // unknown to the table: not seen by a detector
            };
            let visible = !pdg::is_neutrino(p.pdg_id);
            let m = if scale == 1.0 {
                p.momentum
            } else {
                p.momentum * scale
            };
            self.push_particle(m, visible, c3, options);
        }
        Ok(())
    }

    /// Reconstructed level: jets from the `Jet` objects (any pT: the jet
    /// threshold and acceptance are applied later), tracks from the `Track`
    /// objects passing the track cuts. `tracks_available` says whether the
    /// format carries tracks at all.
    pub fn fill_reco(
        &mut self,
        event: &RecoEvent,
        options: &ObserveOptions,
        tracks_available: bool,
    ) {
        self.clear();
        self.jets_given = true;
        self.tracks_available = tracks_available;
        for o in &event.objects {
            match o.kind {
                Some(ObjectKind::Jet) => self.jets.push(reco_momentum(o)),
                Some(ObjectKind::Track)
                    if options.is_track(o.pt, o.eta) && o.pt.is_finite() && o.phi.is_finite() =>
                {
                    self.tracks.push(Track::new(o.pt, o.eta, o.phi));
                }
                _ => {}
            }
        }
    }
}

/// The four-momentum of a reconstructed object from pT, eta, phi and mass.
pub fn reco_momentum(o: &RecoObject) -> FourVector {
    let (s, c) = o.phi.sin_cos();
    let px = o.pt * c;
    let py = o.pt * s;
    let pz = o.pt * o.eta.sinh();
    FourVector::from_p3_mass(px, py, pz, o.mass.max(0.0))
}
