//! The LHE writer.
//!
//! Output is LHE v3. Numbers are printed in their shortest exact form (or as
//! [`WriteOptions::float_style`] says), integers as integers.
//!
//! **Run.** When the run came from LHE (`RunInfo.lhe` is set) its preamble, root attributes (so
//! the source's `version`), header, `<init>` attributes and init trailer are written back verbatim;
//! the beam and process lines are written from `RunInfo.beams`, `weighting_strategy` and
//! `processes`. Otherwise a minimal header is synthesised: `version="3.0"`, an `<initrwgt>`
//! declaring `weight_names[1..]`, an init from `RunInfo.beams` and `processes` (when empty: IDBMUP
//! and EBMUP from the first event's beam particles, IDWTUP 3, one process with the event's cross
//! section and process id) and one `<generator>` line per `RunInfo.tools` entry. (HepMC2's `C`
//! lines give the run one process with only a cross section, LPRUP 0 and XMAXUP 0: it is the
//! whole run's, not the first event's process's, and chunks must write the single run's init.) The header and
//! init are written before the first event, or by [`Writer::finish`] when there is none.
//!
//! **Events from LHE** (`event.lhe` is set): the synthesised beams are left out, statuses are
//! mapped back (21 → -1, 22 → 2, 4 → -9, others as they are), mothers are the raw MOTHUP pairs
//! when the reader kept them and the particle count is unchanged, else the first and last
//! written incoming particle of the production vertex (0 0 for particles from a beam or without
//! a production vertex). Colours come from flows 1 and 2, lifetime and spin from the particle
//! (0 and 9 when NaN). `<rwgt>` and `<weights>` blocks are regenerated from `event.weights` as
//! `LheEventExtra.weight_layout` says, at their places among the verbatim trailer lines; weights
//! not in the layout and not NaN are added to the `<rwgt>` block, under their names.
//! An event with PDF info but no verbatim `#pdf` line gets one after its particles (below).
//!
//! **Other events** (e.g. showered HepMC): the incoming partons (status 21; when there is none,
//! the incoming particles of `event.signal_vertex`) as ISTUP -1 with mothers 0 0, then the
//! resonances (status 22, ISTUP 2) and the final state (status 1) in arena order. Mothers are
//! the range (first, last) of the nearest written ancestors, or of the incoming partons when
//! there is none. Weights after the first go to an `<rwgt>` block named by `RunInfo.weight_names`.
//! PDF info (HepMC2 `F`, HepMC3 `GenPdfInfo`) is written after the particles as Pythia 8 writes
//! it, `#pdf id1 id2 x1 x2 Q xf1 xf2`, which the reader takes back; its set ids give the
//! synthesised init's PDFSUP (from the first event). Dropped: the beams and every other particle
//! (the showering and hadronisation history, decayed hadrons), vertices and their positions, the
//! event number, polarisation angles, barcodes, heavy-ion and random-state records and every
//! HepMC attribute. MeV momenta are converted to GeV.

use super::push_escaped;
use super::reader::pdf_fields;
use crate::error::Result;
use crate::event::{Beam, Event, LheEventExtra, MomentumUnit, Particle, PdfInfo, Process, RunInfo};
use crate::io::float::{push_f64, push_int};
use crate::io::{out_err, EventBuffer, WriteOptions};
use std::io::Write;

