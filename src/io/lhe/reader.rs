//! The LHE reader: lenient, lossless, line by line.
//!
//! # What is read, and how it maps onto the event model
//!
//! The file is scanned line by line, never parsed as XML as a whole.
//!
//! **Run** ([`RunInfo`], filled by [`Reader::new`] up to and including `</init>`):
//! - Everything before `<LesHouchesEvents` is kept in `LheRunExtra.preamble`, the tag's attributes
//!   raw in `root_attributes` (its `version` also in `RunInfo.format_version`), and the text between
//!   the root tag and `<init>` (comments, the `<header>` block) verbatim in `LheRunExtra.header`
//!   (lines joined by `\n`; XML entities are never expanded; CDATA, `&` and `<` are plain text).
//!   `<init>` is recognised only outside `<header>`, comments and CDATA.
//! - Inside `<init>`: the beam line gives `RunInfo.beams` and `weighting_strategy` (IDWTUP), the
//!   NPRUP process lines `RunInfo.processes` (a line right after them that parses as one more
//!   process line is an error, not init text); every other line is kept verbatim in `init_trailer`
//!   (text before `</init>` on the closing line with its `</init>`, which the writer then does
//!   not repeat).
//! - Lenient parses of that text: `<initrwgt>` (in the header or in `<init>`; single or double
//!   quotes) gives `weight_groups` (group `name`, else `type`), `weight_descriptions` and the weight
//!   names; `<generator name= version=>text</generator>` gives `RunInfo.tools`; MadGraph cards give
//!   `cards`: `value = name ! comment` lines of `<MGRunCard>` as ("run_card", name, value), `BLOCK`
//!   entries of `<slha>`/`<MGParamCard>` as ("param_card", "NAME i [j..]", value) with the block
//!   name in upper case (e.g. "MASS 6") and `DECAY` lines as ("param_card", "DECAY id", width);
//!   decay-table branching ratios are not listed. Values are kept as written (text).
//!   Attribute values have the five predefined XML entities decoded. Tags inside comments
//!   (`<!-- <initrwgt>.. -->`, a declaration disabled) declare nothing.
//! - Text after `</LesHouchesEvents>` is kept in `epilogue` (a second `<LesHouchesEvents>` there
//!   is an error: concatenated documents are not read).
//!
//! **Weights.** `RunInfo.weight_names[0]` is [`XWGTUP_NAME`], `"Weight"` (XWGTUP), followed by
//! the ids declared in `<initrwgt>`, in declaration order. When a declared id is `Weight`,
//! XWGTUP is named `XWGTUP` instead, or the first of `XWGTUP_2`, `XWGTUP_3`, .. that no id
//! takes (also once blanks are `_`, as HepMC3 output writes them): a HepMC file cannot have two
//! weights of one name, and the declared ids alone decide it, so every chunk, piece and joined
//! input agrees ([`super::xwgtup_warning`] is the tools' warning). An id first met in an event
//! that is XWGTUP's name is appended like any other (LHE output keeps it; HepMC output refuses
//! the two equal names). An id declared twice in one `<initrwgt>` is an error naming the line of
//! the second declaration; one that an earlier `<initrwgt>` declared is skipped (files repeat
//! the header's block inside `<init>`). `<rwgt><wgt id=..>` values are placed by id (one per line
//! or all on one line; an id given twice in one event, also through a `<weights>` value named
//! `weights_<k>`, is an error: one of its values would be lost). A positional `<weights>` block
//! is named by the declared ids when its count
//! equals the number of declared ids and the event has no `<rwgt>` (POWHEG/Sherpa style), otherwise
//! its values are named `weights_1`, `weights_2`, .. An id or name not seen before is appended to
//! `RunInfo.weight_names` when first met (the run info grows while reading). Every event has one
//! weight per name known when it was read; weights absent from the event are NaN (events read
//! before a name was appended are shorter: treat missing trailing weights as NaN).
//! `LheEventExtra.weight_layout` records which weights were in `<rwgt>` and `<weights>`, and where.
//!
//! **Event.** The beam particles synthesised from the init block come first in the arena
//! (`LheEventExtra.synthesized_beams` of them, named by `event.beams`): pdg IDBMUP, status 4,
//! momentum (0, 0, ±sqrt(E² - m²), E) with m from [`crate::pdg::mass`] (0 if unknown) as generated
//! mass. A beam is synthesised only when an incoming parton goes its way (below): so never for
//! IDBMUP 0 (no beam), nor for an event without incoming partons (NUP = 0 gives an event without
//! particles), nor for a decay (exactly one incoming particle: the decaying one, as in MadGraph's
//! decay files with IDBMUP `6 0`, is not a parton of a beam and begins the event), nor for an
//! event with beams of its own (ISTUP -9, to which its partons' MOTHUP point): those (the first
//! two) are then `event.beams`. The NUP particles follow in file order:
//! - status: ISTUP 1 → 1, -1 → 21, 2 → 22, -9 → 4, anything else kept as is;
//! - PUP(5) → `mass` (never recomputed), ICOLUP → flows (1, c1) and (2, c2) when nonzero,
//!   VTIMUP → `lifetime`, SPINUP → `spin` (NaN when a line omits these two trailing fields).
//!
//! Vertices: each synthesised beam ends in its own vertex whose outgoing particles are the
//! incoming partons (ISTUP -1, MOTHUP 0 0) travelling in its direction. With two such partons of
//! opposite pz signs the one with pz > 0 goes with beam 1 (+z); otherwise the first goes with beam
//! 1, the second with beam 2; with any other number, pz < 0 goes with beam 2 and the rest with
//! beam 1 (a parton whose beam is not synthesised gets no production vertex; the event's own
//! beams are sided the same way). Then one vertex per distinct mother range MOTHUP1..MOTHUP2
//! (MOTHUP2 = 0 means MOTHUP1 alone), in order of first appearance: its incoming particles are the
//! mothers, its outgoing the particles with that range. `event.signal_vertex` is the end vertex of the first incoming parton. When a range cannot
//! be represented (a mother already ends in a vertex of another range, a particle inside its own
//! range, a reversed range, `0 m`), the particle is attached to the end vertex of its first mother
//! that has one (or gets no production vertex), and the raw (MOTHUP1, MOTHUP2) pairs of the whole
//! event are kept in `LheEventExtra.mothers`; the writer uses them while the particle count is
//! unchanged, so nothing is lost. A mother index outside 1..NUP is an error.
//!
//! Event fields: IDPRUP → `process_id`, XWGTUP → `weights[0]`, SCALUP → `scale`, AQEDUP →
//! `alpha_qed`, AQCDUP → `alpha_qcd`; `cross_section` is the sum of the init process cross sections
//! with their errors added in quadrature (accepted and attempted events -1); `number` is the 1-based
//! position of the event in the file (LHE carries no event number; `<event>` attributes are kept raw
//! in `tag_attributes` and not interpreted).
//!
//! Kept verbatim in `LheEventExtra`: lines between `<event>` and the last particle line that are
//! blank, comments or tags (`leading`); after the particles every line that is not part of a
//! `<rwgt>` or `<weights>` block (`#aMCatNLO`, `#pdf`, `<scales>`, `<mgrwt>`, `<clustering>`,
//! unknown tags), in order (`trailer`); `<scales>` attributes are also parsed into `scales`.
//! The first `#pdf` line after the particles, Pythia 8's `#pdf id1 id2 x1 x2 Q xf1 xf2`, also
//! gives `event.pdf` (HepMC's PDF info: parton ids, x, factorisation scale, x f(x)), with the
//! LHAPDF set ids from the init's PDFSUP when positive, else 0 (HepMC's "unknown"); a `#pdf`
//! line of any other form (fields missing, more than seven, not numbers) gives none and is
//! only kept verbatim, so that files of other tools, which may write other things there, read
//! as before.
//!
//! **Numbers** are separated by spaces, tabs or any other control character, and read with
//! Fortran leniency: `D` exponents (`1.0D+00`), exponents without a letter (`0.1-100`), glued
//! numbers split at the sign that follows an exponent or a mantissa (`5.0E+01-1.0E+00-2.0E+00` is
//! three numbers), `+1.0e+00`, `.5E+02`, `-.93E+03`, `9.`. Integer fields accept floats whose digits
//! make an integer (`21.0`, `0.0E+00`, `2.1E+01`); `1.5` there is an error, and so is `1e-400`
//! (whose value underflows to 0) and a field too many.
//!
//! **Errors** name the file, line and event: an event with fewer particle lines than NUP
//! ([`Error::Parse`] at its `</event>`) or with more (a line right after the NUP particle lines,
//! blank lines aside, that parses as a particle line; the free-format lines that may follow the
//! particles, `#aMCatNLO`, `<mgrwt>`, text, never do), a file ending inside an event, a tag or the header
//! ([`Error::Truncated`]), a malformed number, an `<event>` tag that does not begin its line
//! (`</event><event>`, `<!-- c --><event>`, one after `</init>` or in an event's free-format lines:
//! valid XML, but the count of `--chunk` ([`count_events`]) and the splitter of `--threads` find
//! events by their lines, and a count that missed one would lose it from the last chunk; so it is
//! refused, by every path alike), text kept verbatim (header, init text, comments, tags, tag
//! attributes, a new `<wgt>` id, the epilogue) that is not UTF-8, e.g. Latin-1 (named by its
//! first bad byte and column: the event model's text is UTF-8, and pylhe refuses such files
//! too). Blank lines,
//! comments (also opened or closed in the middle of a line, and after `</event>` on its line),
//! text and unknown tags between events are skipped, and `</LesHouchesEvents>` ends the events
//! there too; the end of input between events is accepted without `</LesHouchesEvents>`
//! (files still being written). NUP is never used to reserve more than a little memory.

use super::{
    attribute, event_tag, is_tag, tag_attributes, tag_end, unescape, Attributes, XWGTUP_NAME,
};
use crate::error::{Error, Position, Result};
use crate::event::{
    Beam, CrossSection, Event, LheEventExtra, LheRunExtra, Particle, ParticleId, PdfInfo, Process,
    RunInfo, Tool, Vertex, VertexId,
};
use crate::io::text::{not_utf8, parse_i64, show, LineReader};
use crate::kinematics::FourVector;
use memchr::memmem;
use smallvec::SmallVec;
use std::collections::HashMap;
use std::io::BufRead;

/// Most text kept after `</LesHouchesEvents>`.
const MAX_EPILOGUE: usize = 16 << 20;
/// Strings kept for reuse between events.
const MAX_POOL: usize = 4096;
/// Longest header read before `<init>` (MadGraph's are a few MB): a comment or
/// CDATA section that is never closed would otherwise take the whole file.
const MAX_HEADER: usize = 64 << 20;

/// Streaming LHE reader.
///
/// ```
/// use quirk_merge::io::lhe::Reader;
/// use quirk_merge::Event;
///
/// let text = "<LesHouchesEvents version=\"1.0\">\n<init>\n 2212 2212 6.5D+03 6.5D+03 0 0 0 0 3 1\n 1 0.1 1 1\n</init>\n\
/// <event>\n 3 1 1.0 91.0 -1 -1\n 21 -1 0 0 501 502 0 0 100 100 0 0 9\n 21 -1 0 0 502 501 0 0 -100 100 0 0 9\n\
///  25 1 1 2 0 0 0 0 0 200 125 0 9\n</event>\n</LesHouchesEvents>\n";
/// let mut reader = Reader::new(text.as_bytes(), "higgs.lhe")?;
/// assert_eq!(reader.run_info().beams[0].energy, 6500.0);
/// let mut event = Event::new();
/// assert!(reader.read_event(&mut event)?);
/// assert_eq!(event.particles.len(), 2 + 3); // two synthesised beams, then the file's particles
/// assert_eq!(event.particles[4].pdg_id, 25);
/// assert!(!reader.read_event(&mut event)?);
/// # Ok::<(), quirk_merge::Error>(())
/// ```
pub struct Reader<R> {
    lines: LineReader<R>,
    run: RunInfo,
    state: Box<State>,
}

/// The events of an LHE input, counted without parsing them (for `--chunk`, and to weigh the
/// cross sections of joined inputs): after `</init>`, the lines holding an `<event` tag outside
/// the comments opened on them (`lhe::event_tag`, crate-private). A [`Reader`] starts an event only at such
/// a tag that begins its line and refuses any other it meets, so this is never fewer than the
/// events it reads, and counts the line of such an error too: the last chunk reaches the last
/// event, or the error. It is more only for events commented out over several lines and for
/// tags after `</LesHouchesEvents>` (chunks then differ a little in size; none is lost).
pub fn count_events<R: BufRead>(inner: R, source: &str) -> Result<u64> {
    let mut reader = Reader::new(inner, source)?;
    let mut n = 0;
    while let Some(line) = reader.lines.next_line()? {
        n += u64::from(event_tag(line).is_some());
    }
    Ok(n)
}

