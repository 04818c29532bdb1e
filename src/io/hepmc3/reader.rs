//! HepMC3 Asciiv3 reader (the rules it follows are in the [module docs](super)).

use super::{unescape, END, START, START_OLD};
use crate::error::{Error, Position, Result};
use crate::event::{
    Attribute, AttributeTarget, CrossSection, Event, LengthUnit, MomentumUnit, Particle,
    ParticleId, PdfInfo, RunInfo, Tool, Vertex, VertexId,
};
use crate::io::text::{
    is_space, parse_f64, parse_i32, parse_i64, show, Fields, LineFields, LineReader,
};
use crate::kinematics::FourVector;
use std::collections::HashMap;
use std::io::BufRead;
use std::ops::Range;

/// No link.
const NONE: u32 = u32::MAX;
/// Tag of a parent code that names an implicit vertex (else an explicit one).
const IMPLICIT: u32 = 1 << 31;
/// Largest count an `E` line may declare (HepMC3 counts in `int`).
const MAX_COUNT: usize = i32::MAX as usize;

/// Streaming reader of HepMC3 Asciiv3 text.
///
/// ```
/// use quirk_merge::io::hepmc3::Reader;
/// use quirk_merge::Event;
/// let text = "HepMC::Version 3.02.06\nHepMC::Asciiv3-START_EVENT_LISTING\nW nominal\n\
///             E 7 1 3\nU GEV MM\nW 2.5\nA 1 flow1 501\n\
///             P 1 0 21 0 0 10 10 0 4\nP 2 0 21 0 0 -10 10 0 4\n\
///             V -1 0 [1,2]\nP 3 -1 25 0 0 0 20 20 1\nHepMC::Asciiv3-END_EVENT_LISTING\n";
/// let mut reader = Reader::new(text.as_bytes(), "inline")?;
/// assert_eq!(reader.run_info().weight_names, ["nominal"]);
/// let mut event = Event::new();
/// assert!(reader.read_event(&mut event)?);
/// assert_eq!((event.number, event.weights[0]), (7, 2.5));
/// assert_eq!(event.particles[0].flow(1), Some(501));
/// assert!(!reader.read_event(&mut event)?);
/// # Ok::<(), quirk_merge::Error>(())
/// ```
pub struct Reader<R> {
    lines: LineReader<R>,
    run: RunInfo,
    /// Boxed: large, and kept out of `AnyReader`'s size.
    links: Box<Links>,
    events: u64,
    /// The last line was the end marker: only a new listing (or nothing) may follow.
    after_footer: bool,
    /// An error was returned: no more events.
    failed: bool,
    /// Whitespace-separated reading of a names line that had a single name
    /// with spaces, kept until the first event's weights decide.
    ws_names: Option<Vec<String>>,
    /// Changes of the run information and listing state (see [`Reader::names_generation`]).
    generation: u64,
    /// Weight names that run information between events replaced, and the
    /// `W` line that did: for the next event, then (`names_change_read`) for
    /// the event last read (see [`Reader::names_change`]).
    names_change: Option<(Vec<String>, u64)>,
    names_change_read: bool,
    /// A change from a [`Snapshot`], its line counted back from where the
    /// next piece starts (set by [`Reader::reset_fragment`]).
    names_change_behind: Option<(Vec<String>, u64)>,
}

/// The state of a [`Reader`] between two events ([`Reader::snapshot`]).
#[derive(Clone)]
pub struct Snapshot {
    run: RunInfo,
    after_footer: bool,
    ws_names: Option<Vec<String>>,
    /// A change of the weight names for the next event (run lines read
    /// after the last one), its `W` line given as the number of lines read
    /// after it: the line numbers of a piece are known for certain only
    /// where the next piece starts.
    names_change: Option<(Vec<String>, u64)>,
}

impl Reader<std::io::Empty> {
    /// A reader of pieces of an input ([`Reader::reset_fragment`]) in the
    /// state another reader of it was in.
    pub fn fragments(source: &str, snapshot: &Snapshot) -> Self {
        Self::with_snapshot(std::io::empty(), source, snapshot)
    }
}

impl<R: BufRead> Reader<R> {
    /// A reader of the rest of an input, `inner`, which starts where a
    /// piece would ([`Reader::reset_fragment`]): `line` lines and `events`
    /// events into the input, in the state `snapshot`.
    pub fn resume(inner: R, source: &str, snapshot: &Snapshot, line: u64, events: u64) -> Self {
        let mut reader = Self::with_snapshot(inner, source, snapshot);
        reader.lines.set_lines_before(line);
        reader.start_at(line, events);
        reader
    }

    fn with_snapshot(inner: R, source: &str, snapshot: &Snapshot) -> Self {
        Reader {
            lines: LineReader::new(inner, source),
            run: snapshot.run.clone(),
            links: Box::default(),
            events: 0,
            after_footer: snapshot.after_footer,
            failed: false,
            ws_names: snapshot.ws_names.clone(),
            generation: 0,
            names_change: None,
            names_change_read: false,
            names_change_behind: snapshot.names_change.clone(),
        }
    }
}

impl<R: BufRead> Reader<R> {
    /// Read the header (`HepMC::Version`, the start marker) and the run
    /// information of `inner`; `source` names the input in errors.
    pub fn new(inner: R, source: &str) -> Result<Self> {
        let mut reader = Reader {
            lines: LineReader::new(inner, source),
            run: RunInfo::default(),
            links: Box::default(),
            events: 0,
            after_footer: false,
            failed: false,
            ws_names: None,
            generation: 0,
            names_change: None,
            names_change_read: false,
            names_change_behind: None,
        };
        reader.read_header()?;
        reader.read_run_info(false)?;
        Ok(reader)
    }

    /// What later events are read with ([`Reader::fragments`]).
    pub fn snapshot(&self) -> Snapshot {
        Snapshot {
            run: self.run.clone(),
            after_footer: self.after_footer,
            ws_names: self.ws_names.clone(),
            names_change: self
                .names_change
                .as_ref()
                .filter(|_| !self.names_change_read)
                .map(|(before, line)| {
                    (
                        before.clone(),
                        self.lines.lines_consumed().saturating_sub(*line),
                    )
                }),
        }
    }

    /// When run information before the event last read replaced weight
    /// names (a `W` line between events naming other weights than those in
    /// force): those names and where the change is (the `W` line, the
    /// event). Names given where there were none are no change.
    pub fn names_change(&self) -> Option<(&[String], Position)> {
        let (before, line) = self
            .names_change
            .as_ref()
            .filter(|_| self.names_change_read)?;
        let pos = Position {
            source: self.lines.source().clone(),
            line: *line,
            event: self.events,
        };
        Some((before.as_slice(), pos))
    }

    /// Grows whenever the run information or the listing state change (run
    /// lines between events, markers, weight names decided by the first
    /// event): equal before and after an event that left them as they were.
    pub fn names_generation(&self) -> u64 {
        self.generation
    }

    /// Lines read so far, a line pushed back not counted (where the bytes of
    /// [`Reader::into_inner`] start).
    pub fn lines_consumed(&self) -> u64 {
        self.lines.lines_consumed()
    }

    /// Bytes of the current piece read so far (see [`Reader::reset_fragment`]).
    pub fn fragment_consumed(&self) -> usize {
        self.lines.bytes_consumed()
    }

    /// Give back the underlying reader, with the bytes read ahead but not
    /// yet parsed in front of it.
    pub fn into_inner(self) -> std::io::Chain<std::io::Cursor<Vec<u8>>, R> {
        self.lines.into_inner()
    }

    /// Read the piece `fragment` of an input next: it starts at a line start
    /// between events, `events` events into the input. Lines and events are
    /// numbered as in the whole input.
    pub fn reset_fragment(&mut self, fragment: crate::io::text::Fragment, events: u64) {
        let line = fragment.line;
        self.lines.reset_fragment(fragment);
        self.start_at(line, events);
    }

    /// Go on `line` lines and `events` events into the input.
    fn start_at(&mut self, line: u64, events: u64) {
        if let Some((before, behind)) = self.names_change_behind.take() {
            self.names_change = Some((before, line.saturating_sub(behind)));
        }
        self.lines.event = events;
        self.events = events;
        self.failed = false;
    }

    /// The buffer of the last fragment, for reuse.
    pub fn take_fragment(&mut self) -> Vec<u8> {
        self.lines.take_fragment()
    }

    /// Run information: weight names, tools, run attributes, the file's version.
    pub fn run_info(&self) -> &RunInfo {
        &self.run
    }

    /// The underlying reader.
    pub fn get_ref(&self) -> &R {
        self.lines.get_ref()
    }

    /// Read the next event into `event`; `Ok(false)` at the end of input.
    ///
    /// After an error the reader stops: later calls return an error too.
    pub fn read_event(&mut self, event: &mut Event) -> Result<bool> {
        event.clear();
        if self.failed {
            return Err(self
                .lines
                .error("no more events: reading stopped at an earlier error"));
        }
        if std::mem::take(&mut self.names_change_read) {
            self.names_change = None;
        }
        let result = self.read_event_inner(event);
        match result {
            Ok(true) => self.names_change_read = self.names_change.is_some(),
            Ok(false) => {}
            Err(_) => self.failed = true,
        }
        result
    }

    fn read_header(&mut self) -> Result<()> {
        let mut version_seen = false;
        loop {
            if self.lines.next_line()?.is_none() {
                return Err(self.lines.truncated(format!(
                    "no HepMC3 header: expected 'HepMC::Version' and '{START}'"
                )));
            }
            let line = self.lines.current();
            if line.trim_ascii().is_empty() {
                continue;
            }
            if let Some(v) = line.strip_prefix(b"HepMC::Version") {
                if version_seen {
                    return Err(self
                        .lines
                        .error(format!("second 'HepMC::Version' line, expected '{START}'")));
                }
                let Ok(version) = std::str::from_utf8(v.trim_ascii()) else {
                    return Err(self.lines.not_utf8());
                };
                self.run.format_version = version.to_string();
                version_seen = true;
                continue;
            }
            let line = line.trim_ascii_end();
            if line == START.as_bytes() || line == START_OLD.as_bytes() {
                return Ok(());
            }
            return Err(self.lines.error(format!(
                "expected the HepMC3 header ('HepMC::Version ...', then '{START}'), found '{}'",
                show(line)
            )));
        }
    }

