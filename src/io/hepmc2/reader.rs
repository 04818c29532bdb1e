//! HepMC2 `IO_GenEvent` reader (the format and the choices are described in the
//! [module documentation](super)).
//!
//! The hot path (`P` and `V` lines) parses numbers straight from the line
//! buffer with a byte cursor: no allocation per line, no UTF-8 validation, no
//! tokenizer pass before the number parsers, and no search for the line end
//! first (the parse finds it; a line it does not take whole, cut by the end
//! of the bytes read or not well formed, is read line by line as any other).

use super::BarcodeMap;
use crate::error::{Error, Position, Result};
use crate::event::{Event, LengthUnit, MomentumUnit, Particle, PdfInfo, Process, RunInfo, Vertex};
use crate::event::{ParticleId, VertexId};
use crate::io::text::{is_space, not_utf8, show, LineReader};
use crate::kinematics::FourVector;
use std::io::BufRead;

const START: &[u8] = b"HepMC::IO_GenEvent-START_EVENT_LISTING";
const END: &[u8] = b"HepMC::IO_GenEvent-END_EVENT_LISTING";
const VERSION: &[u8] = b"HepMC::Version";

/// Streaming HepMC2 reader.
///
/// ```
/// use quirk_merge::io::hepmc2::Reader;
/// use quirk_merge::Event;
/// let text = b"HepMC::Version 2.06.09
/// HepMC::IO_GenEvent-START_EVENT_LISTING
/// E 1 -1 -1 -1 -1 0 -1 1 10001 0 0 1 1.5
/// N 1 \"nominal\"
/// U GEV MM
/// V -1 0 0 0 0 0 1 1 0
/// P 10001 2212 0 0 6500 6500 0.938 4 0 0 -1 0
/// P 10002 22 0 0 6500 6500 0 1 0 0 0 0
/// HepMC::IO_GenEvent-END_EVENT_LISTING
/// ";
/// let mut reader = Reader::new(&text[..], "example.hepmc")?;
/// let mut event = Event::new();
/// assert!(reader.read_event(&mut event)?);
/// assert_eq!(event.particles.len(), 2);
/// assert_eq!(event.weights, vec![1.5]);
/// assert_eq!(reader.run_info().weight_names, vec!["nominal".to_string()]);
/// assert!(!reader.read_event(&mut event)?);
/// # Ok::<(), quirk_merge::Error>(())
/// ```
pub struct Reader<R> {
    lines: LineReader<R>,
    run: RunInfo,
    events_read: u64,
    scratch: Box<Scratch>,
    /// Changes of the weight names by `N` lines (see [`Reader::names_generation`]).
    names_generation: u64,
    /// The weight names the event last read replaced (see [`Reader::names_change`]).
    names_change: Option<(Vec<String>, u64)>,
}

/// Buffers reused from event to event (boxed: keeps [`crate::io::AnyReader`] small).
struct Scratch {
    vertex_barcodes: BarcodeMap,
    particle_barcodes: BarcodeMap,
    /// Outgoing particles whose end vertex is named by barcode, resolved when the event is complete.
    pending_ends: Vec<PendingEnd>,
    name_buf: Vec<u8>,
}

struct PendingEnd {
    particle: u32,
    barcode: i32,
    line: u64,
}

/// What the `E` line announced, and the counters that decide completeness.
struct EventCounts {
    n_vtx: usize,
    signal_bc: i32,
    beam_bc: [i32; 2],
    e_line: u64,
}

/// Where the reading of an event's vertices and particles stands.
struct Walk {
    vertices_read: usize,
    /// P lines still expected for the current vertex
    remaining: usize,
    /// of which orphans (they come first)
    orphans_left: usize,
    current_bc: i32,
}

impl Reader<std::io::Empty> {
    /// A reader of pieces of an input ([`Reader::reset_fragment`]) whose
    /// header and earlier events left `run`.
    pub fn fragments(source: &str, run: RunInfo) -> Self {
        Self::without_header(std::io::empty(), source, run)
    }
}

impl<R: BufRead> Reader<R> {
    /// Read the header of `inner` (up to `HepMC::IO_GenEvent-START_EVENT_LISTING`);
    /// `source` names the input in errors.
    pub fn new(inner: R, source: &str) -> Result<Self> {
        let mut reader = Self::without_header(inner, source, RunInfo::default());
        reader.read_header()?;
        Ok(reader)
    }

    /// A reader of the rest of an input, `inner`, which starts where a
    /// piece would ([`Reader::reset_fragment`]): `line` lines and `events`
    /// events into the input, whose header and earlier events left `run`.
    pub fn resume(inner: R, source: &str, run: RunInfo, line: u64, events: u64) -> Self {
        let mut reader = Self::without_header(inner, source, run);
        reader.lines.set_lines_before(line);
        reader.lines.event = events;
        reader.events_read = events;
        reader
    }

    fn without_header(inner: R, source: &str, run: RunInfo) -> Self {
        Reader {
            lines: LineReader::new(inner, source),
            run,
            events_read: 0,
            scratch: Box::new(Scratch {
                vertex_barcodes: BarcodeMap::new(-1),
                particle_barcodes: BarcodeMap::new(1),
                pending_ends: Vec::new(),
                name_buf: Vec::new(),
            }),
            names_generation: 0,
            names_change: None,
        }
    }

    /// Counts the changes of [`RunInfo::weight_names`] made by `N` lines (and
    /// the version a headerless stream learns from a later version line):
    /// equal before and after an event when it left them as they were.
    pub fn names_generation(&self) -> u64 {
        self.names_generation
    }

    /// When the event last read replaced weight names it found (an `N`
    /// line naming other weights than the names in force, which came from
    /// an earlier event): those names and where the change is (the `N`
    /// line, the event). Names learned where there were none are no change.
    pub fn names_change(&self) -> Option<(&[String], Position)> {
        self.names_change.as_ref().map(|(before, line)| {
            let pos = Position {
                source: self.lines.source().clone(),
                line: *line,
                event: self.events_read,
            };
            (before.as_slice(), pos)
        })
    }

    /// Bytes of the current piece read so far (see [`Reader::reset_fragment`]).
    pub fn fragment_consumed(&self) -> usize {
        self.lines.bytes_consumed()
    }

    /// Lines read so far, a line pushed back not counted (where the bytes of
    /// [`Reader::into_inner`] start).
    pub fn lines_consumed(&self) -> u64 {
        self.lines.lines_consumed()
    }

    /// Read the piece `fragment` of an input next: it starts at an event's `E`
    /// line (or a listing marker), `events` events into the input, with
    /// `self`'s run information in force. Lines and events are numbered as
    /// in the whole input, so the events and errors are those of reading it
    /// from the start.
    pub fn reset_fragment(&mut self, fragment: crate::io::text::Fragment, events: u64) {
        self.lines.reset_fragment(fragment);
        self.lines.event = events;
        self.events_read = events;
    }

    /// Set the run's processes (the cross section of the latest `C` line) a
    /// piece starts with: they depend on every event before it.
    pub fn set_run_processes(&mut self, processes: &[Process]) {
        self.run.processes.clear();
        self.run.processes.extend_from_slice(processes);
    }

    /// The buffer of the last fragment, for reuse.
    pub fn take_fragment(&mut self) -> Vec<u8> {
        self.lines.take_fragment()
    }

