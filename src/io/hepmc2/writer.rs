//! HepMC2 `IO_GenEvent` writer, following every rule Delphes 3.5's
//! `DelphesHepMC2` needs (see the [module documentation](super) and
//! [`check_delphes_rules`]).
//!
//! - The header (`HepMC::Version 2.06.09`, `HepMC::IO_GenEvent-START_EVENT_LISTING`)
//!   goes before the first event, the footer at [`Writer::finish`] (also when
//!   no event was written).
//! - Every `E` line has all its fields; `None` fields get HepMC2's defaults
//!   (mpi -1, scale / alpha_QCD / alpha_QED -1, process id 0); the signal
//!   vertex and beams are written as barcodes (0: none); weights are capped by
//!   [`WriteOptions::max_weights`].
//! - `N` is written when the run has weight names (one per written weight;
//!   missing names are `w<k>` with k the 0-based weight index; each name as it
//!   is between double quotes, as HepMC writes it: no escapes, so a name holding
//!   `"` is an [`Error::Event`] that suggests HepMC3 output), `U` after every
//!   `E`, `C`, `H` and `F` when the event has them (`F` with 9 fields when the
//!   pdf set ids are known, else 7).
//! - Vertices in arena order, each followed by its orphan incoming particles
//!   (incoming, no production vertex) and then its outgoing particles; each at its
//!   position, or, when the event's zero positions are unset ones
//!   ([`Event::zero_position_unset`]: HepMC3 input), a vertex without one where
//!   HepMC3 places it ([`Event::vertex_position`]), as HepMC3's `WriterAsciiHepMC2`.
//! - Barcodes: the stored ones when every particle's is positive, every
//!   vertex's negative, and each unique; else particles 10001.. in write order
//!   and vertices -1, -2, .. in arena order.
//! - Integers as integers; floats by [`push_f64`] in the chosen
//!   [`FloatStyle`] (shortest exact by default).
//! - Every line below [`DELPHES_MAX_LINE`] bytes unless
//!   [`WriteOptions::no_line_limit`]; a longer line is an [`Error::Event`] (exit
//!   3, as for every event the target cannot hold) that names the event and the line.
//! - Particles attached to no vertex (neither produced nor ending anywhere: HepMC3
//!   roots such as the outgoing particles of a dissolved vertex without incoming
//!   particles, LHE particles that attach nowhere) are written first, as the
//!   outgoing particles of one vertex of their own with no incoming particles, as
//!   HepMC2 files hold them (single-vertex files, Sherpa); see `Writer::plan`.
//!
//! Each event's text is built in one reused buffer and written with one `write_all`.

use super::BarcodeMap;
use crate::error::{Error, Result};
use crate::event::{position_unset, Event, LengthUnit, MomentumUnit, Particle, RunInfo, VertexId};
use crate::io::float::{push_f64, push_int, FloatStyle};
use crate::io::text::{parse_f64, parse_i64, Fields};
use crate::io::{out_err, EventBuffer, WriteOptions, DELPHES_MAX_LINE};
use crate::kinematics::FourVector;
use std::io::Write;

const HEADER: &[u8] = b"HepMC::Version 2.06.09\nHepMC::IO_GenEvent-START_EVENT_LISTING\n";
const FOOTER: &[u8] = b"HepMC::IO_GenEvent-END_EVENT_LISTING\n";

/// Streaming HepMC2 writer.
///
/// ```
/// use quirk_merge::io::hepmc2::{check_delphes_rules, Writer};
/// use quirk_merge::io::WriteOptions;
/// use quirk_merge::{Event, FourVector, Particle, RunInfo, Vertex};
/// let mut event = Event::new();
/// let v = event.add_vertex(Vertex::default());
/// let beam = event.add_particle(Particle::new(2212, 4, FourVector::new(0.0, 0.0, 6500.0, 6500.0), 0.938));
/// let photon = event.add_particle(Particle::new(22, 1, FourVector::new(1.0, 0.0, 0.0, 1.0), 0.0));
/// event.add_incoming(v, beam);
/// event.add_outgoing(v, photon);
/// let run = RunInfo::default();
/// let mut writer = Writer::new(Vec::new(), WriteOptions::default());
/// writer.write_event(&event, &run)?;
/// let text = writer.finish(&run)?;
/// check_delphes_rules(&text).unwrap();
/// assert!(String::from_utf8_lossy(&text).contains("\nV -1 0 0.0 0.0 0.0 0.0 1 1 0\nP 10001 2212 "));
/// # Ok::<(), quirk_merge::Error>(())
/// ```
pub struct Writer<W: Write> {
    inner: W,
    options: WriteOptions,
    buf: EventBuffer,
    wrote_header: bool,
    events_written: u64,
    scratch: Box<Scratch>,
}

/// Buffers reused from event to event (boxed: keeps [`crate::io::AnyWriter`] small).
struct Scratch {
    /// Per particle: its 1-based place in write order (0: not placed yet).
    write_index: Vec<u32>,
    seen_particles: BarcodeMap,
    seen_vertices: BarcodeMap,
    /// The particles attached to no vertex, in arena order: the outgoing
    /// particles of the extra first vertex (none: no extra vertex).
    homeless: Vec<u32>,
    /// The extra vertex's barcode when the stored barcodes are used.
    home_barcode: i32,
    /// Per vertex: where HepMC3 places it (see [`Event::vertex_positions`]), when the
    /// event's zero positions are unset ones.
    positions: Vec<FourVector>,
    marks: Vec<u32>,
    /// The names of the last `N` line checked for a name given twice, and its
    /// count: the line is written for every event, its names change seldom,
    /// so they are compared (as cheap as writing them) and checked only when
    /// they changed.
    checked_names: (Vec<String>, usize),
}

