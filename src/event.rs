//! The format-neutral event model.
//!
//! An [`Event`] holds its particles and vertices in two arenas (`Vec`s)
//! indexed by [`ParticleId`] and [`VertexId`]; links between them are indices,
//! never pointers. Readers fill a caller's `Event` in place
//! ([`Event::clear`] keeps the capacity), so reading allocates nothing per
//! event once the buffers have grown.
//!
//! Everything a format carries that the model does not understand is kept
//! verbatim (unknown attributes, LHE comment lines and tags, the LHE header)
//! so that writers can put it back.

use crate::kinematics::FourVector;
use serde::{Deserialize, Serialize};
use smallvec::SmallVec;

/// Index of a particle in [`Event::particles`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct ParticleId(pub u32);

/// Index of a vertex in [`Event::vertices`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct VertexId(pub u32);

impl ParticleId {
    /// The arena index.
    pub fn index(self) -> usize {
        self.0 as usize
    }
}
impl VertexId {
    /// The arena index.
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

/// A colour-flow entry: HepMC's (index, value); index 1 is colour, 2 anticolour.
pub type Flow = (i32, i32);

/// One particle.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Particle {
    /// PDG Monte Carlo id.
    pub pdg_id: i32,
    /// Status (HepMC convention: 1 final, 2 decayed, 4 beam; LHE ISTUP is mapped, see README).
    pub status: i32,
    /// Four-momentum in the event's momentum unit.
    pub momentum: FourVector,
    /// Generated mass (HepMC `m`, LHE PUP(5)); kept as written, not recomputed.
    pub mass: f64,
    /// Colour flows (index, value) in the order read.
    pub flows: SmallVec<[Flow; 2]>,
    /// Polarisation angles (HepMC2 theta/phi, HepMC3 `theta`/`phi` attributes); 0 when unset.
    pub theta: f64,
    /// See [`Particle::theta`].
    pub phi: f64,
    /// Vertex where the particle is produced, if any.
    pub production_vertex: Option<VertexId>,
    /// Vertex where the particle ends (decays, interacts), if any.
    pub end_vertex: Option<VertexId>,
    /// HepMC2 barcode as read (0: none; writers then number particles themselves).
    pub barcode: i32,
    /// LHE VTIMUP (proper lifetime c*tau in mm); NaN when the source had none.
    pub lifetime: f64,
    /// LHE SPINUP (cosine of spin angle; 9 = unknown); NaN when the source had none.
    pub spin: f64,
}

impl Default for Particle {
    fn default() -> Self {
        Particle {
            pdg_id: 0,
            status: 0,
            momentum: FourVector::ZERO,
            mass: 0.0,
            flows: SmallVec::new(),
            theta: 0.0,
            phi: 0.0,
            production_vertex: None,
            end_vertex: None,
            barcode: 0,
            lifetime: f64::NAN,
            spin: f64::NAN,
        }
    }
}

impl Particle {
    /// A particle with id, status, momentum and generated mass; no links.
    pub fn new(pdg_id: i32, status: i32, momentum: FourVector, mass: f64) -> Self {
        Particle {
            pdg_id,
            status,
            momentum,
            mass,
            ..Default::default()
        }
    }

    /// The value of flow `index` (1 colour, 2 anticolour), if present.
    pub fn flow(&self, index: i32) -> Option<i32> {
        self.flows.iter().find(|f| f.0 == index).map(|f| f.1)
    }
}

/// One vertex.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Vertex {
    /// Status (HepMC2 `id` field, HepMC3 vertex status).
    pub status: i32,
    /// Position (x, y, z, t) in the event's length unit.
    pub position: FourVector,
    /// Incoming particles, in order.
    pub incoming: SmallVec<[ParticleId; 2]>,
    /// Outgoing particles, in order.
    pub outgoing: SmallVec<[ParticleId; 4]>,
    /// Vertex weights (HepMC2 `V` weights; HepMC3 attribute `weights`).
    pub weights: Vec<f64>,
    /// HepMC2 barcode as read (negative; 0: none).
    pub barcode: i32,
}

/// HepMC3's unset vertex position: all four components zero (`FourVector::is_zero`, so -0
/// too). See [`Event::vertex_position`].
pub fn position_unset(p: &FourVector) -> bool {
    p.px == 0.0 && p.py == 0.0 && p.pz == 0.0 && p.e == 0.0
}