    fn read_header(&mut self) -> Result<()> {
        let mut seen_version = false;
        loop {
            if !self.next_significant()? {
                let what = if seen_version {
                    "expected HepMC::IO_GenEvent-START_EVENT_LISTING after the version line"
                } else {
                    "no HepMC2 header (expected HepMC::Version and HepMC::IO_GenEvent-START_EVENT_LISTING)"
                };
                return Err(self.lines.truncated(what));
            }
            let line = trim(self.lines.current());
            if line.starts_with(VERSION)
                && (line.len() == VERSION.len() || is_space(line[VERSION.len()]))
            {
                if !seen_version {
                    let Ok(version) = std::str::from_utf8(trim(&line[VERSION.len()..])) else {
                        return Err(self.lines.not_utf8());
                    };
                    self.run.format_version = version.to_string();
                }
                seen_version = true;
            } else if line == START {
                return Ok(());
            } else if line_type(line) == b'E' {
                // A stream without header: detection accepts it, and so do we.
                self.lines.push_back();
                return Ok(());
            } else {
                return Err(self
                    .lines
                    .error(unexpected_marker(line, "a HepMC2 header line")));
            }
        }
    }

    /// Run information: the header's version, weight names from the latest `N`
    /// line and the cross section from the latest `C` line read so far.
    pub fn run_info(&self) -> &RunInfo {
        &self.run
    }

    /// The number of the line last read.
    pub fn line_number(&self) -> u64 {
        self.lines.line_number()
    }

    /// The underlying reader.
    pub fn get_ref(&self) -> &R {
        self.lines.get_ref()
    }

    /// Give back the underlying reader, with the bytes read ahead but not
    /// yet parsed in front of it.
    pub fn into_inner(self) -> std::io::Chain<std::io::Cursor<Vec<u8>>, R> {
        self.lines.into_inner()
    }

    /// Advance to the next line that is not blank; `false` at the end of input.
    #[inline]
    fn next_significant(&mut self) -> Result<bool> {
        loop {
            match self.lines.next_line()? {
                None => return Ok(false),
                Some(l) if trim_start(l).is_empty() => continue,
                Some(_) => return Ok(true),
            }
        }
    }

    /// Read the next event into `event`; `Ok(false)` at the end of input.
    ///
    /// `event` is cleared first; its buffers are reused.
    pub fn read_event(&mut self, event: &mut Event) -> Result<bool> {
        // Keep the allocations of the previous event's optional parts.
        let mut spare_xs = event.cross_section.take();
        let mut spare_hi = event.heavy_ion.take();
        event.clear();
        self.names_change = None;

        // Between events: markers, blank lines, then an E line.
        loop {
            if !self.next_significant()? {
                return Ok(false);
            }
            let line = trim_start(self.lines.current());
            if line_type(line) == b'E' {
                if self.lines.beyond_fragment() {
                    // the next piece's first event: the end of this one
                    self.lines.push_back();
                    return Ok(false);
                }
                break;
            }
            let line = trim(line);
            if line == START || line == END {
                continue;
            }
            if line.starts_with(VERSION)
                && (line.len() == VERSION.len() || is_space(line[VERSION.len()]))
            {
                if self.run.format_version.is_empty() {
                    let Ok(version) = std::str::from_utf8(trim(&line[VERSION.len()..])) else {
                        return Err(self.lines.not_utf8());
                    };
                    self.run.format_version = version.to_string();
                    // (part of the run written: later pieces must know it)
                    self.names_generation += 1;
                }
                continue;
            }
            return Err(self.lines.error(unexpected_marker(
                line,
                "an E line or a HepMC2 listing marker",
            )));
        }

        self.events_read += 1;
        self.lines.event = self.events_read;
        self.scratch.vertex_barcodes.clear();
        self.scratch.particle_barcodes.clear();
        self.scratch.pending_ends.clear();

        let counts = {
            let line = trim_start(self.lines.current());
            let mut c = Cursor::after_type(line);
            parse_e_line(&mut c, event).map_err(|f| fail(&self.lines, "E", line, f))?
        };
        let counts = EventCounts {
            e_line: self.lines.line_number(),
            ..counts
        };

        let mut w = Walk {
            vertices_read: 0,
            remaining: 0,
            orphans_left: 0,
            current_bc: 0,
        };
        // the event's own N line was read; the names it replaced
        let mut named = false;
        let mut replaced: Option<Vec<String>> = None;
        loop {
            if w.remaining > 0 {
                // the common case, a P line: found and parsed in one pass
                if let Some(end_bc) =
                    self.parse_in_place(b'P', &mut event.particles, parse_p_fields)
                {
                    self.place_particle(event, end_bc, &mut w)?;
                    continue;
                }
            } else if w.vertices_read < counts.n_vtx {
                if let Some(n) = self.parse_in_place(b'V', &mut event.vertices, parse_v_fields) {
                    self.place_vertex(event, n, &mut w)?;
                    continue;
                }
            }
            if w.vertices_read > 0 && w.vertices_read == counts.n_vtx && w.remaining == 0 {
                self.check_event_end(&counts, w.current_bc)?;
                break;
            }
            if !self.next_significant()? {
                if counts.n_vtx == 0 {
                    break;
                }
                return Err(self.lines.truncated(incomplete(
                    &counts,
                    w.vertices_read,
                    w.remaining,
                    w.current_bc,
                )));
            }
            let line = trim_start(self.lines.current());
            let kind = line_type(line);
            match kind {
                b'P' => {
                    if w.remaining == 0 {
                        let msg = if w.vertices_read == 0 {
                            "P line before the event's first V line".to_string()
                        } else {
                            format!(
                                "P line beyond the particles announced by vertex {}",
                                w.current_bc
                            )
                        };
                        return Err(self.lines.error(msg));
                    }
                    let mut c = Cursor::after_type(line);
                    let end_bc = parse_into_slot(&mut event.particles, |p| parse_p_line(&mut c, p))
                        .map_err(|f| fail(&self.lines, "P", line, f))?;
                    self.place_particle(event, end_bc, &mut w)?;
                }
                b'V' => {
                    if w.remaining > 0 {
                        return Err(self.lines.error(format!(
                            "V line while vertex {} still expects {} P line(s)",
                            w.current_bc, w.remaining
                        )));
                    }
                    if w.vertices_read == counts.n_vtx {
                        return Err(self.lines.error(format!(
                            "more V lines than the {} announced by the E line (line {})",
                            counts.n_vtx, counts.e_line
                        )));
                    }
                    let mut c = Cursor::after_type(line);
                    let n = parse_into_slot(&mut event.vertices, |v| parse_v_line(&mut c, v))
                        .map_err(|f| fail(&self.lines, "V", line, f))?;
                    self.place_vertex(event, n, &mut w)?;
                }
                b'N' | b'U' | b'C' | b'H' | b'F' => {
                    if w.vertices_read > 0 {
                        return Err(self.lines.error(format!(
                            "{} line after the event's first V line (it belongs right after the E line)",
                            kind as char
                        )));
                    }
                    let mut c = Cursor::after_type(line);
                    let name = [kind];
                    let kind_name = std::str::from_utf8(&name).unwrap_or("?");
                    let done = match kind {
                        b'N' => {
                            named = true;
                            let first_change = replaced.is_none();
                            let names = NamesLine {
                                names: &mut self.run.weight_names,
                                replaced: &mut replaced,
                                buf: &mut self.scratch.name_buf,
                                weights: event.weights.len(),
                                e_line: counts.e_line,
                            };
                            parse_n_line(&mut c, names).map(|changed| {
                                self.names_generation += u64::from(changed);
                                if first_change && replaced.as_ref().is_some_and(|r| !r.is_empty())
                                {
                                    self.names_change =
                                        replaced.clone().map(|r| (r, self.lines.line_number()));
                                }
                            })
                        }
                        b'U' => parse_u_line(&mut c, event),
                        b'C' => parse_c_line(&mut c).map(|(value, error)| {
                            let mut xs = spare_xs.take().unwrap_or_default();
                            xs.value.clear();
                            xs.value.push(value);
                            xs.error.clear();
                            xs.error.push(error);
                            xs.accepted_events = -1;
                            xs.attempted_events = -1;
                            event.cross_section = Some(xs);
                            set_run_cross_section(&mut self.run, value, error);
                        }),
                        b'H' => {
                            let mut raw = spare_hi.take().unwrap_or_default();
                            raw.clear();
                            let mut result = Ok(());
                            for (i, tok) in c.rest_tokens().enumerate() {
                                if i > 0 {
                                    raw.push(' ');
                                }
                                // the fields are kept as text (HepMC3's GenHeavyIon)
                                match std::str::from_utf8(tok) {
                                    Ok(t) => raw.push_str(t),
                                    Err(_) => result = Err(Fail::NotUtf8),
                                }
                            }
                            event.heavy_ion = Some(raw);
                            result
                        }
                        _ => parse_f_line(&mut c).map(|pdf| event.pdf = Some(pdf)),
                    };
                    done.map_err(|f| fail(&self.lines, kind_name, line, f))?;
                }
                b'E' => {
                    if counts.n_vtx == 0 {
                        self.lines.push_back();
                        break;
                    }
                    return Err(self.lines.error(incomplete(
                        &counts,
                        w.vertices_read,
                        w.remaining,
                        w.current_bc,
                    )));
                }
                _ => {
                    let t = trim(line);
                    if t == END || t == START || t.starts_with(VERSION) {
                        if counts.n_vtx == 0 {
                            self.lines.push_back();
                            break;
                        }
                        return Err(self.lines.error(incomplete(
                            &counts,
                            w.vertices_read,
                            w.remaining,
                            w.current_bc,
                        )));
                    }
                    return Err(self.lines.error(format!(
                        "expected a V, P, N, U, C, H or F line, found '{}'",
                        show(t)
                    )));
                }
            }
        }

        let names = &self.run.weight_names;
        if !named
            && !names.is_empty()
            && !event.weights.is_empty()
            && names.len() != event.weights.len()
        {
            return Err(Error::Parse {
                pos: Position {
                    source: self.lines.source().clone(),
                    line: counts.e_line,
                    event: self.events_read,
                },
                message: format!(
                    "E line: the event has {} weights and no N line, but the weight names in force (the latest N line's) are {}: {names:?}; HepMC2 needs one name per weight",
                    event.weights.len(),
                    names.len()
                ),
            });
        }
        self.link(event, &counts)?;
        debug_assert!(event.check_links().is_ok(), "{:?}", event.check_links());
        Ok(true)
    }