impl<W: Write> Writer<W> {
    /// A writer on `inner`.
    pub fn new(inner: W, options: WriteOptions) -> Self {
        Writer {
            inner,
            options,
            buf: EventBuffer::with_capacity(1 << 16),
            wrote_header: false,
            events_written: 0,
            scratch: Box::new(Scratch {
                write_index: Vec::new(),
                seen_particles: BarcodeMap::new(1),
                seen_vertices: BarcodeMap::new(-1),
                homeless: Vec::new(),
                home_barcode: -1,
                positions: Vec::new(),
                marks: Vec::new(),
                checked_names: (Vec::new(), 0),
            }),
        }
    }

    /// The underlying writer.
    pub fn get_ref(&self) -> &W {
        &self.inner
    }

    /// The underlying writer, mutably (the parallel pipeline appends
    /// events formatted elsewhere).
    pub fn get_mut(&mut self) -> &mut W {
        &mut self.inner
    }

    /// Write the file header now if it has not been written.
    pub fn write_header(&mut self, _run: &RunInfo) -> Result<()> {
        if !self.wrote_header {
            self.inner.write_all(HEADER).map_err(out_err("output"))?;
            self.wrote_header = true;
        }
        Ok(())
    }

    /// Keep formatted events in this writer's buffer instead of writing them
    /// to the output (see [`crate::io::AnyWriter::keep_events`]); [`Self::kept`] gives
    /// them. (The header must have been skipped.)
    pub fn keep_events(&mut self) {
        debug_assert!(self.wrote_header);
        self.buf.keep();
    }

    /// The events kept so far, when the writer keeps them (see [`Self::keep_events`]).
    pub fn kept(&mut self) -> Option<&mut Vec<u8>> {
        self.buf.kept()
    }

    /// Treat the header as written: later events are formatted alone (for
    /// writers that format events into memory for another writer's file).
    pub fn skip_header(&mut self) {
        self.wrote_header = true;
    }

    fn event_error(&self, event: &Event, message: impl Into<String>) -> Error {
        Error::Event {
            context: crate::io::output_event_context(
                crate::io::Format::HepMC2,
                self.events_written + 1,
                event.number,
            ),
            message: message.into(),
        }
    }

    /// Refuse an `N` line whose names (`run`'s first `n_w`, `w<k>` for those
    /// missing) hold one name twice: HepMC3's HepMC2 reader refuses the file
    /// (`GenRunInfo::set_weight_names`: "Duplicate weight name"). Checked only
    /// when the names differ from those last checked.
    fn check_names(&mut self, event: &Event, run: &RunInfo, n_w: usize) -> Result<()> {
        let named = &run.weight_names[..n_w.min(run.weight_names.len())];
        let (checked, count) = &self.scratch.checked_names;
        if *count == n_w && checked[..] == *named {
            return Ok(());
        }
        let written: Vec<std::borrow::Cow<'_, str>> = (0..n_w)
            .map(|k| match named.get(k) {
                Some(name) => name.as_str().into(),
                None => format!("w{k}").into(),
            })
            .collect();
        if let Some((a, b)) = crate::io::duplicate_weight_name(&written) {
            return Err(self.event_error(
                event,
                format!(
                    "weights {} and {} of {n_w} are both named '{}' (N line): HepMC3 refuses two weights of one name (GenRunInfo::set_weight_names)",
                    a + 1,
                    b + 1,
                    written[b]
                ),
            ));
        }
        self.scratch.checked_names = (named.to_vec(), n_w);
        Ok(())
    }