/// Streaming LHE writer.
///
/// ```
/// use quirk_merge::io::lhe::Writer;
/// use quirk_merge::io::WriteOptions;
/// use quirk_merge::{Event, FourVector, Particle, RunInfo};
///
/// let mut event = Event::new();
/// event.add_particle(Particle::new(21, 21, FourVector::new(0.0, 0.0, 100.0, 100.0), 0.0));
/// event.add_particle(Particle::new(21, 21, FourVector::new(0.0, 0.0, -100.0, 100.0), 0.0));
/// event.add_particle(Particle::new(25, 1, FourVector::new(0.0, 0.0, 0.0, 200.0), 125.0));
/// let mut writer = Writer::new(Vec::new(), WriteOptions::default());
/// writer.write_event(&event, &RunInfo::default())?;
/// let text = String::from_utf8(writer.finish(&RunInfo::default())?).unwrap();
/// assert!(text.contains("\n 25 1 1 2 0 0 0.0 0.0 0.0 200.0 125.0 0.0 9.0\n"));
/// # Ok::<(), quirk_merge::Error>(())
/// ```
pub struct Writer<W: Write> {
    inner: W,
    options: WriteOptions,
    buf: EventBuffer,
    header_written: bool,
    /// LHE index (1-based) of each arena particle; 0 when not written.
    index: Vec<u32>,
    /// Arena ids of the written particles, in output order.
    order: Vec<u32>,
    /// Per vertex: 0 unvisited, 1 in progress, 2 done; and the (first, last) written ancestor.
    vertex_state: Vec<u8>,
    vertex_range: Vec<(u32, u32)>,
    stack: Vec<(u32, u32)>,
    covered: Vec<bool>,
}

const NO_RANGE: (u32, u32) = (u32::MAX, 0);

impl<W: Write> Writer<W> {
    /// A writer on `inner`.
    pub fn new(inner: W, options: WriteOptions) -> Self {
        Writer {
            inner,
            options,
            buf: EventBuffer::with_capacity(64 << 10),
            header_written: false,
            index: Vec::new(),
            order: Vec::new(),
            vertex_state: Vec::new(),
            vertex_range: Vec::new(),
            stack: Vec::new(),
            covered: Vec::new(),
        }
    }

    /// The underlying output, mutably (the parallel pipeline appends events
    /// formatted elsewhere).
    pub fn get_mut(&mut self) -> &mut W {
        &mut self.inner
    }

    /// Write the header and init block now if they have not been written
    /// (synthesised from `run` alone when it holds no LHE header).
    pub fn write_header(&mut self, run: &RunInfo) -> Result<()> {
        if !self.header_written {
            self.buf.clear();
            self.header(run, None);
            self.header_written = true;
            self.flush_buf()?;
        }
        Ok(())
    }

    /// Keep formatted events in this writer's buffer instead of writing them
    /// to the output (see [`crate::io::AnyWriter::keep_events`]); [`Self::kept`] gives
    /// them. (The header must have been skipped.)
    pub fn keep_events(&mut self) {
        debug_assert!(self.header_written);
        self.buf.keep();
    }

    /// The events kept so far, when the writer keeps them (see [`Self::keep_events`]).
    pub fn kept(&mut self) -> Option<&mut Vec<u8>> {
        self.buf.kept()
    }

    /// Treat the header as written: later events are formatted alone.
    pub fn skip_header(&mut self) {
        self.header_written = true;
    }

    /// Write one event (the header and init block first, once).
    pub fn write_event(&mut self, event: &Event, run: &RunInfo) -> Result<()> {
        self.buf.start_event();
        if !self.header_written {
            self.header(run, Some(event));
            self.header_written = true;
        }
        match event.lhe.as_deref() {
            Some(extra) => self.lhe_event(event, extra, run),
            None => self.other_event(event, run),
        }
        self.buf
            .end_event(&mut self.inner)
            .map_err(out_err("output"))
    }

    /// Write the header if no event was written, then `</LesHouchesEvents>` and the source's
    /// epilogue; flush and return the output.
    pub fn finish(mut self, run: &RunInfo) -> Result<W> {
        self.buf.clear();
        if !self.header_written {
            self.header(run, None);
            self.header_written = true;
        }
        self.buf.extend_from_slice(b"</LesHouchesEvents>\n");
        if let Some(extra) = run.lhe.as_deref() {
            self.buf.extend_from_slice(extra.epilogue.as_bytes());
        }
        self.flush_buf()?;
        self.inner.flush().map_err(out_err("output"))?;
        Ok(self.inner)
    }