    /// The next line parsed where it stands in the line buffer when it is a
    /// well-formed line of type `letter` (its element pushed onto `arena` by
    /// `parse`, the line taken); `None`, with nothing changed, for anything
    /// else, which the line-by-line path then reads (and reports) as it
    /// always does.
    #[inline(always)]
    fn parse_in_place<T: Default, N>(
        &mut self,
        letter: u8,
        arena: &mut Vec<T>,
        parse: impl FnOnce(&mut Cursor<'_>, &mut T) -> Result<N, Fail>,
    ) -> Option<N> {
        let rest = self.lines.unread();
        if rest.len() < 2 || rest[0] != letter || !is_space(rest[1]) {
            return None;
        }
        let mut c = Cursor::after_type(rest);
        let n = parse_into_slot(arena, |slot| parse(&mut c, slot)).ok()?;
        c.skip();
        if self.lines.take_found_line(c.i) {
            return Some(n);
        }
        arena.pop();
        None
    }

    /// Link the particle just parsed (the last of the arena) to the current
    /// vertex, as an orphan incoming particle or an outgoing one.
    #[inline]
    fn place_particle(&mut self, event: &mut Event, end_bc: i32, w: &mut Walk) -> Result<()> {
        let index = event.particles.len() as u32 - 1;
        let particle = event.particles.last_mut().expect("just parsed");
        if particle.barcode <= 0 {
            return Err(self.lines.error(format!(
                "particle barcode {} is not positive (HepMC2 particle barcodes are > 0)",
                particle.barcode
            )));
        }
        if !self
            .scratch
            .particle_barcodes
            .insert(particle.barcode, index)
        {
            return Err(self.lines.error(format!(
                "particle barcode {} appears twice in the event",
                particle.barcode
            )));
        }
        let vertex = VertexId(event.vertices.len() as u32 - 1);
        let current_bc = w.current_bc;
        if w.orphans_left > 0 {
            w.orphans_left -= 1;
            if end_bc != current_bc {
                return Err(self.lines.error(format!(
                    "orphan incoming particle {} of vertex {current_bc} names end vertex {end_bc} (expected {current_bc})",
                    particle.barcode
                )));
            }
            particle.end_vertex = Some(vertex);
        } else {
            if end_bc == current_bc {
                return Err(self.lines.error(format!(
                    "particle {} ends at vertex {end_bc}, the vertex that produced it",
                    particle.barcode
                )));
            }
            if end_bc != 0 {
                self.scratch.pending_ends.push(PendingEnd {
                    particle: index,
                    barcode: end_bc,
                    line: self.lines.line_number(),
                });
            }
            particle.production_vertex = Some(vertex);
            if let Some(v) = event.vertices.last_mut() {
                v.outgoing.push(ParticleId(index));
            }
        }
        w.remaining -= 1;
        Ok(())
    }

    /// Register the vertex just parsed (the last of the arena): its barcode,
    /// and the P lines it announced.
    #[inline]
    fn place_vertex(&mut self, event: &mut Event, n: (usize, usize), w: &mut Walk) -> Result<()> {
        let (n_orphan, n_out) = n;
        let index = event.vertices.len() as u32 - 1;
        let vertex = event.vertices.last_mut().expect("just parsed");
        if vertex.barcode >= 0 {
            return Err(self.lines.error(format!(
                "vertex barcode {} is not negative (HepMC2 vertex barcodes are < 0)",
                vertex.barcode
            )));
        }
        if !self.scratch.vertex_barcodes.insert(vertex.barcode, index) {
            return Err(self.lines.error(format!(
                "vertex barcode {} appears twice in the event",
                vertex.barcode
            )));
        }
        w.current_bc = vertex.barcode;
        w.vertices_read += 1;
        w.orphans_left = n_orphan;
        w.remaining = n_orphan.saturating_add(n_out);
        Ok(())
    }

    /// The counts say the event is complete: the next line must start another
    /// event or be a listing marker, else the counts were wrong and the event
    /// must not be passed on.
    fn check_event_end(&mut self, counts: &EventCounts, last_bc: i32) -> Result<()> {
        if !self.next_significant()? {
            return Ok(());
        }
        let line = trim_start(self.lines.current());
        if line_type(line) == b'E' || line.starts_with(b"HepMC::") {
            self.lines.push_back();
            return Ok(());
        }
        let message = match line_type(line) {
            b'V' => format!(
                "more V lines than the {} announced by the E line (line {})",
                counts.n_vtx, counts.e_line
            ),
            b'P' => format!("P line beyond the particles announced by vertex {last_bc}"),
            _ => format!(
                "expected the next E line or the footer after the event's last particle, found '{}'",
                show(trim(line))
            ),
        };
        Err(self.lines.error(message))
    }

    /// Resolve end-vertex, signal-vertex and beam barcodes now that the event is complete.
    fn link(&mut self, event: &mut Event, counts: &EventCounts) -> Result<()> {
        for pe in &self.scratch.pending_ends {
            match self.scratch.vertex_barcodes.get(pe.barcode) {
                Some(v) => event.particles[pe.particle as usize].end_vertex = Some(VertexId(v)),
                None => {
                    return Err(Error::Parse {
                        pos: Position {
                            source: self.lines.source().clone(),
                            line: pe.line,
                            event: self.events_read,
                        },
                        message: format!(
                            "end vertex barcode {} is not a vertex of this event",
                            pe.barcode
                        ),
                    })
                }
            }
        }
        // Incoming lists in arena (file) order.
        for (i, p) in event.particles.iter().enumerate() {
            if let Some(v) = p.end_vertex {
                event.vertices[v.index()]
                    .incoming
                    .push(ParticleId(i as u32));
            }
        }
        // The E line's references, now that the event's barcodes are known: one that names
        // nothing is refused (0 is "none"), as the README promises for every reference.
        let dangling = |what: &str, bc: i32| Error::Parse {
            pos: Position {
                source: self.lines.source().clone(),
                line: counts.e_line,
                event: self.events_read,
            },
            message: format!("the E line's {what} barcode {bc} is not in this event"),
        };
        if counts.signal_bc != 0 {
            match self.scratch.vertex_barcodes.get(counts.signal_bc) {
                Some(v) => event.signal_vertex = Some(VertexId(v)),
                None => return Err(dangling("signal vertex", counts.signal_bc)),
            }
        }
        for (k, (beam, &bc)) in event.beams.iter_mut().zip(&counts.beam_bc).enumerate() {
            if bc != 0 {
                match self.scratch.particle_barcodes.get(bc) {
                    Some(p) => *beam = Some(ParticleId(p)),
                    None => return Err(dangling(["beam 1", "beam 2"][k], bc)),
                }
            }
        }
        Ok(())
    }
}

fn set_run_cross_section(run: &mut RunInfo, value: f64, error: f64) {
    run.processes.truncate(1);
    match run.processes.first_mut() {
        Some(p) => {
            p.cross_section = value;
            p.error = error;
        }
        None => run.processes.push(Process {
            cross_section: value,
            error,
            max_weight: 0.0,
            id: 0,
        }),
    }
}

fn incomplete(
    counts: &EventCounts,
    vertices_read: usize,
    remaining: usize,
    current_bc: i32,
) -> String {
    if remaining > 0 {
        format!(
            "incomplete event (E line {}): vertex {current_bc} still expects {remaining} P line(s), {} of {} vertices read",
            counts.e_line, vertices_read, counts.n_vtx
        )
    } else {
        format!(
            "incomplete event (E line {}): {} of {} vertices read",
            counts.e_line, vertices_read, counts.n_vtx
        )
    }
}

fn unexpected_marker(line: &[u8], expected: &str) -> String {
    if line.starts_with(b"HepMC::Asciiv3-START_EVENT_LISTING")
        || line.starts_with(b"HepMC::GenEvent-START_EVENT_LISTING")
    {
        format!(
            "this is a HepMC3 (Asciiv3) listing, not HepMC2 IO_GenEvent: read it with the HepMC3 reader (found '{}')",
            show(line)
        )
    } else {
        format!("expected {expected}, found '{}'", show(line))
    }
}

/// The line type: the first byte when a separator (or the end) follows it, else 0.
#[inline]
fn line_type(line: &[u8]) -> u8 {
    match line {
        [t] => *t,
        [t, s, ..] if is_space(*s) => *t,
        _ => 0,
    }
}

#[inline]
fn trim_start(mut s: &[u8]) -> &[u8] {
    while let [b, rest @ ..] = s {
        if !is_space(*b) {
            break;
        }
        s = rest;
    }
    s
}

fn trim(s: &[u8]) -> &[u8] {
    let mut s = trim_start(s);
    while let [rest @ .., b] = s {
        if !is_space(*b) {
            break;
        }
        s = rest;
    }
    s
}

/// Why a field could not be read (turned into a positioned [`Error`] by [`fail`]).
#[derive(Debug)]
enum Fail {
    Missing(&'static str),
    Bad {
        what: &'static str,
        nature: &'static str,
        start: usize,
    },
    Extra(usize),
    Message(String),
    /// Text kept as text (a weight name, the `H` line's fields) that is not UTF-8.
    NotUtf8,
}

fn fail<R: BufRead>(lines: &LineReader<R>, kind: &str, line: &[u8], f: Fail) -> Error {
    let token = |start: usize| {
        let rest = line.get(start..).unwrap_or(&[]);
        let end = rest.iter().position(|&b| is_space(b)).unwrap_or(rest.len());
        show(&rest[..end])
    };
    let message = match f {
        Fail::Missing(what) => format!("{kind} line: missing field: expected {what}"),
        Fail::Bad {
            what,
            nature,
            start,
        } => {
            format!(
                "{kind} line: expected {what} ({nature}), found '{}'",
                token(start)
            )
        }
        Fail::Extra(start) => format!(
            "{kind} line: unexpected field '{}' after the last field",
            token(start)
        ),
        Fail::Message(m) => format!("{kind} line: {m}"),
        Fail::NotUtf8 => format!("{kind} line: {}", not_utf8(lines.current())),
    };
    lines.error(message)
}

/// A cursor over one line: numbers are parsed where they stand.
struct Cursor<'a> {
    s: &'a [u8],
    i: usize,
}

impl<'a> Cursor<'a> {
    /// A cursor after the line-type character.
    #[inline]
    fn after_type(line: &'a [u8]) -> Self {
        Cursor { s: line, i: 1 }
    }