    /// Place every particle in write order and decide whether the stored barcodes can be used.
    ///
    /// HepMC2 has no particle without a vertex: each is listed after the `V` line
    /// of the vertex that produces it, or as an orphan incoming particle of the
    /// one it ends in. Those attached to none (a HepMC3 root particle without an
    /// end vertex, e.g. the outgoing particles of a vertex without incoming
    /// particles, which HepMC3 dissolves; an LHE particle that attaches nowhere)
    /// are placed first, as the outgoing particles of one extra vertex with no
    /// incoming particles: the form such particles have in HepMC2 files
    /// (HepMC3's single-vertex `inputSingleVertexHepMC2.hepmc`, Sherpa), so a
    /// HepMC2 -> HepMC3 -> HepMC2 round trip gives that vertex back. (HepMC3's
    /// `WriterAsciiHepMC2` writes only the particles its vertices list and so
    /// drops them; a HepMC2 event never has any, so HepMC2 -> HepMC2 is unchanged.)
    fn plan(&mut self, event: &Event) -> Result<bool> {
        // The links are checked here, in the placement pass, rather than by a
        // separate `Event::check_links` pass: every particle is placed either
        // as an orphan incoming particle (its end vertex checked) or as an
        // outgoing one (its production vertex checked, its end vertex in range).
        let np = event.particles.len();
        let nv = event.vertices.len();
        self.scratch.write_index.clear();
        self.scratch.write_index.resize(np, 0);
        self.scratch.homeless.clear();
        let mut placed = 0u32;
        for (i, p) in event.particles.iter().enumerate() {
            // (one still listed by a vertex is refused below: its links disagree)
            if p.production_vertex.is_none() && p.end_vertex.is_none() {
                placed += 1;
                self.scratch.write_index[i] = placed;
                self.scratch.homeless.push(i as u32);
            }
        }
        for (vi, v) in event.vertices.iter().enumerate() {
            let here = Some(VertexId(vi as u32));
            for (&p, outgoing) in v
                .incoming
                .iter()
                .map(|p| (p, false))
                .chain(v.outgoing.iter().map(|p| (p, true)))
            {
                let side = if outgoing { "outgoing" } else { "incoming" };
                let particle = event.particles.get(p.index()).ok_or_else(|| {
                    self.event_error(
                        event,
                        format!("vertex {} has {side} particle {} of {np}", vi + 1, p.0),
                    )
                })?;
                if outgoing {
                    if particle.production_vertex != here {
                        return Err(self.event_error(
                            event,
                            format!(
                                "vertex {}: outgoing particle {} produced elsewhere",
                                vi + 1,
                                p.0 + 1
                            ),
                        ));
                    }
                    match particle.end_vertex {
                        Some(e) if e.index() >= nv => {
                            return Err(self.event_error(
                                event,
                                format!("particle {} has end vertex {} of {nv}", p.0 + 1, e.0),
                            ))
                        }
                        Some(e) if e.index() == vi => {
                            return Err(self.event_error(
                                event,
                                format!(
                                    "particle {} ends at vertex {}, the vertex that produced it: HepMC2 cannot write a self-loop",
                                    p.0 + 1,
                                    vi + 1
                                ),
                            ))
                        }
                        _ => {}
                    }
                } else {
                    if particle.end_vertex != here {
                        return Err(self.event_error(
                            event,
                            format!(
                                "vertex {}: incoming particle {} ends elsewhere",
                                vi + 1,
                                p.0 + 1
                            ),
                        ));
                    }
                    if particle.production_vertex.is_some() {
                        continue; // written after the vertex that produces it
                    }
                }
                if self.scratch.write_index[p.index()] != 0 {
                    return Err(self.event_error(
                        event,
                        format!("particle {} is listed twice by vertex {}", p.0 + 1, vi + 1),
                    ));
                }
                placed += 1;
                self.scratch.write_index[p.index()] = placed;
            }
        }
        if placed as usize != np {
            let (i, p) = event
                .particles
                .iter()
                .enumerate()
                .find(|(i, _)| self.scratch.write_index[*i] == 0)
                .ok_or_else(|| self.event_error(event, "particle placement is inconsistent"))?;
            let message = format!(
                "particle {} (pdg {}, status {}) is not listed by the vertex it is attached to",
                i + 1,
                p.pdg_id,
                p.status
            );
            return Err(self.event_error(event, message));
        }
        let stored = self.stored_barcodes_valid(event);
        if !stored || self.scratch.homeless.is_empty() {
            return Ok(stored);
        }
        // The extra vertex takes the barcode below every stored one (none left
        // below: every vertex is numbered afresh).
        let lowest = event.vertices.iter().map(|v| v.barcode).min().unwrap_or(0);
        match lowest.checked_sub(1) {
            Some(bc) => {
                self.scratch.home_barcode = bc;
                Ok(true)
            }
            None => Ok(false),
        }
    }

    /// True when the stored barcodes can be written: every particle's positive,
    /// every vertex's negative, each unique.
    fn stored_barcodes_valid(&mut self, event: &Event) -> bool {
        // Strictly increasing particle and decreasing vertex barcodes (what
        // HepMC2 writes and its files hold) are unique without a map.
        let increasing = event.particles.first().is_none_or(|p| p.barcode > 0)
            && event
                .particles
                .windows(2)
                .all(|w| w[0].barcode < w[1].barcode)
            && event.vertices.first().is_none_or(|v| v.barcode < 0)
            && event
                .vertices
                .windows(2)
                .all(|w| w[0].barcode > w[1].barcode);
        if increasing {
            return true;
        }
        self.scratch.seen_particles.clear();
        self.scratch.seen_vertices.clear();
        let particles_ok =
            event.particles.iter().enumerate().all(|(i, p)| {
                p.barcode > 0 && self.scratch.seen_particles.insert(p.barcode, i as u32)
            });
        let stored = particles_ok
            && event.vertices.iter().enumerate().all(|(i, v)| {
                v.barcode < 0 && self.scratch.seen_vertices.insert(v.barcode, i as u32)
            });
        stored
    }