/// Momentum unit.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum MomentumUnit {
    /// GeV (default).
    #[default]
    GeV,
    /// MeV.
    MeV,
}

/// Length unit.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum LengthUnit {
    /// Millimetres (default).
    #[default]
    Mm,
    /// Centimetres.
    Cm,
}

/// Parton density information (HepMC2 `F`, HepMC3 `GenPdfInfo`).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct PdfInfo {
    /// Parton ids.
    pub parton_id: [i32; 2],
    /// Momentum fractions.
    pub x: [f64; 2],
    /// Factorisation scale.
    pub scale: f64,
    /// x f(x) values.
    pub xf: [f64; 2],
    /// LHAPDF set ids (absent in HepMC < 2.05 files: `None`).
    pub pdf_id: Option<[i32; 2]>,
}

/// Cross section of the run as known at this event (HepMC2 `C`, HepMC3 `GenCrossSection`).
#[derive(Debug, PartialEq, Default, Serialize, Deserialize)]
pub struct CrossSection {
    /// Cross section(s) in pb, one per weight when the source gave several.
    pub value: Vec<f64>,
    /// Errors in pb, same length as `value`.
    pub error: Vec<f64>,
    /// Accepted events (HepMC3; -1 when unknown).
    pub accepted_events: i64,
    /// Attempted events (HepMC3; -1 when unknown).
    pub attempted_events: i64,
}

impl Clone for CrossSection {
    fn clone(&self) -> Self {
        CrossSection {
            value: self.value.clone(),
            error: self.error.clone(),
            accepted_events: self.accepted_events,
            attempted_events: self.attempted_events,
        }
    }

    /// Field by field, into the vectors already there: readers give every
    /// event the run's cross section, and the derived `clone_from` allocated
    /// two vectors per event (2% of LHE reading).
    fn clone_from(&mut self, source: &Self) {
        self.value.clone_from(&source.value);
        self.error.clone_from(&source.error);
        self.accepted_events = source.accepted_events;
        self.attempted_events = source.attempted_events;
    }
}

/// What an attribute is attached to (HepMC3 `A` line targets).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum AttributeTarget {
    /// The event.
    Event,
    /// A particle.
    Particle(ParticleId),
    /// A vertex.
    Vertex(VertexId),
}

/// An attribute the model does not interpret, kept verbatim.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Attribute {
    /// Where it belongs.
    pub target: AttributeTarget,
    /// Its name.
    pub name: String,
    /// Its value, as the text written in the file (unescaped).
    pub value: String,
}

/// LHE-specific content of one event that has no place in the neutral model,
/// kept verbatim so that LHE output reproduces it.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct LheEventExtra {
    /// The attributes of the `<event ...>` tag, raw (without the angle brackets and tag name).
    pub tag_attributes: String,
    /// Lines after the particles that are neither `<rwgt>` nor `<weights>` blocks
    /// (comments `#...`, `<scales>`, `<mgrwt>`, unknown tags), verbatim, each without its line end.
    pub trailer: Vec<String>,
    /// Lines between the event's first line and its first particle line, rare but seen.
    pub leading: Vec<String>,
    /// `<scales>` attributes when present (name, value), parsed leniently for users; the raw line stays in `trailer`.
    pub scales: Vec<(String, f64)>,
    /// How the weights were written: number taken from `<rwgt>` ... see the LHE reader.
    pub weight_layout: LheWeightLayout,
    /// How many beam particles the reader synthesised from the init block (0, 1 or 2: those
    /// that begin a vertex), the first in the arena; the LHE writer leaves them out.
    pub synthesized_beams: usize,
    /// The raw (MOTHUP1, MOTHUP2) pairs of the event's particles, in file order, kept only when
    /// the mother ranges could not all be represented by vertices (a mother in two different
    /// ranges, a particle its own mother, a reversed range); empty otherwise. The LHE writer
    /// uses them instead of the vertices while the event still has the same particle count.
    pub mothers: Vec<[i32; 2]>,
    /// True when a single mother was written as (m, 0) (Pythia style) rather than (m, m)
    /// (MadGraph style); the LHE writer follows the same convention.
    pub single_mother_zero: bool,
}