/// Everything of the reader but its line source (so that lines can be borrowed while it changes).
#[derive(Clone)]
struct State {
    /// Weight id or name -> index into `RunInfo::weight_names` (never 0).
    weight_slots: HashMap<String, u32>,
    /// Number of ids declared in `<initrwgt>` (slots 1..=declared).
    declared: usize,
    /// Slot of the k-th positional weight when named `weights_<k+1>`.
    positional_slots: Vec<u32>,
    /// The slot expected for the next `<wgt>` (ids usually come in declaration order).
    next_guess: usize,
    /// Per weight slot: the [`State::serial`] of the last event whose `<rwgt>` gave it a
    /// value, so that an id given twice in one event is found without a search.
    given: Vec<u64>,
    /// Counts the events this state read (from 1; 0 in `given` is never an event).
    serial: u64,
    cross_section: Option<CrossSection>,
    beams: [Particle; 2],
    events: u64,
    done: bool,
    /// Between events, inside a `<!--` comment not closed yet.
    in_comment: bool,
    /// After `</LesHouchesEvents>`.
    in_epilogue: bool,
    mothup: Vec<[i32; 2]>,
    vertex_keys: Vec<[i32; 2]>,
    positional: Vec<f64>,
    pool: Vec<String>,
    rest: Vec<u8>,
}

/// The state of a [`Reader`] between two events ([`Reader::snapshot`]).
#[derive(Clone)]
pub struct Snapshot {
    run: RunInfo,
    state: Box<State>,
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
        reader.lines.event = events;
        reader.state.events = events;
        reader.state.done = false;
        reader
    }

    fn with_snapshot(inner: R, source: &str, snapshot: &Snapshot) -> Self {
        Reader {
            lines: LineReader::new(inner, source),
            run: snapshot.run.clone(),
            state: snapshot.state.clone(),
        }
    }

    /// Read everything of `inner` up to and including `</init>`; `source` names the input in errors.
    pub fn new(inner: R, source: &str) -> Result<Self> {
        let mut lines = LineReader::new(inner, source);
        let mut run = RunInfo::default();
        let mut extra = LheRunExtra::default();
        let (init_line, header_line) = read_header(&mut lines, &mut run, &mut extra)?;
        let mut trailer_lines = Vec::new();
        let after_init = read_init(
            &mut lines,
            &init_line,
            &mut run,
            &mut extra,
            &mut trailer_lines,
        )?;

        let mut ids = Declared::default();
        let init_text = extra.init_trailer.join("\n");
        // the header's lines follow each other in the file, the init text's do not
        let header_lines = |k: usize| header_line + k as u64;
        let init_lines = |k: usize| trailer_lines.get(k).copied().unwrap_or(0);
        let texts: [(&str, &dyn Fn(usize) -> u64); 2] =
            [(&extra.header, &header_lines), (&init_text, &init_lines)];
        for (text, file_line) in texts {
            // the file line of byte `at` of `text`
            let line_of =
                |at: usize| file_line(memchr::memchr_iter(b'\n', &text.as_bytes()[..at]).count());
            parse_initrwgt(
                text,
                &mut extra.weight_groups,
                &mut extra.weight_descriptions,
                &mut ids,
            )
            .map_err(|(at, first, id)| Error::Parse {
                pos: Position {
                    source: lines.source().clone(),
                    line: line_of(at),
                    event: 0,
                },
                message: format!(
                    "the weight id '{id}' is declared twice in one <initrwgt> (first at line {}): <wgt id> values are placed by id, so the two weights could not be told apart",
                    line_of(first)
                ),
            })?;
        }
        let ids = ids.ids;
        parse_generators(&init_text, &mut run.tools);
        parse_generators(&extra.header, &mut run.tools);
        parse_cards(&extra.header, &mut extra.cards);

        let mut weight_slots = HashMap::new();
        run.weight_names.push(xwgtup_name(&ids));
        for id in ids {
            weight_slots.insert(id.clone(), run.weight_names.len() as u32);
            run.weight_names.push(id);
        }
        let declared = run.weight_names.len() - 1;
        let cross_section = run.total_cross_section().map(|(xs, err)| CrossSection {
            value: vec![xs],
            error: vec![err],
            accepted_events: -1,
            attempted_events: -1,
        });
        let beams = [0usize, 1].map(|i| beam_particle(run.beams.get(i), i));
        run.lhe = Some(Box::new(extra));
        let mut reader = Reader {
            lines,
            run,
            state: Box::new(State {
                weight_slots,
                declared,
                positional_slots: Vec::new(),
                next_guess: 1,
                given: Vec::new(),
                serial: 0,
                cross_section,
                beams,
                events: 0,
                done: false,
                in_comment: false,
                in_epilogue: false,
                mothup: Vec::new(),
                vertex_keys: Vec::new(),
                positional: Vec::new(),
                pool: Vec::new(),
                rest: Vec::new(),
            }),
        };
        let Reader { lines, run, state } = &mut reader;
        if let Err(message) = after_close(state, run, &after_init, lines.current()) {
            return Err(lines.error(message));
        }
        Ok(reader)
    }

    /// What later events are read with: the run information and the weight
    /// slots (see [`Reader::fragments`]).
    pub fn snapshot(&self) -> Snapshot {
        Snapshot {
            run: self.run.clone(),
            state: self.state.clone(),
        }
    }

    /// Changes whenever the state later events are read in changes (a weight
    /// name met for the first time, a new positional slot, a comment between
    /// events left open, the epilogue begun or grown): equal before and after an event that left it as it was.
    pub fn names_generation(&self) -> u64 {
        // The epilogue is read piece by piece where the splitter cuts inside it (lines it takes
        // for events): a piece in it goes on from the text the pieces before read, which the
        // LHE output writes at its end. (Every part but the comment's bit only grows, and
        // together they stay far below bit 63, the epilogue being at most MAX_EPILOGUE bytes:
        // a read that changes any of them changes the sum.)
        let epilogue = self.run.lhe.as_ref().map_or(0, |l| l.epilogue.len() as u64);
        (self.run.weight_names.len() as u64
            + ((self.state.positional_slots.len() as u64) << 32)
            + (u64::from(self.state.in_epilogue) << 62)
            + (u64::from(self.state.in_comment) << 63))
            .wrapping_add(epilogue << 16)
    }

    /// Bytes of the current piece read so far (see [`Reader::reset_fragment`]).
    pub fn fragment_consumed(&self) -> usize {
        self.lines.bytes_consumed()
    }

    /// Lines read so far (where the bytes of [`Reader::into_inner`] start).
    pub fn lines_consumed(&self) -> u64 {
        self.lines.lines_consumed()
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
        self.lines.reset_fragment(fragment);
        self.lines.event = events;
        self.state.events = events;
        self.state.done = false;
    }

    /// The buffer of the last fragment, for reuse.
    pub fn take_fragment(&mut self) -> Vec<u8> {
        self.lines.take_fragment()
    }

    /// Run information: complete after [`Reader::new`], except that weight names met for the first
    /// time in an event are appended, and the epilogue is known only at the end of input.
    pub fn run_info(&self) -> &RunInfo {
        &self.run
    }

    /// The underlying reader.
    pub fn get_ref(&self) -> &R {
        self.lines.get_ref()
    }

    /// Read the next event into `event` (cleared first; its buffers are reused);
    /// `Ok(false)` at the end of input.
    pub fn read_event(&mut self, event: &mut Event) -> Result<bool> {
        let mut extra = event.lhe.take().unwrap_or_default();
        let xs = event.cross_section.take();
        event.clear();
        recycle(&mut extra, &mut self.state.pool);
        if self.state.done {
            return Ok(false);
        }
        if self.state.in_epilogue {
            // a piece that starts inside the epilogue
            self.read_epilogue(String::new())?;
            return Ok(false);
        }
        if !self.find_event(&mut extra)? {
            return Ok(false);
        }
        self.state.events += 1;
        self.lines.event = self.state.events;
        let start_line = self.lines.line_number();
        self.read_body(event, &mut extra, start_line)?;

        event.number = self.state.events as i64;
        event.cross_section = match (xs, &self.state.cross_section) {
            (Some(mut old), Some(new)) => {
                old.clone_from(new);
                Some(old)
            }
            (_, new) => new.clone(),
        };
        event.lhe = Some(extra);
        if let Err(message) = event.check_links() {
            return Err(Error::Event {
                context: format!("{} event {}", self.lines.source(), self.state.events),
                message,
            });
        }
        Ok(true)
    }

    /// Skip to the next `<event>` tag; false at `</LesHouchesEvents>` or the end of input.
    fn find_event(&mut self, extra: &mut LheEventExtra) -> Result<bool> {
        let mut open_tag = false;
        loop {
            if self.lines.next_line()?.is_none() {
                self.state.done = true;
                if open_tag {
                    return Err(self.lines.truncated("the input ends inside a tag"));
                }
                return Ok(false);
            }
            if self.lines.beyond_fragment() {
                // the next piece's first line: the end of this one (where the
                // next one starts, in a comment or not)
                self.lines.push_back();
                return Ok(false);
            }
            let t = self.lines.current().trim_ascii_start();
            open_tag = t.first() == Some(&b'<') && tag_end(t).is_none();
            match scan_between(t, true, &mut self.state.in_comment) {
                Between::Nothing => {}
                Between::Event(at) => {
                    let t = &t[at..];
                    let Some((attrs, end)) = tag_attributes(t, 5) else {
                        return Err(self
                            .lines
                            .error("the <event> tag is not closed on its line"));
                    };
                    if push_text(&mut extra.tag_attributes, attrs).is_err() {
                        return Err(self.lines.not_utf8());
                    }
                    self.state.rest.clear();
                    self.state.rest.extend_from_slice(t[end..].trim_ascii());
                    return Ok(true);
                }
                Between::Misplaced(at) => {
                    let message = misplaced_event(&t[..at]);
                    return Err(self.lines.error(message));
                }
                Between::End(at) => {
                    let Ok(epilogue) = epilogue_start(&t[at..]) else {
                        return Err(self.lines.not_utf8());
                    };
                    self.read_epilogue(epilogue)?;
                    return Ok(false);
                }
            }
        }
    }

    /// The text after `</LesHouchesEvents>` (`first`: what followed the tag on
    /// its line), up to the end of input or of the current piece.
    fn read_epilogue(&mut self, first: String) -> Result<()> {
        self.state.in_epilogue = true;
        let mut epilogue = self
            .run
            .lhe
            .as_mut()
            .map(|l| std::mem::take(&mut l.epilogue))
            .unwrap_or_default();
        epilogue.push_str(&first);
        let result = self.epilogue_lines(&mut epilogue);
        if let Some(lhe) = self.run.lhe.as_mut() {
            lhe.epilogue = epilogue;
        }
        result
    }

    fn epilogue_lines(&mut self, epilogue: &mut String) -> Result<()> {
        loop {
            if self.lines.next_line()?.is_none() {
                self.state.done = true;
                return Ok(());
            }
            if self.lines.beyond_fragment() {
                // the next piece's first line: it goes on in the epilogue
                self.lines.push_back();
                return Ok(());
            }
            let line = self.lines.current();
            if is_tag(line.trim_ascii_start(), b"LesHouchesEvents") {
                self.state.done = true;
                return Err(self.lines.error(
                    "a second <LesHouchesEvents> document follows the first: concatenated LHE files are not read; convert them one by one",
                ));
            }
            if push_text(epilogue, line).is_err() {
                self.state.done = true;
                return Err(self.lines.not_utf8());
            }
            epilogue.push('\n');
            if epilogue.len() > MAX_EPILOGUE {
                self.state.done = true;
                return Err(self.lines.error(format!(
                    "more than {} MiB of text after </LesHouchesEvents>",
                    MAX_EPILOGUE >> 20
                )));
            }
        }
    }

    /// Read the event after its `<event>` tag up to and including `</event>`.
    fn read_body(
        &mut self,
        event: &mut Event,
        extra: &mut LheEventExtra,
        start: u64,
    ) -> Result<()> {
        let Reader { lines, run, state } = self;
        let n_event = state.events;

        // The NUP line (possibly on the <event> line itself, after the tag).
        let mut from_tag_line = !state.rest.is_empty();
        let head = loop {
            let line: &[u8] = if from_tag_line {
                from_tag_line = false;
                &state.rest
            } else {
                match lines.next_line()? {
                    Some(l) => l,
                    None => {
                        return Err(lines.truncated(format!(
                            "event {n_event} (from line {start}) has no NUP line"
                        )))
                    }
                }
            };
            let t = line.trim_ascii_start();
            if is_tag(t, b"/event") || is_tag(t, b"event") {
                return Err(lines.error(format!(
                    "event {n_event} (from line {start}) has no NUP line"
                )));
            }
            if t.is_empty() || t[0] == b'#' || t[0] == b'<' {
                if let Some(at) = event_tag(t) {
                    let message = misplaced_event(&t[..at]);
                    return Err(lines.error(message));
                }
                let Ok(s) = pooled(&mut state.pool, line) else {
                    return Err(lines.not_utf8());
                };
                extra.leading.push(s);
                continue;
            }
            match parse_event_line(t) {
                Ok(h) => break h,
                Err(m) => return Err(content_error(lines, m)),
            }
        };

        // Particles: two synthesised beams (those nothing attaches to are
        // removed once the graph is built), then NUP lines.
        let nup = head.nup;
        event.particles.reserve(nup.min(1 << 10) + 2);
        event.particles.extend(state.beams.iter().cloned());
        state.mothup.clear();
        while state.mothup.len() < nup {
            let Some(line) = lines.next_line()? else {
                return Err(lines.truncated(format!(
                    "event {n_event} (from line {start}) ended after {} of its {nup} particle lines",
                    state.mothup.len()
                )));
            };
            let t = line.trim_ascii_start();
            if t.is_empty() || t[0] == b'#' || t[0] == b'<' {
                if is_tag(t, b"/event") || is_tag(t, b"event") {
                    return Err(lines.error(format!(
                        "event {n_event} (from line {start}) has {} particle lines but NUP = {nup}",
                        state.mothup.len()
                    )));
                }
                if let Some(at) = event_tag(t) {
                    let message = misplaced_event(&t[..at]);
                    return Err(lines.error(message));
                }
                let Ok(s) = pooled(&mut state.pool, line) else {
                    return Err(lines.not_utf8());
                };
                extra.leading.push(s);
                continue;
            }
            let mut p = Particle::default();
            let mut m = [0i32; 2];
            if let Err(msg) = parse_particle(t, &mut p, &mut m) {
                let message = format!("particle {}: {msg}", state.mothup.len() + 1);
                return Err(content_error(lines, message));
            }
            event.particles.push(p);
            state.mothup.push(m);
        }

        // Weights: XWGTUP, then one slot per known name.
        event.weights.push(head.xwgtup);
        event.weights.resize(run.weight_names.len(), f64::NAN);
        state.next_guess = 1;
        state.serial += 1;
        state.positional.clear();

        // Trailer lines up to </event>.
        let mut block = Block::None;
        // Until the first line after the particles that is not blank: a particle line there
        // is one more than NUP (free-format lines that follow the particles never parse as one).
        let mut after_particles = true;
        let mut pdf_seen = false;
        loop {
            let Some(line) = lines.next_line()? else {
                return Err(lines.truncated(format!(
                    "event {n_event} (from line {start}) is not closed by </event>"
                )));
            };
            if after_particles {
                let t = line.trim_ascii();
                if !t.is_empty() {
                    after_particles = false;
                    let t = t.strip_suffix(b"</event>").unwrap_or(t);
                    if t.first().is_some_and(|&b| b != b'<' && b != b'#')
                        && parse_particle(t, &mut Particle::default(), &mut [0; 2]).is_ok()
                    {
                        return Err(lines.error(format!(
                            "event {n_event} (from line {start}) has more particle lines than NUP = {nup}"
                        )));
                    }
                }
            }
            let mut text: &[u8] = line;
            let mut first_piece = true;
            let mut closed = false;
            // A line may hold several blocks (`</rwgt><weights>..</weights>`): take it piece by piece.
            loop {
                let t = text.trim_ascii_start();
                let step = match block {
                    Block::Rwgt => state.rwgt_items(t, line, run, event, extra),
                    Block::Weights => state.weights_items(t),
                    Block::None if is_tag(t, b"/event") => {
                        if let Err(message) = after_close(state, run, t, line) {
                            return Err(lines.error(message));
                        }
                        closed = true;
                        break;
                    }
                    Block::None if is_tag(t, b"event") => {
                        return Err(lines.error(format!(
                            "event {n_event} (from line {start}) is not closed before the next <event>"
                        )));
                    }
                    Block::None if is_tag(t, b"rwgt") || is_tag(t, b"weights") => {
                        let rwgt = is_tag(t, b"rwgt");
                        let layout = &mut extra.weight_layout;
                        let at = extra.trailer.len() as u32;
                        if rwgt && !layout.has_rwgt {
                            layout.has_rwgt = true;
                            layout.rwgt_at = at;
                        } else if !rwgt && !layout.has_weights_tag {
                            layout.has_weights_tag = true;
                            layout.weights_at = at;
                            layout.weights_before_rwgt = !layout.has_rwgt;
                        }
                        match tag_attributes(t, if rwgt { 4 } else { 7 }) {
                            // `<weights/>`: an empty block.
                            Some((_, end)) if t[end - 2] == b'/' => Ok(Some(end)),
                            Some((_, end)) => {
                                block = if rwgt { Block::Rwgt } else { Block::Weights };
                                text = &t[end..];
                                first_piece = false;
                                if text.trim_ascii().is_empty() {
                                    break;
                                }
                                continue;
                            }
                            None => {
                                Err("a <rwgt> or <weights> tag is not closed on its line"
                                    .to_string())
                            }
                        }
                    }
                    Block::None => {
                        // A verbatim line (the whole line when it is one); `</event>` may end it.
                        if let Some(at) = event_tag(t) {
                            let message = misplaced_event(&t[..at]);
                            return Err(lines.error(message));
                        }
                        let keep = if first_piece { line } else { t };
                        let (keep, ends) = match keep.trim_ascii_end().strip_suffix(b"</event>") {
                            Some(k) if !k.trim_ascii().is_empty() => (k, true),
                            _ => (keep, false),
                        };
                        // `<rwgt</event>`: what is kept would read back as an opening tag
                        // (or as the end of the event) with nothing after it.
                        let kept = keep.trim_ascii();
                        if ends
                            && [&b"rwgt"[..], b"weights", b"/event", b"event"]
                                .iter()
                                .any(|name| is_tag(kept, name))
                        {
                            return Err(lines
                                .error("a tag is cut off by </event> (expected `>` before it)"));
                        }
                        // (checked first: the text below is parsed from it)
                        let Ok(s) = pooled(&mut state.pool, keep) else {
                            return Err(lines.not_utf8());
                        };
                        if is_tag(t, b"scales") {
                            parse_scales(t, &mut extra.scales);
                        }
                        if let Some(fields) =
                            pdf_fields(keep.trim_ascii_start()).filter(|_| !pdf_seen)
                        {
                            // the first `#pdf` line decides, as in Pythia's reader
                            pdf_seen = true;
                            event.pdf = parse_pdf_line(fields, &run.beams);
                        }
                        extra.trailer.push(s);
                        closed = ends;
                        break;
                    }
                };
                match step {
                    // The block closed at offset `end` of `t`: go on with the rest of the line.
                    Ok(Some(end)) => {
                        block = Block::None;
                        text = &t[end..];
                        first_piece = false;
                    }
                    // The block goes on past this line.
                    Ok(None) => break,
                    Err(m) => return Err(content_error(lines, m)),
                }
                if text.trim_ascii().is_empty() {
                    break;
                }
            }
            if closed {
                break;
            }
        }
        if !matches!(block, Block::None) {
            return Err(lines.error(format!(
                "event {n_event} (from line {start}): a <rwgt> or <weights> block is not closed before </event>"
            )));
        }

        if let Err(message) = state.place_positional(run, event, extra) {
            return Err(lines.error(format!("event {n_event} (from line {start}): {message}")));
        }
        if let Err(m) = state.build_graph(event, extra) {
            return Err(Error::Parse {
                pos: crate::error::Position {
                    source: lines.source().clone(),
                    line: start,
                    event: n_event,
                },
                message: m,
            });
        }
        event.process_id = Some(head.idprup);
        event.scale = Some(head.scalup);
        event.alpha_qed = Some(head.aqedup);
        event.alpha_qcd = Some(head.aqcdup);
        Ok(())
    }
}