    #[inline]
    fn skip(&mut self) {
        while let Some(&b) = self.s.get(self.i) {
            // Every separator is at most b' ': one comparison for the bytes of a token.
            if b > b' ' || !is_space(b) {
                break;
            }
            self.i += 1;
        }
    }

    /// A token ends at `j`: a blank, the end of the line, or a `\n` (a
    /// cursor over the line buffer, where the line's end is found on the way).
    #[inline]
    fn at_separator(&self, j: usize) -> bool {
        match self.s.get(j) {
            None => true,
            Some(&b) => is_space(b) || b == b'\n',
        }
    }

    #[inline]
    fn int(&mut self, what: &'static str) -> Result<i64, Fail> {
        self.int_from(what).map(|(v, _)| v)
    }

    /// The next integer and where its token starts (for the caller's own
    /// range check, which names the token as this one does).
    #[inline]
    fn int_from(&mut self, what: &'static str) -> Result<(i64, usize), Fail> {
        self.skip();
        let start = self.i;
        let s = self.s;
        if start >= s.len() {
            return Err(Fail::Missing(what));
        }
        let mut j = start;
        let neg = match s[j] {
            b'-' => {
                j += 1;
                true
            }
            b'+' => {
                j += 1;
                false
            }
            _ => false,
        };
        let digits = j;
        let mut v: i64 = 0;
        while let Some(&b) = s.get(j) {
            let d = b.wrapping_sub(b'0');
            if d > 9 {
                break;
            }
            v = match v.checked_mul(10).and_then(|v| v.checked_add(d as i64)) {
                Some(v) => v,
                None => {
                    return Err(Fail::Bad {
                        what,
                        nature: "an integer in range",
                        start,
                    })
                }
            };
            j += 1;
        }
        if j == digits || !self.at_separator(j) {
            return Err(Fail::Bad {
                what,
                nature: "an integer",
                start,
            });
        }
        self.i = j;
        Ok((if neg { -v } else { v }, start))
    }

    #[inline]
    fn i32(&mut self, what: &'static str) -> Result<i32, Fail> {
        let (v, start) = self.int_from(what)?;
        i32::try_from(v).map_err(|_| Fail::Bad {
            what,
            nature: "a 32-bit integer",
            start,
        })
    }

