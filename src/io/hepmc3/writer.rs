//! HepMC3 Asciiv3 writer (the rules it follows are in the [module docs](super)).

use super::{escape_into, END, START, VERSION_LINE};
use crate::error::{Error, Result};
use crate::event::{
    AttributeTarget, Event, LengthUnit, MomentumUnit, ParticleId, RunInfo, VertexId,
};
use crate::io::float::{push_f64, push_int};
use crate::io::text::show;
use crate::io::{out_err, EventBuffer, WriteOptions, DELPHES_MAX_LINE};
use crate::kinematics::FourVector;
use std::cmp::Reverse;
use std::collections::BinaryHeap;
use std::io::Write;

/// Name of the output in I/O errors (the writer does not know the file name).
const OUTPUT: &str = "HepMC3 output";
const UNSET: u32 = u32::MAX;

/// Streaming writer of HepMC3 Asciiv3 text.
///
/// ```
/// use quirk_merge::io::{hepmc3, WriteOptions};
/// use quirk_merge::{Event, FourVector, Particle, RunInfo, Vertex};
/// let mut event = Event::new();
/// let a = event.add_particle(Particle::new(2212, 4, FourVector::new(0.0, 0.0, 6500.0, 6500.0), 0.938));
/// let b = event.add_particle(Particle::new(2212, 4, FourVector::new(0.0, 0.0, -6500.0, 6500.0), 0.938));
/// let h = event.add_particle(Particle::new(25, 1, FourVector::new(0.0, 0.0, 0.0, 125.0), 125.0));
/// let v = event.add_vertex(Vertex::default());
/// event.add_incoming(v, a);
/// event.add_incoming(v, b);
/// event.add_outgoing(v, h);
/// let mut writer = hepmc3::Writer::new(Vec::new(), WriteOptions::default());
/// writer.write_event(&event, &RunInfo::default())?;
/// let text = String::from_utf8(writer.finish(&RunInfo::default())?).unwrap();
/// assert!(text.contains("\nE 0 1 3\nU GEV MM\nP 1 0 2212 0.0 0.0 6500.0 6500.0 0.938 4\n"));
/// assert!(text.contains("\nV -1 0 [1,2]\nP 3 -1 25 0.0 0.0 0.0 125.0 125.0 1\n"));
/// # Ok::<(), quirk_merge::Error>(())
/// ```
pub struct Writer<W: Write> {
    inner: W,
    options: WriteOptions,
    buf: EventBuffer,
    order: Order,
    header_written: bool,
    events: u64,
    /// How many weight names the output has declared (the header's `W`
    /// line, and any `W` line between events since); `None` before the
    /// first event of a writer whose header is written elsewhere.
    names_in_force: Option<usize>,
}

/// The order in which [`Writer`] writes an event: the particle written as
/// `P k` is `particles[k - 1]`, the vertex written as `V -k` is `vertices[k - 1]`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct WriteOrder {
    /// Arena ids of the particles in output order.
    pub particles: Vec<ParticleId>,
    /// Arena ids of the vertices in output order.
    pub vertices: Vec<VertexId>,
}

/// The order [`Writer`] writes `event` in, or why it cannot write it
/// (inconsistent links, a vertex without incoming particles, a cycle).
///
/// Reading the written event back gives particle `k` of the new arena for
/// `order.particles[k]` of `event`, and the same for vertices.
pub fn write_order(event: &Event) -> Result<WriteOrder> {
    let mut order = Order::default();
    order.compute(event).map_err(|message| Error::Event {
        context: format!("HepMC3 output, event number {}", event.number),
        message,
    })?;
    Ok(WriteOrder {
        particles: order.particles.iter().map(|&p| ParticleId(p)).collect(),
        vertices: order.vertices.iter().map(|&v| VertexId(v)).collect(),
    })
}

/// The topological order of one event, with reusable buffers.
#[derive(Default)]
struct Order {
    /// Arena index of the particles in output order.
    particles: Vec<u32>,
    /// Arena index of the vertices in output order.
    vertices: Vec<u32>,
    /// Output number (0-based) of each arena particle.
    new_particle: Vec<u32>,
    /// Output number (0-based) of each arena vertex.
    new_vertex: Vec<u32>,
    /// Incoming particles of each vertex not written yet.
    pending: Vec<u32>,
    ready: BinaryHeap<Reverse<u32>>,
    /// A cycle was broken and the event did not declare cycles: the writer
    /// declares them (`A 0 cycles 1`), as HepMC3 needs to read the event back.
    declare_cycles: bool,
}