    /// Read `W`, `T` and run `A` lines up to the next other line (pushed back).
    /// `fresh`: these lines start a new run-information block that replaces the current one.
    fn read_run_info(&mut self, fresh: bool) -> Result<()> {
        let mut fresh = fresh;
        // the names in force before this block replaced the run information
        let mut replaced: Option<Vec<String>> = None;
        while self.lines.next_line()?.is_some() {
            let line = self.lines.current();
            if line.trim_ascii().is_empty() {
                continue;
            }
            let kind = record_type(line);
            if !matches!(kind, Some(b'W' | b'T' | b'A')) {
                self.lines.push_back();
                return Ok(());
            }
            self.generation += 1;
            if fresh {
                let version = std::mem::take(&mut self.run.format_version);
                replaced = Some(std::mem::take(&mut self.run.weight_names));
                self.run = RunInfo {
                    format_version: version,
                    ..RunInfo::default()
                };
                self.ws_names = None;
                fresh = false;
            }
            let value = line.get(2..).unwrap_or_default();
            match kind {
                Some(b'W') => {
                    let Some(names) = unescape(value) else {
                        return Err(self.lines.not_utf8());
                    };
                    self.run.weight_names = names.split('\n').map(str::to_string).collect();
                    if names.is_empty() {
                        self.run.weight_names.clear();
                    }
                    self.ws_names = None;
                    if let Some((a, b)) = crate::io::duplicate_weight_name(&self.run.weight_names) {
                        return Err(self.lines.error(duplicate_names(
                            a,
                            b,
                            &self.run.weight_names[b],
                        )));
                    }
                    if self.run.weight_names.len() == 1 && names.split_whitespace().nth(1).is_some()
                    {
                        self.ws_names =
                            Some(names.split_whitespace().map(str::to_string).collect());
                    }
                    if let Some(before) = replaced.as_ref() {
                        if !before.is_empty()
                            && *before != self.run.weight_names
                            && self.names_change.is_none()
                        {
                            self.names_change = Some((before.clone(), self.lines.line_number()));
                        }
                    }
                }
                Some(b'T') => {
                    let Some(text) = unescape(value) else {
                        return Err(self.lines.not_utf8());
                    };
                    let mut parts = text.splitn(3, '\n');
                    self.run.tools.push(Tool {
                        name: parts.next().unwrap_or_default().to_string(),
                        version: parts.next().unwrap_or_default().to_string(),
                        description: parts.next().unwrap_or_default().to_string(),
                    });
                }
                _ => {
                    let (name, value) = name_and_value(&line[1..]);
                    if name.is_empty() {
                        return Err(self
                            .lines
                            .error("run attribute without a name: expected 'A name value'"));
                    }
                    let (Ok(name), Some(value)) = (std::str::from_utf8(name), unescape(value))
                    else {
                        return Err(self.lines.not_utf8());
                    };
                    self.run.attributes.push((name.to_string(), value));
                }
            }
        }
        Ok(())
    }

    fn read_event_inner(&mut self, event: &mut Event) -> Result<bool> {
        // Find the E line, reading run information and listing markers on the way.
        loop {
            if self.lines.next_line()?.is_none() {
                return Ok(false);
            }
            let line = self.lines.current();
            if line.trim_ascii().is_empty() {
                continue;
            }
            if line.starts_with(b"HepMC::") {
                self.marker()?;
                continue;
            }
            if self.after_footer {
                return Err(self.lines.error(format!(
                    "'{}' after '{END}': expected a new HepMC3 header or the end of input",
                    show(line)
                )));
            }
            match record_type(line) {
                Some(b'E') => {
                    if self.lines.beyond_fragment() {
                        // the next piece's first event: the end of this one
                        self.lines.push_back();
                        return Ok(false);
                    }
                    break;
                }
                Some(b'W' | b'T' | b'A') => {
                    self.lines.push_back();
                    self.read_run_info(true)?;
                }
                _ => {
                    return Err(self.lines.error(format!(
                        "expected an event ('E' line), found '{}'",
                        show(line)
                    )))
                }
            }
        }
        self.events += 1;
        self.lines.event = self.events;
        self.parse_event_line(event)?;

        let mut at_end = false;
        loop {
            // the common case, a P line: found and parsed in one pass
            if let Some(fields) = self.particle_in_place() {
                self.links.lines += 1;
                self.place_particle(event, fields)?;
                continue;
            }
            if self.vertex_in_place() {
                self.links.lines += 1;
                continue;
            }
            if self.lines.next_line()?.is_none() {
                at_end = true;
                break;
            }
            let line = self.lines.current();
            self.links.lines += 1;
            let kind = record_type(line);
            match kind {
                Some(b'P') => self.parse_particle(event)?,
                Some(b'V') => self.parse_vertex()?,
                Some(b'A') => {
                    if !self.parse_attribute()? {
                        // `A name value`: run information follows the event, if it is complete
                        if !self.links.complete(event) {
                            let target = Fields::new(&self.lines.current()[1..]).next_token().unwrap_or_default();
                            let message = format!(
                                "expected the attribute target (an integer) after 'A', found '{}': a run attribute ('A name value') cannot come {}",
                                show(target),
                                self.links.inside(event)
                            );
                            return Err(self.lines.error(message));
                        }
                        self.lines.push_back();
                        break;
                    }
                }
                Some(b'W') if !self.links.weights_read && !self.links.body_started => self.parse_weights(event)?,
                Some(b'U') => self.parse_units(event)?,
                Some(b'W' | b'T') if !self.links.complete(event) => {
                    // run information (it ends the event) where the event still lacks lines
                    let what = if kind == Some(b'T') {
                        "a T line (a tool: run information)"
                    } else if self.links.weights_read {
                        "a second W line (weight names: run information)"
                    } else {
                        "a W line after the event's first V or P line (weight names: run information)"
                    };
                    let expected = if kind == Some(b'T') { "U, W, A, V and P" } else { "U, A, V and P" };
                    let message = format!("{what} {}: expected its {expected} lines", self.links.inside(event));
                    return Err(self.lines.error(message));
                }
                Some(b'E' | b'W' | b'T') => {
                    self.lines.push_back();
                    break;
                }
                _ if line.trim_ascii().is_empty() => {}
                _ if line.starts_with(b"HepMC::") => {
                    self.lines.push_back();
                    break;
                }
                _ => {
                    return Err(self.lines.error(format!(
                        "malformed line: expected a record letter (E, U, W, A, V, P, T) and a space, found '{}'",
                        show(line)
                    )))
                }
            }
        }
        self.finish_event(event, at_end)?;
        Ok(true)
    }

    /// A `HepMC::` line between events.
    fn marker(&mut self) -> Result<()> {
        self.generation += 1;
        let line = self.lines.current().trim_ascii_end();
        if line == END.as_bytes() {
            self.after_footer = true;
        } else if let Some(v) = line.strip_prefix(b"HepMC::Version") {
            let Ok(version) = std::str::from_utf8(v.trim_ascii()) else {
                return Err(self.lines.not_utf8());
            };
            self.run.format_version = version.to_string();
        } else if line == START.as_bytes() || line == START_OLD.as_bytes() {
            self.after_footer = false;
        } else {
            return Err(self.lines.error(format!(
                "unexpected line '{}' in a HepMC3 listing",
                show(line)
            )));
        }
        Ok(())
    }

    fn position_here(&self) -> Position {
        self.lines.position()
    }

    fn parse_event_line(&mut self, event: &mut Event) -> Result<()> {
        let pos = self.position_here();
        let err = |m: String| Error::Parse {
            pos: pos.clone(),
            message: m,
        };
        let line = self.lines.current();
        let mut f = LineFields::new(&line[1..], &err);
        event.number = f.i64("event number")?;
        let n_vertices = f.count("number of vertices")?;
        let n_particles = f.count("number of particles")?;
        if n_vertices > MAX_COUNT || n_particles > MAX_COUNT {
            return Err(err(format!(
                "the E line declares more than {MAX_COUNT} vertices or particles"
            )));
        }
        event.position = optional_position(&mut f, &err)?;
        // a vertex without `@` (or at `@ 0 0 0 0`) has no position of its own in HepMC3
        event.zero_position_unset = true;
        self.links.begin(n_vertices, n_particles, pos.line);
        // Grow with the data: the arenas keep their capacity between events anyway.
        event.particles.reserve(n_particles.min(1 << 12));
        Ok(())
    }

    fn parse_units(&mut self, event: &mut Event) -> Result<()> {
        let mut f = Fields::new(&self.lines.current()[1..]);
        event.momentum_unit = match f.next_token() {
            Some(b"GEV") => MomentumUnit::GeV,
            Some(b"MEV") => MomentumUnit::MeV,
            other => {
                let found = show(other.unwrap_or_default());
                return Err(self.lines.error(format!(
                    "expected the momentum unit GEV or MEV, found '{found}'"
                )));
            }
        };
        event.length_unit = match f.next_token() {
            Some(b"MM") => LengthUnit::Mm,
            Some(b"CM") => LengthUnit::Cm,
            other => {
                let found = show(other.unwrap_or_default());
                return Err(self.lines.error(format!(
                    "expected the length unit MM or CM, found '{found}'"
                )));
            }
        };
        if let Some(t) = f.next_token() {
            return Err(self
                .lines
                .error(format!("unexpected field '{}' after the units", show(t))));
        }
        Ok(())
    }

    fn parse_weights(&mut self, event: &mut Event) -> Result<()> {
        self.links.weights_read = true;
        for t in Fields::new(&self.lines.current()[1..]) {
            match parse_f64(t) {
                Some(w) => event.weights.push(w),
                None => {
                    return Err(self
                        .lines
                        .error(format!("expected a weight (a number), found '{}'", show(t))))
                }
            }
        }
        if let Some(names) = self.ws_names.take() {
            self.generation += 1;
            if event.weights.len() == names.len()
                && event.weights.len() != self.run.weight_names.len()
            {
                if let Some((a, b)) = crate::io::duplicate_weight_name(&names) {
                    // (the names line is the run's, before this event)
                    return Err(self.lines.error(duplicate_names(a, b, &names[b])));
                }
                self.run.weight_names = names;
            }
        }
        let declared = self.run.weight_names.len();
        if declared > 0 && event.weights.len() != declared {
            return Err(self.lines.error(format!(
                "the event has {} weights but the run declares {declared} weight names",
                event.weights.len()
            )));
        }
        Ok(())
    }

    fn parse_particle(&mut self, event: &mut Event) -> Result<()> {
        let line = self.lines.current();
        // The bulk of a file: numbers parsed in place; the strict field parser
        // runs only to say what is wrong with a line the fast path refuses.
        let fields = match fast_particle(&line[1..]) {
            Some(f) => f,
            None => self.slow_particle()?,
        };
        self.place_particle(event, fields)
    }

    /// The next line parsed where it stands in the line buffer when it is a
    /// `P` line the fast path takes (the line then taken); `None`, with nothing
    /// changed, for anything else, which the line-by-line path then reads (and
    /// reports) as it always does.
    #[inline]
    fn particle_in_place(&mut self) -> Option<ParticleFields> {
        let rest = self.lines.unread();
        if rest.len() < 2 || rest[0] != b'P' || !is_space(rest[1]) {
            return None;
        }
        let mut c = Cursor { s: rest, i: 1 };
        let fields = particle_fields(&mut c)?;
        c.skip_space();
        self.lines.take_found_line(c.i).then_some(fields)
    }