    #[inline]
    fn count(&mut self, what: &'static str) -> Result<usize, Fail> {
        let v = self.int(what)?;
        usize::try_from(v).map_err(|_| Fail::Message(format!("{what} is negative ({v})")))
    }

    #[inline]
    fn f64(&mut self, what: &'static str) -> Result<f64, Fail> {
        self.skip();
        let start = self.i;
        let rest = match self.s.get(start..) {
            Some(r) if !r.is_empty() => r,
            _ => return Err(Fail::Missing(what)),
        };
        // A lone `0` is common (positions, theta, phi, massless particles).
        if rest[0] == b'0' && self.at_separator(start + 1) {
            self.i = start + 1;
            return Ok(0.0);
        }
        match crate::io::decimal::parse_partial(rest) {
            Some((v, n)) if self.at_separator(start + n) => {
                self.i = start + n;
                Ok(v)
            }
            _ => Err(Fail::Bad {
                what,
                nature: "a number",
                start,
            }),
        }
    }

    /// Nothing but separators may follow.
    #[inline]
    fn end(&mut self) -> Result<(), Fail> {
        self.skip();
        if self.i < self.s.len() {
            Err(Fail::Extra(self.i))
        } else {
            Ok(())
        }
    }

    fn rest_tokens(&self) -> impl Iterator<Item = &'a [u8]> {
        self.s[self.i.min(self.s.len())..]
            .split(|&b| is_space(b))
            .filter(|t| !t.is_empty())
    }
}

fn parse_e_line(c: &mut Cursor<'_>, event: &mut Event) -> Result<EventCounts, Fail> {
    event.number = c.int("the event number")?;
    event.mpi = Some(c.i32("the number of multi-parton interactions")?);
    event.scale = Some(c.f64("the event scale")?);
    event.alpha_qcd = Some(c.f64("alpha_QCD")?);
    event.alpha_qed = Some(c.f64("alpha_QED")?);
    event.process_id = Some(c.i32("the signal process id")?);
    let signal_bc = c.i32("the signal vertex barcode")?;
    let n_vtx = c.count("the number of vertices")?;
    let beam1 = c.i32("the barcode of beam 1")?;
    let beam2 = c.i32("the barcode of beam 2")?;
    let n_rnd = c.count("the number of random states")?;
    for _ in 0..n_rnd {
        event
            .random_states
            .push(c.int("a random state (as many as announced)")?);
    }
    let n_w = c.count("the number of weights")?;
    for _ in 0..n_w {
        event
            .weights
            .push(c.f64("a weight (as many as announced)")?);
    }
    c.end()?;
    Ok(EventCounts {
        n_vtx,
        signal_bc,
        beam_bc: [beam1, beam2],
        e_line: 0,
    })
}

/// What an `N` line is read into, and checked against.
struct NamesLine<'a> {
    /// The names in force, replaced by the line's.
    names: &'a mut Vec<String>,
    /// A copy of `names` from before their first change, once changed.
    replaced: &'a mut Option<Vec<String>>,
    buf: &'a mut Vec<u8>,
    /// The weights of the event (its `E` line, at `e_line`).
    weights: usize,
    e_line: u64,
}

/// Parse `N n "name" ..` into the names, reusing the strings already there;
/// true when that changed them. `n` must be the event's number of weights:
/// HepMC 2.06 stops reading otherwise (`GenEvent::read_weight_names` sets
/// the stream's badbit), and a name without its weight, or a weight
/// without its name, has no place in the model (the writers would have to
/// drop or invent names). A name given twice is an error: HepMC3's reader
/// refuses it (`GenRunInfo::set_weight_names`).
fn parse_n_line(c: &mut Cursor<'_>, line: NamesLine<'_>) -> Result<bool, Fail> {
    let NamesLine {
        names,
        replaced,
        buf,
        weights,
        e_line,
    } = line;
    let n = c.count("the number of weight names")?;
    if n != weights {
        return Err(Fail::Message(format!(
            "it names {n} weights, but the event has {weights} (E line {e_line})"
        )));
    }
    let mut keep = |names: &Vec<String>| {
        if replaced.is_none() {
            *replaced = Some(names.clone());
        }
    };
    let mut changed = false;
    let mut k = 0;
    while k < n {
        c.skip();
        if c.s.get(c.i) != Some(&b'"') {
            return if c.i >= c.s.len() {
                Err(Fail::Missing("a quoted weight name (as many as announced)"))
            } else {
                Err(Fail::Bad {
                    what: "a weight name",
                    nature: "in double quotes",
                    start: c.i,
                })
            };
        }
        c.i += 1;
        // The name runs to the next `"`: HepMC2 has no escapes (HepMC 2.06 and
        // HepMC3 read and write names so), and a backslash is one backslash.
        let Some(len) = memchr::memchr(b'"', &c.s[c.i..]) else {
            return Err(Fail::Message("a weight name has no closing quote".into()));
        };
        buf.clear();
        buf.extend_from_slice(&c.s[c.i..c.i + len]);
        if std::str::from_utf8(buf).is_err() {
            return Err(Fail::NotUtf8);
        }
        c.i += len + 1;
        if !c.at_separator(c.i) {
            return Err(Fail::Message(
                "a closing quote must be followed by a space".into(),
            ));
        }
        match names.get(k) {
            Some(old) if old.as_bytes() == &buf[..] => {}
            Some(_) => {
                keep(names);
                names[k] = String::from_utf8_lossy(buf).into_owned();
                changed = true;
            }
            None => {
                keep(names);
                names.push(String::from_utf8_lossy(buf).into_owned());
                changed = true;
            }
        }
        k += 1;
    }
    if names.len() > n {
        keep(names);
        changed = true;
        names.truncate(n);
    }
    c.end()?;
    // (names that did not change were checked when they did)
    if changed {
        if let Some((a, b)) = crate::io::duplicate_weight_name(names) {
            return Err(Fail::Message(format!(
                "weights {} and {} are both named '{}': HepMC3 refuses two weights of one name (GenRunInfo::set_weight_names), and one could not be told from the other",
                a + 1,
                b + 1,
                names[b]
            )));
        }
    }
    Ok(changed)
}

fn parse_u_line(c: &mut Cursor<'_>, event: &mut Event) -> Result<(), Fail> {
    c.skip();
    let momentum = c
        .rest_tokens()
        .next()
        .ok_or(Fail::Missing("the momentum unit (GEV or MEV)"))?;
    event.momentum_unit = if momentum.eq_ignore_ascii_case(b"GEV") {
        MomentumUnit::GeV
    } else if momentum.eq_ignore_ascii_case(b"MEV") {
        MomentumUnit::MeV
    } else {
        return Err(Fail::Bad {
            what: "the momentum unit",
            nature: "GEV or MEV",
            start: c.i,
        });
    };
    c.i += momentum.len();
    c.skip();
    let length = c
        .rest_tokens()
        .next()
        .ok_or(Fail::Missing("the length unit (MM or CM)"))?;
    event.length_unit = if length.eq_ignore_ascii_case(b"MM") {
        LengthUnit::Mm
    } else if length.eq_ignore_ascii_case(b"CM") {
        LengthUnit::Cm
    } else {
        return Err(Fail::Bad {
            what: "the length unit",
            nature: "MM or CM",
            start: c.i,
        });
    };
    c.i += length.len();
    c.end()
}

fn parse_c_line(c: &mut Cursor<'_>) -> Result<(f64, f64), Fail> {
    let value = c.f64("the cross section in pb")?;
    let error = c.f64("the cross-section error in pb")?;
    c.end()?;
    Ok((value, error))
}