impl Order {
    fn compute(&mut self, event: &Event) -> Result<(), String> {
        let np = event.particles.len();
        let nv = event.vertices.len();
        self.check_consistency(event)?;
        if np > i32::MAX as usize || nv > i32::MAX as usize {
            return Err("too many particles or vertices for HepMC3 (at most 2^31 - 1)".into());
        }
        self.particles.clear();
        self.vertices.clear();
        self.new_particle.clear();
        self.new_particle.resize(np, UNSET);
        self.new_vertex.clear();
        self.new_vertex.resize(nv, UNSET);
        self.pending.clear();
        self.ready.clear();
        self.declare_cycles = false;
        // A vertex with no incoming particles (Sherpa, single-vertex HepMC2
        // files) cannot be written: HepMC3's reader refuses `V id status []`.
        // It is dissolved: its outgoing particles are written without a
        // production vertex (parent 0), and its status, position and weights
        // are lost.
        let mut dissolved = 0usize;
        for v in event.vertices.iter() {
            if v.incoming.is_empty() {
                dissolved += 1;
            }
            self.pending.push(v.incoming.len() as u32);
        }
        let beams = event.beams.iter().flatten().map(|b| b.index());
        let parentless = (0..np).filter(|&i| event.particles[i].production_vertex.is_none());
        let orphaned = event
            .vertices
            .iter()
            .filter(|v| v.incoming.is_empty())
            .flat_map(|v| v.outgoing.iter().map(|p| p.index()));
        let beams: Vec<usize> = beams
            .filter(|&b| b < np && event.particles[b].production_vertex.is_none())
            .collect();
        let orphaned: Vec<usize> = orphaned.filter(|&p| p < np).collect();
        for p in beams.into_iter().chain(parentless).chain(orphaned) {
            self.emit(event, p);
        }
        let nv = nv - dissolved;
        let mut cycles_allowed = None;
        loop {
            while let Some(Reverse(v)) = self.ready.pop() {
                if self.new_vertex[v as usize] != UNSET {
                    continue; // written earlier to break a cycle
                }
                self.new_vertex[v as usize] = self.vertices.len() as u32;
                self.vertices.push(v);
                for p in &event.vertices[v as usize].outgoing {
                    self.emit(event, p.index());
                }
            }
            if self.vertices.len() == nv {
                return Ok(());
            }
            let stuck = self.break_cycle(event);
            // HepMC2 cannot declare cycles (Sherpa's HepMC2 files have them):
            // an undeclared cycle is declared in the output.
            if !*cycles_allowed.get_or_insert_with(|| declares_cycles(event)) {
                self.declare_cycles = true;
            }
            self.ready.push(Reverse(stuck as u32));
        }
    }

    /// The vertex to write next when none is ready (a cycle): the first one
    /// some of whose incoming particles are written, else the first not written.
    /// Like HepMC3, its `V` line then lists particles that come later.
    fn break_cycle(&self, event: &Event) -> usize {
        // dissolved vertices (no incoming particles) are never written
        let unwritten = || {
            (0..event.vertices.len())
                .filter(|&v| self.new_vertex[v] == UNSET && !event.vertices[v].incoming.is_empty())
        };
        unwritten()
            .find(|&v| (self.pending[v] as usize) < event.vertices[v].incoming.len())
            .or_else(|| unwritten().next())
            .unwrap_or(0)
    }

    /// Every link must be stated on both sides, once: otherwise the traversal would be wrong.
    fn check_consistency(&mut self, event: &Event) -> Result<(), String> {
        event.check_links()?;
        // Reuse `new_particle` as flags: bit 0 listed as incoming, bit 1 listed as outgoing.
        let flags = &mut self.new_particle;
        flags.clear();
        flags.resize(event.particles.len(), 0);
        for (i, v) in event.vertices.iter().enumerate() {
            for (list, bit) in [(v.incoming.as_slice(), 1), (v.outgoing.as_slice(), 2)] {
                for p in list {
                    if flags[p.index()] & bit != 0 {
                        return Err(format!(
                            "particle {} is listed twice (vertex {})",
                            p.0 + 1,
                            -(i as i64) - 1
                        ));
                    }
                    flags[p.index()] |= bit;
                }
            }
        }
        for (i, p) in event.particles.iter().enumerate() {
            let expected =
                u32::from(p.end_vertex.is_some()) | (u32::from(p.production_vertex.is_some()) << 1);
            if flags[i] != expected {
                return Err(format!(
                    "particle {} names a production or end vertex that does not list it",
                    i + 1
                ));
            }
        }
        Ok(())
    }

    fn emit(&mut self, event: &Event, p: usize) {
        if self.new_particle[p] != UNSET {
            return;
        }
        self.new_particle[p] = self.particles.len() as u32;
        self.particles.push(p as u32);
        if let Some(v) = event.particles[p].end_vertex {
            let pending = &mut self.pending[v.index()];
            *pending -= 1;
            if *pending == 0 && self.new_vertex[v.index()] == UNSET {
                self.ready.push(Reverse(v.0));
            }
        }
    }

    fn particle_id(&self, p: ParticleId) -> u32 {
        self.new_particle[p.index()] + 1
    }