/// How the weights of an LHE event were laid out in the file, so that LHE
/// output writes them back the same way.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct LheWeightLayout {
    /// Indices into [`Event::weights`] written in a `<rwgt>` block, in order.
    pub rwgt: Vec<u32>,
    /// Indices into [`Event::weights`] written in a `<weights>` block, in order.
    pub weights_tag: Vec<u32>,
    /// True when the event had an (even empty) `<weights>` block.
    pub has_weights_tag: bool,
    /// True when the event had an (even empty) `<rwgt>` block.
    pub has_rwgt: bool,
    /// Position of the `<rwgt>` / `<weights>` blocks within `trailer` (the index of the trailer line they preceded).
    pub rwgt_at: u32,
    /// See `rwgt_at`.
    pub weights_at: u32,
    /// True when the `<weights>` block came before the `<rwgt>` block (both at the same trailer position).
    pub weights_before_rwgt: bool,
}

/// One event.
#[derive(Debug, PartialEq, Default, Serialize, Deserialize)]
pub struct Event {
    /// Event number.
    pub number: i64,
    /// Particle arena.
    pub particles: Vec<Particle>,
    /// Vertex arena.
    pub vertices: Vec<Vertex>,
    /// Weights, named by [`RunInfo::weight_names`] (same order). The first is the nominal weight.
    pub weights: Vec<f64>,
    /// Momentum unit of `particles`.
    pub momentum_unit: MomentumUnit,
    /// Length unit of vertex positions.
    pub length_unit: LengthUnit,
    /// Event scale (HepMC `event_scale`, LHE SCALUP).
    pub scale: Option<f64>,
    /// alpha_s (HepMC `alphaQCD`, LHE AQCDUP).
    pub alpha_qcd: Option<f64>,
    /// alpha_QED (HepMC `alphaQED`, LHE AQEDUP).
    pub alpha_qed: Option<f64>,
    /// Signal process id (HepMC `signal_process_id`, LHE IDPRUP).
    pub process_id: Option<i32>,
    /// Number of multi-parton interactions (HepMC `mpi`).
    pub mpi: Option<i32>,
    /// Signal process vertex.
    pub signal_vertex: Option<VertexId>,
    /// The two beam particles, when known.
    pub beams: [Option<ParticleId>; 2],
    /// Random-generator state values (HepMC2 `E` line, HepMC3 attribute `random_states`).
    pub random_states: Vec<i64>,
    /// Parton densities.
    pub pdf: Option<PdfInfo>,
    /// Cross section.
    pub cross_section: Option<CrossSection>,
    /// HepMC2 `H` line (heavy-ion information), raw fields after the `H`.
    pub heavy_ion: Option<String>,
    /// HepMC3 event position offset (`E ... @ x y z t`).
    pub position: Option<FourVector>,
    /// True when an all-zero vertex position means that none was given, as in HepMC3
    /// (whose reader sets it: a `V` line without `@`, an implicit vertex, and `@ 0 0 0 0`,
    /// which HepMC3 takes as unset), rather than an explicit 0 0 0 0 (HepMC2, where
    /// Sherpa writes such vertices below displaced ones). HepMC2 output, which has no
    /// unset position, writes such a vertex where HepMC3 places it
    /// ([`Event::vertex_position`]), as HepMC3's `WriterAsciiHepMC2` does; with false it
    /// writes the zeros, so HepMC2 -> HepMC2 stays exact.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub zero_position_unset: bool,
    /// Attributes not otherwise understood, verbatim.
    pub attributes: Vec<Attribute>,
    /// LHE-only content, present when the event came from LHE.
    pub lhe: Option<Box<LheEventExtra>>,
}

impl Clone for Event {
    fn clone(&self) -> Self {
        Event {
            number: self.number,
            particles: self.particles.clone(),
            vertices: self.vertices.clone(),
            weights: self.weights.clone(),
            momentum_unit: self.momentum_unit,
            length_unit: self.length_unit,
            scale: self.scale,
            alpha_qcd: self.alpha_qcd,
            alpha_qed: self.alpha_qed,
            process_id: self.process_id,
            mpi: self.mpi,
            signal_vertex: self.signal_vertex,
            beams: self.beams,
            random_states: self.random_states.clone(),
            pdf: self.pdf.clone(),
            cross_section: self.cross_section.clone(),
            heavy_ion: self.heavy_ion.clone(),
            position: self.position,
            zero_position_unset: self.zero_position_unset,
            attributes: self.attributes.clone(),
            lhe: self.lhe.clone(),
        }
    }