    /// Write one event (the file header first, once).
    pub fn write_event(&mut self, event: &Event, run: &RunInfo) -> Result<()> {
        let stored = self.plan(event)?;
        // the extra first vertex of the particles attached to none
        let home = usize::from(!self.scratch.homeless.is_empty());
        // HepMC2 has no unset position: a vertex whose zeros mean that none was given
        // (HepMC3 input) is written where HepMC3 places it, its ancestors' place, as
        // HepMC3's WriterAsciiHepMC2 does. Explicit zeros (HepMC2 input) stay zeros. (No
        // place set anywhere: every vertex is at zero, nothing to look up.)
        let inherit = event.zero_position_unset
            && (event.position.is_some_and(|p| !position_unset(&p))
                || event.vertices.iter().any(|v| !position_unset(&v.position)));
        if inherit {
            let s = &mut *self.scratch;
            event.vertex_positions(&mut s.positions, &mut s.marks);
        }
        if 10000u64 + event.particles.len() as u64 > i32::MAX as u64
            || (event.vertices.len() + home) as u64 > i32::MAX as u64
        {
            return Err(
                self.event_error(event, "too many particles or vertices for HepMC2 barcodes")
            );
        }
        let n_w = self
            .options
            .max_weights
            .map_or(event.weights.len(), |m| m.min(event.weights.len()));
        if !run.weight_names.is_empty() && n_w > 0 {
            self.check_names(event, run, n_w)?;
        }
        let particle_bc = |i: usize| -> i32 {
            if stored {
                event.particles[i].barcode
            } else {
                10000 + self.scratch.write_index[i] as i32
            }
        };
        let vertex_bc = |i: usize| -> i32 {
            if stored {
                event.vertices[i].barcode
            } else {
                -((i + home) as i32) - 1
            }
        };
        let signal = match event.signal_vertex {
            None => 0,
            Some(v) if v.index() < event.vertices.len() => vertex_bc(v.index()),
            Some(v) => {
                return Err(self.event_error(
                    event,
                    format!("the signal vertex {} does not exist", v.0 + 1),
                ));
            }
        };
        let mut beams = [0i32; 2];
        for (bc, beam) in beams.iter_mut().zip(event.beams) {
            match beam {
                None => {}
                Some(p) if p.index() < event.particles.len() => *bc = particle_bc(p.index()),
                Some(p) => {
                    return Err(self.event_error(
                        event,
                        format!("the beam particle {} does not exist", p.0 + 1),
                    ))
                }
            }
        }

        let style = self.options.float_style;
        self.buf.start_event();
        let out = &mut *self.buf;
        if !self.wrote_header {
            out.extend_from_slice(HEADER);
        }
        let text_start = out.len();

        let mut lines = LineEnds::new(text_start);
        // E line
        out.extend_from_slice(b"E ");
        push_int(out, event.number);
        out.push(b' ');
        push_int(out, event.mpi.unwrap_or(-1));
        for v in [event.scale, event.alpha_qcd, event.alpha_qed] {
            out.push(b' ');
            push_f64(out, v.unwrap_or(-1.0), style);
        }
        for v in [
            event.process_id.unwrap_or(0),
            signal,
            (event.vertices.len() + home) as i32,
            beams[0],
            beams[1],
        ] {
            out.push(b' ');
            push_int(out, v);
        }
        out.push(b' ');
        push_int(out, event.random_states.len());
        for &r in &event.random_states {
            out.push(b' ');
            push_int(out, r);
        }
        out.push(b' ');
        push_int(out, n_w);
        for &w in &event.weights[..n_w] {
            out.push(b' ');
            // an absent weight (NaN: an LHE weight missing from this event) is
            // written as 0: Delphes' and HepMC's C++ readers stop at "nan"
            push_f64(out, if w.is_nan() { 0.0 } else { w }, style);
        }
        lines.end(out);

        // N line
        if !run.weight_names.is_empty() && n_w > 0 {
            out.extend_from_slice(b"N ");
            push_int(out, n_w);
            for k in 0..n_w {
                out.extend_from_slice(b" \"");
                match run.weight_names.get(k) {
                    Some(name) => {
                        if !push_quoted(out, name) {
                            return Err(self.event_error(
                                event,
                                format!(
                                    "weight {} of {n_w} is named '{name}': a HepMC2 N line cannot hold a '\"' in a name (HepMC 2 and HepMC3 read a name up to the next '\"', with no escapes); write HepMC3 output (.hepmc3), which keeps the name",
                                    k + 1
                                ),
                            ));
                        }
                    }
                    None => {
                        out.push(b'w');
                        push_int(out, k);
                    }
                }
                out.push(b'"');
            }
            lines.end(out);
        }

        // U line, after every E (an E resets the units in Delphes)
        out.extend_from_slice(match event.momentum_unit {
            MomentumUnit::GeV => b"U GEV",
            MomentumUnit::MeV => b"U MEV",
        });
        out.extend_from_slice(match event.length_unit {
            LengthUnit::Mm => b" MM",
            LengthUnit::Cm => b" CM",
        });
        lines.end(out);

        // C line
        if let Some(xs) = &event.cross_section {
            if let Some(&value) = xs.value.first() {
                out.extend_from_slice(b"C ");
                push_f64(out, value, style);
                out.push(b' ');
                push_f64(out, xs.error.first().copied().unwrap_or(0.0), style);
                lines.end(out);
            }
        }

        // H line
        if let Some(raw) = &event.heavy_ion {
            out.push(b'H');
            for tok in raw.split_ascii_whitespace() {
                out.push(b' ');
                out.extend_from_slice(tok.as_bytes());
            }
            lines.end(out);
        }

        // F line
        if let Some(pdf) = &event.pdf {
            out.extend_from_slice(b"F ");
            push_int(out, pdf.parton_id[0]);
            out.push(b' ');
            push_int(out, pdf.parton_id[1]);
            for v in [pdf.x[0], pdf.x[1], pdf.scale, pdf.xf[0], pdf.xf[1]] {
                out.push(b' ');
                push_f64(out, v, style);
            }
            if let Some(ids) = pdf.pdf_id {
                out.push(b' ');
                push_int(out, ids[0]);
                out.push(b' ');
                push_int(out, ids[1]);
            }
            lines.end(out);
        }

        // V and P lines: first the extra vertex of the particles attached to
        // none, at the event's position (where HepMC3 places its root vertex,
        // which produces them), then the event's vertices
        if home == 1 {
            out.extend_from_slice(b"V ");
            push_int(
                out,
                if stored {
                    self.scratch.home_barcode
                } else {
                    -1
                },
            );
            out.extend_from_slice(b" 0");
            let at = event.position.unwrap_or_default();
            for x in [at.px, at.py, at.pz, at.e] {
                out.push(b' ');
                push_f64(out, x, style);
            }
            out.extend_from_slice(b" 0 ");
            push_int(out, self.scratch.homeless.len());
            out.extend_from_slice(b" 0");
            lines.end(out);
            for &i in &self.scratch.homeless {
                let i = i as usize;
                push_particle(out, &event.particles[i], particle_bc(i), 0, style);
                lines.end(out);
            }
        }
        for (vi, v) in event.vertices.iter().enumerate() {
            let n_orphan = v
                .incoming
                .iter()
                .filter(|p| event.particles[p.index()].production_vertex.is_none())
                .count();
            out.extend_from_slice(b"V ");
            push_int(out, vertex_bc(vi));
            out.push(b' ');
            push_int(out, v.status);
            let at = if inherit {
                self.scratch.positions[vi]
            } else {
                v.position
            };
            for x in [at.px, at.py, at.pz, at.e] {
                out.push(b' ');
                push_f64(out, x, style);
            }
            out.push(b' ');
            push_int(out, n_orphan);
            out.push(b' ');
            push_int(out, v.outgoing.len());
            out.push(b' ');
            push_int(out, v.weights.len());
            for &w in &v.weights {
                out.push(b' ');
                push_f64(out, w, style);
            }
            lines.end(out);
            let orphans = v
                .incoming
                .iter()
                .filter(|p| event.particles[p.index()].production_vertex.is_none());
            for &pid in orphans.chain(v.outgoing.iter()) {
                let p = &event.particles[pid.index()];
                let end = p.end_vertex.map_or(0, |e| vertex_bc(e.index()));
                push_particle(out, p, particle_bc(pid.index()), end, style);
                lines.end(out);
            }
        }

        if !self.options.no_line_limit && lines.longest >= DELPHES_MAX_LINE {
            if let Some((k, len)) = long_line(&self.buf[text_start..]) {
                let kind = self.buf[text_start..]
                    .split(|&b| b == b'\n')
                    .nth(k)
                    .and_then(|l| l.first().copied())
                    .unwrap_or(b'?');
                // (the place in the output is the event's: a worker of the
                // pipeline formats its events without the lines before them)
                return Err(self.event_error(
                    event,
                    format!(
                        "line {} of the event ({} line) is {len} bytes; Delphes reads only lines shorter than {DELPHES_MAX_LINE} bytes: {}",
                        k + 1,
                        kind as char,
                        crate::io::long_line_hint(kind),
                    ),
                ));
            }
        }

        self.buf
            .end_event(&mut self.inner)
            .map_err(out_err("output"))?;
        self.wrote_header = true;
        self.events_written += 1;
        Ok(())
    }