    fn flush_buf(&mut self) -> Result<()> {
        self.inner.write_all(&self.buf).map_err(out_err("output"))
    }

    fn f64(&mut self, v: f64) {
        self.buf.push(b' ');
        push_f64(&mut self.buf, v, self.options.float_style);
    }

    fn int(&mut self, v: i64) {
        self.buf.push(b' ');
        push_int(&mut self.buf, v);
    }

    /// Is weight `i` kept under `max_weights`?
    fn keeps(&self, i: usize) -> bool {
        self.options.max_weights.is_none_or(|m| i < m)
    }

    // -----------------------------------------------------------------------
    // Header and init

    fn header(&mut self, run: &RunInfo, event: Option<&Event>) {
        match run.lhe.as_deref() {
            Some(extra) => {
                self.buf.extend_from_slice(extra.preamble.as_bytes());
                self.buf.extend_from_slice(b"<LesHouchesEvents");
                push_attributes(&mut self.buf, &extra.root_attributes);
                self.buf.extend_from_slice(b">\n");
                self.buf.extend_from_slice(extra.header.as_bytes());
                if !extra.header.is_empty() && !extra.header.ends_with('\n') {
                    self.buf.push(b'\n');
                }
                self.buf.extend_from_slice(b"<init");
                push_attributes(&mut self.buf, &extra.init_attributes);
                self.buf.extend_from_slice(b">\n");
                self.init_numbers(run, event, &run.processes);
                for line in &extra.init_trailer {
                    self.buf.extend_from_slice(line.as_bytes());
                    self.buf.push(b'\n');
                }
                // (a last line that closed the block keeps its `</init>`: see the reader)
                let closed = extra
                    .init_trailer
                    .last()
                    .is_some_and(|l| l.trim_end().ends_with("</init>"));
                if !closed {
                    self.buf.extend_from_slice(b"</init>\n");
                }
            }
            None => {
                self.buf
                    .extend_from_slice(b"<LesHouchesEvents version=\"3.0\">\n<header>\n");
                self.buf.extend_from_slice(
                    format!(
                        "<!-- written by quirk-merge {} -->\n",
                        env!("CARGO_PKG_VERSION")
                    )
                    .as_bytes(),
                );
                let n = run.weight_names.len();
                if n > 1 && self.keeps(1) {
                    self.buf
                        .extend_from_slice(b"<initrwgt>\n<weightgroup name=\"weights\">\n");
                    for (i, name) in run.weight_names.iter().enumerate().skip(1) {
                        if !self.keeps(i) {
                            break;
                        }
                        self.buf.extend_from_slice(b"<weight id=\"");
                        push_escaped(&mut self.buf, name);
                        self.buf.extend_from_slice(b"\"></weight>\n");
                    }
                    self.buf.extend_from_slice(b"</weightgroup>\n</initrwgt>\n");
                }
                self.buf.extend_from_slice(b"</header>\n<init>\n");
                let processes = if run.processes.is_empty() {
                    vec![default_process(run, event)]
                } else {
                    run.processes.clone()
                };
                self.init_numbers(run, event, &processes);
                for tool in &run.tools {
                    self.buf.extend_from_slice(b"<generator name=\"");
                    push_escaped(&mut self.buf, &tool.name);
                    self.buf.extend_from_slice(b"\" version=\"");
                    push_escaped(&mut self.buf, &tool.version);
                    self.buf.extend_from_slice(b"\">");
                    push_text(&mut self.buf, &tool.description);
                    self.buf.extend_from_slice(b"</generator>\n");
                }
                self.buf.extend_from_slice(b"</init>\n");
            }
        }
    }