    /// The output id of a vertex; 0 for a vertex that is not written
    /// (dissolved: it had no incoming particles).
    fn vertex_id(&self, v: VertexId) -> i64 {
        match self.new_vertex.get(v.index()) {
            Some(&k) if k != UNSET => -(k as i64) - 1,
            _ => 0,
        }
    }
}

impl<W: Write> Writer<W> {
    /// A writer on `inner`; nothing is written before the first event (or `finish`).
    pub fn new(inner: W, options: WriteOptions) -> Self {
        Writer {
            inner,
            options,
            buf: EventBuffer::with_capacity(1 << 16),
            order: Order::default(),
            header_written: false,
            events: 0,
            names_in_force: None,
        }
    }

    /// The underlying output.
    pub fn get_ref(&self) -> &W {
        &self.inner
    }

    /// The underlying output, mutably (the parallel pipeline appends events
    /// formatted elsewhere).
    pub fn get_mut(&mut self) -> &mut W {
        &mut self.inner
    }

    /// Write the header and run information now if they have not been written.
    pub fn write_header(&mut self, run: &RunInfo) -> Result<()> {
        if !self.header_written {
            self.buf.clear();
            self.header(run)?;
            self.inner.write_all(&self.buf).map_err(out_err(OUTPUT))?;
            self.header_written = true;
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

    /// The next event follows, in the output, events written with `run`
    /// (`None`: it is the output's first event, whose run the header
    /// declares). For a writer that formats a stretch of events written
    /// after other writers' ones: the `W` line of names that grew is then
    /// where one writer puts it.
    pub fn continue_after(&mut self, run: Option<&RunInfo>) {
        self.names_in_force = run.map(|r| self.declared(r));
    }

    /// Write to the output the `W` line of the names of `run` beyond those
    /// in force (see [`Self::continue_after`]); nothing when there are none.
    /// `context` names the event they come before, for the error of a line
    /// too long.
    pub fn declare_weight_names(&mut self, run: &RunInfo, context: String) -> Result<()> {
        let declared = self.declared(run);
        if self.names_in_force.is_none_or(|n| declared <= n) {
            return Ok(());
        }
        let mut line = Vec::new();
        names_line(
            &mut line,
            self.options,
            &run.weight_names[..declared],
            context,
        )?;
        self.inner.write_all(&line).map_err(out_err(OUTPUT))?;
        self.names_in_force = Some(declared);
        Ok(())
    }

    /// The weight names of `run` the output declares.
    fn declared(&self, run: &RunInfo) -> usize {
        kept_weights(self.options, run.weight_names.len())
    }

    /// Write one event; the header and the run information of `run` come
    /// first, once. When `run` has more weight names than the output has
    /// declared (names first met in the middle of an input: LHE weight ids,
    /// HepMC2 `N` lines, HepMC3 `W` lines between events), a `W` line
    /// declares them all before the event, as HepMC3 writes run information
    /// that changed, and as its reader (and ours) takes it.
    pub fn write_event(&mut self, event: &Event, run: &RunInfo) -> Result<()> {
        self.buf.start_event();
        let declared = self.declared(run);
        let (index, number) = (self.events + 1, event.number);
        let context =
            move || crate::io::output_event_context(crate::io::Format::HepMC3, index, number);
        if !self.header_written {
            self.header(run)?;
        } else if self.names_in_force.is_some_and(|n| declared > n) {
            names_line(
                &mut self.buf,
                self.options,
                &run.weight_names[..declared],
                context(),
            )?;
        }
        self.events += 1;
        self.order.compute(event).map_err(|message| Error::Event {
            context: context(),
            message,
        })?;
        let mut out = Lines {
            buf: &mut self.buf,
            options: self.options,
        };
        out.event(event, &self.order)
            .map_err(|message| Error::Event {
                context: context(),
                message,
            })?;
        self.buf
            .end_event(&mut self.inner)
            .map_err(out_err(OUTPUT))?;
        self.header_written = true;
        self.names_in_force = Some(declared);
        Ok(())
    }

    /// Write the footer (and the header when no event was written), flush,
    /// and give back the output.
    pub fn finish(mut self, run: &RunInfo) -> Result<W> {
        self.buf.clear();
        if !self.header_written {
            self.header(run)?;
        }
        self.buf.extend_from_slice(END.as_bytes());
        self.buf.push(b'\n');
        self.inner.write_all(&self.buf).map_err(out_err(OUTPUT))?;
        self.inner.flush().map_err(out_err(OUTPUT))?;
        Ok(self.inner)
    }

    /// Put the header and run information into the buffer.
    fn header(&mut self, run: &RunInfo) -> Result<()> {
        let mut out = Lines {
            buf: &mut self.buf,
            options: self.options,
        };
        out.run(run).map_err(|message| Error::Event {
            context: "HepMC3 output, run information".into(),
            message,
        })
    }
}

/// How many of `n` weights (or names, or cross sections) `--max-weights` keeps.
fn kept_weights(options: WriteOptions, n: usize) -> usize {
    options.max_weights.map_or(n, |m| m.min(n))
}

/// A `W` line of weight names between events, into `buf` (`context`: the
/// event it comes before).
fn names_line(
    buf: &mut Vec<u8>,
    options: WriteOptions,
    names: &[String],
    context: String,
) -> Result<()> {
    Lines { buf, options }
        .weight_names(names)
        .map_err(|message| Error::Event { context, message })
}

/// Builds lines into the event buffer, checking Delphes' line limit.
struct Lines<'a> {
    buf: &'a mut Vec<u8>,
    options: WriteOptions,
}

impl Lines<'_> {
    fn end_line(&mut self, start: usize) -> Result<(), String> {
        let len = self.buf.len() - start;
        if len >= DELPHES_MAX_LINE && !self.options.no_line_limit {
            let head = show(&self.buf[start..]);
            let hint = crate::io::long_line_hint(self.buf[start]);
            return Err(format!(
                "the line '{head}' would be {len} bytes, but Delphes reads lines of fewer than {DELPHES_MAX_LINE}: {hint}"
            ));
        }
        self.buf.push(b'\n');
        Ok(())
    }