/// A parse error at the current line, or a truncation error when that line was the last of the
/// input (a file cut in the middle of a line).
fn content_error<R: BufRead>(lines: &mut LineReader<R>, message: String) -> Error {
    let pos = lines.position();
    match lines.next_line() {
        Ok(None) => Error::Truncated {
            pos,
            message: format!("the input ends inside an event ({message})"),
        },
        _ => Error::Parse { pos, message },
    }
}

/// Go on after the `</init>` or `</event>` tag `t` starts with, on the rest of its line: an
/// `<event>` tag there is an error (it must begin its line: the count of `--chunk` finds events
/// by their lines), a comment opened there goes on, `</LesHouchesEvents>` starts the epilogue (read by
/// the next [`Reader::read_event`]). `line` is the whole line, for the message when the text
/// kept there is not UTF-8.
fn after_close(
    state: &mut State,
    run: &mut RunInfo,
    t: &[u8],
    line: &[u8],
) -> std::result::Result<(), String> {
    let Some(from) = tag_end(t).map(|e| e + 1) else {
        return Ok(());
    };
    let rest = &t[from..];
    if rest.trim_ascii().is_empty() {
        return Ok(());
    }
    match scan_between(rest, false, &mut state.in_comment) {
        Between::Nothing | Between::Event(_) => Ok(()),
        Between::Misplaced(at) => Err(misplaced_event(&t[..from + at])),
        Between::End(at) => {
            let epilogue = epilogue_start(&rest[at..]).map_err(|_| not_utf8(line))?;
            state.in_epilogue = true;
            if let Some(lhe) = run.lhe.as_mut() {
                lhe.epilogue.push_str(&epilogue);
            }
            Ok(())
        }
    }
}

/// What text between events holds ([`scan_between`]).
enum Between {
    /// Nothing the reader acts on: blanks, comments, text, other tags.
    Nothing,
    /// An `<event` tag at this offset that begins its line.
    Event(usize),
    /// An `<event` tag at this offset after other text on its line.
    Misplaced(usize),
    /// A `</LesHouchesEvents` tag at this offset.
    End(usize),
}

/// The first `<event` or `</LesHouchesEvents` tag outside comments in `s`, text between events:
/// a line (`line_start`) or what follows `</init>` or `</event>` on one. `in_comment` says
/// whether `s` starts inside a `<!--` comment and becomes whether it ends in one (when no tag
/// was found).
fn scan_between(s: &[u8], line_start: bool, in_comment: &mut bool) -> Between {
    let mut i = 0;
    loop {
        if *in_comment {
            match memmem::find(&s[i..], b"-->") {
                Some(k) => {
                    i += k + 3;
                    *in_comment = false;
                }
                None => return Between::Nothing,
            }
        }
        let Some(j) = memchr::memchr(b'<', &s[i..]) else {
            return Between::Nothing;
        };
        let at = i + j;
        let r = &s[at..];
        if r.starts_with(b"<!--") {
            *in_comment = true;
            i = at + 4;
        } else if is_tag(r, b"event") {
            return if line_start && s[..at].trim_ascii().is_empty() {
                Between::Event(at)
            } else {
                Between::Misplaced(at)
            };
        } else if is_tag(r, b"/LesHouchesEvents") {
            return Between::End(at);
        } else {
            i = at + 1;
        }
    }
}

/// The error for an `<event` tag after the text `before` on its line.
fn misplaced_event(before: &[u8]) -> String {
    format!(
        "an <event> tag must begin its line (put it on a line of its own); found after '{}'",
        show(before.trim_ascii())
    )
}

/// The start of the epilogue from `t`, which starts with `</LesHouchesEvents>`: the text after
/// the tag (an error when it is not UTF-8).
fn epilogue_start(t: &[u8]) -> std::result::Result<String, std::str::Utf8Error> {
    let rest = tag_end(t).map_or(&[][..], |e| t[e + 1..].trim_ascii_end());
    let mut epilogue = String::new();
    if !rest.trim_ascii().is_empty() {
        push_text(&mut epilogue, rest)?;
        epilogue.push('\n');
    }
    Ok(epilogue)
}