fn parse_f_line(c: &mut Cursor<'_>) -> Result<PdfInfo, Fail> {
    let id1 = c.i32("the parton id 1")?;
    let id2 = c.i32("the parton id 2")?;
    let x1 = c.f64("x1")?;
    let x2 = c.f64("x2")?;
    let scale = c.f64("the factorisation scale")?;
    let xf1 = c.f64("x f(x) of parton 1")?;
    let xf2 = c.f64("x f(x) of parton 2")?;
    c.skip();
    // HepMC < 2.05 wrote no pdf set ids.
    let pdf_id = if c.i < c.s.len() {
        let p1 = c.i32("the pdf set id 1")?;
        let p2 = c.i32("the pdf set id 2 (an F line has 7 or 9 fields)")?;
        Some([p1, p2])
    } else {
        None
    };
    c.end()?;
    Ok(PdfInfo {
        parton_id: [id1, id2],
        x: [x1, x2],
        scale,
        xf: [xf1, xf2],
        pdf_id,
    })
}

fn parse_v_line(c: &mut Cursor<'_>, v: &mut Vertex) -> Result<(usize, usize), Fail> {
    let n = parse_v_fields(c, v)?;
    c.end()?;
    Ok(n)
}

/// The fields of a V line (what may follow them is the caller's to check).
#[inline]
fn parse_v_fields(c: &mut Cursor<'_>, v: &mut Vertex) -> Result<(usize, usize), Fail> {
    v.barcode = c.i32("the vertex barcode")?;
    v.status = c.i32("the vertex id")?;
    let x = c.f64("x")?;
    let y = c.f64("y")?;
    let z = c.f64("z")?;
    let t = c.f64("t")?;
    v.position = FourVector::new(x, y, z, t);
    let n_orphan = c.count("the number of orphan incoming particles")?;
    let n_out = c.count("the number of outgoing particles")?;
    let n_w = c.count("the number of vertex weights")?;
    for _ in 0..n_w {
        v.weights
            .push(c.f64("a vertex weight (as many as announced)")?);
    }
    Ok((n_orphan, n_out))
}

/// Parse into a new element at the end of `arena`, removed again when the
/// parse fails. In place: a Particle returned by value went through the stack
/// twice (store-forwarding stalls on the copy into the arena).
#[inline(always)]
fn parse_into_slot<T: Default, N>(
    arena: &mut Vec<T>,
    parse: impl FnOnce(&mut T) -> Result<N, Fail>,
) -> Result<N, Fail> {
    arena.push(T::default());
    let result = parse(arena.last_mut().expect("just pushed"));
    if result.is_err() {
        arena.pop();
    }
    result
}

fn parse_p_line(c: &mut Cursor<'_>, p: &mut Particle) -> Result<i32, Fail> {
    let end_bc = parse_p_fields(c, p)?;
    c.end()?;
    Ok(end_bc)
}