    fn f64(&mut self, v: f64) {
        self.buf.push(b' ');
        push_f64(self.buf, v, self.options.float_style);
    }

    fn int<I: itoa::Integer + Copy>(&mut self, v: I)
    where
        u8: TryFrom<I>,
    {
        self.buf.push(b' ');
        push_int(self.buf, v);
    }

    fn text(&mut self, s: &str) {
        self.buf.push(b' ');
        escape_into(self.buf, s);
    }

    fn position(&mut self, p: &FourVector) {
        self.buf.extend_from_slice(b" @");
        for c in [p.px, p.py, p.pz, p.e] {
            self.f64(c);
        }
    }

    fn max_weights(&self, n: usize) -> usize {
        kept_weights(self.options, n)
    }

    fn run(&mut self, run: &RunInfo) -> Result<(), String> {
        self.buf.extend_from_slice(VERSION_LINE.as_bytes());
        self.buf.push(b'\n');
        self.buf.extend_from_slice(START.as_bytes());
        self.buf.push(b'\n');
        self.weight_names(&run.weight_names[..self.max_weights(run.weight_names.len())])?;
        for tool in &run.tools {
            let start = self.buf.len();
            self.buf.push(b'T');
            self.text(&tool.name);
            self.buf.extend_from_slice(b"\\|");
            escape_into(self.buf, &tool.version);
            self.buf.extend_from_slice(b"\\|");
            escape_into(self.buf, &tool.description);
            self.end_line(start)?;
        }
        for (name, value) in &run.attributes {
            check_name(name)?;
            let start = self.buf.len();
            self.buf.push(b'A');
            self.buf.push(b' ');
            self.buf.extend_from_slice(name.as_bytes());
            self.text(value);
            self.end_line(start)?;
        }
        Ok(())
    }

    /// The run's `W` line of weight names (none when there are none). Two
    /// names written alike (equal, or equal once whitespace is `_`: `a b` and
    /// `a_b`) are an error: HepMC3's reader refuses the file
    /// (`GenRunInfo::set_weight_names`: "Duplicate weight name"). The line is
    /// written only when the names change (the header, names that grew), so
    /// the check costs nothing per event.
    fn weight_names(&mut self, names: &[String]) -> Result<(), String> {
        if names.is_empty() {
            return Ok(());
        }
        // HepMC3 splits names at whitespace: keep each name one word.
        let words: Vec<String> = names
            .iter()
            .map(|name| crate::io::hepmc3_weight_name(name))
            .collect();
        if let Some((a, b)) = crate::io::duplicate_weight_name(&words) {
            let written = if names[a] == names[b] {
                String::new()
            } else {
                format!(
                    " ('{}' and '{}' once whitespace is written '_', as HepMC3 needs)",
                    names[a], names[b]
                )
            };
            return Err(format!(
                "weights {} and {} of {} are both named '{}'{written}: HepMC3 refuses two weights of one name (GenRunInfo::set_weight_names)",
                a + 1,
                b + 1,
                names.len(),
                words[b]
            ));
        }
        let start = self.buf.len();
        self.buf.push(b'W');
        for (i, word) in words.iter().enumerate() {
            self.buf
                .extend_from_slice(if i == 0 { b" " } else { b"\\|" });
            escape_into(self.buf, word);
        }
        self.end_line(start)
    }

    /// Start an attribute line `A id name`.
    fn attribute(&mut self, id: i64, name: &str) -> usize {
        let start = self.buf.len();
        self.buf.push(b'A');
        self.int(id);
        self.buf.push(b' ');
        self.buf.extend_from_slice(name.as_bytes());
        start
    }