    /// The next line, when it is a `V` line of the usual form that would be
    /// read without error (`V id status [p1,p2,...]`, optionally `@ x y z t`),
    /// parsed where it stands in the line buffer and registered (the line then
    /// taken): true. Anything else, well-formed or not, leaves everything as it
    /// was (false): [`Reader::parse_vertex`] then reads it, and is the one that
    /// says what is wrong with a line.
    #[inline]
    fn vertex_in_place(&mut self) -> bool {
        let rest = self.lines.unread();
        if rest.len() < 2 || rest[0] != b'V' || !is_space(rest[1]) {
            return false;
        }
        let links = &mut self.links;
        let start = links.incoming.len();
        let mut c = Cursor { s: rest, i: 1 };
        let parsed = vertex_fields(&mut c, links);
        let taken = match parsed {
            Some(fields) => {
                c.skip_space();
                let k = fields.k;
                let fits = links.explicit_slot(k) == NONE
                    && links.vertex_room().is_none()
                    && links.incoming[start..]
                        .iter()
                        .all(|&q| q >= 1 && q as usize <= links.n_particles);
                (fits && self.lines.take_found_line(c.i)).then_some(fields)
            }
            None => None,
        };
        let Some(fields) = taken else {
            self.links.incoming.truncate(start);
            return false;
        };
        self.links.body_started = true;
        let line = self.lines.line_number();
        self.links
            .add_explicit(fields.k, fields.status, fields.position, start, line);
        true
    }

    /// Add the particle of a `P` line to the event, checking its id and parent.
    #[inline]
    fn place_particle(&mut self, event: &mut Event, fields: ParticleFields) -> Result<()> {
        let ParticleFields {
            id,
            parent,
            pdg_id,
            momentum,
            mass,
            status,
        } = fields;
        let err = |m: String| self.lines.error(m);
        let links = &mut self.links;
        links.body_started = true;
        let expected = event.particles.len() + 1;
        if expected > links.n_particles {
            return Err(err(format!(
                "more particles than the E line declares ({})",
                links.n_particles
            )));
        }
        if id != expected as i64 {
            return Err(err(format!(
                "particle id {id} out of order: expected {expected} (particles are numbered 1..n in order)"
            )));
        }
        let code = if parent == 0 {
            NONE
        } else if parent > 0 {
            if parent == id {
                return Err(err(format!("particle {id} names itself as its parent")));
            }
            if parent > id {
                return Err(err(format!(
                    "parent particle {parent} is not defined yet (a mother must come before its daughters)"
                )));
            }
            let mother = (parent - 1) as usize;
            let mut slot = links.implicit_of[mother];
            if slot == NONE {
                if let Some(m) = links.vertex_room() {
                    return Err(err(m));
                }
                slot = links.implicit.len() as u32;
                links.implicit.push(mother as u32);
                links.implicit_of[mother] = slot;
            }
            slot | IMPLICIT
        } else {
            let k = parent.unsigned_abs() as usize;
            if k > links.n_vertices {
                return Err(err(format!(
                    "parent vertex {parent} outside -1..-{} (the E line declares {} vertices)",
                    links.n_vertices, links.n_vertices
                )));
            }
            let slot = links.explicit_slot(k);
            if slot == NONE {
                return Err(err(format!(
                    "parent vertex {parent} is not defined yet (its V line must come before the particles it produces)"
                )));
            }
            slot
        };
        links.parent.push(code);
        links.implicit_of.push(NONE);
        event
            .particles
            .push(Particle::new(pdg_id, status, momentum, mass));
        Ok(())
    }

    /// The fields of a `P` line by the strict parser, or the error that names the bad field.
    #[cold]
    fn slow_particle(&self) -> Result<ParticleFields> {
        let err = |m: String| self.lines.error(m);
        let mut f = LineFields::new(&self.lines.current()[1..], &err);
        let id = f.i64("particle id")?;
        let parent = f.i64("parent (0, a particle id or a vertex id)")?;
        let pdg_id = f.i32("PDG id")?;
        let px = f.f64("px")?;
        let py = f.f64("py")?;
        let pz = f.f64("pz")?;
        let e = f.f64("energy")?;
        let mass = f.f64("mass")?;
        let status = f.i32("status")?;
        if let Some(t) = f.opt_token() {
            return Err(err(format!(
                "unexpected field '{}' after the status",
                show(t)
            )));
        }
        Ok(ParticleFields {
            id,
            parent,
            pdg_id,
            momentum: FourVector::new(px, py, pz, e),
            mass,
            status,
        })
    }

    fn parse_vertex(&mut self) -> Result<()> {
        let pos = self.position_here();
        let err = |m: String| Error::Parse {
            pos: pos.clone(),
            message: m,
        };
        let links = &mut self.links;
        links.body_started = true;
        let mut f = LineFields::new(&self.lines.current()[1..], &err);
        let id = f.i64("vertex id")?;
        if id >= 0 || id.unsigned_abs() as usize > links.n_vertices {
            return Err(err(format!(
                "vertex id {id} outside -1..-{} (the E line declares {} vertices)",
                links.n_vertices, links.n_vertices
            )));
        }
        let k = id.unsigned_abs() as usize;
        // HepMC3 3.0 wrote no status.
        let status = if f.rest().starts_with(b"[") {
            0
        } else {
            f.i32("vertex status")?
        };
        let rest = f.rest();
        let close = match memchr::memchr(b']', rest) {
            Some(c) if rest.first() == Some(&b'[') => c,
            _ => {
                return Err(err(
                    "expected the incoming particles as [p1,p2,...]".to_string()
                ))
            }
        };
        if links.explicit_slot(k) != NONE {
            return Err(err(format!("vertex {id} is defined twice")));
        }
        if let Some(m) = links.vertex_room() {
            return Err(err(m));
        }
        let start = links.incoming.len();
        let inner = &rest[1..close];
        if !inner.trim_ascii().is_empty() {
            for piece in inner.split(|&b| b == b',') {
                let q = match parse_i64(piece.trim_ascii()) {
                    Some(q) if q >= 1 && q as usize <= links.n_particles => q as usize,
                    _ => {
                        return Err(err(format!(
                            "incoming particle '{}' is not a particle id 1..{}",
                            show(piece.trim_ascii()),
                            links.n_particles
                        )))
                    }
                };
                links.incoming.push(q as u32);
            }
        }
        let mut after = LineFields::new(&rest[close + 1..], &err);
        let position = optional_position(&mut after, &err)?.unwrap_or(FourVector::ZERO);
        links.add_explicit(k, status, position, start, pos.line);
        Ok(())
    }

    /// An `A id name value` line; `Ok(false)` when it is a run attribute (`A name value`).
    fn parse_attribute(&mut self) -> Result<bool> {
        let line = self.lines.current();
        let mut f = Fields::new(&line[1..]);
        let Some(token) = f.next_token() else {
            return Ok(false);
        };
        let digits = token
            .strip_prefix(b"-")
            .or(token.strip_prefix(b"+"))
            .unwrap_or(token);
        let id = match parse_i64(token) {
            Some(id) => i32::try_from(id).ok(),
            None if !digits.is_empty() && digits.iter().all(u8::is_ascii_digit) => None,
            None => return Ok(false),
        };
        let Some(id) = id else {
            return Err(self.lines.error(format!(
                "attribute target {} out of range: expected a 32-bit integer (0 for the event, a particle id > 0, a vertex id < 0)",
                show(token)
            )));
        };
        let (name, value) = name_and_value(f.rest());
        if name.is_empty() {
            return Err(self
                .lines
                .error("attribute without a name: expected 'A id name value'"));
        }
        // Names and values are text (kept verbatim when not understood): refused here, at
        // their line, when they are not UTF-8. (A value is UTF-8 when its raw text is, and
        // may be when it is not: `\` can stand between the bytes of a character.)
        if !f.rest().is_ascii()
            && (std::str::from_utf8(name).is_err()
                || (std::str::from_utf8(value).is_err() && unescape(value).is_none()))
        {
            return Err(self.lines.not_utf8());
        }
        let links = &mut self.links;
        let name_start = links.attr_text.len();
        links.attr_text.extend_from_slice(name);
        let value_start = links.attr_text.len();
        links.attr_text.extend_from_slice(value);
        links.attrs.push(RawAttribute {
            id,
            name: name_start..value_start,
            value: value_start..links.attr_text.len(),
            line: self.lines.line_number(),
            flow: flow_index(name),
        });
        Ok(true)
    }

    /// Check the counts, build the links and attributes of the event.
    fn finish_event(&mut self, event: &mut Event, at_end: bool) -> Result<()> {
        let links = &mut self.links;
        let n_found_v = links.explicit.len() + links.implicit.len();
        if event.particles.len() != links.n_particles || n_found_v != links.n_vertices {
            let message = format!(
                "event {} (E line {}) declares {} vertices and {} particles, but has {} and {}",
                event.number,
                links.e_line,
                links.n_vertices,
                links.n_particles,
                n_found_v,
                event.particles.len()
            );
            return Err(if at_end {
                self.lines.truncated(message)
            } else {
                self.lines.error(message)
            });
        }
        let source = self.lines.source().clone();
        let events = self.events;
        let at = |line: u64, message: String| Error::Parse {
            pos: Position {
                source: source.clone(),
                line,
                event: events,
            },
            message,
        };
        links.build(event, &at)?;
        links.attributes(event, &at)?;
        set_beams(event);
        debug_assert_eq!(event.check_links(), Ok(()));
        Ok(())
    }
}

/// One `V` line.
struct ExplicitVertex {
    /// The id is `-k`.
    k: u32,
    status: i32,
    position: FourVector,
    /// Range in [`Links::incoming`].
    incoming: Range<usize>,
    line: u64,
}

/// One event `A` line, resolved at the end of the event.
struct RawAttribute {
    id: i32,
    name: Range<usize>,
    value: Range<usize>,
    line: u64,
    /// `flowN`: N, found once when the line is read.
    flow: Option<i32>,
}