    /// Field by field, into the arenas already there. The merger copies each
    /// production event into the output event before adding ~1000 pions: the
    /// derived `clone_from` (a fresh clone) threw the output's arenas away and
    /// grew them again, reallocating and copying ~400 kB every event.
    fn clone_from(&mut self, source: &Self) {
        let Event {
            number,
            particles,
            vertices,
            weights,
            momentum_unit,
            length_unit,
            scale,
            alpha_qcd,
            alpha_qed,
            process_id,
            mpi,
            signal_vertex,
            beams,
            random_states,
            pdf,
            cross_section,
            heavy_ion,
            position,
            zero_position_unset,
            attributes,
            lhe,
        } = source;
        self.number = *number;
        self.particles.clone_from(particles);
        self.vertices.clone_from(vertices);
        self.weights.clone_from(weights);
        self.momentum_unit = *momentum_unit;
        self.length_unit = *length_unit;
        self.scale = *scale;
        self.alpha_qcd = *alpha_qcd;
        self.alpha_qed = *alpha_qed;
        self.process_id = *process_id;
        self.mpi = *mpi;
        self.signal_vertex = *signal_vertex;
        self.beams = *beams;
        self.random_states.clone_from(random_states);
        self.pdf.clone_from(pdf);
        self.cross_section.clone_from(cross_section);
        self.heavy_ion.clone_from(heavy_ion);
        self.position = *position;
        self.zero_position_unset = *zero_position_unset;
        self.attributes.clone_from(attributes);
        self.lhe.clone_from(lhe);
    }
}

impl Event {
    /// An empty event.
    pub fn new() -> Self {
        Self::default()
    }

    /// Empty the event for reuse, keeping the arenas' capacity.
    pub fn clear(&mut self) {
        self.number = 0;
        self.particles.clear();
        self.vertices.clear();
        self.weights.clear();
        self.momentum_unit = MomentumUnit::GeV;
        self.length_unit = LengthUnit::Mm;
        self.scale = None;
        self.alpha_qcd = None;
        self.alpha_qed = None;
        self.process_id = None;
        self.mpi = None;
        self.signal_vertex = None;
        self.beams = [None, None];
        self.random_states.clear();
        self.pdf = None;
        self.cross_section = None;
        self.heavy_ion = None;
        self.position = None;
        self.zero_position_unset = false;
        self.attributes.clear();
        self.lhe = None;
    }

    /// Add a particle (its links are set by [`Event::add_incoming`] / [`Event::add_outgoing`]).
    pub fn add_particle(&mut self, p: Particle) -> ParticleId {
        let id = ParticleId(self.particles.len() as u32);
        self.particles.push(p);
        id
    }

    /// Add a vertex without particles.
    pub fn add_vertex(&mut self, v: Vertex) -> VertexId {
        let id = VertexId(self.vertices.len() as u32);
        self.vertices.push(v);
        id
    }

    /// Make `p` an incoming particle of `v` (sets its end vertex).
    pub fn add_incoming(&mut self, v: VertexId, p: ParticleId) {
        self.vertices[v.index()].incoming.push(p);
        self.particles[p.index()].end_vertex = Some(v);
    }

    /// Make `p` an outgoing particle of `v` (sets its production vertex).
    pub fn add_outgoing(&mut self, v: VertexId, p: ParticleId) {
        self.vertices[v.index()].outgoing.push(p);
        self.particles[p.index()].production_vertex = Some(v);
    }

    /// The particle with this id.
    pub fn particle(&self, id: ParticleId) -> &Particle {
        &self.particles[id.index()]
    }

    /// The vertex with this id.
    pub fn vertex(&self, id: VertexId) -> &Vertex {
        &self.vertices[id.index()]
    }

    /// Ids of all particles.
    pub fn particle_ids(&self) -> impl Iterator<Item = ParticleId> {
        (0..self.particles.len() as u32).map(ParticleId)
    }

    /// Final-state particles (status 1).
    pub fn final_state(&self) -> impl Iterator<Item = &Particle> {
        self.particles.iter().filter(|p| p.status == 1)
    }