    fn event(&mut self, event: &Event, order: &Order) -> Result<(), String> {
        // E, U, W
        let start = self.buf.len();
        self.buf.push(b'E');
        self.int(event.number);
        self.int(order.vertices.len());
        self.int(event.particles.len());
        if let Some(p) = &event.position {
            self.position(p);
        }
        self.end_line(start)?;
        self.buf.extend_from_slice(match event.momentum_unit {
            MomentumUnit::GeV => b"U GEV",
            MomentumUnit::MeV => b"U MEV",
        });
        self.buf.extend_from_slice(match event.length_unit {
            LengthUnit::Mm => b" MM\n",
            LengthUnit::Cm => b" CM\n",
        });
        let n_weights = self.max_weights(event.weights.len());
        if n_weights > 0 {
            let start = self.buf.len();
            self.buf.push(b'W');
            for &w in &event.weights[..n_weights] {
                // an absent weight (NaN: an LHE weight missing from this event) is
                // written as 0: HepMC3's reader stops at "nan"
                self.f64(if w.is_nan() { 0.0 } else { w });
            }
            self.end_line(start)?;
        }
        self.event_attributes(event, order)?;
        self.object_attributes(event, order)?;

        // The body: parentless particles, then each vertex followed by what it produces.
        let n_parentless = order.particles.len()
            - order
                .vertices
                .iter()
                .map(|&v| event.vertices[v as usize].outgoing.len())
                .sum::<usize>();
        for &p in &order.particles[..n_parentless] {
            self.particle(event, order, ParticleId(p))?;
        }
        for &v in &order.vertices {
            let vertex = &event.vertices[v as usize];
            let start = self.buf.len();
            self.buf.push(b'V');
            self.int(order.vertex_id(VertexId(v)));
            self.int(vertex.status);
            self.buf.extend_from_slice(b" [");
            for (i, &p) in vertex.incoming.iter().enumerate() {
                if i > 0 {
                    self.buf.push(b',');
                }
                push_int(self.buf, order.particle_id(p));
            }
            self.buf.push(b']');
            let pos = &vertex.position;
            if [pos.px, pos.py, pos.pz, pos.e]
                .iter()
                .any(|c| c.to_bits() != 0)
            {
                self.position(pos);
            }
            self.end_line(start)?;
            for &p in &vertex.outgoing {
                self.particle(event, order, p)?;
            }
        }
        Ok(())
    }

    fn particle(&mut self, event: &Event, order: &Order, id: ParticleId) -> Result<(), String> {
        let p = &event.particles[id.index()];
        let start = self.buf.len();
        self.buf.push(b'P');
        self.int(order.particle_id(id));
        self.int(p.production_vertex.map_or(0, |v| order.vertex_id(v)));
        self.int(p.pdg_id);
        for c in [
            p.momentum.px,
            p.momentum.py,
            p.momentum.pz,
            p.momentum.e,
            p.mass,
        ] {
            self.f64(c);
        }
        self.int(p.status);
        self.end_line(start)
    }

    /// The event's understood fields (in HepMC3's alphabetical order), then its verbatim attributes.
    fn event_attributes(&mut self, event: &Event, order: &Order) -> Result<(), String> {
        if order.declare_cycles {
            let start = self.attribute(0, "cycles");
            self.int(1);
            self.end_line(start)?;
        }
        if let Some(xs) = &event.cross_section {
            let start = self.attribute(0, "GenCrossSection");
            let n = self.max_weights(xs.value.len()).max(1);
            self.f64(xs.value.first().copied().unwrap_or(0.0));
            self.f64(xs.error.first().copied().unwrap_or(0.0));
            self.int(xs.accepted_events);
            self.int(xs.attempted_events);
            for i in 1..n.min(xs.value.len()) {
                self.f64(xs.value[i]);
                self.f64(xs.error.get(i).copied().unwrap_or(0.0));
            }
            self.end_line(start)?;
        }
        // A verbatim `GenHeavyIon` (one with more than the HepMC2 fields) is written here,
        // in HepMC3's place for it, not among the other verbatim attributes: else reading
        // the output and writing it again would move it.
        let heavy_ion_verbatim = event
            .attributes
            .iter()
            .position(|a| a.target == AttributeTarget::Event && a.name == "GenHeavyIon");
        if let Some(i) = heavy_ion_verbatim {
            let start = self.attribute(0, "GenHeavyIon");
            self.text(&event.attributes[i].value);
            self.end_line(start)?;
        } else if let Some(h) = &event.heavy_ion {
            let start = self.attribute(0, "GenHeavyIon");
            self.text(&super::heavy_ion_attribute(h));
            self.end_line(start)?;
        }
        if let Some(pdf) = &event.pdf {
            let start = self.attribute(0, "GenPdfInfo");
            self.int(pdf.parton_id[0]);
            self.int(pdf.parton_id[1]);
            for v in [pdf.x[0], pdf.x[1], pdf.scale, pdf.xf[0], pdf.xf[1]] {
                self.f64(v);
            }
            let ids = pdf.pdf_id.unwrap_or([0, 0]);
            self.int(ids[0]);
            self.int(ids[1]);
            self.end_line(start)?;
        }
        for (name, value) in [
            ("alphaQCD", event.alpha_qcd),
            ("alphaQED", event.alpha_qed),
            ("event_scale", event.scale),
        ] {
            if let Some(v) = value {
                let start = self.attribute(0, name);
                self.f64(v);
                self.end_line(start)?;
            }
        }
        if let Some(mpi) = event.mpi {
            let start = self.attribute(0, "mpi");
            self.int(mpi);
            self.end_line(start)?;
        }
        if !event.random_states.is_empty() {
            let start = self.attribute(0, "random_states");
            for &r in &event.random_states {
                self.int(r);
            }
            self.end_line(start)?;
        }
        if let Some(id) = event.process_id {
            let start = self.attribute(0, "signal_process_id");
            self.int(id);
            self.end_line(start)?;
        }
        if let Some(v) = event.signal_vertex.filter(|&v| order.vertex_id(v) != 0) {
            if v.index() >= event.vertices.len() {
                return Err(format!("the signal vertex {} is not in the event", v.0));
            }
            let start = self.attribute(0, "signal_process_vertex");
            self.int(order.vertex_id(v));
            self.end_line(start)?;
        }
        for (i, a) in event.attributes.iter().enumerate() {
            if Some(i) == heavy_ion_verbatim {
                continue;
            }
            check_name(&a.name)?;
            if let AttributeTarget::Vertex(v) = a.target {
                if v.index() < event.vertices.len() && order.vertex_id(v) == 0 {
                    continue; // the vertex was dissolved
                }
            }
            let id = match a.target {
                AttributeTarget::Event => 0,
                AttributeTarget::Particle(p) if p.index() < event.particles.len() => {
                    order.particle_id(p) as i64
                }
                AttributeTarget::Vertex(v) if v.index() < event.vertices.len() => {
                    order.vertex_id(v)
                }
                _ => {
                    return Err(format!(
                        "attribute '{}' belongs to an object not in the event",
                        a.name
                    ))
                }
            };
            let start = self.attribute(id, &a.name);
            self.text(&a.value);
            self.end_line(start)?;
        }
        Ok(())
    }