/// The links of one event as read, resolved when the event is complete.
/// Reused between events.
#[derive(Default)]
struct Links {
    n_vertices: usize,
    n_particles: usize,
    e_line: u64,
    /// Lines read in this event, bounding how far `dense` may grow.
    lines: usize,
    weights_read: bool,
    body_started: bool,
    /// A `V` line listed a particle that came later: the cycle check is needed.
    forward: bool,
    explicit: Vec<ExplicitVertex>,
    /// Incoming particle ids (1-based) of all `V` lines.
    incoming: Vec<u32>,
    /// `dense[k - 1]`: the index in `explicit` of vertex `-k`, or NONE.
    dense: Vec<u32>,
    /// The same for ids too large for `dense`.
    sparse: HashMap<u32, u32>,
    /// Mother particle index of each implicit vertex, in creation order.
    implicit: Vec<u32>,
    /// Per particle: its implicit end vertex (index in `implicit`), or NONE.
    implicit_of: Vec<u32>,
    /// Per particle: NONE, an index in `explicit`, or `IMPLICIT | index in implicit`.
    parent: Vec<u32>,
    attrs: Vec<RawAttribute>,
    attr_text: Vec<u8>,
    // Scratch of `build`.
    taken: Vec<bool>,
    implicit_arena: Vec<u32>,
    explicit_arena: Vec<u32>,
    indegree: Vec<u32>,
    stack: Vec<u32>,
    seen: Vec<u8>,
    /// Scratch of `attributes`: each attribute's target, and whether it was understood.
    targets: Vec<(AttributeTarget, bool)>,
    /// Scratch of `attributes`: the order in which they are resolved.
    order: Vec<usize>,
}

/// Bits of [`Links::seen`] and of the event-level mask: which understood attributes were set.
mod seen {
    pub const THETA: u8 = 1;
    pub const PHI: u8 = 2;
    pub const SPIN: u8 = 4;
    pub const LIFETIME: u8 = 8;
    pub const WEIGHTS: u8 = 16;
    pub const RANDOM: u16 = 1;
    pub const SCALE: u16 = 2;
    pub const AQCD: u16 = 4;
    pub const AQED: u16 = 8;
    pub const MPI: u16 = 16;
    pub const PROCESS: u16 = 32;
    pub const SIGNAL: u16 = 64;
    pub const XS: u16 = 128;
    pub const PDF: u16 = 256;
    pub const HEAVY_ION: u16 = 512;
}

impl Links {
    /// The event has the vertices and particles its `E` line declares.
    fn complete(&self, event: &Event) -> bool {
        event.particles.len() == self.n_particles
            && self.explicit.len() + self.implicit.len() == self.n_vertices
    }

    /// "inside event 1 (E line 4), which declares .. and has .. so far", for
    /// errors at lines that cannot come before the event is complete.
    fn inside(&self, event: &Event) -> String {
        format!(
            "inside event {} (E line {}), which declares {} vertices and {} particles and has {} and {} so far",
            event.number,
            self.e_line,
            self.n_vertices,
            self.n_particles,
            self.explicit.len() + self.implicit.len(),
            event.particles.len()
        )
    }

    fn begin(&mut self, n_vertices: usize, n_particles: usize, e_line: u64) {
        for v in &self.explicit {
            if let Some(d) = self.dense.get_mut(v.k as usize - 1) {
                *d = NONE;
            }
        }
        self.sparse.clear();
        self.explicit.clear();
        self.incoming.clear();
        self.implicit.clear();
        self.implicit_of.clear();
        self.parent.clear();
        self.attrs.clear();
        self.attr_text.clear();
        self.n_vertices = n_vertices;
        self.n_particles = n_particles;
        self.e_line = e_line;
        self.lines = 1;
        self.weights_read = false;
        self.body_started = false;
        self.forward = false;
    }

    fn explicit_slot(&self, k: usize) -> u32 {
        let d = self.dense.get(k - 1).copied().unwrap_or(NONE);
        if d == NONE && !self.sparse.is_empty() {
            return self.sparse.get(&(k as u32)).copied().unwrap_or(NONE);
        }
        d
    }

    /// Register vertex `-k` of a `V` line read at `line`, whose incoming
    /// particles are `incoming[start..]`; a particle listed before its `P`
    /// line makes the cycle check needed.
    fn add_explicit(
        &mut self,
        k: usize,
        status: i32,
        position: FourVector,
        start: usize,
        line: u64,
    ) {
        if self.incoming[start..]
            .iter()
            .any(|&q| q as usize > self.parent.len())
        {
            self.forward = true;
        }
        let slot = self.explicit.len() as u32;
        self.explicit.push(ExplicitVertex {
            k: k as u32,
            status,
            position,
            incoming: start..self.incoming.len(),
            line,
        });
        self.set_explicit_slot(k, slot);
    }

    fn set_explicit_slot(&mut self, k: usize, slot: u32) {
        if k > self.dense.len() {
            // Grow with what was read, never with what a line claims.
            if k > (1 << 16) + 2 * self.lines {
                self.sparse.insert(k as u32, slot);
                return;
            }
            self.dense.resize(k, NONE);
        }
        self.dense[k - 1] = slot;
    }

    /// Why no vertex may be added, if so.
    fn vertex_room(&self) -> Option<String> {
        (self.explicit.len() + self.implicit.len() >= self.n_vertices).then(|| {
            format!(
                "more vertices (explicit and implicit) than the E line declares ({})",
                self.n_vertices
            )
        })
    }

    /// Fill the vertex arena and all links.
    fn build(&mut self, event: &mut Event, at: &dyn Fn(u64, String) -> Error) -> Result<()> {
        let nv = self.n_vertices;
        let np = event.particles.len();
        // Vertex -k goes to slot k-1; implicit vertices fill the unused ids in creation order.
        self.taken.clear();
        self.taken.resize(nv, false);
        self.explicit_arena.clear();
        for v in &self.explicit {
            self.taken[v.k as usize - 1] = true;
            self.explicit_arena.push(v.k - 1);
        }
        self.implicit_arena.clear();
        self.implicit_arena.extend(
            self.taken
                .iter()
                .enumerate()
                .filter(|(_, &t)| !t)
                .map(|(i, _)| i as u32),
        );
        event.vertices.resize_with(nv, Vertex::default);

        for v in &self.explicit {
            let a = v.k as usize - 1;
            let vertex = &mut event.vertices[a];
            vertex.status = v.status;
            vertex.position = v.position;
            for &q in &self.incoming[v.incoming.clone()] {
                let p = q as usize - 1;
                if p >= np {
                    return Err(at(
                        v.line,
                        format!(
                            "vertex -{}: incoming particle {q} does not exist (the event has {np})",
                            v.k
                        ),
                    ));
                }
                let particle = &mut event.particles[p];
                if let Some(other) = particle.end_vertex {
                    return Err(at(
                        v.line,
                        format!(
                            "particle {q} is an incoming particle of vertex -{} and of vertex -{}",
                            other.0 + 1,
                            v.k
                        ),
                    ));
                }
                particle.end_vertex = Some(VertexId(a as u32));
                vertex.incoming.push(ParticleId(p as u32));
            }
        }
        for (i, &mother) in self.implicit.iter().enumerate() {
            let a = self.implicit_arena[i];
            let particle = &mut event.particles[mother as usize];
            if let Some(other) = particle.end_vertex {
                let line = self
                    .explicit
                    .iter()
                    .find(|v| v.k == other.0 + 1)
                    .map_or(0, |v| v.line);
                return Err(at(
                    line,
                    format!(
                        "particle {} ends in vertex -{} and is also the parent of other particles (an implicit vertex)",
                        mother + 1,
                        other.0 + 1
                    ),
                ));
            }
            particle.end_vertex = Some(VertexId(a));
            event.vertices[a as usize].incoming.push(ParticleId(mother));
        }
        for (p, &code) in self.parent.iter().enumerate() {
            if code == NONE {
                continue;
            }
            let a = if code & IMPLICIT != 0 {
                self.implicit_arena[(code & !IMPLICIT) as usize]
            } else {
                self.explicit_arena[code as usize]
            };
            event.vertices[a as usize]
                .outgoing
                .push(ParticleId(p as u32));
            event.particles[p].production_vertex = Some(VertexId(a));
        }
        if self.forward {
            self.check_acyclic(event, at)?;
        }
        Ok(())
    }

    /// Only needed when a `V` line listed later particles: otherwise file order is topological.
    fn check_acyclic(&mut self, event: &Event, at: &dyn Fn(u64, String) -> Error) -> Result<()> {
        self.indegree.clear();
        self.stack.clear();
        for (a, v) in event.vertices.iter().enumerate() {
            let d = v
                .incoming
                .iter()
                .filter(|p| event.particles[p.index()].production_vertex.is_some())
                .count() as u32;
            self.indegree.push(d);
            if d == 0 {
                self.stack.push(a as u32);
            }
        }
        let mut done = 0;
        while let Some(a) = self.stack.pop() {
            done += 1;
            for p in &event.vertices[a as usize].outgoing {
                if let Some(w) = event.particles[p.index()].end_vertex {
                    let d = &mut self.indegree[w.index()];
                    *d -= 1;
                    if *d == 0 {
                        self.stack.push(w.0);
                    }
                }
            }
        }
        // Sherpa's events have cycles, and say so: `A 0 cycles 1`.
        if done == event.vertices.len() || self.declares_cycles() {
            return Ok(());
        }
        let stuck = self
            .explicit
            .iter()
            .find(|v| self.indegree[v.k as usize - 1] > 0)
            .map_or((0, 0), |v| (v.line, v.k));
        Err(at(
            stuck.0,
            format!(
                "the particles and vertices form a cycle through vertex -{} (a particle would be its own ancestor) and the event does not declare cycles ('A 0 cycles 1')",
                stuck.1
            ),
        ))
    }

    /// The event has a nonzero `cycles` attribute: its last copy, the one that counts (see
    /// [`Self::attributes`]; an earlier nonzero copy overridden by `cycles 0` declared them).
    fn declares_cycles(&self) -> bool {
        self.attrs
            .iter()
            .rev()
            .find(|a| a.id == 0 && &self.attr_text[a.name.clone()] == b"cycles")
            .is_some_and(|a| {
                single(&self.attr_text[a.value.clone()], parse_i64).is_some_and(|c| c != 0)
            })
    }