    /// Where vertex `v` is, as HepMC3 places it (`GenVertex::position()`): at its own
    /// position when it has one, otherwise where the production vertex of its first incoming
    /// particle that has one is (recursively), and at the top at the event's position (zero
    /// when the event has none). An all-zero position is unset, as in HepMC3: its writer omits
    /// it (`V -1 0 [1]`, implicit vertices) and its reader takes an explicit `@ 0 0 0 0` as
    /// unset. When the event declares cycles (a nonzero `cycles` attribute), HepMC3 does not
    /// look at the ancestors: the event's position. Numbers that must be a place (the merge's
    /// production point and the jets tree's places) come from here.
    pub fn vertex_position(&self, v: VertexId) -> FourVector {
        let top = self.position.unwrap_or(FourVector::ZERO);
        let cycles = self.declares_cycles();
        let mut at = v;
        // (bounded: a cycle of unset vertices ends at the event's position, never loops)
        for _ in 0..=self.vertices.len() {
            let Some(vertex) = self.vertices.get(at.index()) else {
                break;
            };
            if !position_unset(&vertex.position) {
                return vertex.position;
            }
            if cycles {
                break;
            }
            let parent = vertex.incoming.iter().find_map(|p| {
                self.particles
                    .get(p.index())
                    .and_then(|p| p.production_vertex)
            });
            match parent {
                Some(w) => at = w,
                None => break,
            }
        }
        top
    }

    /// [`Event::vertex_position`] of every vertex, into `out` (indexed by vertex), in time
    /// linear in the event's size: each vertex is looked up once, the chains of unset
    /// vertices above it sharing the answer (one lookup per vertex would be quadratic in a
    /// long chain of unset vertices). `marks` is scratch space, reused between calls.
    pub fn vertex_positions(&self, out: &mut Vec<FourVector>, marks: &mut Vec<u32>) {
        const DONE: u32 = u32::MAX;
        let nv = self.vertices.len();
        let top = self.position.unwrap_or(FourVector::ZERO);
        let cycles = self.declares_cycles();
        out.clear();
        out.resize(nv, top);
        marks.clear();
        marks.resize(nv, 0);
        // the vertex an unset vertex takes its place from (None: the top)
        let parent = |v: usize| -> Option<usize> {
            if cycles {
                return None;
            }
            self.vertices[v]
                .incoming
                .iter()
                .find_map(|p| {
                    self.particles
                        .get(p.index())
                        .and_then(|p| p.production_vertex)
                })
                .map(|w| w.index())
                .filter(|&w| w < nv)
        };
        for v in 0..nv {
            if marks[v] == DONE {
                continue;
            }
            // the unset vertices met from `v` are marked with its walk number
            let walk = v as u32 + 1;
            let mut at = v;
            let place = loop {
                if marks[at] == DONE {
                    break out[at];
                }
                if marks[at] == walk {
                    break top; // a cycle of unset vertices
                }
                let vertex = &self.vertices[at];
                if !position_unset(&vertex.position) {
                    marks[at] = DONE;
                    out[at] = vertex.position;
                    break vertex.position;
                }
                marks[at] = walk;
                match parent(at) {
                    Some(w) => at = w,
                    None => break top,
                }
            };
            let mut at = v;
            while marks[at] == walk {
                marks[at] = DONE;
                out[at] = place;
                match parent(at) {
                    Some(w) => at = w,
                    None => break,
                }
            }
        }
    }

    /// True when the event declares cycles (a nonzero `cycles` attribute, HepMC3).
    fn declares_cycles(&self) -> bool {
        self.attributes.iter().any(|a| {
            a.target == AttributeTarget::Event
                && a.name == "cycles"
                && a.value
                    .split_ascii_whitespace()
                    .next()
                    .and_then(|t| t.parse::<i64>().ok())
                    .is_some_and(|c| c != 0)
        })
    }

    /// The nominal (first) weight, 1 when the event has none.
    pub fn weight(&self) -> f64 {
        self.weights.first().copied().unwrap_or(1.0)
    }