    /// Write the footer (the header too when no event was written), flush, and return the output.
    pub fn finish(mut self, _run: &RunInfo) -> Result<W> {
        self.buf.clear();
        if !self.wrote_header {
            self.buf.extend_from_slice(HEADER);
        }
        self.buf.extend_from_slice(FOOTER);
        self.inner.write_all(&self.buf).map_err(out_err("output"))?;
        self.inner.flush().map_err(out_err("output"))?;
        Ok(self.inner)
    }
}

/// Append a `P` line (without its line end) for `p` with barcode `bc` and end vertex barcode `end`.
#[inline]
fn push_particle(out: &mut Vec<u8>, p: &Particle, bc: i32, end: i32, style: FloatStyle) {
    out.extend_from_slice(b"P ");
    push_int(out, bc);
    out.push(b' ');
    push_int(out, p.pdg_id);
    let m = &p.momentum;
    for x in [m.px, m.py, m.pz, m.e, p.mass] {
        out.push(b' ');
        push_f64(out, x, style);
    }
    out.push(b' ');
    push_int(out, p.status);
    out.push(b' ');
    push_f64(out, p.theta, style);
    out.push(b' ');
    push_f64(out, p.phi, style);
    out.push(b' ');
    push_int(out, end);
    out.push(b' ');
    push_int(out, p.flows.len());
    for &(index, value) in &p.flows {
        out.push(b' ');
        push_int(out, index);
        out.push(b' ');
        push_int(out, value);
    }
}

/// Ends lines in the event buffer, keeping the count and the longest length
/// (so the Delphes limit needs no second pass over the text).
struct LineEnds {
    start: usize,
    longest: usize,
    count: u64,
}

impl LineEnds {
    fn new(start: usize) -> LineEnds {
        LineEnds {
            start,
            longest: 0,
            count: 0,
        }
    }

    #[inline]
    fn end(&mut self, out: &mut Vec<u8>) {
        self.longest = self.longest.max(out.len() - self.start);
        out.push(b'\n');
        self.start = out.len();
        self.count += 1;
    }
}