    /// Understood particle and vertex attributes, in output order.
    fn object_attributes(&mut self, event: &Event, order: &Order) -> Result<(), String> {
        let mut name = String::new();
        for (k, &i) in order.particles.iter().enumerate() {
            let p = &event.particles[i as usize];
            let id = k as i64 + 1;
            for &(index, value) in &p.flows {
                name.clear();
                name.push_str("flow");
                name.push_str(itoa::Buffer::new().format(index));
                let start = self.attribute(id, &name);
                self.int(value);
                self.end_line(start)?;
            }
            let angles = [("theta", p.theta), ("phi", p.phi)];
            for (name, v) in angles.into_iter().filter(|(_, v)| v.to_bits() != 0) {
                let start = self.attribute(id, name);
                self.f64(v);
                self.end_line(start)?;
            }
            let lhe = [("lhe_spin", p.spin, 9.0), ("lhe_lifetime", p.lifetime, 0.0)];
            for (name, v, _) in lhe
                .into_iter()
                .filter(|&(_, v, default)| !v.is_nan() && v != default)
            {
                let start = self.attribute(id, name);
                self.f64(v);
                self.end_line(start)?;
            }
        }
        for (k, &v) in order.vertices.iter().enumerate() {
            let weights = &event.vertices[v as usize].weights;
            if !weights.is_empty() {
                let start = self.attribute(-(k as i64) - 1, "weights");
                for &w in weights {
                    self.f64(w);
                }
                self.end_line(start)?;
            }
        }
        Ok(())
    }
}

/// The event says that its graph has cycles (HepMC3's event attribute
/// `cycles`, which Sherpa's events carry).
fn declares_cycles(event: &Event) -> bool {
    event.attributes.iter().any(|a| {
        a.target == AttributeTarget::Event
            && a.name == "cycles"
            && a.value.trim().parse::<i64>().is_ok_and(|c| c != 0)
    })
}