    /// Convert the event in place to GeV and mm, the units the merge computes
    /// in (its pion temperature and masses are GeV): in an MeV event, momenta
    /// and generated masses are divided by 1000; in a cm event, vertex
    /// positions and the event position are multiplied by 10. The units then
    /// say GeV and mm, so writers label the numbers correctly. What HepMC's
    /// own unit conversion (`use_units` / `set_units`) leaves alone is left
    /// alone here too: event and PDF scales, attributes kept verbatim, and LHE
    /// lifetimes (VTIMUP, in mm in every format). A GeV, mm event is not
    /// touched. A position too large to be written in mm is an error naming
    /// its vertex, rather than an infinity in the output.
    pub fn to_gev_mm(&mut self) -> Result<(), String> {
        if self.momentum_unit == MomentumUnit::MeV {
            // division, not `* 1e-3`: 1e-3 is not exact, 1000 is
            let gev = |v: &mut FourVector| {
                v.px /= 1000.0;
                v.py /= 1000.0;
                v.pz /= 1000.0;
                v.e /= 1000.0;
            };
            for p in self.particles.iter_mut() {
                gev(&mut p.momentum);
                p.mass /= 1000.0;
            }
            self.momentum_unit = MomentumUnit::GeV;
        }
        if self.length_unit == LengthUnit::Cm {
            let mm = |x: &FourVector| {
                let y = *x * 10.0;
                let overflows = |a: f64, b: f64| a.is_finite() && !b.is_finite();
                let any = overflows(x.px, y.px)
                    || overflows(x.py, y.py)
                    || overflows(x.pz, y.pz)
                    || overflows(x.e, y.e);
                (!any).then_some(y)
            };
            for (k, v) in self.vertices.iter_mut().enumerate() {
                v.position = mm(&v.position).ok_or_else(|| {
                    format!(
                        "vertex {}: the position ({}, {}, {}, {}) cm is too large to convert to mm",
                        k + 1,
                        v.position.px,
                        v.position.py,
                        v.position.pz,
                        v.position.e
                    )
                })?;
            }
            if let Some(x) = self.position {
                self.position = Some(mm(&x).ok_or_else(|| {
                    format!(
                        "the event position ({}, {}, {}, {}) cm is too large to convert to mm",
                        x.px, x.py, x.pz, x.e
                    )
                })?);
            }
            self.length_unit = LengthUnit::Mm;
        }
        Ok(())
    }

    /// Check that every link points into the arenas and that the particle and
    /// vertex sides of each link agree. Readers call this before handing out an event.
    pub fn check_links(&self) -> Result<(), String> {
        let np = self.particles.len();
        let nv = self.vertices.len();
        for (i, p) in self.particles.iter().enumerate() {
            for (what, v) in [("production", p.production_vertex), ("end", p.end_vertex)] {
                if let Some(v) = v {
                    if v.index() >= nv {
                        return Err(format!(
                            "particle {} has {what} vertex {} of {nv}",
                            i + 1,
                            v.0
                        ));
                    }
                }
            }
        }
        for (i, v) in self.vertices.iter().enumerate() {
            for &p in v.incoming.iter() {
                if p.index() >= np {
                    return Err(format!(
                        "vertex {} has incoming particle {} of {np}",
                        i + 1,
                        p.0
                    ));
                }
                if self.particles[p.index()].end_vertex != Some(VertexId(i as u32)) {
                    return Err(format!(
                        "vertex {}: incoming particle {} ends elsewhere",
                        i + 1,
                        p.0 + 1
                    ));
                }
            }
            for &p in v.outgoing.iter() {
                if p.index() >= np {
                    return Err(format!(
                        "vertex {} has outgoing particle {} of {np}",
                        i + 1,
                        p.0
                    ));
                }
                if self.particles[p.index()].production_vertex != Some(VertexId(i as u32)) {
                    return Err(format!(
                        "vertex {}: outgoing particle {} produced elsewhere",
                        i + 1,
                        p.0 + 1
                    ));
                }
            }
        }
        Ok(())
    }
}

/// One incoming beam of a run.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Beam {
    /// PDG id (LHE IDBMUP).
    pub pdg_id: i32,
    /// Energy in GeV (LHE EBMUP).
    pub energy: f64,
    /// PDF author group (LHE PDFGUP).
    pub pdf_group: i32,
    /// PDF set id (LHE PDFSUP).
    pub pdf_set: i32,
}

/// One process of a run (LHE init process line).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Process {
    /// Cross section in pb (XSECUP).
    pub cross_section: f64,
    /// Its error in pb (XERRUP).
    pub error: f64,
    /// Maximum weight (XMAXUP).
    pub max_weight: f64,
    /// Process id (LPRUP).
    pub id: i32,
}

/// A generator or tool record (LHE `<generator>`, HepMC3 `T` line).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Tool {
    /// Name.
    pub name: String,
    /// Version.
    pub version: String,
    /// Description.
    pub description: String,
}