    /// Resolve the attributes: understood ones into the model, the rest verbatim.
    ///
    /// An attribute given several times for one object (the event, a particle, a vertex)
    /// counts once, with its last copy, understood when that copy parses and kept verbatim
    /// otherwise; the copies before it are dropped: HepMC3's reader keeps one value per name
    /// and object, the last one read (pyhepmc reads `alphaQCD 0.1` then `0.2` as 0.2). (Kept
    /// verbatim, earlier copies would come back as the understood value when that value is
    /// not written, e.g. theta 0, and every read and write would lose one more copy: found
    /// by the hepmc3 fuzz target.)
    fn attributes(&mut self, event: &mut Event, at: &dyn Fn(u64, String) -> Error) -> Result<()> {
        if self.attrs.is_empty() {
            return Ok(());
        }
        let np = event.particles.len();
        let nv = event.vertices.len();
        self.seen.clear();
        self.seen.resize(np + nv, 0);
        self.targets.clear();
        for a in &self.attrs {
            let name = &self.attr_text[a.name.clone()];
            let target = if a.id == 0 {
                AttributeTarget::Event
            } else if a.id > 0 {
                if a.id as usize > np {
                    return Err(at(
                        a.line,
                        format!(
                            "attribute '{}' of particle {}, but the event has {np} particles",
                            show(name),
                            a.id
                        ),
                    ));
                }
                AttributeTarget::Particle(ParticleId(a.id as u32 - 1))
            } else {
                if a.id.unsigned_abs() as usize > nv {
                    return Err(at(
                        a.line,
                        format!(
                            "attribute '{}' of vertex {}, but the event has {nv} vertices",
                            show(name),
                            a.id
                        ),
                    ));
                }
                AttributeTarget::Vertex(VertexId(a.id.unsigned_abs() - 1))
            };
            self.targets.push((target, false));
        }
        // HepMC3 keeps one value per name and object, the last one read (GenEvent::add_attribute
        // replaces): the copies before the last of each (object, name) are dropped, whatever
        // they hold. A flow is named by its index (`flow1` and `flow01` are one flow here).
        let mut order = std::mem::take(&mut self.order);
        order.clear();
        order.extend(0..self.attrs.len());
        {
            let attrs = &self.attrs;
            let text = &self.attr_text;
            let key = |i: usize| {
                let a = &attrs[i];
                let name = if a.flow.is_some() {
                    &[][..]
                } else {
                    &text[a.name.clone()]
                };
                (a.id, a.flow, name)
            };
            order.sort_unstable_by(|&i, &j| key(i).cmp(&key(j)).then(j.cmp(&i)));
            for w in order.windows(2) {
                if key(w[0]) == key(w[1]) {
                    self.targets[w[1]].1 = true; // superseded: dropped, not kept verbatim
                }
            }
        }
        // The survivors in file order.
        order.clear();
        order.extend((0..self.attrs.len()).filter(|&i| !self.targets[i].1));
        let mut event_seen: u16 = 0;
        for &i in &order {
            let a = &self.attrs[i];
            let name = &self.attr_text[a.name.clone()];
            let raw = &self.attr_text[a.value.clone()];
            // Understood values are numbers: no escapes to undo unless a backslash is present.
            let unescaped;
            let value: &[u8] = if memchr::memchr(b'\\', raw).is_some() {
                // (UTF-8: checked at the A line)
                unescaped = unescape(raw).unwrap_or_default();
                unescaped.as_bytes()
            } else {
                raw
            };
            let (target, understood) = &mut self.targets[i];
            *understood = match *target {
                AttributeTarget::Event => event_attribute(event, &mut event_seen, name, value),
                AttributeTarget::Particle(p) => particle_attribute(
                    &mut event.particles[p.index()],
                    &mut self.seen[p.index()],
                    name,
                    a.flow,
                    value,
                ),
                AttributeTarget::Vertex(v) => vertex_attribute(
                    &mut event.vertices[v.index()],
                    &mut self.seen[np + v.index()],
                    name,
                    value,
                ),
            };
        }
        for (a, &(target, understood)) in self.attrs.iter().zip(&self.targets) {
            if !understood {
                event.attributes.push(Attribute {
                    target,
                    // (UTF-8, both: checked at the A line)
                    name: String::from_utf8_lossy(&self.attr_text[a.name.clone()]).into_owned(),
                    value: unescape(&self.attr_text[a.value.clone()]).unwrap_or_default(),
                });
            }
        }
        self.order = order;
        Ok(())
    }
}

/// Set an understood event attribute; false when it is not one (or does not parse, or is
/// `signal_vertex_id` after `signal_process_vertex` or the other way round).
fn event_attribute(event: &mut Event, seen_mask: &mut u16, name: &[u8], value: &[u8]) -> bool {
    let bit = match name {
        b"random_states" => seen::RANDOM,
        b"event_scale" => seen::SCALE,
        b"alphaQCD" => seen::AQCD,
        b"alphaQED" => seen::AQED,
        b"mpi" => seen::MPI,
        b"signal_process_id" => seen::PROCESS,
        b"signal_process_vertex" | b"signal_vertex_id" => seen::SIGNAL,
        b"GenCrossSection" => seen::XS,
        b"GenPdfInfo" => seen::PDF,
        b"GenHeavyIon" => seen::HEAVY_ION,
        _ => return false,
    };
    if *seen_mask & bit != 0 {
        return false;
    }
    let ok = match bit {
        seen::RANDOM => match numbers(value, parse_i64) {
            Some(v) => {
                event.random_states = v;
                true
            }
            None => false,
        },
        seen::SCALE => set(&mut event.scale, single(value, parse_f64)),
        seen::AQCD => set(&mut event.alpha_qcd, single(value, parse_f64)),
        seen::AQED => set(&mut event.alpha_qed, single(value, parse_f64)),
        seen::MPI => set(&mut event.mpi, single(value, parse_i32)),
        seen::PROCESS => set(&mut event.process_id, single(value, parse_i32)),
        seen::SIGNAL => {
            let vertex = single(value, parse_i32)
                .filter(|&v| v < 0 && v.unsigned_abs() as usize <= event.vertices.len())
                .map(|v| VertexId(v.unsigned_abs() - 1));
            set(&mut event.signal_vertex, vertex)
        }
        seen::XS => set(&mut event.cross_section, cross_section(value)),
        seen::HEAVY_ION => {
            // The HepMC2 fields fill `heavy_ion` (so HepMC2 output has its `H` line); the
            // attribute stays verbatim too unless it is exactly what the writer makes of
            // them, as HepMC3's later fields (centrality, spectators, ...) have no other home.
            let Some(fields) = heavy_ion_fields(value) else {
                return false;
            };
            let canonical = super::heavy_ion_attribute(&fields).as_bytes() == value;
            event.heavy_ion = Some(fields);
            *seen_mask |= bit;
            return canonical;
        }
        _ => set(&mut event.pdf, pdf_info(value)),
    };
    if ok {
        *seen_mask |= bit;
    }
    ok
}

/// The 13 HepMC2 `H` line fields of a `GenHeavyIon` value, as written: HepMC3's `v0` form
/// (what HepMC 3.1+ writes) and its older unversioned one (the 13 fields, then centrality).
/// The `v1` form lacks spectator counts and eccentricity, so it gives none (kept verbatim).
fn heavy_ion_fields(value: &[u8]) -> Option<String> {
    let text = std::str::from_utf8(value).ok()?;
    let mut tokens = text.split_ascii_whitespace().peekable();
    let versioned = tokens.peek()?.starts_with('v');
    if versioned && tokens.next() != Some("v0") {
        return None;
    }
    let fields: Vec<&str> = tokens.by_ref().take(13).collect();
    let ints_ok = fields.len() == 13 && fields[..9].iter().all(|t| t.parse::<i32>().is_ok());
    if !ints_ok
        || !fields[9..]
            .iter()
            .all(|t| parse_f64(t.as_bytes()).is_some())
    {
        return None;
    }
    if !versioned && tokens.next().is_none() {
        return None; // HepMC3 fails on an unversioned value without its centrality
    }
    Some(fields.join(" "))
}

/// N of a particle colour-flow attribute `flowN` (`flow1`, `flow2`, ..).
fn flow_index(name: &[u8]) -> Option<i32> {
    name.strip_prefix(b"flow").and_then(parse_i32)
}

/// Set an understood particle attribute (`flow`: the N of a `flowN` name); false when it is
/// not one (or does not parse).
fn particle_attribute(
    p: &mut Particle,
    seen_bits: &mut u8,
    name: &[u8],
    flow: Option<i32>,
    value: &[u8],
) -> bool {
    if let Some(index) = flow {
        // (a bare integer, as written: then `single` would find the same)
        return match parse_i32(value).or_else(|| single(value, parse_i32)) {
            Some(v) => {
                p.flows.push((index, v));
                true
            }
            None => false,
        };
    }
    let (bit, field) = match name {
        b"theta" => (seen::THETA, &mut p.theta),
        b"phi" => (seen::PHI, &mut p.phi),
        b"lhe_spin" => (seen::SPIN, &mut p.spin),
        b"lhe_lifetime" => (seen::LIFETIME, &mut p.lifetime),
        _ => return false,
    };
    if *seen_bits & bit != 0 {
        // (only one copy of a name reaches here: see `Links::attributes`)
        return true;
    }
    match single(value, parse_f64) {
        Some(v) => {
            *field = v;
            *seen_bits |= bit;
            true
        }
        None => false,
    }
}

fn vertex_attribute(v: &mut Vertex, seen_bits: &mut u8, name: &[u8], value: &[u8]) -> bool {
    if name != b"weights" {
        return false;
    }
    if *seen_bits & seen::WEIGHTS != 0 {
        return true; // as in particle_attribute
    }
    match numbers(value, parse_f64) {
        Some(w) => {
            v.weights = w;
            *seen_bits |= seen::WEIGHTS;
            true
        }
        None => false,
    }
}

fn set<T>(field: &mut Option<T>, value: Option<T>) -> bool {
    match value {
        Some(v) => {
            *field = Some(v);
            true
        }
        None => false,
    }
}

/// The value as exactly one number.
fn single<T>(value: &[u8], parse: fn(&[u8]) -> Option<T>) -> Option<T> {
    let mut f = Fields::new(value);
    let v = parse(f.next_token()?)?;
    f.next_token().is_none().then_some(v)
}

/// The value as a list of numbers (possibly empty).
fn numbers<T>(value: &[u8], parse: fn(&[u8]) -> Option<T>) -> Option<Vec<T>> {
    Fields::new(value).map(parse).collect()
}

/// An event count written as an integer, or as a float with an integral value.
fn count_field(tok: &[u8]) -> Option<i64> {
    parse_i64(tok).or_else(|| {
        let v = parse_f64(tok)?;
        (v.fract() == 0.0 && v.abs() < 9.0e18).then_some(v as i64)
    })
}

/// `xs err [accepted [attempted [xs_i err_i]...]]`.
fn cross_section(value: &[u8]) -> Option<CrossSection> {
    let mut f = Fields::new(value);
    let mut xs = CrossSection {
        value: vec![parse_f64(f.next_token()?)?],
        error: vec![parse_f64(f.next_token()?)?],
        accepted_events: -1,
        attempted_events: -1,
    };
    if let Some(t) = f.next_token() {
        xs.accepted_events = count_field(t)?;
    }
    if let Some(t) = f.next_token() {
        xs.attempted_events = count_field(t)?;
    }
    while let Some(t) = f.next_token() {
        xs.value.push(parse_f64(t)?);
        xs.error.push(parse_f64(f.next_token()?)?);
    }
    Some(xs)
}