    /// The beam line and the process lines.
    fn init_numbers(&mut self, run: &RunInfo, event: Option<&Event>, processes: &[Process]) {
        let beams = [0, 1].map(|i| beam_of(run, event, i));
        for b in &beams {
            self.int(b.pdg_id.into());
        }
        for b in &beams {
            self.f64(b.energy);
        }
        for b in &beams {
            self.int(b.pdf_group.into());
        }
        for b in &beams {
            self.int(b.pdf_set.into());
        }
        self.int(run.weighting_strategy.unwrap_or(3).into());
        self.int(processes.len() as i64);
        self.buf.push(b'\n');
        for p in processes {
            self.f64(p.cross_section);
            self.f64(p.error);
            self.f64(p.max_weight);
            self.int(p.id.into());
            self.buf.push(b'\n');
        }
    }

    // -----------------------------------------------------------------------
    // Events

    fn event_line(&mut self, event: &Event, run: &RunInfo, nup: usize) {
        let idprup = event
            .process_id
            .or_else(|| run.processes.first().map(|p| p.id))
            .unwrap_or(1);
        self.int(nup as i64);
        self.int(idprup.into());
        self.f64(event.weight());
        self.f64(event.scale.unwrap_or(-1.0));
        self.f64(event.alpha_qed.unwrap_or(-1.0));
        self.f64(event.alpha_qcd.unwrap_or(-1.0));
        self.buf.push(b'\n');
    }

    fn particle_line(&mut self, p: &Particle, istup: i32, mothers: [i32; 2], unit: f64) {
        self.int(p.pdg_id.into());
        self.int(istup.into());
        self.int(mothers[0].into());
        self.int(mothers[1].into());
        self.int(p.flow(1).unwrap_or(0).into());
        self.int(p.flow(2).unwrap_or(0).into());
        let m = &p.momentum;
        for v in [m.px, m.py, m.pz, m.e, p.mass] {
            self.f64(v * unit);
        }
        if p.lifetime.is_nan() {
            // as floats, so that reading back and writing again gives the same text
            self.buf.extend_from_slice(b" 0.0");
        } else {
            self.f64(p.lifetime);
        }
        if p.spin.is_nan() {
            self.buf.extend_from_slice(b" 9.0");
        } else {
            self.f64(p.spin);
        }
        self.buf.push(b'\n');
    }

    /// PDF info as Pythia 8 writes it after the particles, `#pdf id1 id2 x1 x2 Q xf1 xf2`,
    /// which the reader (and Pythia's) takes back; the set ids go to the init's PDFSUP.
    fn pdf_line(&mut self, pdf: &PdfInfo) {
        self.buf.extend_from_slice(b"#pdf");
        self.int(pdf.parton_id[0].into());
        self.int(pdf.parton_id[1].into());
        for v in [pdf.x[0], pdf.x[1], pdf.scale, pdf.xf[0], pdf.xf[1]] {
            self.f64(v);
        }
        self.buf.push(b'\n');
    }