/// Append a weight name for a quoted field as HepMC 2.06 and HepMC3 write it:
/// its bytes as they are, line ends as spaces. There are no escapes: their
/// readers (and pyhepmc, and ours) take a name up to the next `"`, so a `\`
/// written as `\\` would read back as two. False, with the name partly
/// written, when it holds a `"`, which no HepMC2 reader can give back.
fn push_quoted(out: &mut Vec<u8>, name: &str) -> bool {
    for &b in name.as_bytes() {
        match b {
            b'"' => return false,
            b'\n' | b'\r' => out.push(b' '),
            _ => out.push(b),
        }
    }
    true
}

/// The first line (0-based index, length without its line end) of at least `DELPHES_MAX_LINE` bytes.
fn long_line(text: &[u8]) -> Option<(usize, usize)> {
    let mut start = 0;
    for (k, end) in memchr::memchr_iter(b'\n', text).enumerate() {
        if end - start >= DELPHES_MAX_LINE {
            return Some((k, end - start));
        }
        start = end + 1;
    }
    None
}

/// Check that HepMC2 text obeys the rules Delphes 3.5's `DelphesHepMC2` needs.
///
/// The rules: the text is the header (`HepMC::Version`, `HepMC::IO_GenEvent-START_EVENT_LISTING`),
/// events, and the footer as its last line, each line ended by `\n`; no line starts
/// with whitespace or is [`DELPHES_MAX_LINE`] bytes or longer; every `E` line has all
/// its fields with counts that match (random states, weights) and is followed by
/// a `U` line (`GEV`/`MEV`, `MM`/`CM`, upper case) before its first `V`; `N`, `C`, `H`
/// and `F` lines have their fields; the event has exactly `n_vtx` `V` lines, each
/// with a negative, unique barcode, followed by exactly `n_orphan + n_out` `P` lines;
/// every `P` line has its 11 fields plus the announced flow pairs, a positive unique
/// barcode, and an end vertex barcode that is 0 or a vertex of the event (for the
/// orphans: their own vertex); integers are written as integers; signal vertex and
/// beams are 0 or exist. Returns the first violation with its line number.
///
/// ```
/// use quirk_merge::io::hepmc2::check_delphes_rules;
/// let good = b"HepMC::Version 2.06.09\nHepMC::IO_GenEvent-START_EVENT_LISTING\n\
/// E 1 -1 -1 -1 -1 0 0 0 0 0 0 0\nU GEV MM\nHepMC::IO_GenEvent-END_EVENT_LISTING\n";
/// assert!(check_delphes_rules(good).is_ok());
/// let no_units = b"HepMC::Version 2.06.09\nHepMC::IO_GenEvent-START_EVENT_LISTING\n\
/// E 1 -1 -1 -1 -1 0 0 0 0 0 0 0\nHepMC::IO_GenEvent-END_EVENT_LISTING\n";
/// assert!(check_delphes_rules(no_units).unwrap_err().contains("no U line"));
/// ```
pub fn check_delphes_rules(text: &[u8]) -> Result<(), String> {
    let body = text
        .strip_suffix(b"\n")
        .ok_or_else(|| "the text does not end with a line end".to_string())?;
    let lines: Vec<&[u8]> = body.split(|&b| b == b'\n').collect();
    for (i, l) in lines.iter().enumerate() {
        let n = i + 1;
        if l.len() >= DELPHES_MAX_LINE {
            return Err(format!(
                "line {n}: {} bytes (Delphes needs < {DELPHES_MAX_LINE})",
                l.len()
            ));
        }
        match l.first() {
            None => return Err(format!("line {n}: empty line")),
            Some(b) if b.is_ascii_whitespace() => {
                return Err(format!("line {n}: starts with whitespace"))
            }
            _ => {}
        }
        if l.contains(&b'\r') {
            return Err(format!("line {n}: carriage return"));
        }
    }
    if lines.len() < 3 {
        return Err("fewer than three lines (header and footer)".into());
    }
    if !lines[0].starts_with(b"HepMC::Version ") {
        return Err("line 1: expected HepMC::Version".into());
    }
    if lines[1] != b"HepMC::IO_GenEvent-START_EVENT_LISTING" {
        return Err("line 2: expected HepMC::IO_GenEvent-START_EVENT_LISTING".into());
    }
    let last = lines.len() - 1;
    if lines[last] != b"HepMC::IO_GenEvent-END_EVENT_LISTING" {
        return Err(format!(
            "line {}: expected the footer as the last line",
            last + 1
        ));
    }
    let mut i = 2;
    while i < last {
        i = check_event(&lines, i, last)?;
    }
    Ok(())
}