/// Which multi-line weight block the trailer is inside.
#[derive(Clone, Copy)]
enum Block {
    None,
    Rwgt,
    Weights,
}

impl State {
    /// Parse `<wgt id=..>value</wgt>` items of `s` until `</rwgt>`; the offset after
    /// `</rwgt>` when the block closes in `s`, a part of the line `line` (for the message of an
    /// id that is not UTF-8). (The hot path of MadGraph files: no allocation.)
    fn rwgt_items(
        &mut self,
        s: &[u8],
        line: &[u8],
        run: &mut RunInfo,
        event: &mut Event,
        extra: &mut LheEventExtra,
    ) -> std::result::Result<Option<usize>, String> {
        let mut i = 0;
        loop {
            while i < s.len() && s[i].is_ascii_whitespace() {
                i += 1;
            }
            let r = &s[i..];
            match r.first() {
                None => return Ok(None),
                Some(b'<') => {}
                Some(_) => {
                    return Err(format!(
                        "unexpected text in <rwgt>: '{}'",
                        show(r.trim_ascii())
                    ))
                }
            }
            // The usual form, `<wgt id='ID'> VALUE </wgt>`, in one pass.
            if let Some((id, value, used)) = simple_wgt(r) {
                let slot = self
                    .slot_for_id(id, run, &mut event.weights)
                    .ok_or_else(|| not_utf8(line))?;
                self.mark_given(slot, id)?;
                if let Some(w) = event.weights.get_mut(slot) {
                    *w = value;
                }
                extra.weight_layout.rwgt.push(slot as u32);
                i += used;
                continue;
            }
            if is_tag(r, b"/rwgt") {
                let end = tag_end(r).ok_or("the </rwgt> tag is not closed")?;
                return Ok(Some(i + end + 1));
            }
            if !is_tag(r, b"wgt") {
                return Err(format!("unexpected '{}' in <rwgt>", show(r)));
            }
            let (attrs, end) =
                tag_attributes(r, 3).ok_or("the <wgt> tag is not closed on its line")?;
            let id = wgt_id(attrs).ok_or_else(|| format!("<wgt> without id: '{}'", show(r)))?;
            let body = &r[end..];
            let close = body
                .iter()
                .position(|&b| b == b'<')
                .filter(|&c| body[c..].starts_with(b"</wgt"))
                .ok_or("<wgt> not closed by </wgt> on its line")?;
            let value_text = body[..close].trim_ascii();
            let value = lenient_f64(value_text).ok_or_else(|| {
                format!(
                    "expected a weight value in <wgt>, found '{}'",
                    show(value_text)
                )
            })?;
            let slot = self
                .slot_for_id(id, run, &mut event.weights)
                .ok_or_else(|| not_utf8(line))?;
            self.mark_given(slot, id)?;
            if let Some(w) = event.weights.get_mut(slot) {
                *w = value;
            }
            extra.weight_layout.rwgt.push(slot as u32);
            let close_end = body[close..]
                .iter()
                .position(|&b| b == b'>')
                .ok_or("the </wgt> tag is not closed")?;
            i += end + close + close_end + 1;
        }
    }

    /// The weight slot of `id`, appending a new name when it is new; `None` when `id` is not
    /// UTF-8 (a weight name is text: it would be kept altered).
    fn slot_for_id(
        &mut self,
        id: &[u8],
        run: &mut RunInfo,
        weights: &mut Vec<f64>,
    ) -> Option<usize> {
        let guess = self.next_guess;
        if let Some(name) = run.weight_names.get(guess) {
            if short_eq(name.as_bytes(), id) {
                self.next_guess = guess + 1;
                return Some(guess);
            }
        }
        std::str::from_utf8(id).ok()?;
        let key = unescape(id);
        let slot = match self.weight_slots.get(&*key) {
            Some(&s) => s as usize,
            None => {
                let s = run.weight_names.len();
                run.weight_names.push(key.to_string());
                self.weight_slots.insert(key.into_owned(), s as u32);
                s
            }
        };
        if weights.len() < run.weight_names.len() {
            weights.resize(run.weight_names.len(), f64::NAN);
        }
        self.next_guess = slot + 1;
        Some(slot)
    }

    /// Note that this event's `<rwgt>` gives weight `slot` (of id `id`) its value: an error
    /// when it gave one already. An event holds one value per weight, and taking the last
    /// would lose the first without a word (LHE output wrote the last one twice).
    #[inline]
    fn mark_given(&mut self, slot: usize, id: &[u8]) -> std::result::Result<(), String> {
        if self.given.len() <= slot {
            self.given.resize(slot + 1, 0);
        }
        if self.given[slot] == self.serial {
            return Err(format!(
                "the weight id '{}' is given twice in this event (<wgt id> must be unique in an event: one of the two values would be lost)",
                show(id)
            ));
        }
        self.given[slot] = self.serial;
        Ok(())
    }

    /// Collect the numbers of a `<weights>` block in `s`; the offset after `</weights>` when it closes.
    fn weights_items(&mut self, s: &[u8]) -> std::result::Result<Option<usize>, String> {
        let close = memchr::memchr_iter(b'<', s).find(|&i| s[i..].starts_with(b"</weights"));
        let (numbers, end) = match close {
            Some(i) => {
                let e = tag_end(&s[i..]).ok_or("the </weights> tag is not closed")?;
                (&s[..i], Some(i + e + 1))
            }
            None => (s, None),
        };
        let mut f = NumFields::new(numbers);
        while !f.is_done() {
            let v = f.f64("a weight in <weights>")?;
            self.positional.push(v);
        }
        Ok(end)
    }

    /// Give the positional `<weights>` values their slots (see the module documentation);
    /// an error when one's name, `weights_<k>`, is an id this event's `<rwgt>` gave.
    fn place_positional(
        &mut self,
        run: &mut RunInfo,
        event: &mut Event,
        extra: &mut LheEventExtra,
    ) -> std::result::Result<(), String> {
        let layout = &mut extra.weight_layout;
        if !layout.has_weights_tag {
            return Ok(());
        }
        let n = self.positional.len();
        if !layout.has_rwgt && n == self.declared && n > 0 {
            for (k, &v) in self.positional.iter().enumerate() {
                event.weights[k + 1] = v;
                layout.weights_tag.push(k as u32 + 1);
            }
            return Ok(());
        }
        for (k, &v) in self.positional.iter().enumerate() {
            if self.positional_slots.len() <= k {
                let name = format!("weights_{}", k + 1);
                let slot = match self.weight_slots.get(&name) {
                    Some(&s) => s,
                    None => {
                        let s = run.weight_names.len() as u32;
                        run.weight_names.push(name.clone());
                        self.weight_slots.insert(name, s);
                        s
                    }
                };
                self.positional_slots.push(slot);
            }
            let slot = self.positional_slots[k] as usize;
            if self.given.get(slot) == Some(&self.serial) {
                return Err(format!(
                    "value {} of <weights> is the weight 'weights_{}', which this event's <rwgt> gives too (one of the two values would be lost)",
                    k + 1,
                    k + 1
                ));
            }
            if event.weights.len() < run.weight_names.len() {
                event.weights.resize(run.weight_names.len(), f64::NAN);
            }
            event.weights[slot] = v;
            layout.weights_tag.push(slot as u32);
        }
        Ok(())
    }

    /// Beam vertices, then one vertex per mother range (see the module documentation).
    fn build_graph(
        &mut self,
        event: &mut Event,
        extra: &mut LheEventExtra,
    ) -> std::result::Result<(), String> {
        let mothup = &self.mothup;
        let n = mothup.len();
        let keys = &mut self.vertex_keys;
        keys.clear();
        let arena = |lhe_index: i32| ParticleId(lhe_index as u32 + 1);

        // Incoming partons (ISTUP -1, no mothers) to the beams.
        let mut incoming: SmallVec<[usize; 4]> = SmallVec::new();
        // The event's own beams (ISTUP -9, status 4), the first two.
        let mut own: SmallVec<[usize; 2]> = SmallVec::new();
        for (k, m) in mothup.iter().enumerate() {
            let status = event.particles[k + 2].status;
            if *m == [0, 0] && status == 21 {
                incoming.push(k);
            } else if status == 4 && own.len() < 2 {
                own.push(k);
            }
        }
        let pz = |k: usize| event.particles[k + 2].momentum.pz;
        // The beam side (0: +z, 1: -z) of each of `ks`.
        let sides = |ks: &[usize]| -> SmallVec<[usize; 4]> {
            if let [a, b] = ks[..] {
                let first = if pz(a) < 0.0 && pz(b) > 0.0 { 1 } else { 0 };
                [first, 1 - first].into_iter().collect()
            } else {
                ks.iter().map(|&k| usize::from(pz(k) < 0.0)).collect()
            }
        };
        // The synthesised beams partons go to: none when the event has its own (their
        // partons' MOTHUP name them), none for a decay (one incoming particle, the
        // decaying one, not a parton of a beam), none for IDBMUP 0 (no beam).
        let synthesised = own.is_empty() && incoming.len() != 1;
        let (incoming_sides, own_sides) = (sides(&incoming), sides(&own));
        let mut beam_vertex: [Option<VertexId>; 2] = [None, None];
        for (&k, &beam) in incoming.iter().zip(&incoming_sides) {
            if !synthesised || event.particles[beam].pdg_id == 0 {
                continue;
            }
            let v = match beam_vertex[beam] {
                Some(v) => v,
                None => {
                    let v = event.add_vertex(Vertex::default());
                    keys.push([-1, -1]);
                    event.add_incoming(v, ParticleId(beam as u32));
                    beam_vertex[beam] = Some(v);
                    v
                }
            };
            event.add_outgoing(v, ParticleId(k as u32 + 2));
        }
        let first_incoming = incoming.first().copied();

        // Mother ranges.
        let mut inconsistent = false;
        let mut single_zero = false;
        for (k, &[m1, m2]) in mothup.iter().enumerate() {
            if m1 == 0 && m2 == 0 {
                continue;
            }
            if m1 != 0 && m2 == 0 {
                single_zero = true;
            }
            let (mut a, mut b) = (m1, if m2 == 0 { m1 } else { m2 });
            if m1 == 0 {
                a = m2;
                inconsistent = true;
            }
            for m in [a, b] {
                if m < 1 || m as usize > n {
                    return Err(format!(
                        "particle {} has mother {m} (MOTHUP {m1} {m2}), outside 1..{n}",
                        k + 1
                    ));
                }
            }
            if b < a {
                std::mem::swap(&mut a, &mut b);
                inconsistent = true;
            }
            let me = k as i32 + 1;
            if a <= me && me <= b {
                inconsistent = true;
                continue;
            }
            let p = ParticleId(k as u32 + 2);
            match event.particles[arena(a).index()].end_vertex {
                Some(v) => {
                    if keys.get(v.index()) != Some(&[a, b]) {
                        inconsistent = true;
                    }
                    event.add_outgoing(v, p);
                }
                None => {
                    let taken = (a..=b).find_map(|m| event.particles[arena(m).index()].end_vertex);
                    match taken {
                        Some(v) => {
                            inconsistent = true;
                            event.add_outgoing(v, p);
                        }
                        None => {
                            let v = event.add_vertex(Vertex::default());
                            keys.push([a, b]);
                            for m in a..=b {
                                event.add_incoming(v, arena(m));
                            }
                            event.add_outgoing(v, p);
                        }
                    }
                }
            }
        }
        if inconsistent {
            extra.mothers.extend_from_slice(mothup);
        }
        extra.single_mother_zero = single_zero;
        event.signal_vertex = first_incoming.and_then(|k| event.particles[k + 2].end_vertex);

        // The beams: the synthesised ones that begin a vertex (the others are removed),
        // else the event's own.
        let used = beam_vertex.map(|v| v.is_some());
        let removed = drop_unused_beams(event, used);
        extra.synthesized_beams = 2 - removed;
        let mut next = 0;
        for (side, &u) in used.iter().enumerate() {
            if u {
                event.beams[side] = Some(ParticleId(next));
                next += 1;
            }
        }
        for (&k, &side) in own.iter().zip(&own_sides) {
            event.beams[side] = Some(ParticleId((k + 2 - removed) as u32));
        }
        Ok(())
    }
}