    fn lhe_event(&mut self, event: &Event, extra: &LheEventExtra, run: &RunInfo) {
        self.buf.extend_from_slice(b"<event");
        push_attributes(&mut self.buf, &extra.tag_attributes);
        self.buf.extend_from_slice(b">\n");
        for line in &extra.leading {
            self.buf.extend_from_slice(line.as_bytes());
            self.buf.push(b'\n');
        }
        let skip = event.particles.len().min(extra.synthesized_beams);
        let written = &event.particles[skip..];
        self.event_line(event, run, written.len());
        let unit = unit_factor(event);
        let raw = !extra.mothers.is_empty() && extra.mothers.len() == written.len();
        for (k, p) in written.iter().enumerate() {
            let mothers = match extra.mothers.get(k) {
                Some(&m) if raw => m,
                _ => graph_mothers(event, p, skip, extra.single_mother_zero),
            };
            self.particle_line(p, status_to_istup(p.status), mothers, unit);
        }
        // The reader keeps a `#pdf` line verbatim: write one only for PDF info that has none.
        if let Some(pdf) = &event.pdf {
            if !extra
                .trailer
                .iter()
                .any(|l| pdf_fields(l.trim_start().as_bytes()).is_some())
            {
                self.pdf_line(pdf);
            }
        }

        // Weights the layout does not place go to the <rwgt> block.
        let layout = &extra.weight_layout;
        self.covered.clear();
        self.covered.resize(event.weights.len(), false);
        for &i in layout.rwgt.iter().chain(&layout.weights_tag) {
            if let Some(c) = self.covered.get_mut(i as usize) {
                *c = true;
            }
        }
        let mut uncovered = std::mem::take(&mut self.order);
        uncovered.clear();
        uncovered.extend(
            (1..event.weights.len())
                .filter(|&i| !self.covered[i] && !event.weights[i].is_nan())
                .map(|i| i as u32),
        );
        let has_rwgt = layout.has_rwgt || !uncovered.is_empty();
        let n = extra.trailer.len();
        let rwgt_at = if layout.has_rwgt {
            (layout.rwgt_at as usize).min(n)
        } else {
            n
        };
        let weights_at = (layout.weights_at as usize).min(n);
        for i in 0..=n {
            let weights_here = layout.has_weights_tag && i == weights_at;
            if weights_here && layout.weights_before_rwgt {
                self.weights_block(event, &layout.weights_tag);
            }
            if has_rwgt && i == rwgt_at {
                self.rwgt_block(event, run, layout.rwgt.iter().chain(&uncovered).copied());
            }
            if weights_here && !layout.weights_before_rwgt {
                self.weights_block(event, &layout.weights_tag);
            }
            if let Some(line) = extra.trailer.get(i) {
                self.buf.extend_from_slice(line.as_bytes());
                self.buf.push(b'\n');
            }
        }
        self.order = uncovered;
        self.buf.extend_from_slice(b"</event>\n");
    }

    fn rwgt_block(&mut self, event: &Event, run: &RunInfo, slots: impl Iterator<Item = u32>) {
        self.buf.extend_from_slice(b"<rwgt>\n");
        for slot in slots {
            let i = slot as usize;
            let Some(&w) = event.weights.get(i) else {
                continue;
            };
            if !self.keeps(i) {
                continue;
            }
            self.buf.extend_from_slice(b"<wgt id=\"");
            match run.weight_names.get(i) {
                Some(name) => push_escaped(&mut self.buf, name),
                None => push_int(&mut self.buf, i),
            }
            self.buf.extend_from_slice(b"\">");
            self.f64(w);
            self.buf.extend_from_slice(b" </wgt>\n");
        }
        self.buf.extend_from_slice(b"</rwgt>\n");
    }

    fn weights_block(&mut self, event: &Event, slots: &[u32]) {
        self.buf.extend_from_slice(b"<weights>");
        for &slot in slots {
            let i = slot as usize;
            if let (Some(&w), true) = (event.weights.get(i), self.keeps(i)) {
                self.f64(w);
            }
        }
        self.buf.extend_from_slice(b" </weights>\n");
    }