/// Check the event whose E line is `lines[i]`; returns the index after it.
fn check_event(lines: &[&[u8]], mut i: usize, end: usize) -> Result<usize, String> {
    let e_line = i + 1;
    let mut f = Checked::new(lines[i], e_line);
    f.kind(b"E")?;
    f.int("event number")?;
    f.int("mpi")?;
    for what in ["scale", "alpha_QCD", "alpha_QED"] {
        f.float(what)?;
    }
    f.int("signal process id")?;
    let signal = f.int("signal vertex barcode")?;
    let n_vtx = f.count("n_vtx")?;
    let beams = [f.int("beam 1 barcode")?, f.int("beam 2 barcode")?];
    let n_rnd = f.count("n_rnd")?;
    for _ in 0..n_rnd {
        f.int("random state")?;
    }
    let n_w = f.count("n_weights")?;
    for _ in 0..n_w {
        f.float("weight")?;
    }
    f.end()?;
    i += 1;

    let mut units = false;
    while i < end {
        let mut f = Checked::new(lines[i], i + 1);
        let kind = match f.fields.clone().next() {
            Some([k @ (b'N' | b'U' | b'C' | b'H' | b'F')]) => *k,
            _ => break,
        };
        f.token("line type")?;
        match kind {
            b'N' => {
                let n = f.count("number of names")?;
                check_names(f.fields.rest(), n).map_err(|m| format!("line {}: {m}", i + 1))?;
            }
            b'U' => {
                let m = f.token("momentum unit")?;
                let l = f.token("length unit")?;
                if !(m == b"GEV" || m == b"MEV") || !(l == b"MM" || l == b"CM") {
                    return Err(format!(
                        "line {}: units must be GEV|MEV and MM|CM in upper case",
                        i + 1
                    ));
                }
                f.end()?;
                units = true;
            }
            b'C' => {
                f.float("cross section")?;
                f.float("cross-section error")?;
                f.end()?;
            }
            b'H' => {
                for _ in 0..9 {
                    f.int("heavy-ion integer field")?;
                }
                for _ in 0..4 {
                    f.float("heavy-ion float field")?;
                }
                f.end()?;
            }
            _ => {
                f.int("parton id 1")?;
                f.int("parton id 2")?;
                for what in ["x1", "x2", "scale", "xf1", "xf2"] {
                    f.float(what)?;
                }
                if f.fields.clone().next().is_some() {
                    f.int("pdf id 1")?;
                    f.int("pdf id 2")?;
                }
                f.end()?;
            }
        }
        i += 1;
    }
    if !units {
        return Err(format!(
            "event at line {e_line}: no U line after the E line"
        ));
    }

    let mut vertex_bcs = std::collections::HashSet::new();
    let mut particle_bcs = std::collections::HashSet::new();
    let mut end_refs: Vec<(i64, usize)> = Vec::new();
    for _ in 0..n_vtx {
        if i >= end {
            return Err(format!(
                "event at line {e_line}: fewer V lines than n_vtx {n_vtx}"
            ));
        }
        let mut f = Checked::new(lines[i], i + 1);
        f.kind(b"V")?;
        let bc = f.int("vertex barcode")?;
        if bc >= 0 || !vertex_bcs.insert(bc) {
            return Err(format!(
                "line {}: vertex barcode {bc} is not negative or not unique",
                i + 1
            ));
        }
        f.int("vertex id")?;
        for what in ["x", "y", "z", "t"] {
            f.float(what)?;
        }
        let n_orphan = f.count("n_orphan")?;
        let n_out = f.count("n_out")?;
        let n_vw = f.count("n_weights")?;
        for _ in 0..n_vw {
            f.float("vertex weight")?;
        }
        f.end()?;
        let v_line = i + 1;
        i += 1;
        for k in 0..n_orphan + n_out {
            if i >= end || !lines[i].starts_with(b"P ") {
                return Err(format!(
                    "vertex at line {v_line}: fewer P lines than the {} announced",
                    n_orphan + n_out
                ));
            }
            let mut f = Checked::new(lines[i], i + 1);
            f.kind(b"P")?;
            let pbc = f.int("particle barcode")?;
            if pbc <= 0 || !particle_bcs.insert(pbc) {
                return Err(format!(
                    "line {}: particle barcode {pbc} is not positive or not unique",
                    i + 1
                ));
            }
            f.int("pdg id")?;
            for what in ["px", "py", "pz", "E", "m"] {
                f.float(what)?;
            }
            f.int("status")?;
            f.float("theta")?;
            f.float("phi")?;
            let end_bc = f.int("end vertex barcode")?;
            let n_flow = f.count("n_flow")?;
            for _ in 0..2 * n_flow {
                f.int("flow")?;
            }
            f.end()?;
            if k < n_orphan && end_bc != bc {
                return Err(format!(
                    "line {}: an orphan particle must end at its vertex {bc}",
                    i + 1
                ));
            }
            if end_bc > 0 {
                return Err(format!(
                    "line {}: positive end vertex barcode {end_bc}",
                    i + 1
                ));
            }
            if end_bc != 0 {
                end_refs.push((end_bc, i + 1));
            }
            i += 1;
        }
    }
    if i < end && !lines[i].starts_with(b"E ") {
        return Err(format!(
            "line {}: expected the next E line or the footer",
            i + 1
        ));
    }
    for (bc, line) in end_refs {
        if !vertex_bcs.contains(&bc) {
            return Err(format!("line {line}: end vertex {bc} is not in the event"));
        }
    }
    if signal != 0 && !vertex_bcs.contains(&signal) {
        return Err(format!(
            "line {e_line}: signal vertex {signal} is not in the event"
        ));
    }
    for b in beams {
        if b != 0 && !particle_bcs.contains(&b) {
            return Err(format!("line {e_line}: beam {b} is not in the event"));
        }
    }
    Ok(i)
}