/// Remove the synthesised beams (arena ids 0 and 1) that are not `used` (that
/// begin no vertex, so appear in none), renumbering the particles after them;
/// returns how many were removed.
fn drop_unused_beams(event: &mut Event, used: [bool; 2]) -> usize {
    let removed = match used {
        [true, true] => return 0,
        [true, false] => {
            event.particles.remove(1);
            1
        }
        [false, true] => {
            event.particles.remove(0);
            1
        }
        [false, false] => {
            event.particles.drain(..2);
            2
        }
    };
    let shift = |p: &mut ParticleId| {
        let before = u32::from(p.0 > 0 && !used[0]) + u32::from(p.0 > 1 && !used[1]);
        p.0 -= before;
    };
    for v in &mut event.vertices {
        v.incoming.iter_mut().for_each(shift);
        v.outgoing.iter_mut().for_each(shift);
    }
    removed
}

/// The synthesised beam particle `i` (0: +z, 1: -z) of an init beam.
fn beam_particle(beam: Option<&Beam>, i: usize) -> Particle {
    let (id, e) = beam.map_or((0, 0.0), |b| (b.pdg_id, b.energy));
    let m = crate::pdg::mass(id).unwrap_or(0.0);
    let p = (e * e - m * m).max(0.0).sqrt();
    let pz = if i == 0 { p } else { -p };
    Particle::new(id, 4, FourVector::new(0.0, 0.0, pz, e), m)
}

/// Clear an event's LHE extra for reuse, keeping its strings in `pool`.
fn recycle(extra: &mut LheEventExtra, pool: &mut Vec<String>) {
    extra.tag_attributes.clear();
    for s in extra.trailer.drain(..).chain(extra.leading.drain(..)) {
        if pool.len() < MAX_POOL {
            pool.push(s);
        }
    }
    extra.scales.clear();
    let layout = &mut extra.weight_layout;
    layout.rwgt.clear();
    layout.weights_tag.clear();
    layout.has_rwgt = false;
    layout.has_weights_tag = false;
    layout.rwgt_at = 0;
    layout.weights_at = 0;
    layout.weights_before_rwgt = false;
    extra.synthesized_beams = 0;
    extra.mothers.clear();
    extra.single_mother_zero = false;
}

/// A string holding `bytes`, reusing one of `pool`; an error when they are not UTF-8 (see
/// [`push_text`]).
fn pooled(
    pool: &mut Vec<String>,
    bytes: &[u8],
) -> std::result::Result<String, std::str::Utf8Error> {
    let text = std::str::from_utf8(bytes)?;
    let mut s = pool.pop().unwrap_or_default();
    s.clear();
    s.push_str(text);
    Ok(s)
}

/// Append `bytes`, text kept verbatim, to `out`; an error (nothing appended) when they are not
/// UTF-8: the caller refuses the line ([`LineReader::not_utf8`]), as replacing the bytes would
/// change the text without a word (and pylhe's XML parser refuses such files too).
fn push_text(out: &mut String, bytes: &[u8]) -> std::result::Result<(), std::str::Utf8Error> {
    out.push_str(std::str::from_utf8(bytes)?);
    Ok(())
}

// ---------------------------------------------------------------------------
// Header and init

/// Tracks comments, CDATA sections and the `<header>` block while scanning header lines.
#[derive(Default, Clone, Copy)]
struct XmlScan {
    comment: bool,
    cdata: bool,
    header: bool,
}

impl XmlScan {
    /// A hint for errors when the scan ends inside a comment or CDATA section.
    fn unclosed(&self) -> &'static str {
        if self.comment {
            " (a <!-- comment in the header is never closed)"
        } else if self.cdata {
            " (a <![CDATA[ section in the header is never closed)"
        } else {
            ""
        }
    }

    /// Advance over one line; the offset of an `<init>` tag outside comments, CDATA and `<header>`.
    fn find_init(&mut self, line: &[u8]) -> Option<usize> {
        let mut i = 0;
        while i < line.len() {
            if self.comment || self.cdata {
                let close: &[u8] = if self.comment { b"-->" } else { b"]]>" };
                match memmem::find(&line[i..], close) {
                    Some(j) => {
                        i += j + close.len();
                        self.comment = false;
                        self.cdata = false;
                    }
                    None => return None,
                }
                continue;
            }
            i += memchr::memchr(b'<', &line[i..])?;
            let r = &line[i..];
            if r.starts_with(b"<!--") {
                self.comment = true;
                i += 4;
            } else if r.starts_with(b"<![CDATA[") {
                self.cdata = true;
                i += 9;
            } else if self.header {
                if is_tag(r, b"/header") {
                    self.header = false;
                }
                i += 1;
            } else if is_tag(r, b"header") {
                let self_closing = tag_end(r).is_some_and(|e| e > 0 && r[e - 1] == b'/');
                self.header = !self_closing;
                i += 1;
            } else if is_tag(r, b"init") {
                return Some(i);
            } else {
                i += 1;
            }
        }
        None
    }

    fn inside(&self) -> bool {
        self.comment || self.cdata || self.header
    }
}

/// Read the preamble, the root tag and the header; return the line holding `<init` (from the
/// tag on) and the file line of the header's first line (`LheRunExtra.header` has one line per
/// file line from there).
fn read_header<R: BufRead>(
    lines: &mut LineReader<R>,
    run: &mut RunInfo,
    extra: &mut LheRunExtra,
) -> Result<(Vec<u8>, u64)> {
    let mut root = loop {
        let Some(line) = lines.next_line()? else {
            return Err(lines.truncated("expected the <LesHouchesEvents> tag"));
        };
        let kept = match memmem::find(line, b"<LesHouchesEvents") {
            Some(pos) => &line[..pos],
            None => line,
        };
        if push_text(&mut extra.preamble, kept).is_err() {
            return Err(lines.not_utf8());
        }
        if kept.len() < line.len() {
            break line[kept.len()..].to_vec();
        }
        extra.preamble.push('\n');
    };
    // The root tag may span lines.
    let after = loop {
        if let Some((attrs, end)) = tag_attributes(&root, b"LesHouchesEvents".len()) {
            if push_text(&mut extra.root_attributes, attrs).is_err() {
                // (the current line is the tag's last: the bytes may be on an earlier one)
                return Err(lines.not_utf8());
            }
            if let Some(v) = attribute(attrs, b"version") {
                run.format_version = unescape(v).into_owned();
            }
            break root[end..].to_vec();
        }
        match lines.next_line()? {
            Some(l) if root.len() < 1 << 16 => {
                root.push(b'\n');
                root.extend_from_slice(l);
            }
            Some(_) => return Err(lines.error("the <LesHouchesEvents> tag is not closed")),
            None => return Err(lines.truncated("the <LesHouchesEvents> tag is not closed")),
        }
    };

    let mut scan = XmlScan::default();
    let mut first = (!after.trim_ascii().is_empty()).then_some(after);
    let header_line = lines.line_number() + u64::from(first.is_none());
    loop {
        let owned;
        let line: &[u8] = match first.take() {
            Some(f) => {
                owned = f;
                &owned
            }
            None => match lines.next_line()? {
                Some(l) => l,
                None => {
                    let message = format!("expected <init> after the header{}", scan.unclosed());
                    return Err(lines.truncated(message));
                }
            },
        };
        if extra.header.len() > MAX_HEADER {
            let message = format!(
                "the header is longer than {} MiB and has no <init>{}",
                MAX_HEADER >> 20,
                scan.unclosed()
            );
            return Err(lines.error(message));
        }
        let before = scan;
        if let Some(k) = scan.find_init(line) {
            let prefix = &line[..k];
            if !prefix.trim_ascii().is_empty() {
                // The text before the tag becomes a header line of its own, so it
                // must pass as one: a `<header` or `<init` cut off by the tag
                // (`<init<init>`) would open a tag at that line's end, and an
                // `<event` tag before it is an event before `<init>`.
                let mut again = before;
                let t = prefix.trim_ascii();
                if again.find_init(prefix).is_some() || again.inside() {
                    let message = format!("a broken tag before the <init> tag: '{}'", show(t));
                    return Err(lines.error(message));
                }
                if let Some(message) = event_before_init(t) {
                    return Err(lines.error(message));
                }
                if push_text(&mut extra.header, prefix).is_err() {
                    return Err(lines.not_utf8());
                }
                extra.header.push('\n');
            }
            return Ok((line[k..].to_vec(), header_line));
        }
        if !scan.inside() {
            if let Some(message) = event_before_init(line.trim_ascii_start()) {
                return Err(lines.error(message));
            }
        }
        if push_text(&mut extra.header, line).is_err() {
            return Err(lines.not_utf8());
        }
        extra.header.push('\n');
    }
}

/// The error for header text `t` (from its first byte that is not a blank)
/// that starts an event or closes the file: `<init>` has not been met yet.
fn event_before_init(t: &[u8]) -> Option<String> {
    (is_tag(t, b"event") || is_tag(t, b"/LesHouchesEvents"))
        .then(|| format!("expected <init> before '{}'", show(t)))
}

/// Read the init block from its tag (`init_line`) to `</init>`; the closing line from its
/// `</init>` tag on (empty when text came before the tag). `trailer_lines` gets the file line
/// of each `init_trailer` line.
fn read_init<R: BufRead>(
    lines: &mut LineReader<R>,
    init_line: &[u8],
    run: &mut RunInfo,
    extra: &mut LheRunExtra,
    trailer_lines: &mut Vec<u64>,
) -> Result<Vec<u8>> {
    let Some((attrs, end)) = tag_attributes(init_line, 4) else {
        return Err(lines.error("the <init> tag is not closed on its line"));
    };
    if push_text(&mut extra.init_attributes, attrs).is_err() {
        return Err(lines.not_utf8());
    }
    let mut nprup: Option<usize> = None;
    // Until the first line after the NPRUP process lines that is not blank: a process
    // line there is one more than NPRUP (what follows them never parses as one).
    let mut after_processes = false;
    let mut closing = Vec::new();
    let mut first = Some(init_line[end..].to_vec()).filter(|r| !r.trim_ascii().is_empty());
    loop {
        let owned;
        let line: &[u8] = match first.take() {
            Some(f) => {
                owned = f;
                &owned
            }
            None => match lines.next_line()? {
                Some(l) => l,
                None => return Err(lines.truncated("the <init> block is not closed by </init>")),
            },
        };
        let t = line.trim_ascii_start();
        if is_tag(t, b"/init") {
            closing = t.to_vec();
            break;
        }
        if is_tag(t, b"event") {
            // Without this the events would be read into the init block up to the end.
            return Err(lines.error(
                "expected </init> before the first <event>: the <init> block is not closed",
            ));
        }
        let (content, closes) = match line.trim_ascii_end().strip_suffix(b"</init>") {
            Some(c) => (c, true),
            None => (line, false),
        };
        let ct = content.trim_ascii_start();
        let numeric = !(ct.is_empty() || ct[0] == b'#' || ct[0] == b'<');
        if after_processes && !ct.is_empty() {
            after_processes = false;
            if let (true, Some(n)) = (numeric, nprup) {
                if parse_process_line(ct).is_ok() {
                    return Err(lines.error(format!(
                        "the <init> block has more process lines than NPRUP = {n}"
                    )));
                }
            }
        }
        let counted = (nprup.is_some(), run.processes.len());
        let result = match nprup {
            None if numeric => parse_beam_line(ct, run).map(|n| nprup = Some(n)),
            Some(n) if numeric && run.processes.len() < n => {
                parse_process_line(ct).map(|p| run.processes.push(p))
            }
            _ => {
                if !ct.is_empty() || !closes {
                    // Text before `</init>` on the closing line keeps the tag, so that
                    // the writer closes the block on that same line: on a line of its
                    // own, `  <event</init>` would turn into an event tag inside the
                    // block and `x</init></init>` into a close and a stray tag.
                    let kept = if closes {
                        line.trim_ascii_end()
                    } else {
                        content
                    };
                    let mut s = String::new();
                    if push_text(&mut s, kept).is_err() {
                        return Err(lines.not_utf8());
                    }
                    extra.init_trailer.push(s);
                    trailer_lines.push(lines.line_number());
                }
                Ok(())
            }
        };
        if let Err(m) = result {
            return Err(lines.error(m));
        }
        if counted != (nprup.is_some(), run.processes.len()) {
            // a beam or process line: the last one expected?
            after_processes = nprup == Some(run.processes.len());
        }
        if closes {
            break;
        }
    }
    match nprup {
        None => Err(lines.error("the <init> block has no beam line")),
        Some(n) if run.processes.len() < n => Err(lines.error(format!(
            "the <init> block has {} process lines but NPRUP = {n}",
            run.processes.len()
        ))),
        _ => Ok(closing),
    }
}