/// Attribute names are one word: the reader takes the first token as the name.
fn check_name(name: &str) -> Result<(), String> {
    if name.is_empty() || name.contains(char::is_whitespace) {
        return Err(format!(
            "attribute name '{name}' is empty or contains whitespace, which HepMC3 cannot represent"
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::event::{Attribute, CrossSection, Particle, PdfInfo, Vertex};
    use crate::io::hepmc3::Reader;

    fn two_beams_one_vertex() -> Event {
        let mut ev = Event::new();
        ev.number = 12;
        // Arena order deliberately not topological: the products first, the beams last.
        let h = ev.add_particle(Particle::new(
            25,
            2,
            FourVector::new(0.0, 0.0, 1.0, 126.0),
            125.0,
        ));
        let g = ev.add_particle(Particle::new(
            22,
            1,
            FourVector::new(1.0, 0.0, 0.0, 1.0),
            0.0,
        ));
        let a = ev.add_particle(Particle::new(
            2212,
            4,
            FourVector::new(0.0, 0.0, 10.0, 10.0),
            0.938,
        ));
        let b = ev.add_particle(Particle::new(
            2212,
            4,
            FourVector::new(0.0, 0.0, -10.0, 10.0),
            0.938,
        ));
        let decay = ev.add_vertex(Vertex {
            position: FourVector::new(0.0, 0.0, 0.5, 0.5),
            weights: vec![0.5],
            ..Vertex::default()
        });
        let hard = ev.add_vertex(Vertex::default());
        ev.add_incoming(hard, a);
        ev.add_incoming(hard, b);
        ev.add_outgoing(hard, h);
        ev.add_incoming(decay, h);
        ev.add_outgoing(decay, g);
        ev.beams = [Some(a), Some(b)];
        ev.signal_vertex = Some(hard);
        ev.particles[g.index()].flows.push((1, 501));
        ev.particles[g.index()].spin = 9.0;
        ev.particles[g.index()].lifetime = 0.25;
        ev.weights = vec![1.0, 2.0, 3.0];
        ev.cross_section = Some(CrossSection {
            value: vec![10.0, 11.0, 12.0],
            error: vec![1.0, 1.1, 1.2],
            accepted_events: 5,
            attempted_events: 6,
        });
        ev.pdf = Some(PdfInfo {
            parton_id: [21, 21],
            x: [0.1, 0.2],
            scale: 91.1876,
            xf: [0.5, 0.6],
            pdf_id: None,
        });
        ev.attributes.push(Attribute {
            target: AttributeTarget::Particle(h),
            name: "note".into(),
            value: "a\\b\nc".into(),
        });
        ev
    }

    fn write(ev: &Event, run: &RunInfo, options: WriteOptions) -> Result<String> {
        let mut w = Writer::new(Vec::new(), options);
        w.write_event(ev, run)?;
        Ok(String::from_utf8(w.finish(run)?).unwrap())
    }

    #[test]
    fn writes_topologically_with_renumbering() {
        let ev = two_beams_one_vertex();
        let run = RunInfo {
            weight_names: vec!["nominal".into(), "mu r=2".into(), "x|y\\z".into()],
            ..RunInfo::default()
        };
        let text = write(&ev, &run, WriteOptions::default()).unwrap();
        let expected = "HepMC::Version 3.02.06\nHepMC::Asciiv3-START_EVENT_LISTING\nW nominal\\|mu_r=2\\|x|y\\\\z\n\
            E 12 2 4\nU GEV MM\nW 1.0 2.0 3.0\n\
            A 0 GenCrossSection 10.0 1.0 5 6 11.0 1.1 12.0 1.2\n\
            A 0 GenPdfInfo 21 21 0.1 0.2 91.1876 0.5 0.6 0 0\n\
            A 0 signal_process_vertex -1\nA 3 note a\\\\b\\|c\nA 4 flow1 501\nA 4 lhe_lifetime 0.25\nA -2 weights 0.5\n\
            P 1 0 2212 0.0 0.0 10.0 10.0 0.938 4\nP 2 0 2212 0.0 0.0 -10.0 10.0 0.938 4\n\
            V -1 0 [1,2]\nP 3 -1 25 0.0 0.0 1.0 126.0 125.0 2\n\
            V -2 0 [3] @ 0.0 0.0 0.5 0.5\nP 4 -2 22 1.0 0.0 0.0 1.0 0.0 1\n\
            HepMC::Asciiv3-END_EVENT_LISTING\n";
        assert_eq!(text, expected);
        assert_eq!(super::super::check_delphes_rules(text.as_bytes()), Ok(()));
        let order = write_order(&ev).unwrap();
        assert_eq!(
            order.particles,
            [ParticleId(2), ParticleId(3), ParticleId(0), ParticleId(1)]
        );
        assert_eq!(order.vertices, [VertexId(1), VertexId(0)]);

        // Read back: the same event up to the renumbering.
        let mut r = Reader::new(text.as_bytes(), "t").unwrap();
        let mut back = Event::new();
        assert!(r.read_event(&mut back).unwrap());
        assert_eq!(back.particles[3].flows.as_slice(), [(1, 501)]);
        assert!(
            back.particles[3].spin.is_nan(),
            "spin 9 is LHE's unknown and is not written"
        );
        assert_eq!(back.signal_vertex, Some(VertexId(0)));
        assert_eq!(back.vertices[1].weights, [0.5]);
        assert_eq!(back.attributes[0].value, "a\\b\nc");
        assert_eq!(back.pdf.as_ref().unwrap().pdf_id, Some([0, 0]));
        assert_eq!(r.run_info().weight_names, ["nominal", "mu_r=2", "x|y\\z"]);
        // Written again: the same bytes.
        assert_eq!(
            write(&back, r.run_info(), WriteOptions::default()).unwrap(),
            text
        );
    }

    #[test]
    fn max_weights_and_line_limit() {
        let mut ev = two_beams_one_vertex();
        let options = WriteOptions {
            max_weights: Some(1),
            ..WriteOptions::default()
        };
        let text = write(&ev, &RunInfo::default(), options).unwrap();
        assert!(
            text.contains("\nW 1.0\nA 0 GenCrossSection 10.0 1.0 5 6\n"),
            "{text}"
        );
        ev.weights = vec![0.123456789; 2000];
        let err = write(&ev, &RunInfo::default(), WriteOptions::default())
            .unwrap_err()
            .to_string();
        assert!(
            err.starts_with(
                "HepMC3 output, event 1 (number 12): the line 'W 0.123456789 0.123456789"
            ),
            "{err}"
        );
        assert!(err.contains("would be 24001 bytes"), "{err}");
        assert!(err.contains("--max-weights"), "{err}");
        let unlimited = WriteOptions {
            no_line_limit: true,
            ..WriteOptions::default()
        };
        assert!(write(&ev, &RunInfo::default(), unlimited).is_ok());
    }

    #[test]
    fn unrepresentable_events_are_errors() {
        // A vertex without incoming particles (HepMC3 cannot read `V id status []`)
        // is dissolved: its particles come out without a production vertex.
        let mut ev = two_beams_one_vertex();
        let v = ev.add_vertex(Vertex::default());
        let g = ev.add_particle(Particle::new(
            22,
            1,
            FourVector::new(0.0, 0.0, 1.0, 1.0),
            0.0,
        ));
        ev.add_outgoing(v, g);
        let text = write(&ev, &RunInfo::default(), WriteOptions::default()).unwrap();
        assert!(!text.contains("[]"), "{text}");
        assert!(text.contains("\nE 12 2 5\n"), "{text}");
        let mut r = Reader::new(text.as_bytes(), "t").unwrap();
        let mut back = Event::new();
        assert!(r.read_event(&mut back).unwrap());
        assert_eq!(back.vertices.len(), 2);
        assert_eq!(back.particles.len(), 5);
        assert!(back
            .particles
            .iter()
            .any(|p| p.pdg_id == 22 && p.production_vertex.is_none() && p.momentum.pz == 1.0));

        // A cycle: the photon feeds the hard vertex that (indirectly) produces it.
        let mut ev = two_beams_one_vertex();
        ev.particles[2].end_vertex = None;
        ev.vertices[1].incoming.retain(|p| p.0 != 2);
        ev.add_incoming(VertexId(1), ParticleId(1));
        // Undeclared (HepMC2 cannot declare cycles), the writer declares it.
        let text = write(&ev, &RunInfo::default(), WriteOptions::default()).unwrap();
        assert!(text.contains("\nA 0 cycles 1\n"), "{text}");
        let mut r = Reader::new(text.as_bytes(), "t").unwrap();
        let mut back = Event::new();
        assert!(r.read_event(&mut back).unwrap());
        // Declared, it is written with a forward reference, and reads back.
        ev.attributes.push(Attribute {
            target: AttributeTarget::Event,
            name: "cycles".into(),
            value: "1".into(),
        });
        let text = write(&ev, &RunInfo::default(), WriteOptions::default()).unwrap();
        assert!(
            !text.contains("\nA 0 cycles 1\nA 0 cycles"),
            "declared once: {text}"
        );
        assert!(text.contains("\nV -1 0 [2,4]\nP 3 -1 25"), "{text}");
        let mut r = Reader::new(text.as_bytes(), "t").unwrap();
        let mut back = Event::new();
        assert!(r.read_event(&mut back).unwrap());
        assert_eq!(
            back.vertices[0].incoming.as_slice(),
            [ParticleId(1), ParticleId(3)]
        );

        let mut ev = two_beams_one_vertex();
        ev.attributes[0].name = "two words".into();
        let err = write(&ev, &RunInfo::default(), WriteOptions::default())
            .unwrap_err()
            .to_string();
        assert!(err.contains("attribute name 'two words'"), "{err}");
    }

    #[test]
    fn footer_without_events() {
        let mut run = RunInfo::default();
        run.tools.push(crate::event::Tool {
            name: "quirk-merge".into(),
            version: "0.1".into(),
            description: "test".into(),
        });
        run.attributes.push(("seed".into(), "42".into()));
        let w = Writer::new(Vec::new(), WriteOptions::default());
        let text = String::from_utf8(w.finish(&run).unwrap()).unwrap();
        assert_eq!(
            text,
            "HepMC::Version 3.02.06\nHepMC::Asciiv3-START_EVENT_LISTING\nT quirk-merge\\|0.1\\|test\nA seed 42\nHepMC::Asciiv3-END_EVENT_LISTING\n"
        );
        let r = Reader::new(text.as_bytes(), "t").unwrap();
        assert_eq!(r.run_info().tools, run.tools);
        assert_eq!(r.run_info().attributes, run.attributes);
    }
}