/// Check `n` quoted names (each up to the next `"`: HepMC2 has no escapes) and nothing after them.
fn check_names(mut rest: &[u8], n: usize) -> Result<(), String> {
    for _ in 0..n {
        rest = rest.trim_ascii_start();
        rest = rest
            .strip_prefix(b"\"")
            .ok_or("expected a weight name in double quotes")?;
        let j = memchr::memchr(b'"', rest).ok_or("unterminated weight name")?;
        rest = &rest[j + 1..];
        if !matches!(rest.first(), None | Some(b' ')) {
            return Err("a closing quote must be followed by a space".into());
        }
    }
    if rest.trim_ascii().is_empty() {
        Ok(())
    } else {
        Err("text after the announced weight names".into())
    }
}

/// Field-by-field checks of one line for [`check_delphes_rules`].
struct Checked<'a> {
    fields: Fields<'a>,
    line: usize,
}

impl<'a> Checked<'a> {
    fn new(text: &'a [u8], line: usize) -> Self {
        Checked {
            fields: Fields::new(text),
            line,
        }
    }

    fn token(&mut self, what: &str) -> Result<&'a [u8], String> {
        self.fields
            .next_token()
            .ok_or_else(|| format!("line {}: missing {what}", self.line))
    }

    fn kind(&mut self, k: &[u8]) -> Result<(), String> {
        let t = self.token("line type")?;
        if t == k {
            Ok(())
        } else {
            Err(format!(
                "line {}: expected a {} line, found '{}'",
                self.line,
                String::from_utf8_lossy(k),
                String::from_utf8_lossy(t)
            ))
        }
    }

    fn int(&mut self, what: &str) -> Result<i64, String> {
        let t = self.token(what)?;
        parse_i64(t).ok_or_else(|| {
            format!(
                "line {}: {what} '{}' is not an integer",
                self.line,
                String::from_utf8_lossy(t)
            )
        })
    }

    fn count(&mut self, what: &str) -> Result<usize, String> {
        let v = self.int(what)?;
        usize::try_from(v).map_err(|_| format!("line {}: {what} is negative", self.line))
    }

    fn float(&mut self, what: &str) -> Result<f64, String> {
        let t = self.token(what)?;
        parse_f64(t).ok_or_else(|| {
            format!(
                "line {}: {what} '{}' is not a number",
                self.line,
                String::from_utf8_lossy(t)
            )
        })
    }

    fn end(&mut self) -> Result<(), String> {
        match self.fields.next_token() {
            None => Ok(()),
            Some(t) => Err(format!(
                "line {}: unexpected field '{}'",
                self.line,
                String::from_utf8_lossy(t)
            )),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::event::{ParticleId, Vertex};
    use crate::{FourVector, Particle};

    /// Beam -> vertex 1 -> Z -> vertex 2 -> two muons.
    fn chain() -> Event {
        let mut e = Event::new();
        let v1 = e.add_vertex(Vertex::default());
        let v2 = e.add_vertex(Vertex::default());
        let p = |pdg, status| Particle::new(pdg, status, FourVector::new(0.0, 0.0, 1.0, 2.0), 0.5);
        let beam = e.add_particle(p(2212, 4));
        let z = e.add_particle(p(23, 2));
        let mu1 = e.add_particle(p(13, 1));
        let mu2 = e.add_particle(p(-13, 1));
        e.add_incoming(v1, beam);
        e.add_outgoing(v1, z);
        e.add_incoming(v2, z);
        e.add_outgoing(v2, mu1);
        e.add_outgoing(v2, mu2);
        e
    }

    fn error_of(e: &Event) -> String {
        let mut w = Writer::new(Vec::new(), WriteOptions::default());
        match w.write_event(e, &RunInfo::default()) {
            Err(err) => err.to_string(),
            Ok(()) => panic!("written: {}", String::from_utf8_lossy(w.get_ref())),
        }
    }

    #[test]
    fn links_are_checked_while_placing() {
        let mut w = Writer::new(Vec::new(), WriteOptions::default());
        w.write_event(&chain(), &RunInfo::default()).unwrap();
        let text = String::from_utf8(w.finish(&RunInfo::default()).unwrap()).unwrap();
        assert!(
            text.contains("\nV -1 0 0.0 0.0 0.0 0.0 1 1 0\nP 10001 2212 "),
            "{text}"
        );
        assert!(
            text.contains(" 2 0.0 0.0 -2 0\nV -2 0 0.0 0.0 0.0 0.0 0 2 0\n"),
            "{text}"
        );

        let mut e = chain();
        e.vertices[1].outgoing.push(ParticleId(9));
        assert!(error_of(&e).contains("vertex 2 has outgoing particle 9 of 4"));
        let mut e = chain();
        e.vertices[0].incoming.push(ParticleId(7));
        assert!(error_of(&e).contains("vertex 1 has incoming particle 7 of 4"));
        let mut e = chain();
        e.particles[2].production_vertex = Some(VertexId(0));
        assert!(error_of(&e).contains("vertex 2: outgoing particle 3 produced elsewhere"));
        let mut e = chain();
        e.particles[0].end_vertex = Some(VertexId(1));
        assert!(error_of(&e).contains("vertex 1: incoming particle 1 ends elsewhere"));
        let mut e = chain();
        e.particles[3].end_vertex = Some(VertexId(5));
        assert!(error_of(&e).contains("particle 4 has end vertex 5 of 2"));
        let mut e = chain();
        e.vertices[1].outgoing.push(ParticleId(2));
        assert!(error_of(&e).contains("particle 3 is listed twice by vertex 2"));
    }
}