/// IDBMUP1 IDBMUP2 EBMUP1 EBMUP2 PDFGUP1 PDFGUP2 PDFSUP1 PDFSUP2 IDWTUP NPRUP; returns NPRUP.
fn parse_beam_line(t: &[u8], run: &mut RunInfo) -> std::result::Result<usize, String> {
    let mut f = NumFields::new(t);
    let id = [f.i32("IDBMUP1")?, f.i32("IDBMUP2")?];
    let e = [f.f64("EBMUP1")?, f.f64("EBMUP2")?];
    let group = [f.i32("PDFGUP1")?, f.i32("PDFGUP2")?];
    let set = [f.i32("PDFSUP1")?, f.i32("PDFSUP2")?];
    run.weighting_strategy = Some(f.i32("IDWTUP")?);
    let n = f.int("NPRUP")?;
    f.finish("NPRUP")?;
    let n = usize::try_from(n).map_err(|_| format!("expected NPRUP >= 0, found {n}"))?;
    for i in 0..2 {
        run.beams.push(Beam {
            pdg_id: id[i],
            energy: e[i],
            pdf_group: group[i],
            pdf_set: set[i],
        });
    }
    Ok(n)
}

/// XSECUP XERRUP XMAXUP LPRUP.
fn parse_process_line(t: &[u8]) -> std::result::Result<Process, String> {
    let mut f = NumFields::new(t);
    let p = Process {
        cross_section: f.f64("XSECUP")?,
        error: f.f64("XERRUP")?,
        max_weight: f.f64("XMAXUP")?,
        id: f.i32("LPRUP")?,
    };
    f.finish("LPRUP")?;
    Ok(p)
}

/// The weight ids declared in `<initrwgt>` blocks so far, in order.
#[derive(Default)]
struct Declared {
    ids: Vec<String>,
    /// Per id: the `<initrwgt>` block (counted over the texts parsed) and the
    /// offset in its text of the `<weight` tag that declared it.
    at: HashMap<String, (usize, usize)>,
    blocks: usize,
}

/// Weight groups and ids of every `<initrwgt>` block in `text`. An id that an earlier block
/// declared is skipped: files repeat the header's block inside `<init>` (HepMC3's
/// `LHEF_example.lhe`, pylhe's `testlhef3.lhe`). An id declared twice in one block is an
/// error, (offset of its second `<weight` tag, of its first, the id): an event's `<wgt id>`
/// could not say which of the two weights it gives.
fn parse_initrwgt(
    text: &str,
    groups: &mut Vec<(String, Vec<String>)>,
    descriptions: &mut Vec<(String, String)>,
    ids: &mut Declared,
) -> std::result::Result<(), (usize, usize, String)> {
    let text = blank_comments(text);
    let bytes = text.as_bytes();
    let mut from = 0;
    while let Some(start) = memmem::find(&bytes[from..], b"<initrwgt").map(|i| i + from) {
        let end = memmem::find(&bytes[start..], b"</initrwgt").map_or(bytes.len(), |i| i + start);
        let region = &bytes[start..end];
        from = end.max(start + 1);
        if !is_tag(region, b"initrwgt") {
            continue;
        }
        ids.blocks += 1;
        let block = ids.blocks;
        let mut group: Option<usize> = None;
        let mut i = 0;
        while let Some(j) = memchr::memchr(b'<', &region[i..]) {
            i += j;
            let r = &region[i..];
            if is_tag(r, b"weightgroup") {
                let attrs = tag_attributes(r, 11).map_or(&[][..], |(a, _)| a);
                let name = attribute(attrs, b"name")
                    .or_else(|| attribute(attrs, b"type"))
                    .map(|v| unescape(v).into_owned())
                    .unwrap_or_default();
                groups.push((name, Vec::new()));
                group = Some(groups.len() - 1);
            } else if is_tag(r, b"/weightgroup") {
                group = None;
            } else if is_tag(r, b"weight") {
                let Some((attrs, end)) = tag_attributes(r, 6) else {
                    break;
                };
                let self_closing = r[end - 2] == b'/';
                let description = if self_closing {
                    String::new()
                } else {
                    let body = &r[end..];
                    let close = memmem::find(body, b"</weight").unwrap_or(body.len());
                    String::from_utf8_lossy(body[..close].trim_ascii()).into_owned()
                };
                if let Some(id) = attribute(attrs, b"id") {
                    let id = unescape(id).into_owned();
                    match ids.at.get(&id) {
                        Some(&(b, first)) if b == block => return Err((start + i, first, id)),
                        Some(_) => {}
                        None => {
                            ids.at.insert(id.clone(), (block, start + i));
                            let g = match group {
                                Some(g) => g,
                                None => {
                                    groups.push((String::new(), Vec::new()));
                                    let g = groups.len() - 1;
                                    group = Some(g);
                                    g
                                }
                            };
                            groups[g].1.push(id.clone());
                            descriptions.push((id.clone(), description));
                            ids.ids.push(id);
                        }
                    }
                }
            }
            i += 1;
        }
    }
    groups.retain(|(_, ids)| !ids.is_empty());
    Ok(())
}

/// The name XWGTUP gets, `RunInfo::weight_names[0]`: [`XWGTUP_NAME`] unless a declared id is
/// that name, else the first of `XWGTUP`, `XWGTUP_2`, `XWGTUP_3`, .. that no id takes, also
/// once blanks are `_` as HepMC3 output writes them (a HepMC file cannot have two weights of
/// one name). From the declared ids alone, so every chunk, piece and joined input of a run
/// agrees.
fn xwgtup_name(ids: &[String]) -> String {
    if !ids.iter().any(|id| id == XWGTUP_NAME) {
        return XWGTUP_NAME.to_string();
    }
    let taken: std::collections::HashSet<String> = ids
        .iter()
        .map(|id| crate::io::hepmc3_weight_name(id))
        .collect();
    let mut k = 1usize;
    loop {
        let name = if k == 1 {
            "XWGTUP".to_string()
        } else {
            format!("XWGTUP_{k}")
        };
        if !taken.contains(&name) {
            return name;
        }
        k += 1;
    }
}

/// `text` with its XML comments `<!-- .. -->` blanked out (every byte a space, so offsets stay):
/// an `<initrwgt>` or `<weight>` tag in a comment (a declaration disabled) declares nothing, as
/// for an XML parser such as pylhe's. CDATA sections are passed over (a `<!--` in one opens
/// no comment) and kept.
fn blank_comments(text: &str) -> std::borrow::Cow<'_, str> {
    let bytes = text.as_bytes();
    let mut blanked: Option<Vec<u8>> = None;
    let mut i = 0;
    while let Some(j) = memchr::memchr(b'<', &bytes[i..]) {
        i += j;
        let r = &bytes[i..];
        if r.starts_with(b"<![CDATA[") {
            i = memmem::find(r, b"]]>").map_or(bytes.len(), |k| i + k + 3);
        } else if r.starts_with(b"<!--") {
            let end = memmem::find(&r[4..], b"-->").map_or(bytes.len(), |k| i + 4 + k + 3);
            blanked.get_or_insert_with(|| bytes.to_vec())[i..end].fill(b' ');
            i = end;
        } else {
            i += 1;
        }
    }
    match blanked {
        // (whole characters were replaced, from a `<` to a `>` or the end: still UTF-8)
        Some(b) => std::borrow::Cow::Owned(String::from_utf8_lossy(&b).into_owned()),
        None => std::borrow::Cow::Borrowed(text),
    }
}

/// `<generator name=.. version=..>description</generator>` tags starting a line of `text`.
fn parse_generators(text: &str, tools: &mut Vec<Tool>) {
    let bytes = text.as_bytes();
    let mut line_start = 0;
    while line_start < bytes.len() {
        let line_end =
            memchr::memchr(b'\n', &bytes[line_start..]).map_or(bytes.len(), |i| i + line_start);
        let line = &bytes[line_start..line_end];
        let t = line.trim_ascii_start();
        if is_tag(t, b"generator") {
            let offset = line_start + (line.len() - t.len());
            let r = &bytes[offset..];
            if let Some((attrs, end)) = tag_attributes(r, 9) {
                let description = if r[end - 2] == b'/' {
                    String::new()
                } else {
                    let body = &r[end..];
                    let close = memmem::find(body, b"</generator").unwrap_or(0);
                    String::from_utf8_lossy(body[..close].trim_ascii()).into_owned()
                };
                let get = |name: &[u8]| {
                    attribute(attrs, name)
                        .map(|v| unescape(v).into_owned())
                        .unwrap_or_default()
                };
                tools.push(Tool {
                    name: get(b"name"),
                    version: get(b"version"),
                    description,
                });
            }
        }
        line_start = line_end + 1;
    }
}

/// The lenient parse of MadGraph run and param cards in the header.
fn parse_cards(header: &str, cards: &mut Vec<(String, String, String)>) {
    for (tag, close) in [("<MGRunCard", "</MGRunCard")] {
        for body in regions(header, tag, close) {
            for line in body.lines() {
                let line = strip_cdata(line);
                let line = line.split('!').next().unwrap_or("");
                let t = line.trim();
                if t.starts_with('#') {
                    continue;
                }
                let Some((value, name)) = t.split_once('=') else {
                    continue;
                };
                let (value, name) = (value.trim(), name.trim());
                if value.is_empty() || name.is_empty() || name.contains(char::is_whitespace) {
                    continue;
                }
                cards.push(("run_card".into(), name.into(), value.into()));
            }
        }
    }
    for (tag, close) in [("<slha", "</slha"), ("<MGParamCard", "</MGParamCard")] {
        for body in regions(header, tag, close) {
            let mut block: Option<String> = None;
            for line in body.lines() {
                let line = strip_cdata(line);
                let line = line.split('#').next().unwrap_or("");
                let mut words = line.split_whitespace();
                let Some(first) = words.next() else {
                    continue;
                };
                if first.eq_ignore_ascii_case("block") {
                    // SLHA is case-insensitive: block names are listed in upper case.
                    block = words.next().map(str::to_ascii_uppercase);
                    continue;
                }
                if first.eq_ignore_ascii_case("decay") {
                    block = None;
                    if let (Some(id), Some(width)) = (words.next(), words.next()) {
                        cards.push(("param_card".into(), format!("DECAY {id}"), width.into()));
                    }
                    continue;
                }
                let Some(b) = &block else {
                    continue;
                };
                let fields: Vec<&str> = std::iter::once(first).chain(words).collect();
                if let Some((value, indices)) = fields.split_last() {
                    if indices.is_empty() {
                        cards.push(("param_card".into(), b.clone(), (*value).into()));
                    } else {
                        cards.push((
                            "param_card".into(),
                            format!("{b} {}", indices.join(" ")),
                            (*value).into(),
                        ));
                    }
                }
            }
        }
    }
}

/// The bodies of the `open ... close` blocks of `text` (after the open tag's `>`).
fn regions<'a>(text: &'a str, open: &str, close: &str) -> Vec<&'a str> {
    let mut out = Vec::new();
    let mut from = 0;
    while let Some(i) = text[from..].find(open).map(|i| i + from) {
        let name = &open.as_bytes()[1..];
        let r = &text.as_bytes()[i..];
        if !is_tag(r, name) {
            from = i + 1;
            continue;
        }
        let Some(gt) = tag_end(r) else {
            break;
        };
        let body_start = i + gt + 1;
        let body_end = text[body_start..]
            .find(close)
            .map_or(text.len(), |j| j + body_start);
        out.push(&text[body_start..body_end]);
        from = body_end.max(body_start);
    }
    out
}

fn strip_cdata(line: &str) -> std::borrow::Cow<'_, str> {
    if line.contains("<![CDATA[") || line.contains("]]>") {
        std::borrow::Cow::Owned(line.replace("<![CDATA[", "").replace("]]>", ""))
    } else {
        std::borrow::Cow::Borrowed(line)
    }
}

/// Numeric attributes of a `<scales ...>` tag.
fn parse_scales(t: &[u8], scales: &mut Vec<(String, f64)>) {
    let attrs = match tag_attributes(t, 6) {
        Some((a, _)) => a,
        None => t.get(7..).unwrap_or(&[]),
    };
    for (name, value) in Attributes::new(attrs) {
        if let Some(v) = lenient_f64(value.trim_ascii()) {
            scales.push((String::from_utf8_lossy(name).into_owned(), v));
        }
    }
}