/// The fields of a P line (what may follow them is the caller's to check).
#[inline]
fn parse_p_fields(c: &mut Cursor<'_>, p: &mut Particle) -> Result<i32, Fail> {
    p.barcode = c.i32("the particle barcode")?;
    p.pdg_id = c.i32("the PDG id")?;
    let px = c.f64("px")?;
    let py = c.f64("py")?;
    let pz = c.f64("pz")?;
    let e = c.f64("E")?;
    p.momentum = FourVector::new(px, py, pz, e);
    p.mass = c.f64("the generated mass")?;
    p.status = c.i32("the status")?;
    p.theta = c.f64("the polarisation theta")?;
    p.phi = c.f64("the polarisation phi")?;
    let end_bc = c.i32("the end vertex barcode")?;
    let n_flow = c.count("the number of flows")?;
    for _ in 0..n_flow {
        let index = c.i32("a flow index (as many flows as announced)")?;
        let value = c.i32("a flow value")?;
        p.flows.push((index, value));
    }
    Ok(end_bc)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::text::test_reads::{same_events_however_cut, shown, two_reads};

    const HEAD: &str = "HepMC::Version 2.06.09\nHepMC::IO_GenEvent-START_EVENT_LISTING\n";

    fn read_all(text: &str) -> Result<Vec<Event>> {
        let mut r = Reader::new(text.as_bytes(), "t.hepmc")?;
        let mut out = Vec::new();
        let mut ev = Event::new();
        while r.read_event(&mut ev)? {
            out.push(ev.clone());
        }
        Ok(out)
    }

    fn err_of(text: &str) -> String {
        match read_all(text) {
            Ok(evs) => panic!("expected an error, read {} events", evs.len()),
            Err(e) => e.to_string(),
        }
    }

    #[test]
    fn forward_end_vertex_and_incoming_order() {
        // Particle 10002 ends at vertex -2 which is written after it.
        let text = format!(
            "{HEAD}E 7 -1 -1 -1 -1 0 -2 2 10001 0 0 0\n\
             V -1 0 0 0 0 0 1 1 0\n\
             P 10001 2212 0 0 1 1 0 4 0 0 -1 0\n\
             P 10002 23 0 0 1 1 91 2 0 0 -2 0\n\
             V -2 0 1 2 3 4 0 2 0\n\
             P 10003 11 0 0 1 1 0 1 0 0 0 2 1 501 2 0\n\
             P 10004 -11 0 0 1 1 0 1 0.5 0.25 0 0\n\
             HepMC::IO_GenEvent-END_EVENT_LISTING\n"
        );
        let evs = read_all(&text).unwrap();
        assert_eq!(evs.len(), 1);
        let e = &evs[0];
        assert_eq!(e.number, 7);
        assert_eq!(e.signal_vertex, Some(VertexId(1)));
        assert_eq!(e.beams, [Some(ParticleId(0)), None]);
        assert_eq!(e.particles[1].end_vertex, Some(VertexId(1)));
        assert_eq!(e.vertices[1].incoming.as_slice(), &[ParticleId(1)]);
        assert_eq!(e.vertices[0].incoming.as_slice(), &[ParticleId(0)]);
        assert_eq!(e.particles[0].production_vertex, None);
        assert_eq!(e.particles[2].flows.as_slice(), &[(1, 501), (2, 0)]);
        assert_eq!(e.particles[3].theta, 0.5);
        assert_eq!(e.vertices[1].position, FourVector::new(1.0, 2.0, 3.0, 4.0));
        assert_eq!(e.mpi, Some(-1));
        assert_eq!(e.scale, Some(-1.0));
        e.check_links().unwrap();
    }

    #[test]
    fn errors_name_the_line() {
        let base = "E 1 -1 -1 -1 -1 0 -1 1 0 0 0 0\nV -1 0 0 0 0 0 0 1 0\n";
        let msg = err_of(&format!("{HEAD}{base}P 10001 22 0 0 1 1 0 1 0 0 -9 0\n"));
        assert!(
            msg.contains("t.hepmc:5") && msg.contains("end vertex barcode -9"),
            "{msg}"
        );
        let msg = err_of(&format!("{HEAD}{base}P 10001 22 0 0 1 1 0 1 0 0 -1 0\n"));
        assert!(msg.contains(":5") && msg.contains("produced it"), "{msg}");
        let msg = err_of(&format!("{HEAD}{base}P 10001 22 0 0 1 1.0 0 1.0 0 0 0 0\n"));
        assert!(
            msg.contains("expected the status (an integer), found '1.0'"),
            "{msg}"
        );
        let msg = err_of(&format!("{HEAD}{base}P 10001 22 0 0 1 1 0 1 0 0 0\n"));
        assert!(
            msg.contains("missing field: expected the number of flows"),
            "{msg}"
        );
        let msg = err_of(&format!("{HEAD}{base}P 10001 22 0 0 1 1 0 1 0 0 0 0 7\n"));
        assert!(msg.contains("unexpected field '7'"), "{msg}");
        let msg = err_of(&format!(
            "{HEAD}E 1 -1 -1 -1 -1 0 -1 2 0 0 0 0\nV -1 0 0 0 0 0 0 0 0\nV -1 0 0 0 0 0 0 0 0\n"
        ));
        assert!(
            msg.contains(":5") && msg.contains("vertex barcode -1 appears twice"),
            "{msg}"
        );
        let msg = err_of(&format!(
            "{HEAD}E 1 -1 -1 -1 -1 0 -1 1 0 0 0 0\nV -1 0 0 0 0 0 0 2 0\nP 5 22 0 0 1 1 0 1 0 0 0 0\nP 5 22 0 0 1 1 0 1 0 0 0 0\n"
        ));
        assert!(
            msg.contains(":6") && msg.contains("particle barcode 5 appears twice"),
            "{msg}"
        );
        let msg = err_of(&format!(
            "{HEAD}E 1 -1 -1 -1 -1 0 -1 1 0 0 0 0\nV 3 0 0 0 0 0 0 0 0\n"
        ));
        assert!(msg.contains("not negative"), "{msg}");
        let msg = err_of(&format!(
            "{HEAD}E 1 -1 -1 -1 -1 0 -1 1 0 0 0 0\nV -1 0 0 0 0 0 1 0 0\nP 1 22 0 0 1 1 0 1 0 0 -2 0\n"
        ));
        assert!(msg.contains("orphan"), "{msg}");
    }

    #[test]
    fn short_events_are_never_returned() {
        let ev1 =
            "E 1 -1 -1 -1 -1 0 -1 1 0 0 0 0\nV -1 0 0 0 0 0 0 1 0\nP 1 22 0 0 1 1 0 1 0 0 0 0\n";
        let short =
            "E 2 -1 -1 -1 -1 0 -1 2 0 0 0 0\nV -1 0 0 0 0 0 0 1 0\nP 1 22 0 0 1 1 0 1 0 0 0 0\n";
        // The end of input in the middle of event 2.
        let text = format!("{HEAD}{ev1}{short}");
        let mut r = Reader::new(text.as_bytes(), "t").unwrap();
        let mut e = Event::new();
        assert!(r.read_event(&mut e).unwrap());
        match r.read_event(&mut e) {
            Err(Error::Truncated { pos, message }) => {
                assert_eq!(pos.line, 8);
                assert_eq!(pos.event, 2);
                assert!(message.contains("1 of 2 vertices"), "{message}");
            }
            other => panic!("{other:?}"),
        }
        // The next E line comes early.
        let msg = err_of(&format!("{HEAD}{short}{ev1}"));
        assert!(
            msg.contains(":6") && msg.contains("incomplete event (E line 3)"),
            "{msg}"
        );
        // The footer comes early.
        let msg = err_of(&format!(
            "{HEAD}{short}HepMC::IO_GenEvent-END_EVENT_LISTING\n"
        ));
        assert!(msg.contains("incomplete event"), "{msg}");
        // A vertex with fewer particles than announced.
        let msg = err_of(&format!("{HEAD}E 1 -1 -1 -1 -1 0 -1 2 0 0 0 0\nV -1 0 0 0 0 0 0 2 0\nP 1 22 0 0 1 1 0 1 0 0 0 0\nV -2 0 0 0 0 0 0 0 0\n"));
        assert!(msg.contains("still expects 1 P line"), "{msg}");
    }

    #[test]
    fn too_few_announced_particles_are_caught_before_the_event_is_returned() {
        let text = format!(
            "{HEAD}E 1 -1 -1 -1 -1 0 -1 1 0 0 0 0\nV -1 0 0 0 0 0 0 1 0\n\
             P 1 22 0 0 1 1 0 1 0 0 0 0\nP 2 22 0 0 1 1 0 1 0 0 0 0\n"
        );
        let mut r = Reader::new(text.as_bytes(), "t").unwrap();
        let mut e = Event::new();
        let msg = r.read_event(&mut e).unwrap_err().to_string();
        assert!(
            msg.contains("t:6") && msg.contains("beyond the particles announced by vertex -1"),
            "{msg}"
        );
        let text = format!(
            "{HEAD}E 1 -1 -1 -1 -1 0 -1 1 0 0 0 0\nV -1 0 0 0 0 0 0 0 0\nV -2 0 0 0 0 0 0 0 0\n"
        );
        let msg = err_of(&text);
        assert!(
            msg.contains("t.hepmc:5") && msg.contains("more V lines than the 1 announced"),
            "{msg}"
        );
    }

    #[test]
    fn headers_footers_and_empty_events() {
        let ev = "E 3 -1 -1 -1 -1 0 0 0 0 0 2 11 -12 1 2.5\nU MEV CM\nC 1.5 0.5\nF 1 2 0.1 0.2 10 0.3 0.4\n";
        let text = format!(
            "\n\n{HEAD}{ev}HepMC::IO_GenEvent-END_EVENT_LISTING\n\nHepMC::Version 2.06.10\n\
             HepMC::IO_GenEvent-START_EVENT_LISTING\n{ev}{ev}HepMC::IO_GenEvent-END_EVENT_LISTING\n"
        );
        let mut r = Reader::new(text.as_bytes(), "t").unwrap();
        let mut e = Event::new();
        let mut n = 0;
        while r.read_event(&mut e).unwrap() {
            n += 1;
            assert!(e.vertices.is_empty());
            assert_eq!(e.random_states, vec![11, -12]);
            assert_eq!(e.weights, vec![2.5]);
            assert_eq!(e.momentum_unit, MomentumUnit::MeV);
            assert_eq!(e.length_unit, LengthUnit::Cm);
            assert_eq!(e.pdf.as_ref().unwrap().pdf_id, None);
            assert_eq!(e.cross_section.as_ref().unwrap().value, vec![1.5]);
        }
        assert_eq!(n, 3);
        assert_eq!(r.run_info().format_version, "2.06.09");
        assert_eq!(r.run_info().total_cross_section(), Some((1.5, 0.5)));
    }

    /// Names run to the next `"`, backslashes and all, as HepMC 2.06 and
    /// HepMC3 (pyhepmc) read them: a `\\` is two backslashes, not an escape
    /// (before, `\\` and `\"` were undone, so what HepMC wrote as `a\\b`
    /// read as `a\b`, and a name ending in `\` swallowed its closing quote).
    #[test]
    fn weight_names_quoted_without_escapes() {
        let text = format!(
            "{HEAD}E 1 -1 -1 -1 -1 0 0 0 0 0 0 4 1 2 3 4\nN 4 \"a b \" \"two\\\\\" \"back\\slash\\x\" \"end\\\"\n\
             E 2 -1 -1 -1 -1 0 0 0 0 0 0 1 1\nN 1 \"only\"\n"
        );
        let mut r = Reader::new(text.as_bytes(), "t").unwrap();
        let mut e = Event::new();
        assert!(r.read_event(&mut e).unwrap());
        assert_eq!(
            r.run_info().weight_names,
            vec!["a b ", "two\\\\", "back\\slash\\x", "end\\"]
        );
        assert!(r.read_event(&mut e).unwrap());
        assert_eq!(r.run_info().weight_names, vec!["only"]);
        let msg = err_of(&format!(
            "{HEAD}E 1 -1 -1 -1 -1 0 0 0 0 0 0 2 1 2\nN 2 \"a\"\n"
        ));
        assert!(
            msg.contains("missing field: expected a quoted weight name"),
            "{msg}"
        );
        // `\"` is no escape: the name ends there, and text follows its quote.
        let msg = err_of(&format!(
            "{HEAD}E 1 -1 -1 -1 -1 0 0 0 0 0 0 1 1\nN 1 \"q\\\"uote\"\n"
        ));
        assert!(
            msg.contains("a closing quote must be followed by a space"),
            "{msg}"
        );
    }

    /// An `N` line names as many weights as its event carries (HepMC 2.06
    /// stops reading otherwise: `GenEvent::read_weight_names` sets badbit),
    /// and an event without one carries as many as the names in force, or
    /// none: the writers never have to drop or invent a name (they wrote
    /// `N 1 "Weight"` for `N 2 "Weight" "x"`, or `w1` for a second weight, and
    /// HepMC3 output whose events had fewer weights than names, which its
    /// own reader refused).
    #[test]
    fn weight_names_and_weights_agree() {
        let e = |n: u64, w: &str| format!("E {n} -1 -1 -1 -1 0 0 0 0 0 0 {w}\n");
        let msg = err_of(&format!("{HEAD}{}N 2 \"Weight\" \"x\"\n", e(1, "1 0.5")));
        assert_eq!(
            msg,
            "t.hepmc:4 (event 1): N line: it names 2 weights, but the event has 1 (E line 3)"
        );
        let msg = err_of(&format!("{HEAD}{}N 1 \"Weight\"\n", e(1, "2 0.5 0.25")));
        assert_eq!(
            msg,
            "t.hepmc:4 (event 1): N line: it names 1 weights, but the event has 2 (E line 3)"
        );
        // no N line: the names of the latest one, for as many weights (or none)
        let named = format!("{HEAD}{}N 2 \"a\" \"b\"\n", e(1, "2 1 2"));
        let evs = read_all(&format!("{named}{}{}", e(2, "2 3 4"), e(3, "0"))).unwrap();
        assert_eq!(evs.len(), 3);
        let msg = err_of(&format!("{named}{}", e(2, "1 3")));
        assert_eq!(
            msg,
            "t.hepmc:5 (event 2): E line: the event has 1 weights and no N line, but the weight names in force (the latest N line's) are 2: [\"a\", \"b\"]; HepMC2 needs one name per weight"
        );
        // weights never named (files before HepMC 2.06 have no N lines)
        assert_eq!(
            read_all(&format!("{HEAD}{}{}", e(1, "1 1"), e(2, "3 1 2 3")))
                .unwrap()
                .len(),
            2
        );
    }

    #[test]
    fn headerless_and_hepmc3_inputs() {
        let evs = read_all("E 1 -1 -1 -1 -1 0 0 0 0 0 0 0\n").unwrap();
        assert_eq!(evs.len(), 1);
        let msg = match Reader::new(
            &b"HepMC::Version 3.02.05\nHepMC::Asciiv3-START_EVENT_LISTING\n"[..],
            "x.hepmc",
        ) {
            Err(e) => e.to_string(),
            Ok(_) => panic!("HepMC3 accepted"),
        };
        assert!(
            msg.contains("x.hepmc:2") && msg.contains("HepMC3 (Asciiv3)"),
            "{msg}"
        );
        assert!(matches!(
            Reader::new(&b""[..], "e"),
            Err(Error::Truncated { .. })
        ));
    }

    /// An `E` line naming a signal vertex or beam the event does not have is refused at
    /// that line (it was read as none and counted, silently: the README refuses every
    /// reference to a missing object); 0 stays "none".
    #[test]
    fn dangling_e_line_references_are_refused() {
        let body = "V -1 0 0 0 0 0 0 1 0\nP 10001 22 0 0 1 1 0 1 0 0 0 0\n";
        let read = |refs: &str| {
            let text = format!("{HEAD}E 1 -1 -1 -1 -1 0 {refs} 0 0\n{body}");
            let mut r = Reader::new(text.as_bytes(), "t").unwrap();
            let mut e = Event::new();
            r.read_event(&mut e).map(|_| e).map_err(|e| e.to_string())
        };
        for (refs, want) in [
            ("-7 1 0 0", "signal vertex barcode -7"),
            ("-1 1 10005 0", "beam 1 barcode 10005"),
            ("0 1 10001 10006", "beam 2 barcode 10006"),
        ] {
            let msg = read(refs).expect_err(refs);
            assert!(msg.contains("t:3 (event 1)") && msg.contains(want), "{msg}");
        }
        let e = read("-1 1 10001 0").unwrap();
        assert_eq!(e.signal_vertex, Some(VertexId(0)));
        assert_eq!(e.beams, [Some(ParticleId(0)), None]);
        let e = read("0 1 0 0").unwrap();
        assert_eq!((e.signal_vertex, e.beams), (None, [None, None]));
    }

    /// The events of `r`, shown.
    fn events_of<R: BufRead>(r: R) -> Vec<String> {
        let mut r = Reader::new(r, "t").unwrap();
        shown(|e| r.read_event(e))
    }

    /// P and V lines are parsed where they stand in the line buffer unless a
    /// line is cut by its end (or is not well formed): the events must not
    /// depend on where reads cut the lines, nor on CRLF line ends or blanks
    /// at the line ends, which the in-place path handles too.
    #[test]
    fn events_do_not_depend_on_where_reads_cut_the_lines() {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/fixtures/scalar_m2000_gg.hepmc2.gz"
        );
        let mut text = Vec::new();
        std::io::Read::read_to_end(
            &mut crate::io::input::open(path).expect("fixture").reader,
            &mut text,
        )
        .unwrap();
        // the first five events
        let cut = text
            .windows(3)
            .enumerate()
            .filter(|(_, w)| *w == b"\nE ")
            .nth(5)
            .map(|(i, _)| i + 1)
            .unwrap();
        let mut text = text[..cut].to_vec();
        text.extend_from_slice(END);
        text.push(b'\n');
        let whole = same_events_however_cut(&text, &|r| events_of(r));
        assert_eq!(whole.len(), 5);
        let blanks: Vec<u8> = text
            .iter()
            .flat_map(|&b| {
                if b == b'\n' {
                    vec![b' ', b'\t', b'\n']
                } else {
                    vec![b]
                }
            })
            .collect();
        assert!(events_of(&blanks[..]) == whole, "blanks at the line ends");
    }

    /// Two reads, the first of `first` bytes: every line cut at every place.
    #[test]
    fn events_do_not_depend_on_where_one_read_ends() {
        let text = format!(
            "{HEAD}E 7 -1 -1 -1 -1 0 -2 2 10001 10002 0 1 1.5\nN 1 \"nominal\"\nU GEV MM\n\
             V -1 0 0 0 0 0 0 1 0\nP 10001 2212 0 0 6500 6500 0.938 4 0 0 -2 0\n\
             V -2 11 1.5 -2.25e-3 0 3 1 2 0\nP 10002 21 0 0 868.1918463931057 868.1918463931057 0 21 0 0 -2 2 1 101 2 102\n\
             P 10003 35 0 0 -286.37037102166335 2022.754063807875 2002.3800871093847 62 0 0 0 0\n\
             P 10004 -2 1e-3 2 3 4 0.33 1 0.5 0.25 0 1 1 501\n\
             E 8 -1 -1 -1 -1 0 0 0 0 0 0 1 2\n{}\n",
            std::str::from_utf8(END).unwrap()
        );
        let whole = events_of(text.as_bytes());
        assert_eq!(whole.len(), 2);
        for first in 1..text.len() {
            let cut = events_of(two_reads(text.as_bytes(), first));
            assert!(cut == whole, "first read of {first} bytes");
        }
    }
}