/// Information about the whole run: what a file says before (or around) its events.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct RunInfo {
    /// The two beams (from LHE init; empty when unknown).
    pub beams: Vec<Beam>,
    /// LHE IDWTUP weighting strategy.
    pub weighting_strategy: Option<i32>,
    /// Processes with their cross sections.
    pub processes: Vec<Process>,
    /// Names of the event weights, in the order of [`Event::weights`].
    pub weight_names: Vec<String>,
    /// Generators and tools that made the file.
    pub tools: Vec<Tool>,
    /// Run attributes (HepMC3 run `A` lines), verbatim.
    pub attributes: Vec<(String, String)>,
    /// The version written in the file header (HepMC `HepMC::Version` or LHE `version`).
    pub format_version: String,
    /// LHE-only run content.
    pub lhe: Option<Box<LheRunExtra>>,
}

/// LHE-only run content kept verbatim.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct LheRunExtra {
    /// Everything before `<LesHouchesEvents` (an `<?xml?>` line, comments), verbatim.
    pub preamble: String,
    /// The attributes of the `<LesHouchesEvents ...>` tag, raw.
    pub root_attributes: String,
    /// Text between `<LesHouchesEvents>` and `<init>`: comments, the `<header>` block (verbatim).
    pub header: String,
    /// The `<init>` tag's attributes, raw.
    pub init_attributes: String,
    /// Lines inside `<init>` after the process lines (`<generator>`, comments, tags), verbatim;
    /// text before `</init>` on the line that closes the block is kept with its `</init>`.
    pub init_trailer: Vec<String>,
    /// Weight groups from `<initrwgt>`: (group name, weight ids).
    pub weight_groups: Vec<(String, Vec<String>)>,
    /// Weight descriptions from `<initrwgt>`: (id, text).
    pub weight_descriptions: Vec<(String, String)>,
    /// Lenient parse of the MadGraph cards in the header: (card, parameter, value), e.g.
    /// ("run_card", "ebeam1", "6500.0") or ("param_card", "MASS 6", "1.73e2").
    pub cards: Vec<(String, String, String)>,
    /// Text after `</LesHouchesEvents>` (POWHEG writes some), verbatim.
    pub epilogue: String,
}

impl RunInfo {
    /// Total cross section in pb summed over processes, when the run declares any.
    pub fn total_cross_section(&self) -> Option<(f64, f64)> {
        if self.processes.is_empty() {
            return None;
        }
        let xs = self.processes.iter().map(|p| p.cross_section).sum();
        let err2: f64 = self.processes.iter().map(|p| p.error * p.error).sum();
        Some((xs, err2.sqrt()))
    }