/// `id1 id2 x1 x2 scale xf1 xf2 [pdf_id1 pdf_id2]`.
fn pdf_info(value: &[u8]) -> Option<PdfInfo> {
    let mut t: [&[u8]; 9] = [&[]; 9];
    let mut n = 0;
    for tok in Fields::new(value) {
        *t.get_mut(n)? = tok;
        n += 1;
    }
    if n != 9 && n != 7 {
        return None;
    }
    Some(PdfInfo {
        parton_id: [parse_i32(t[0])?, parse_i32(t[1])?],
        x: [parse_f64(t[2])?, parse_f64(t[3])?],
        scale: parse_f64(t[4])?,
        xf: [parse_f64(t[5])?, parse_f64(t[6])?],
        pdf_id: match n {
            9 => Some([parse_i32(t[7])?, parse_i32(t[8])?]),
            _ => None,
        },
    })
}

/// The first two parentless particles with status 4, completed by other parentless ones.
fn set_beams(event: &mut Event) {
    let mut beams = [None, None];
    let mut n = 0;
    for pass in [true, false] {
        for (i, p) in event.particles.iter().enumerate() {
            if n == 2 {
                break;
            }
            if p.production_vertex.is_none() && (p.status == 4) == pass {
                beams[n] = Some(ParticleId(i as u32));
                n += 1;
            }
        }
    }
    event.beams = beams;
}

/// The fields of a `P` line.
struct ParticleFields {
    id: i64,
    parent: i64,
    pdg_id: i32,
    momentum: FourVector,
    mass: f64,
    status: i32,
}

/// Parse `id parent pdg px py pz e m status` in one pass, or `None` for
/// anything unusual (then the strict parser explains).
#[inline]
fn fast_particle(s: &[u8]) -> Option<ParticleFields> {
    let mut c = Cursor { s, i: 0 };
    let fields = particle_fields(&mut c)?;
    c.at_end().then_some(fields)
}

/// The fields of a `P` line after the record letter, by the fast path (what
/// may follow them is the caller's to check).
#[inline]
fn particle_fields(c: &mut Cursor<'_>) -> Option<ParticleFields> {
    let id = c.int()?;
    let parent = c.int()?;
    let pdg_id = i32::try_from(c.int()?).ok()?;
    let momentum = FourVector::new(c.float()?, c.float()?, c.float()?, c.float()?);
    let mass = c.float()?;
    let status = i32::try_from(c.int()?).ok()?;
    Some(ParticleFields {
        id,
        parent,
        pdg_id,
        momentum,
        mass,
        status,
    })
}

/// What a `V` line holds besides its incoming particles.
struct VertexFields {
    /// The id is `-k`.
    k: usize,
    status: i32,
    position: FourVector,
}

/// The fields of a `V` line after the record letter by the fast path, the
/// incoming particle ids pushed onto `links.incoming` (the caller takes them
/// back when it refuses the line); `None` for any form but the usual one:
/// a negative id within the E line's count, a status (absent in HepMC3 3.0),
/// `[p1,p2,...]` of plain digits, then nothing or `@ x y z t`.
#[inline]
fn vertex_fields(c: &mut Cursor<'_>, links: &mut Links) -> Option<VertexFields> {
    let id = c.int()?;
    if id >= 0 || id.unsigned_abs() as usize > links.n_vertices {
        return None;
    }
    c.skip_space();
    let status = if c.s.get(c.i) == Some(&b'[') {
        0
    } else {
        i32::try_from(c.int()?).ok()?
    };
    c.skip_space();
    if c.s.get(c.i) != Some(&b'[') {
        return None;
    }
    c.i += 1;
    if c.s.get(c.i) == Some(&b']') {
        c.i += 1;
    } else {
        loop {
            let mut q: u64 = 0;
            let first = c.i;
            while let Some(d) =
                c.s.get(c.i)
                    .map(|b| b.wrapping_sub(b'0'))
                    .filter(|&d| d < 10)
            {
                q = q * 10 + u64::from(d);
                c.i += 1;
                if c.i - first > 9 {
                    return None; // beyond any particle count the E line may declare
                }
            }
            if c.i == first {
                return None;
            }
            links.incoming.push(q as u32);
            match c.s.get(c.i) {
                Some(b',') => c.i += 1,
                Some(b']') => {
                    c.i += 1;
                    break;
                }
                _ => return None,
            }
        }
    }
    c.skip_space();
    let position = match c.s.get(c.i) {
        Some(b'@') if c.s.get(c.i + 1).is_some_and(|&b| is_space(b)) => {
            c.i += 1;
            FourVector::new(c.float()?, c.float()?, c.float()?, c.float()?)
        }
        None | Some(b'\n') => FourVector::ZERO,
        _ => return None,
    };
    Some(VertexFields {
        k: id.unsigned_abs() as usize,
        status,
        position,
    })
}

/// Numbers read in place from a line: each must end at whitespace or the end.
struct Cursor<'a> {
    s: &'a [u8],
    i: usize,
}

impl Cursor<'_> {
    #[inline]
    fn skip_space(&mut self) {
        while self.i < self.s.len() && is_space(self.s[self.i]) {
            self.i += 1;
        }
    }

    /// A token ends at `at`: a blank, the end of the line, or a `\n` (a
    /// cursor over the line buffer, where the line's end is found on the way).
    #[inline]
    fn ends_token(&self, at: usize) -> bool {
        at == self.s.len() || is_space(self.s[at]) || self.s[at] == b'\n'
    }

    #[inline]
    fn int(&mut self) -> Option<i64> {
        self.skip_space();
        let s = &self.s[self.i..];
        let (negative, start) = match s.first()? {
            b'-' => (true, 1),
            b'+' => (false, 1),
            _ => (false, 0),
        };
        let mut value: i64 = 0;
        let mut j = start;
        while let Some(d) = s.get(j).map(|b| b.wrapping_sub(b'0')).filter(|&d| d < 10) {
            value = value.checked_mul(10)?.checked_add(i64::from(d))?;
            j += 1;
        }
        if j == start || !self.ends_token(self.i + j) {
            return None;
        }
        self.i += j;
        Some(if negative { -value } else { value })
    }

    #[inline]
    fn float(&mut self) -> Option<f64> {
        self.skip_space();
        let (value, n) = crate::io::decimal::parse_partial(&self.s[self.i..])?;
        if n == 0 || !self.ends_token(self.i + n) {
            return None;
        }
        self.i += n;
        Some(value)
    }

    fn at_end(&mut self) -> bool {
        self.skip_space();
        self.i == self.s.len()
    }
}

/// The record letter of a line: its first byte when followed by whitespace or nothing.
fn record_type(line: &[u8]) -> Option<u8> {
    match line {
        [b] => Some(*b),
        [b, s, ..] if is_space(*s) => Some(*b),
        _ => None,
    }
}

/// Split `name value`: the name is the first token, the value everything
/// after the single separator that follows it (kept verbatim, as HepMC3 does).
fn name_and_value(s: &[u8]) -> (&[u8], &[u8]) {
    let start = s.iter().position(|&b| !is_space(b)).unwrap_or(s.len());
    let s = &s[start..];
    match s.iter().position(|&b| is_space(b)) {
        Some(end) => (&s[..end], &s[end + 1..]),
        None => (s, &[]),
    }
}

/// `[@ x y z t]` at the end of an `E` or `V` line; nothing else may follow.
fn optional_position(
    f: &mut LineFields<'_>,
    err: &dyn Fn(String) -> Error,
) -> Result<Option<FourVector>> {
    match f.opt_token() {
        None => Ok(None),
        Some(b"@") => {
            let x = f.f64("position x")?;
            let y = f.f64("position y")?;
            let z = f.f64("position z")?;
            let t = f.f64("position t")?;
            match f.opt_token() {
                None => Ok(Some(FourVector::new(x, y, z, t))),
                Some(tok) => Err(err(format!(
                    "unexpected field '{}' after the position",
                    show(tok)
                ))),
            }
        }
        Some(tok) => Err(err(format!(
            "unexpected field '{}': expected '@ x y z t' or the end of the line",
            show(tok)
        ))),
    }
}