    /// An event that did not come from LHE: incoming partons, resonances, final state.
    fn other_event(&mut self, event: &Event, run: &RunInfo) {
        let np = event.particles.len();
        self.index.clear();
        self.index.resize(np, 0);
        self.order.clear();
        for (i, p) in event.particles.iter().enumerate() {
            if p.status == 21 {
                self.order.push(i as u32);
            }
        }
        if self.order.is_empty() {
            if let Some(v) = event
                .signal_vertex
                .and_then(|v| event.vertices.get(v.index()))
            {
                self.order
                    .extend(v.incoming.iter().filter(|q| q.index() < np).map(|q| q.0));
            }
        }
        let n_in = self.order.len();
        for &i in &self.order {
            self.index[i as usize] = 1; // mark; numbered below
        }
        for (i, p) in event.particles.iter().enumerate() {
            if (p.status == 22 || p.status == 1) && self.index[i] == 0 {
                self.order.push(i as u32);
            }
        }
        for (k, &i) in self.order.iter().enumerate() {
            self.index[i as usize] = k as u32 + 1;
        }

        self.buf.extend_from_slice(b"<event>\n");
        self.event_line(event, run, self.order.len());
        let unit = unit_factor(event);
        self.vertex_state.clear();
        self.vertex_state.resize(event.vertices.len(), 0);
        self.vertex_range.clear();
        self.vertex_range.resize(event.vertices.len(), NO_RANGE);
        let order = std::mem::take(&mut self.order);
        for (k, &i) in order.iter().enumerate() {
            let p = &event.particles[i as usize];
            let (istup, mothers) = if k < n_in {
                (-1, [0, 0])
            } else {
                let range = p
                    .production_vertex
                    .map_or(NO_RANGE, |v| self.ancestor_range(event, v.0));
                let mothers = if range != NO_RANGE {
                    [range.0 as i32, range.1 as i32]
                } else if n_in > 0 {
                    [1, n_in as i32]
                } else {
                    [0, 0]
                };
                (if p.status == 22 { 2 } else { 1 }, mothers)
            };
            self.particle_line(p, istup, mothers, unit);
        }
        self.order = order;
        if let Some(pdf) = &event.pdf {
            self.pdf_line(pdf);
        }
        let n = event.weights.len();
        if n > 1 && self.keeps(1) {
            let slots = (1..n as u32).filter(|&i| !event.weights[i as usize].is_nan());
            self.rwgt_block(event, run, slots);
        }
        self.buf.extend_from_slice(b"</event>\n");
    }

    /// The (first, last) LHE index of the nearest written ancestors of vertex `v`
    /// (depth-first, memoised per vertex; cycles are cut).
    fn ancestor_range(&mut self, event: &Event, v: u32) -> (u32, u32) {
        let nv = event.vertices.len();
        if v as usize >= nv {
            return NO_RANGE;
        }
        if self.vertex_state[v as usize] == 2 {
            return self.vertex_range[v as usize];
        }
        let merge = |a: (u32, u32), b: (u32, u32)| (a.0.min(b.0), a.1.max(b.1));
        self.stack.clear();
        self.stack.push((v, 0));
        self.vertex_state[v as usize] = 1;
        while let Some(&(u, k)) = self.stack.last() {
            let incoming = &event.vertices[u as usize].incoming;
            if let Some(q) = incoming.get(k as usize) {
                if let Some(top) = self.stack.last_mut() {
                    top.1 += 1;
                }
                let idx = self.index.get(q.index()).copied().unwrap_or(0);
                if idx > 0 {
                    let r = &mut self.vertex_range[u as usize];
                    *r = merge(*r, (idx, idx));
                    continue;
                }
                let Some(w) = event
                    .particles
                    .get(q.index())
                    .and_then(|p| p.production_vertex)
                else {
                    continue;
                };
                let w = w.0;
                match self.vertex_state.get(w as usize) {
                    Some(0) => {
                        self.vertex_state[w as usize] = 1;
                        self.stack.push((w, 0));
                    }
                    Some(2) => {
                        let r = merge(self.vertex_range[u as usize], self.vertex_range[w as usize]);
                        self.vertex_range[u as usize] = r;
                    }
                    _ => {} // in progress (a cycle) or out of range
                }
            } else {
                self.vertex_state[u as usize] = 2;
                self.stack.pop();
                if let Some(&(parent, _)) = self.stack.last() {
                    let r = merge(
                        self.vertex_range[parent as usize],
                        self.vertex_range[u as usize],
                    );
                    self.vertex_range[parent as usize] = r;
                }
            }
        }
        self.vertex_range[v as usize]
    }
}

/// The model's status back to ISTUP (the inverse of the reader's mapping).
pub(crate) fn status_to_istup(status: i32) -> i32 {
    match status {
        21 => -1,
        22 => 2,
        4 => -9,
        other => other,
    }
}