// ---------------------------------------------------------------------------
// Event lines and numbers

/// The text after the tag of a `#pdf` line (Pythia's tag, exactly: `#pdf`
/// then a blank or the end of the line), else None (`#pdfset`, `# pdf`).
pub(crate) fn pdf_fields(t: &[u8]) -> Option<&[u8]> {
    let rest = t.strip_prefix(b"#pdf")?;
    rest.first().is_none_or(|&b| b <= b' ').then_some(rest)
}

/// `id1 id2 x1 x2 Q xf1 xf2`, the fields of the `#pdf` line Pythia 8's LHE
/// writer puts after the particles (its reader takes them in this order; the
/// densities are x f(x), as HepMC's), with the LHAPDF set ids from the init's
/// PDFSUP when positive, else 0 (HepMC's value for an unknown set; Pythia's
/// HepMC interface writes 0 too). Anything else, a field too few or too many,
/// one that is not a number or a parton id that is not an integer, is None:
/// other tools may write other things after `#pdf`, and the line is kept
/// verbatim whatever it holds.
fn parse_pdf_line(fields: &[u8], beams: &[Beam]) -> Option<PdfInfo> {
    let mut f = NumFields::new(fields);
    let parton_id = [f.i32("id1").ok()?, f.i32("id2").ok()?];
    let x = [f.f64("x1").ok()?, f.f64("x2").ok()?];
    let scale = f.f64("Q").ok()?;
    let xf = [f.f64("xf1").ok()?, f.f64("xf2").ok()?];
    f.finish("xf2").ok()?;
    let set = |i: usize| beams.get(i).map_or(0, |b| b.pdf_set.max(0));
    Some(PdfInfo {
        parton_id,
        x,
        scale,
        xf,
        pdf_id: Some([set(0), set(1)]),
    })
}

/// The fields of the event's first line.
struct EventLine {
    nup: usize,
    idprup: i32,
    xwgtup: f64,
    scalup: f64,
    aqedup: f64,
    aqcdup: f64,
}

/// NUP IDPRUP XWGTUP SCALUP AQEDUP AQCDUP.
fn parse_event_line(t: &[u8]) -> std::result::Result<EventLine, String> {
    let mut f = NumFields::new(t);
    let nup = f.int("NUP")?;
    let nup = usize::try_from(nup).map_err(|_| format!("expected NUP >= 0, found {nup}"))?;
    let head = EventLine {
        nup,
        idprup: f.i32("IDPRUP")?,
        xwgtup: f.f64("XWGTUP")?,
        scalup: f.f64("SCALUP")?,
        aqedup: f.f64("AQEDUP")?,
        aqcdup: f.f64("AQCDUP")?,
    };
    f.finish("AQCDUP")?;
    Ok(head)
}

/// IDUP ISTUP MOTHUP1 MOTHUP2 ICOLUP1 ICOLUP2 PX PY PZ E M [VTIMUP [SPINUP]].
fn parse_particle(
    t: &[u8],
    p: &mut Particle,
    mothers: &mut [i32; 2],
) -> std::result::Result<(), String> {
    let mut f = NumFields::new(t);
    p.pdg_id = f.i32("IDUP")?;
    p.status = status_from_istup(f.i32("ISTUP")?);
    mothers[0] = f.i32("MOTHUP1")?;
    mothers[1] = f.i32("MOTHUP2")?;
    let c1 = f.i32("ICOLUP1")?;
    let c2 = f.i32("ICOLUP2")?;
    if c1 != 0 {
        p.flows.push((1, c1));
    }
    if c2 != 0 {
        p.flows.push((2, c2));
    }
    let px = f.f64("PX")?;
    let py = f.f64("PY")?;
    let pz = f.f64("PZ")?;
    let e = f.f64("E")?;
    p.momentum = FourVector::new(px, py, pz, e);
    p.mass = f.f64("M")?;
    if !f.is_done() {
        p.lifetime = f.f64("VTIMUP")?;
    }
    if !f.is_done() {
        p.spin = f.f64("SPINUP")?;
    }
    f.finish("SPINUP")
}

/// ISTUP to the model's status (see the module documentation).
pub(crate) fn status_from_istup(istup: i32) -> i32 {
    match istup {
        1 => 1,
        -1 => 21,
        2 => 22,
        -9 => 4,
        other => other,
    }
}

/// A cursor over the numbers of one line: whitespace separates fields, and a
/// field holding several glued numbers is split (see [`lex_fortran`]).
/// Space, tab, CR and every other control character separate numbers.
struct NumFields<'a> {
    rest: &'a [u8],
    pending: &'a [u8],
}

impl<'a> NumFields<'a> {
    fn new(line: &'a [u8]) -> Self {
        NumFields {
            rest: line,
            pending: &[],
        }
    }

    /// A byte loop, not [`crate::io::text::skip_blanks`]'s eight bytes at a
    /// time: here the branch predictor runs ahead to the next column, where
    /// the word-wide skip made each field's start wait on a load, a mask and a
    /// bit count (LHE reading 8-10% faster; tools/bench/NOTES.md).
    #[inline]
    fn skip_space(&mut self) {
        let n = self.rest.iter().take_while(|&&b| b <= b' ').count();
        self.rest = &self.rest[n..];
    }

    #[inline]
    fn token(&mut self, what: &str) -> std::result::Result<&'a [u8], String> {
        if !self.pending.is_empty() {
            return Ok(std::mem::take(&mut self.pending));
        }
        self.skip_space();
        let n = self.rest.iter().take_while(|&&b| b > b' ').count();
        if n == 0 {
            return Err(format!("missing field: expected {what}"));
        }
        let (tok, rest) = self.rest.split_at(n);
        self.rest = rest;
        Ok(tok)
    }

    fn is_done(&mut self) -> bool {
        self.skip_space();
        self.pending.is_empty() && self.rest.is_empty()
    }

    /// An error unless the line is used up.
    fn finish(&mut self, last: &str) -> std::result::Result<(), String> {
        if self.is_done() {
            return Ok(());
        }
        let extra = if self.pending.is_empty() {
            self.rest
        } else {
            self.pending
        };
        Err(format!("unexpected '{}' after {last}", show(extra)))
    }

    /// Keep what follows a number glued to it (it must start with a sign).
    fn keep_rest(
        &mut self,
        tok: &'a [u8],
        used: usize,
        what: &str,
    ) -> std::result::Result<(), String> {
        if used < tok.len() {
            if !matches!(tok[used], b'+' | b'-') {
                return Err(format!("expected {what} (a number), found '{}'", show(tok)));
            }
            self.pending = &tok[used..];
        }
        Ok(())
    }

    #[inline]
    fn f64(&mut self, what: &str) -> std::result::Result<f64, String> {
        if self.pending.is_empty() {
            // the usual case: a number ending at a blank or the end of the line
            self.skip_space();
            if let Some((v, n)) = crate::io::decimal::parse_partial(self.rest) {
                if self.rest.get(n).is_none_or(|&b| b <= b' ') {
                    self.rest = &self.rest[n..];
                    return Ok(v);
                }
            }
        }
        let tok = self.token(what)?;
        if let Some((v, n)) = crate::io::decimal::parse_partial(tok) {
            if n == tok.len() {
                return Ok(v);
            }
            // `5.0E+01-1.0E+00`: a complete number with exponent, then a glued one.
            if matches!(tok[n], b'+' | b'-') && tok[..n].iter().any(|&b| b == b'e' || b == b'E') {
                self.pending = &tok[n..];
                return Ok(v);
            }
        }
        let (v, n) = lex_fortran(tok)
            .ok_or_else(|| format!("expected {what} (a number), found '{}'", show(tok)))?;
        self.keep_rest(tok, n, what)?;
        Ok(v)
    }

    #[inline]
    fn int(&mut self, what: &str) -> std::result::Result<i64, String> {
        if self.pending.is_empty() {
            // the usual case: up to 18 digits ending at a blank or the end of the line
            self.skip_space();
            let r = self.rest;
            let sign = usize::from(matches!(r.first(), Some(b'+' | b'-')));
            let mut v: i64 = 0;
            let mut i = sign;
            while let Some(&b) = r.get(i) {
                let d = b.wrapping_sub(b'0');
                if d > 9 || i - sign >= 18 {
                    break;
                }
                v = v * 10 + d as i64;
                i += 1;
            }
            if i > sign && r.get(i).is_none_or(|&b| b <= b' ') {
                self.rest = &r[i..];
                return Ok(if r[0] == b'-' { -v } else { v });
            }
        }
        let tok = self.token(what)?;
        if let Some(v) = parse_i64(tok) {
            return Ok(v);
        }
        let err = || format!("expected {what} (an integer), found '{}'", show(tok));
        // Glued integers: `501-502`.
        let sign = usize::from(matches!(tok.first(), Some(b'+' | b'-')));
        let digits = tok[sign..]
            .iter()
            .take_while(|b| b.is_ascii_digit())
            .count();
        if digits > 0 && matches!(tok.get(sign + digits), Some(b'+' | b'-')) {
            self.pending = &tok[sign + digits..];
            return parse_i64(&tok[..sign + digits]).ok_or_else(err);
        }
        // An integer written as a float: `21.0`, `0.0E+00`. Whether it is one is
        // decided on the digits, not on the value: `1e-400` underflows to 0.0.
        let (v, n) = lex_fortran(tok).ok_or_else(err)?;
        if !integral_digits(&tok[..n]) || v.abs() > 9.007_199_254_740_992e15 {
            return Err(err());
        }
        self.keep_rest(tok, n, what)?;
        Ok(v as i64)
    }

    fn i32(&mut self, what: &str) -> std::result::Result<i32, String> {
        let v = self.int(what)?;
        i32::try_from(v).map_err(|_| format!("expected {what} (a 32-bit integer), found {v}"))
    }
}

/// Parse one Fortran-style number at the start of `tok`: optional sign, mantissa,
/// then an exponent with a letter `E`/`D` (any case) or, Fortran's form for
/// three-digit exponents, a sign and digits ending the token or followed by a sign
/// (`0.1-100`). Returns the value and the bytes used; what follows (a glued number) is the caller's.
fn lex_fortran(tok: &[u8]) -> Option<(f64, usize)> {
    let digits = |from: usize| {
        tok[from.min(tok.len())..]
            .iter()
            .take_while(|b| b.is_ascii_digit())
            .count()
    };
    let mut i = usize::from(matches!(tok.first(), Some(b'+' | b'-')));
    let int_digits = digits(i);
    i += int_digits;
    let mut frac_digits = 0;
    if tok.get(i) == Some(&b'.') {
        i += 1;
        frac_digits = digits(i);
        i += frac_digits;
    }
    if int_digits + frac_digits == 0 {
        return None;
    }
    let mantissa_end = i;
    let mut exponent: &[u8] = &[];
    match tok.get(i) {
        Some(b'e' | b'E' | b'd' | b'D') => {
            let mut j = i + 1;
            if matches!(tok.get(j), Some(b'+' | b'-')) {
                j += 1;
            }
            let n = digits(j);
            if n == 0 {
                return None;
            }
            exponent = &tok[i + 1..j + n];
            i = j + n;
        }
        Some(b'+' | b'-') => {
            let n = digits(i + 1);
            let end = i + 1 + n;
            if n > 0 && (end == tok.len() || matches!(tok[end], b'+' | b'-')) {
                exponent = &tok[i..end];
                i = end;
            }
        }
        _ => {}
    }
    let mut buf = [0u8; 64];
    let len = mantissa_end + 1 + exponent.len();
    if len > buf.len() {
        return None;
    }
    buf[..mantissa_end].copy_from_slice(&tok[..mantissa_end]);
    let mut n = mantissa_end;
    if !exponent.is_empty() {
        buf[n] = b'e';
        n += 1;
        buf[n..n + exponent.len()].copy_from_slice(exponent);
        n += exponent.len();
    }
    crate::io::decimal::parse(&buf[..n]).map(|v| (v, i))
}