    /// Give an LHE run written the epilogue (the text after `</LesHouchesEvents>`) of `end`,
    /// the run of the last input read to its end, or none (`None`: the reading stopped before
    /// the end, or the last input is not LHE). The run written is taken at the first event,
    /// before the epilogue is read, so its own is empty or another input's. As the first
    /// input's header is written because its events come first, the last input's epilogue is
    /// written only when its events end the output: a chunk other than the last writes none,
    /// the last the whole run's, and so chunks joined are the single run.
    pub fn take_epilogue_of(&mut self, end: Option<&RunInfo>) {
        if let Some(to) = self.lhe.as_deref_mut() {
            let from = end
                .and_then(|r| r.lhe.as_deref())
                .map_or("", |l| l.epilogue.as_str());
            if to.epilogue != from {
                from.clone_into(&mut to.epilogue);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn event(n: usize, number: i64) -> Event {
        let mut e = Event::new();
        e.number = number;
        let v = e.add_vertex(Vertex::default());
        for i in 0..n {
            let p = e.add_particle(Particle::new(
                211,
                1,
                FourVector::new(i as f64, 0.0, 1.0, 2.0),
                0.14,
            ));
            e.add_outgoing(v, p);
        }
        e.weights = vec![1.0, 0.5];
        e.cross_section = Some(CrossSection {
            value: vec![number as f64],
            error: vec![0.1],
            accepted_events: 3,
            attempted_events: 4,
        });
        e.scale = Some(91.0);
        e
    }

    /// MeV momenta and masses become GeV, cm positions mm, and the units say
    /// so; scales and lifetimes (not in those units) are kept; a GeV, mm event
    /// is not touched; an overflow is an error naming the vertex.
    #[test]
    fn to_gev_mm_converts_momenta_masses_and_positions() {
        let mut e = event(2, 1);
        e.particles[1].lifetime = 0.5;
        e.vertices[0].position = FourVector::new(1.0, -2.0, 3.0, 4.0);
        e.position = Some(FourVector::new(0.5, 0.0, 0.0, 1.0));
        let gev_mm = e.clone();
        e.to_gev_mm().unwrap();
        assert_eq!(format!("{e:?}"), format!("{gev_mm:?}"));

        e.momentum_unit = MomentumUnit::MeV;
        e.length_unit = LengthUnit::Cm;
        e.to_gev_mm().unwrap();
        assert_eq!(
            (e.momentum_unit, e.length_unit),
            (MomentumUnit::GeV, LengthUnit::Mm)
        );
        assert_eq!(
            e.particles[1].momentum,
            FourVector::new(0.001, 0.0, 0.001, 0.002)
        );
        assert_eq!(e.particles[1].mass, 0.14 / 1000.0);
        assert_eq!(e.particles[1].lifetime, 0.5);
        assert_eq!(
            e.vertices[0].position,
            FourVector::new(10.0, -20.0, 30.0, 40.0)
        );
        assert_eq!(e.position, Some(FourVector::new(5.0, 0.0, 0.0, 10.0)));
        assert_eq!(e.scale, Some(91.0));

        e.length_unit = LengthUnit::Cm;
        e.vertices[0].position.pz = f64::MAX;
        let err = e.to_gev_mm().unwrap_err();
        assert!(
            err.starts_with("vertex 1: the position") && err.contains("too large"),
            "{err}"
        );
    }

    /// `vertex_positions` gives `vertex_position` of every vertex: inherited along chains
    /// of unset vertices (also one met halfway from another start), the top at the event's
    /// position, a cycle of unset vertices and a declared cycle at the event's position, a
    /// link to a vertex that does not exist at the top.
    #[test]
    fn vertex_positions_is_vertex_position_of_each() {
        let mut e = Event::new();
        e.position = Some(FourVector::new(9.0, 9.0, 9.0, 9.0));
        let at = FourVector::new(1.0, 2.0, 3.0, 4.0);
        let p = || Particle::new(21, 2, FourVector::new(0.0, 0.0, 1.0, 1.0), 0.0);
        let vs: Vec<VertexId> = (0..8).map(|_| e.add_vertex(Vertex::default())).collect();
        e.vertices[1].position = at;
        // 3 <- 2 <- 1 (set) <- 0 (unset, no parent): 2 and 3 at 1's place, 0 at the top
        for (from, to) in [(0, 1), (1, 2), (2, 3), (5, 4), (4, 5), (5, 6)] {
            let q = e.add_particle(p());
            e.add_outgoing(vs[from], q);
            e.add_incoming(vs[to], q);
        }
        // 7 comes from a vertex that does not exist
        let q = e.add_particle(p());
        e.particles[q.index()].production_vertex = Some(VertexId(40));
        e.add_incoming(vs[7], q);
        let (mut out, mut marks) = (Vec::new(), Vec::new());
        for declared in [false, true] {
            if declared {
                e.attributes.push(Attribute {
                    target: AttributeTarget::Event,
                    name: "cycles".into(),
                    value: "1".into(),
                });
            }
            // twice: the scratch space is reused
            for _ in 0..2 {
                e.vertex_positions(&mut out, &mut marks);
                let each: Vec<FourVector> = vs.iter().map(|&v| e.vertex_position(v)).collect();
                assert_eq!(out, each);
            }
            let top = e.position.unwrap();
            let inherited = if declared { top } else { at };
            assert_eq!(
                out,
                [top, at, inherited, inherited, top, top, top, top],
                "{declared}"
            );
        }
    }

    /// `clone_from` gives what `clone` gives, into the arenas already there.
    #[test]
    fn clone_from_is_clone_keeping_the_arenas() {
        // (lifetime and spin are NaN: compared as printed)
        let same = |a: &Event, b: &Event| format!("{a:?}") == format!("{b:?}");
        let big = event(3000, 1);
        let small = event(3, 2);
        let mut out = big.clone();
        assert!(same(&out, &big));
        let (cap, ptr) = (out.particles.capacity(), out.particles.as_ptr());
        out.clone_from(&small);
        assert!(same(&out, &small), "{out:?}");
        assert_eq!(out.particles.capacity(), cap);
        assert_eq!(out.particles.as_ptr(), ptr);
        let mut xs = big.cross_section.clone().unwrap();
        xs.clone_from(small.cross_section.as_ref().unwrap());
        assert_eq!(Some(xs), small.cross_section);
        out.clone_from(&Event::new());
        assert!(same(&out, &Event::new()));
    }
}