/// Mothers of an LHE-origin particle from its production vertex (indices after `skip` beams).
fn graph_mothers(event: &Event, p: &Particle, skip: usize, single_zero: bool) -> [i32; 2] {
    let Some(v) = p
        .production_vertex
        .and_then(|v| event.vertices.get(v.index()))
    else {
        return [0, 0];
    };
    if v.incoming.is_empty() || v.incoming.iter().any(|q| q.index() < skip) {
        return [0, 0];
    }
    let index = |q: &crate::event::ParticleId| (q.index() - skip + 1) as i32;
    let first = v.incoming.iter().map(index).min().unwrap_or(0);
    let last = v.incoming.iter().map(index).max().unwrap_or(0);
    if first == last {
        [first, if single_zero { 0 } else { first }]
    } else {
        [first, last]
    }
}

/// Beam `i` from the run, else from the event's beam particle, else unknown (0).
fn beam_of(run: &RunInfo, event: Option<&Event>, i: usize) -> Beam {
    if let Some(b) = run.beams.get(i) {
        return b.clone();
    }
    let particle = event.and_then(|e| e.beams[i].and_then(|b| e.particles.get(b.index())));
    let mut beam = Beam::default();
    if let Some((p, e)) = particle.zip(event) {
        beam.pdg_id = p.pdg_id;
        beam.energy = p.momentum.e * unit_factor(e);
    }
    if let Some(pdf) = event.and_then(|e| e.pdf.as_ref()) {
        if let Some(ids) = pdf.pdf_id {
            beam.pdf_set = ids[i];
        }
    }
    beam
}

/// The beams and processes of the init synthesised for `run` (one without an
/// LHE header) with `event` the first event written, as [`Writer`] writes
/// them: a run given these writes the same init with any first event. A
/// chunk's first event is not the single run's (HepMC3's cross section is
/// the events' own, `GenCrossSection`): the conversion fills them in from the
/// first event selected, so that every chunk writes the single run's init.
/// `None` for a run read from LHE, whose init is its own.
pub fn synthesised_init(run: &RunInfo, event: &Event) -> Option<(Vec<Beam>, Vec<Process>)> {
    if run.lhe.is_some() {
        return None;
    }
    let beams = (0..2).map(|i| beam_of(run, Some(event), i)).collect();
    let processes = if run.processes.is_empty() {
        vec![default_process(run, Some(event))]
    } else {
        run.processes.clone()
    };
    Some((beams, processes))
}

/// The process of a synthesised init: the event's cross section and process id.
fn default_process(run: &RunInfo, event: Option<&Event>) -> Process {
    let cs = event.and_then(|e| e.cross_section.as_ref());
    Process {
        cross_section: cs.and_then(|c| c.value.first().copied()).unwrap_or(0.0),
        error: cs.and_then(|c| c.error.first().copied()).unwrap_or(0.0),
        max_weight: event.map_or(1.0, |e| e.weight().abs()),
        id: event
            .and_then(|e| e.process_id)
            .or_else(|| run.processes.first().map(|p| p.id))
            .unwrap_or(1),
    }
}

fn unit_factor(event: &Event) -> f64 {
    match event.momentum_unit {
        MomentumUnit::GeV => 1.0,
        MomentumUnit::MeV => 1e-3,
    }
}

/// ` attrs` when there are any.
fn push_attributes(out: &mut Vec<u8>, attrs: &str) {
    if !attrs.is_empty() {
        out.push(b' ');
        out.extend_from_slice(attrs.as_bytes());
    }
}