/// True when the number `num` (as [`lex_fortran`] takes it: sign, mantissa,
/// exponent with or without a letter) is an integer exactly, by its digits:
/// `2.10E+01` is, `1.5`, `1e-400` and `0.99999999999999999999` are not
/// (their values, 1.5, 0.0 and 1.0, would say otherwise for the last two).
fn integral_digits(num: &[u8]) -> bool {
    let body = num
        .strip_prefix(b"+")
        .or(num.strip_prefix(b"-"))
        .unwrap_or(num);
    let exp_at = body
        .iter()
        .position(|&b| matches!(b, b'e' | b'E' | b'd' | b'D' | b'+' | b'-'))
        .unwrap_or(body.len());
    let (mantissa, exp) = body.split_at(exp_at);
    let exp = match exp.split_first() {
        Some((b, rest)) if b.is_ascii_alphabetic() => rest,
        _ => exp,
    };
    let (negative, exp_digits) = match exp.split_first() {
        Some((b'-', d)) => (true, d),
        Some((b'+', d)) => (false, d),
        _ => (false, exp),
    };
    // saturating: beyond 10^9 the answer no longer changes
    let mut e: i64 = 0;
    for &d in exp_digits.iter().take_while(|b| b.is_ascii_digit()) {
        e = (e * 10 + i64::from(d - b'0')).min(1 << 40);
    }
    if negative {
        e = -e;
    }
    let int_len = mantissa.iter().take_while(|&&b| b != b'.').count() as i64;
    let digits = mantissa.iter().filter(|&&b| b != b'.');
    // the place value of the last nonzero digit, 10^(int_len - 1 - j + e), must be >= 1
    match digits.enumerate().filter(|&(_, &d)| d != b'0').last() {
        None => true,
        Some((j, _)) => int_len - 1 - j as i64 + e >= 0,
    }
}

/// `<wgt id='ID'> VALUE </wgt>` (or `id="ID"`) at the start of `r`, ID
/// without `&` (no entities to expand) and VALUE a plain number: the id, the
/// value and the bytes taken. Anything else is left to the general code.
#[inline]
fn simple_wgt(r: &[u8]) -> Option<(&[u8], f64, usize)> {
    let rest = r.strip_prefix(b"<wgt id=")?;
    let (&q, rest) = rest.split_first()?;
    if q != b'\'' && q != b'"' {
        return None;
    }
    // Ids are short (`1`, `mg_reweight_12`): byte by byte, cheaper than a
    // memchr call; an entity (`&amp;`) needs unescaping, the general path.
    let mut k = 0;
    loop {
        let &b = rest.get(k)?;
        if b == q {
            break;
        }
        if b == b'&' {
            return None;
        }
        k += 1;
    }
    let id = &rest[..k];
    let after = rest[k + 1..].strip_prefix(b">")?;
    let body = crate::io::text::skip_blanks(after);
    let (value, n) = crate::io::decimal::parse_partial(body)?;
    let tail = crate::io::text::skip_blanks(&body[n..]);
    let tail = tail.strip_prefix(b"</wgt>")?;
    Some((id, value, r.len() - tail.len()))
}

/// `a == b` for the short strings of weight ids, without a call to memcmp.
#[inline]
fn short_eq(a: &[u8], b: &[u8]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x == y)
}

/// The `id` attribute of a `<wgt>` tag; `id='..'` first is the fast path.
#[inline]
fn wgt_id(attrs: &[u8]) -> Option<&[u8]> {
    if let Some(rest) = attrs.strip_prefix(b"id=") {
        if let Some(&q) = rest.first().filter(|&&q| q == b'"' || q == b'\'') {
            if let Some(close) = rest[1..].iter().position(|&b| b == q) {
                return Some(&rest[1..1 + close]);
            }
        }
    }
    attribute(attrs, b"id")
}

/// One number, whole token, with Fortran leniency.
fn lenient_f64(tok: &[u8]) -> Option<f64> {
    if let Some(v) = crate::io::decimal::parse(tok) {
        return Some(v);
    }
    match lex_fortran(tok) {
        Some((v, n)) if n == tok.len() => Some(v),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn numbers(line: &str) -> Vec<f64> {
        let mut f = NumFields::new(line.as_bytes());
        let mut out = Vec::new();
        while !f.is_done() {
            out.push(f.f64("x").unwrap());
        }
        out
    }

    /// The fast path takes MadGraph's form and leaves everything else to the
    /// general code (which reads it or says what is wrong).
    #[test]
    fn simple_wgt_takes_only_the_plain_form() {
        let line = b"<wgt id='12'> +8.4983487e+08 </wgt>  <wgt id='13'>1</wgt>";
        let (id, v, n) = simple_wgt(line).unwrap();
        assert_eq!((id, v), (&b"12"[..], 8.4983487e8));
        assert_eq!(&line[n..], b"  <wgt id='13'>1</wgt>");
        assert_eq!(
            simple_wgt(b"<wgt id=\"a b\">-1.5</wgt>").map(|r| r.1),
            Some(-1.5)
        );
        assert_eq!(
            simple_wgt(b"<wgt id=''>2</wgt>").map(|r| (r.0, r.1)),
            Some((&b""[..], 2.0))
        );
        for other in [
            &b"<wgt id='x&amp;y'>1</wgt>"[..], // an entity: unescaped by the general code
            b"<wgt id='1\">1</wgt>",           // quotes that do not match
            b"<wgt id='1'",                    // cut
            b"<wgt id='1'>1",                  // not closed
            b"<wgt id='1'>1 </wg>",
            b"<wgt id='1'>one</wgt>",
            b"<wgt  id='1'>1</wgt>", // other spacing: the general code
            b"<wgt id=1>1</wgt>",
        ] {
            assert!(
                simple_wgt(other).is_none(),
                "{}",
                String::from_utf8_lossy(other)
            );
        }
        assert!(short_eq(b"mg_reweight_1", b"mg_reweight_1"));
        assert!(!short_eq(b"mg_reweight_1", b"mg_reweight_2"));
        assert!(!short_eq(b"1", b"10"));
        assert!(short_eq(b"", b""));
    }

    #[test]
    fn fortran_numbers() {
        assert_eq!(numbers("1.0D+00 9.1d+01"), vec![1.0, 91.0]);
        assert_eq!(numbers("0.1-100"), vec![0.1e-100]);
        assert_eq!(numbers("5.0E+01-1.0E+00-2.0E+00"), vec![50.0, -1.0, -2.0]);
        assert_eq!(
            numbers("+1.0e+00 .5E+02 -.93E+03 9. -.0E+00"),
            vec![1.0, 50.0, -930.0, 9.0, -0.0]
        );
        assert_eq!(numbers("0.1-100-2.0E+00"), vec![0.1e-100, -2.0]);
        assert_eq!(numbers("1.0-2.0"), vec![1.0, -2.0]);
        assert!(numbers("-0.0")[0].is_sign_negative());
        let mut f = NumFields::new(b"1.0abc");
        assert!(f.f64("PX").unwrap_err().contains("PX"));
        let mut f = NumFields::new(b"1.0E");
        assert!(f.f64("PX").is_err());
    }

    #[test]
    fn lenient_integers() {
        let mut f = NumFields::new(b"21.0 0.0E+00 501-502 -1");
        assert_eq!(f.int("a").unwrap(), 21);
        assert_eq!(f.int("b").unwrap(), 0);
        assert_eq!(f.int("c").unwrap(), 501);
        assert_eq!(f.int("d").unwrap(), -502);
        assert_eq!(f.int("e").unwrap(), -1);
        assert!(f.is_done());
        let mut f = NumFields::new(b"1.5");
        assert!(f.int("IDUP").unwrap_err().contains("IDUP"));
        let mut f = NumFields::new(b"2.10E+01 -5.0D0 1.5+1 0.0E+00 1e3 .5E+01 -0.0");
        for want in [21, -5, 15, 0, 1000, 5, 0] {
            assert_eq!(f.int("x").unwrap(), want);
        }
    }

    /// An integer field's float form is judged by its digits: `1e-400` is
    /// 0.0 as a value (it underflows) but not an integer, like `1e-300`.
    #[test]
    fn integer_fields_that_underflow_are_not_integers() {
        for tok in [
            "1e-400",
            "1e-300",
            "-1.0E-400",
            "0.1",
            "1.00000000000000000001",
            "5D-999",
        ] {
            let mut f = NumFields::new(tok.as_bytes());
            let err = f.int("IDUP").unwrap_err();
            assert_eq!(err, format!("expected IDUP (an integer), found '{tok}'"));
        }
        assert!(integral_digits(b"0.000E-400"));
        assert!(integral_digits(b"1.5+1"));
        assert!(integral_digits(b"-120.0e-1"));
        assert!(!integral_digits(b"-121.0e-1"));
        assert!(integral_digits(b"1e99999999999999999999"));
    }

    #[test]
    fn particle_line() {
        let mut p = Particle::default();
        let mut m = [0; 2];
        parse_particle(
            b"21 -1 0 0 501 502 0.0E+00 0.0E+00 1.0E+02 1.0E+02 0.1-100 0.0E+00 9.0E+00",
            &mut p,
            &mut m,
        )
        .unwrap();
        assert_eq!((p.pdg_id, p.status, m), (21, 21, [0, 0]));
        assert_eq!(p.flows.as_slice(), &[(1, 501), (2, 502)]);
        assert_eq!(p.mass, 0.1e-100);
        assert_eq!(p.spin, 9.0);
        let err = parse_particle(b"21 1 1 2 0 0 1 2 3 4 0 0 9 7", &mut p, &mut m).unwrap_err();
        assert!(err.contains("'7'"), "{err}");
        let err = parse_particle(b"21 1 1 2 0 0 1 2 3", &mut p, &mut m).unwrap_err();
        assert!(err.contains("expected E"), "{err}");
    }

    #[test]
    fn run_card_and_param_card() {
        let header = "<MGRunCard>\n<![CDATA[\n#  comment = no\n 6500.0 = ebeam1 ! beam 1 energy\n {'default': False} = mxx_only ! x\n  True  = use_syst\n]]>\n</MGRunCard>\n\
<slha>\nBLOCK MASS # \n      6 1.730000e+02 # mt\nBLOCK YUKAWA\n 5 4.7e+00\nDECAY 6 1.491500e+00 # WT\n  1.0 2 5 24\n</slha>\n";
        let mut cards = Vec::new();
        parse_cards(header, &mut cards);
        let get = |c: &str, k: &str| {
            cards
                .iter()
                .find(|(a, b, _)| a == c && b == k)
                .map(|x| x.2.clone())
        };
        assert_eq!(get("run_card", "ebeam1").as_deref(), Some("6500.0"));
        assert_eq!(
            get("run_card", "mxx_only").as_deref(),
            Some("{'default': False}")
        );
        assert_eq!(get("run_card", "use_syst").as_deref(), Some("True"));
        assert_eq!(get("param_card", "MASS 6").as_deref(), Some("1.730000e+02"));
        assert_eq!(get("param_card", "YUKAWA 5").as_deref(), Some("4.7e+00"));
        assert_eq!(
            get("param_card", "DECAY 6").as_deref(),
            Some("1.491500e+00")
        );
        assert_eq!(cards.len(), 6, "{cards:?}");
    }

    #[test]
    fn initrwgt_groups() {
        let text = "<initrwgt>\n<weightgroup name='scale' combine=\"envelope\">\n<weight id=\"1\" MUR=\"0.5\"> mur=0.5 </weight>\n\
<weight id='2'>two\n lines</weight>\n</weightgroup>\n<weight id=\"x&amp;y\"/>\n</initrwgt>";
        let mut extra = LheRunExtra::default();
        let mut ids = Declared::default();
        let (mut groups, mut descriptions) = (Vec::new(), Vec::new());
        parse_initrwgt(text, &mut groups, &mut descriptions, &mut ids).unwrap();
        // repeated declarations in another block are skipped
        parse_initrwgt(text, &mut groups, &mut descriptions, &mut ids).unwrap();
        extra.weight_groups = groups;
        extra.weight_descriptions = descriptions;
        assert_eq!(ids.ids, vec!["1", "2", "x&y"]);
        assert_eq!(
            extra.weight_groups,
            vec![
                ("scale".to_string(), vec!["1".to_string(), "2".to_string()]),
                (String::new(), vec!["x&y".to_string()])
            ]
        );
        assert_eq!(extra.weight_descriptions[0].1, "mur=0.5");
        assert_eq!(extra.weight_descriptions[1].1, "two\n lines");
    }

    #[test]
    fn header_scan_ignores_init_in_comments_and_header() {
        let mut s = XmlScan::default();
        assert_eq!(s.find_init(b"<!-- <init> -->"), None);
        assert_eq!(s.find_init(b"<header> a < b && c <initrwgt>"), None);
        assert_eq!(s.find_init(b"<init>"), None);
        assert_eq!(s.find_init(b"</header>  <init>"), Some(11));
    }
}