/// The error for weight names `a` and `b` (0-based) of a `W` line, both `name`.
fn duplicate_names(a: usize, b: usize, name: &str) -> String {
    format!(
        "weights {} and {} are both named '{name}': HepMC3 refuses two weights of one name (GenRunInfo::set_weight_names), and one could not be told from the other",
        a + 1,
        b + 1
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::text::test_reads::{same_events_however_cut, shown, trickle, two_reads};

    const HEAD: &str = "HepMC::Version 3.02.06\nHepMC::Asciiv3-START_EVENT_LISTING\n";

    fn read_all(text: &str) -> Result<Vec<Event>> {
        let mut r = Reader::new(text.as_bytes(), "test")?;
        let mut out = Vec::new();
        let mut ev = Event::new();
        while r.read_event(&mut ev)? {
            out.push(ev.clone());
        }
        Ok(out)
    }

    fn message(e: Error) -> String {
        e.to_string()
    }

    #[test]
    fn implicit_vertices_take_the_free_ids_in_order() {
        // Like example.hepmc3: V -3 explicit, implicit vertices of particles 1, 2 and 4.
        let text = format!(
            "{HEAD}E 1 3 6\nU GEV MM\nP 1 0 11 0 0 1 1 0 4\nP 2 1 11 0 0 1 1 0 2\nP 3 0 -11 0 0 -1 1 0 4\n\
             V -3 0 [2,3]\nP 4 -3 23 0 0 0 2 2 2\nP 5 4 13 0 0 1 1 0 1\nP 6 4 -13 0 0 -1 1 0 1\n"
        );
        let ev = &read_all(&text).unwrap()[0];
        assert_eq!(ev.vertices.len(), 3);
        // implicit of particle 1 -> -1, of particle 4 -> -2, explicit -3 -> index 2
        assert_eq!(ev.vertices[0].incoming.as_slice(), [ParticleId(0)]);
        assert_eq!(ev.vertices[1].incoming.as_slice(), [ParticleId(3)]);
        assert_eq!(
            ev.vertices[2].incoming.as_slice(),
            [ParticleId(1), ParticleId(2)]
        );
        assert_eq!(
            ev.vertices[1].outgoing.as_slice(),
            [ParticleId(4), ParticleId(5)]
        );
        assert_eq!(ev.particles[3].production_vertex, Some(VertexId(2)));
        assert_eq!(ev.beams, [Some(ParticleId(0)), Some(ParticleId(2))]);
    }

    #[test]
    fn forward_references_in_vertex_lists_resolve() {
        let text = format!(
            "{HEAD}E 1 2 4\nP 1 0 2212 0 0 1 1 0 4\nV -2 0 [1,3]\nP 2 -2 21 0 0 1 1 0 1\nV -1 0 [2]\nP 3 -1 21 0 0 1 1 0 1\nP 4 -1 21 0 0 1 1 0 1\n"
        );
        // Particle 3 is produced by -1, which is fed by 2, produced by -2, which 3 feeds: a cycle.
        let err = message(read_all(&text).unwrap_err());
        assert!(
            err.contains("test:5 (event 1): the particles and vertices form a cycle"),
            "{err}"
        );
        let ok = text
            .replace("V -2 0 [1,3]", "V -2 0 [1]")
            .replace("V -1 0 [2]", "V -1 0 [2,4]");
        let err = message(read_all(&ok).unwrap_err());
        assert!(err.contains("cycle"), "{err}");
        let longer = format!(
            "{HEAD}E 1 2 4\nP 1 0 2212 0 0 1 1 0 4\nV -2 0 [1,3]\nP 2 -2 21 0 0 1 1 0 1\nV -1 0 [2]\nP 3 -1 21 0 0 1 1 0 1\nP 4 -2 21 0 0 1 1 0 1\n"
        );
        let err = message(read_all(&longer).unwrap_err());
        assert!(err.contains("cycle"), "{err}");
        let acyclic = format!(
            "{HEAD}E 1 2 4\nP 1 0 2212 0 0 1 1 0 4\nV -2 0 [1]\nP 2 -2 21 0 0 1 1 0 1\nV -1 0 [2,3]\nP 3 -2 21 0 0 1 1 0 1\nP 4 -1 21 0 0 1 1 0 1\n"
        );
        let ev = &read_all(&acyclic).unwrap()[0];
        assert_eq!(
            ev.vertices[0].incoming.as_slice(),
            [ParticleId(1), ParticleId(2)]
        );
        assert_eq!(
            ev.vertices[1].outgoing.as_slice(),
            [ParticleId(1), ParticleId(2)]
        );
    }

    #[test]
    fn bad_references_name_their_line() {
        let base = format!("{HEAD}E 1 1 3\nP 1 0 2212 0 0 1 1 0 4\nV -1 0 [1]\nP 2 -1 21 0 0 1 1 0 1\nP 3 2 21 0 0 1 1 0 1\n");
        assert_eq!(
            read_all(&base).unwrap_err().to_string(),
            "test:7 (event 1): more vertices (explicit and implicit) than the E line declares (1)"
        );
        let cases = [
            (
                "P 3 2 21",
                "P 3 3 21",
                "test:7 (event 1): particle 3 names itself as its parent",
            ),
            (
                "P 3 2 21",
                "P 3 4 21",
                "test:7 (event 1): parent particle 4 is not defined yet",
            ),
            (
                "P 2 -1 21",
                "P 2 -2 21",
                "test:6 (event 1): parent vertex -2 is not defined yet",
            ),
            (
                "P 2 -1 21",
                "P 2 -3 21",
                "test:6 (event 1): parent vertex -3 outside -1..-2",
            ),
            (
                "V -1 0 [1]",
                "V -1 0 [5]",
                "test:5 (event 1): incoming particle '5' is not a particle id 1..3",
            ),
            (
                "P 2 -1 21",
                "P 4 -1 21",
                "test:6 (event 1): particle id 4 out of order: expected 2",
            ),
        ];
        for (from, to, expected) in cases {
            let text = base.replace("E 1 1 3", "E 1 2 3").replacen(from, to, 1);
            let err = message(read_all(&text).unwrap_err());
            assert!(err.starts_with(expected), "{from} -> {to}: {err}");
        }
    }

    /// Inside an event that is not complete, an `A` line whose target is not
    /// an integer, a `T` line or a second `W` line is an error naming that
    /// line and what was expected there (they were taken for run information
    /// after the event, and the error was the event's counts, "has 0 and 0").
    /// After a complete event they are still the run information that follows it.
    #[test]
    fn run_lines_inside_an_event_name_what_was_expected() {
        let event = "E 1 1 2\nU GEV MM\nW 1\nA 1 flow1 501\nP 1 0 21 0 0 1 1 0 4\nV -1 0 [1]\nP 2 -1 21 0 0 1 1 0 1\n";
        let at_line_7 = |line: &str| {
            let text = format!("{HEAD}W w\n{}", event.replace("A 1 flow1 501", line));
            message(read_all(&text).unwrap_err())
        };
        let inside = "inside event 1 (E line 4), which declares 1 vertices and 2 particles and has 0 and 0 so far";
        for target in ["abc", "1.5", "-", "0x1"] {
            assert_eq!(
                at_line_7(&format!("A {target} flow1 501")),
                format!("test:7 (event 1): expected the attribute target (an integer) after 'A', found '{target}': a run attribute ('A name value') cannot come {inside}")
            );
        }
        for target in ["9223372036854775808", "2147483648", "-2147483649"] {
            assert_eq!(
                at_line_7(&format!("A {target} flow1 501")),
                format!("test:7 (event 1): attribute target {target} out of range: expected a 32-bit integer (0 for the event, a particle id > 0, a vertex id < 0)")
            );
        }
        assert_eq!(
            at_line_7("T tool\\|1.0\\|text"),
            format!("test:7 (event 1): a T line (a tool: run information) {inside}: expected its U, W, A, V and P lines")
        );
        assert_eq!(
            at_line_7("W a\\|b"),
            format!("test:7 (event 1): a second W line (weight names: run information) {inside}: expected its U, A, V and P lines")
        );
        let text = format!("{HEAD}E 1 1 2\nP 1 0 21 0 0 1 1 0 4\nW 1\n");
        assert_eq!(
            message(read_all(&text).unwrap_err()),
            "test:5 (event 1): a W line after the event's first V or P line (weight names: run information) inside event 1 (E line 3), which declares 1 vertices and 2 particles and has 0 and 1 so far: expected its U, A, V and P lines"
        );
        // after a complete event: the run information of the next events
        let text = format!(
            "{HEAD}W w\n{event}A tool_note abc\nT tool\\|1.0\\|text\nW v\n{}",
            event.replace("E 1", "E 2")
        );
        let mut r = Reader::new(text.as_bytes(), "t").unwrap();
        let mut ev = Event::new();
        assert!(r.read_event(&mut ev).unwrap());
        assert!(r.read_event(&mut ev).unwrap());
        assert_eq!(r.run_info().weight_names, ["v"]);
        assert_eq!(
            r.run_info().attributes,
            [("tool_note".to_string(), "abc".to_string())]
        );
    }

    #[test]
    fn fast_particle_path_agrees_with_the_strict_parser() {
        let lines = [
            " 1 0 2212 0.0 -0.0 1.2300000000000000E+00 .5 9.3827200001330713e-01 4",
            "\t2 -3 -11  +1e-300  5E+02 -4.5999999997161737e+01 46 0 21 ",
            " 3 2 22 inf -inf 1 1 0 1",
        ];
        for line in lines {
            let fast = fast_particle(line.as_bytes()).expect(line);
            let t: Vec<&[u8]> = Fields::new(line.as_bytes()).collect();
            assert_eq!(fast.id, parse_i64(t[0]).unwrap());
            assert_eq!(fast.parent, parse_i64(t[1]).unwrap());
            assert_eq!(fast.pdg_id, parse_i32(t[2]).unwrap());
            let m = fast.momentum;
            for (v, tok) in [m.px, m.py, m.pz, m.e, fast.mass].iter().zip(&t[3..8]) {
                assert_eq!(v.to_bits(), parse_f64(tok).unwrap().to_bits(), "{line}");
            }
            assert_eq!(fast.status, parse_i32(t[8]).unwrap());
        }
        // Refused by the fast path; the strict parser then names the field.
        for line in [
            " 1 0 22 1 1 1 1 0",
            " 1 0 22 1 1 1 1 0 1 x",
            " 1 0 2.0 1 1 1 1 0 1",
            " 1 0 22 1,0 1 1 1 0 1",
        ] {
            assert!(fast_particle(line.as_bytes()).is_none(), "{line}");
        }
        let text = format!("{HEAD}E 1 0 1\nP 1 0 22 1 1 1.5e 1 0 1\n");
        assert_eq!(
            message(read_all(&text).unwrap_err()),
            "test:4 (event 1): expected pz (a number), found '1.5e'"
        );
    }

    /// V lines are parsed where they stand in the line buffer when they have
    /// the usual form and would be read without error. Read in pieces of 1 and
    /// 7 bytes, no line is whole in the buffer and the line-by-line parser
    /// reads them all: both must give the same events, and the same errors.
    #[test]
    fn vertex_fast_path_agrees_with_the_strict_parser() {
        let event = |vertices: usize, v: &str| {
            format!(
                "{HEAD}E 1 {vertices} 3\nP 1 0 2212 0 0 1 1 0.938 4\nP 2 0 2212 0 0 -1 1 0.938 4\n\
                 {v}\nP 3 -1 25 0 0 0 2 125 1\n"
            )
        };
        let in_pieces = |text: &str, step: usize| -> std::result::Result<Vec<String>, String> {
            let mut r = Reader::new(trickle(text.as_bytes(), step), "test").map_err(message)?;
            let mut out = Vec::new();
            let mut e = Event::new();
            while r.read_event(&mut e).map_err(message)? {
                out.push(format!("{e:?}"));
            }
            Ok(out)
        };
        let whole = |text: &str| -> std::result::Result<Vec<String>, String> {
            read_all(text)
                .map(|evs| evs.iter().map(|e| format!("{e:?}")).collect())
                .map_err(message)
        };
        for v in [
            "V -1 0 [1,2]",
            "V -1 0 [1,2] @ 0.5 -1e-3 2 3",
            "V -1 0 [1,2] @ 0.0000000000000000e0 0 -2.5813202052974550e-18 1.8232947482055743e-17 ",
            "V -1 -7 [2]\t",
            "V -1 [1,2]",            // HepMC3 3.0: no status
            "V -1 3 [1,2]@ 1 2 3 4", // `@` right after the list
            "V -1 0 [ 1 , 2 ]",      // blanks in the list: the line-by-line parser only
            "V -1 0 [+1,2]",         // a sign: the same
            "V -1 0 []",
        ] {
            let text = event(1, v);
            let expected = whole(&text);
            assert!(expected.is_ok(), "{v}: {expected:?}");
            for step in [1, 7] {
                assert_eq!(
                    in_pieces(&text, step),
                    expected,
                    "{v}, reads of {step} bytes"
                );
            }
        }
        let shared = format!("{HEAD}E 1 2 3\nP 1 0 2212 0 0 1 1 0.938 4\nP 2 0 2212 0 0 -1 1 0.938 4\nV -1 0 [1,2]\nV -2 0 [1]\nP 3 -1 25 0 0 0 2 125 1\n");
        let two = format!("{HEAD}E 1 2 3\nP 1 0 2212 0 0 1 1 0.938 4\nP 2 0 2212 0 0 -1 1 0.938 4\nV -1 0 [1]\nV -1 0 [2]\n");
        for (text, error) in [
            (event(1, "V -2 0 [1,2]"), "test:6 (event 1): vertex id -2 outside -1..-1 (the E line declares 1 vertices)"),
            (event(1, "V -1 0 [1,4]"), "test:6 (event 1): incoming particle '4' is not a particle id 1..3"),
            (event(1, "V -1 0 [1,2] @ 1 2 3"), "test:6 (event 1): missing field: expected position t"),
            (event(1, "V -1 0 [1,2] x"), "test:6 (event 1): unexpected field 'x': expected '@ x y z t' or the end of the line"),
            (event(1, "V -1 0 [0]"), "test:6 (event 1): incoming particle '0' is not a particle id 1..3"),
            (event(0, "V -1 0 [1,2]"), "test:6 (event 1): vertex id -1 outside -1..-0 (the E line declares 0 vertices)"),
            (two, "test:7 (event 1): vertex -1 is defined twice"),
            // found when the event is complete, at the line the V line was read from
            (
                shared,
                "test:7 (event 1): particle 1 is an incoming particle of vertex -1 and of vertex -2",
            ),
        ] {
            assert_eq!(whole(&text), Err(error.to_string()));
            for step in [1, 7] {
                assert_eq!(in_pieces(&text, step), Err(error.to_string()), "reads of {step} bytes");
            }
        }
    }

    #[test]
    fn huge_declared_counts_do_not_allocate() {
        let text = format!("{HEAD}E 1 1000000000 1000000000\nP 1 0 2212 0 0 1 1 0 4\nV -999999999 0 [1]\nP 2 -999999999 21 0 0 1 1 0 1\n");
        let err = read_all(&text).unwrap_err();
        assert!(matches!(err, Error::Truncated { .. }), "{err}");
        assert!(
            err.to_string()
                .contains("declares 1000000000 vertices and 1000000000 particles, but has 1 and 2"),
            "{err}"
        );
    }

    #[test]
    fn attributes_before_and_after_their_objects() {
        let text = format!(
            "{HEAD}W a\\|b c\\|d\\\\e\nT Pythia\\|8.3\\|the generator\nA note  two spaces\nE 3 1 3 @ 1 2 3 4\nU MEV CM\nW 1 2 3\n\
             A 0 alphaQCD 0.118\nA 0 GenCrossSection 1.5 0.1 10 20 1.6 0.2\nA 0 GenPdfInfo 21 -2 0.1 0.2 91.2 1.5 2.5 0 0\n\
             A 3 flow1 501\nA -1 weights 0.5 0.25\nA 0 signal_process_vertex 0\nA 0 custom value \\| x\n\
             P 1 0 2212 0 0 1 1 0 4\nP 2 0 2212 0 0 -1 1 0 4\nV -1 0 [1,2] @ 0 0 1 2\nP 3 -1 21 0 0 1 1 0 1\n\
             A 3 flow2 502\nA 3 theta 0.5\nA 3 theta 0.7\nA 3 lhe_spin -1\n"
        );
        let mut r = Reader::new(text.as_bytes(), "t").unwrap();
        let run = r.run_info().clone();
        assert_eq!(run.weight_names, ["a", "b c", "d\\e"]);
        assert_eq!(run.tools[0].description, "the generator");
        assert_eq!(
            run.attributes,
            [("note".to_string(), " two spaces".to_string())]
        );
        let mut ev = Event::new();
        assert!(r.read_event(&mut ev).unwrap());
        assert_eq!(ev.position, Some(FourVector::new(1.0, 2.0, 3.0, 4.0)));
        assert_eq!(
            (ev.momentum_unit, ev.length_unit),
            (MomentumUnit::MeV, LengthUnit::Cm)
        );
        assert_eq!(ev.alpha_qcd, Some(0.118));
        let xs = ev.cross_section.clone().unwrap();
        assert_eq!(
            (xs.value, xs.error, xs.accepted_events, xs.attempted_events),
            (vec![1.5, 1.6], vec![0.1, 0.2], 10, 20)
        );
        assert_eq!(ev.pdf.as_ref().unwrap().pdf_id, Some([0, 0]));
        let p = &ev.particles[2];
        assert_eq!(p.flows.as_slice(), [(1, 501), (2, 502)]);
        // A repeated particle attribute: the last copy counts, the earlier is dropped (as in HepMC3).
        assert_eq!((p.theta, p.spin), (0.7, -1.0));
        assert!(p.lifetime.is_nan());
        assert_eq!(ev.vertices[0].weights, [0.5, 0.25]);
        assert_eq!(ev.vertices[0].position, FourVector::new(0.0, 0.0, 1.0, 2.0));
        let verbatim: Vec<_> = ev
            .attributes
            .iter()
            .map(|a| (a.target, a.name.as_str(), a.value.as_str()))
            .collect();
        assert_eq!(
            verbatim,
            [
                (AttributeTarget::Event, "signal_process_vertex", "0"),
                (AttributeTarget::Event, "custom", "value \n x"),
                // (the earlier `theta 0.5` of particle 3 is superseded and dropped)
            ]
        );
        assert!(!r.read_event(&mut ev).unwrap());
    }

    #[test]
    fn weight_counts_must_match_names() {
        let text = format!("{HEAD}W a\\|b\nE 1 0 1\nW 1\nP 1 0 22 0 0 1 1 0 1\n");
        let err = message(read_all(&text).unwrap_err());
        assert_eq!(
            err,
            "test:5 (event 1): the event has 1 weights but the run declares 2 weight names"
        );
        // One names line with spaces and no separator: HepMC3 splits it at the spaces.
        let text = format!("{HEAD}W a b\nE 1 0 1\nW 1 2\nP 1 0 22 0 0 1 1 0 1\n");
        let mut r = Reader::new(text.as_bytes(), "t").unwrap();
        let mut ev = Event::new();
        assert!(r.read_event(&mut ev).unwrap());
        assert_eq!(r.run_info().weight_names, ["a", "b"]);
    }

    #[test]
    fn run_information_between_events_replaces_the_run() {
        let text = format!(
            "{HEAD}W one\nE 1 0 1\nW 1\nP 1 0 22 0 0 1 1 0 1\nW x\\|y\nA k v\nE 2 0 1\nW 1 2\nP 1 0 22 0 0 1 1 0 1\n{}\n\n{HEAD}E 3 0 1\nW 3 4\nP 1 0 22 0 0 1 1 0 1\n",
            super::END
        );
        let mut r = Reader::new(text.as_bytes(), "t").unwrap();
        let mut ev = Event::new();
        assert!(r.read_event(&mut ev).unwrap());
        assert_eq!(r.run_info().weight_names, ["one"]);
        assert!(r.read_event(&mut ev).unwrap());
        assert_eq!(r.run_info().weight_names, ["x", "y"]);
        assert_eq!(r.run_info().attributes.len(), 1);
        assert!(r.read_event(&mut ev).unwrap());
        assert_eq!((ev.number, ev.weights.len()), (3, 2));
        assert!(!r.read_event(&mut ev).unwrap());
    }

    #[test]
    fn header_errors() {
        assert!(matches!(
            Reader::new(&b""[..], "t"),
            Err(Error::Truncated { .. })
        ));
        let err = Reader::new(
            &b"HepMC::Version 2.06\nHepMC::IO_GenEvent-START_EVENT_LISTING\n"[..],
            "t",
        )
        .err()
        .unwrap();
        assert!(
            err.to_string()
                .starts_with("t:2: expected the HepMC3 header"),
            "{err}"
        );
        let old = "HepMC::Version 3.00.00\nHepMC::GenEvent-START_EVENT_LISTING\nE 0 1 2\nP 1 0 11 0 0 1 1 0 4\nV -1 [1]\nP 2 -1 11 0 0 1 1 0 1\n";
        let evs = read_all(old).unwrap();
        assert_eq!(evs[0].vertices[0].status, 0);
        let junk = format!("{HEAD}{}\nE 1 0 0\n", super::END);
        assert!(message(read_all(&junk).unwrap_err())
            .contains("after 'HepMC::Asciiv3-END_EVENT_LISTING'"));
    }

    /// The events of `r`, shown.
    fn events_of<R: BufRead>(r: R) -> Vec<String> {
        let mut r = Reader::new(r, "t").unwrap();
        shown(|e| r.read_event(e))
    }

    /// P lines are parsed where they stand in the line buffer unless a line
    /// is cut by its end (or is unusual): the events must not depend on where
    /// reads cut the lines, nor on CRLF line ends or blanks at the line ends.
    #[test]
    fn events_do_not_depend_on_where_reads_cut_the_lines() {
        // five events of the HepMC2 fixture, written as HepMC3
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/fixtures/scalar_m2000_gg.hepmc2.gz"
        );
        let input = crate::io::input::open(path).expect("fixture");
        let mut r2 = crate::io::hepmc2::Reader::new(input.reader, "fixture").unwrap();
        let mut w = crate::io::hepmc3::Writer::new(Vec::new(), Default::default());
        let mut e = Event::new();
        for _ in 0..5 {
            assert!(r2.read_event(&mut e).unwrap());
            w.write_event(&e, r2.run_info()).unwrap();
        }
        let text = w.finish(r2.run_info()).unwrap();
        let whole = same_events_however_cut(&text, &|r| events_of(r));
        assert_eq!(whole.len(), 5);
        // (blanks after an A line's value are part of the value: P lines only)
        let mut blanks = Vec::new();
        for line in text.split_inclusive(|&b| b == b'\n') {
            if line.starts_with(b"P ") {
                blanks.extend_from_slice(&line[..line.len() - 1]);
                blanks.extend_from_slice(b" \t\n");
            } else {
                blanks.extend_from_slice(line);
            }
        }
        assert!(events_of(&blanks[..]) == whole, "blanks at the line ends");
    }

    /// Two reads, the first of `first` bytes: every line cut at every place.
    #[test]
    fn events_do_not_depend_on_where_one_read_ends() {
        let text = format!(
            "{HEAD}E 1 3 6\nU GEV MM\nP 1 0 11 0 0 1 1 0 4\nP 2 1 11 0 0 1 1 0 2\nP 3 0 -11 0 0 -1 1 0 4\n\
             V -3 0 [2,3]\nP 4 -3 23 0 0 0 2 2 22\nP 5 4 13 0 0 1 1 0 1\nP 6 4 -13 0 0 -1 1 0 11\n\
             E 2 0 1\nP 1 0 22 1.5e-3 -2.25 1e2 100.01 0 1\n"
        );
        let whole = events_of(text.as_bytes());
        assert_eq!(whole.len(), 2);
        for first in 1..text.len() {
            let cut = events_of(two_reads(text.as_bytes(), first));
            assert!(cut == whole, "first read of {first} bytes");
        }
    }
}