/// Element text with `&` and `<` escaped.
fn push_text(out: &mut Vec<u8>, text: &str) {
    for b in text.bytes() {
        match b {
            b'&' => out.extend_from_slice(b"&amp;"),
            b'<' => out.extend_from_slice(b"&lt;"),
            _ => out.push(b),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::event::Vertex;
    use crate::io::lhe::reader::status_from_istup;
    use crate::kinematics::FourVector;

    #[test]
    fn status_round_trip() {
        for istup in [-9, -2, -1, 1, 2, 3] {
            assert_eq!(status_to_istup(status_from_istup(istup)), istup);
        }
    }

    /// A showered-looking event: beams -> partons -> hard vertex -> Z (22) and a quark (23);
    /// Z -> Z copy (2) -> leptons; quark -> quark + gluon (final).
    fn showered() -> Event {
        let mut e = Event::new();
        let p =
            |id, st, pz: f64, e: f64| Particle::new(id, st, FourVector::new(0.0, 0.0, pz, e), 0.0);
        let b1 = e.add_particle(p(2212, 4, 6500.0, 6500.0));
        let b2 = e.add_particle(p(2212, 4, -6500.0, 6500.0));
        let q1 = e.add_particle(p(2, 21, 50.0, 50.0));
        let q2 = e.add_particle(p(-2, 21, -40.0, 40.0));
        let z = e.add_particle(p(23, 22, 10.0, 91.2));
        let q3 = e.add_particle(p(1, 23, 0.0, 0.0));
        let zs = e.add_particle(p(23, 2, 10.0, 91.2));
        let l1 = e.add_particle(p(11, 1, 30.0, 45.0));
        let l2 = e.add_particle(p(-11, 1, -20.0, 46.0));
        let q4 = e.add_particle(p(1, 1, 0.5, 0.5));
        let g = e.add_particle(p(21, 1, 0.5, 0.5));
        let vertex = |e: &mut Event, inc: &[crate::ParticleId], out: &[crate::ParticleId]| {
            let v = e.add_vertex(Vertex::default());
            for &i in inc {
                e.add_incoming(v, i);
            }
            for &o in out {
                e.add_outgoing(v, o);
            }
            v
        };
        vertex(&mut e, &[b1], &[q1]);
        vertex(&mut e, &[b2], &[q2]);
        let hard = vertex(&mut e, &[q1, q2], &[z, q3]);
        vertex(&mut e, &[z], &[zs]);
        vertex(&mut e, &[zs], &[l1, l2]);
        vertex(&mut e, &[q3], &[q4, g]);
        e.signal_vertex = Some(hard);
        e.beams = [Some(b1), Some(b2)];
        e.weights = vec![2.5, 3.0];
        e
    }

    #[test]
    fn showered_event_keeps_partons_resonances_and_final_state() {
        let e = showered();
        e.check_links().unwrap();
        let run = RunInfo {
            weight_names: vec!["nominal".into(), "muR=2".into()],
            ..Default::default()
        };
        let mut w = Writer::new(Vec::new(), WriteOptions::default());
        w.write_event(&e, &run).unwrap();
        let text = String::from_utf8(w.finish(&run).unwrap()).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        let at = lines.iter().position(|l| *l == "<event>").unwrap();
        assert_eq!(lines[at + 1], " 7 1 2.5 -1.0 -1.0 -1.0");
        let fields = |l: &str| l.split_whitespace().take(4).collect::<Vec<_>>().join(" ");
        assert_eq!(fields(lines[at + 2]), "2 -1 0 0");
        assert_eq!(fields(lines[at + 3]), "-2 -1 0 0");
        assert_eq!(fields(lines[at + 4]), "23 2 1 2");
        assert_eq!(fields(lines[at + 5]), "11 1 3 3"); // through the Z copy, not written
        assert_eq!(fields(lines[at + 6]), "-11 1 3 3");
        assert_eq!(fields(lines[at + 7]), "1 1 1 2"); // through the status-23 quark
        assert_eq!(fields(lines[at + 8]), "21 1 1 2");
        assert_eq!(lines[at + 9], "<rwgt>");
        assert_eq!(lines[at + 10], "<wgt id=\"muR=2\"> 3.0 </wgt>");
        assert!(text.contains("<weight id=\"muR=2\"></weight>"), "{text}");
        assert!(
            text.contains(" 2212 2212 6500.0 6500.0 0 0 0 0 3 1\n"),
            "{text}"
        );
    }
}
