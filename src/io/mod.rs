//! Reading and writing event files.
//!
//! One module per format, all of the same shape (learned from noodles):
//! `<format>::Reader<R: BufRead>` built by `Reader::new(inner, name)`, which
//! reads the file header; `read_event(&mut Event) -> Result<bool>` filling the
//! caller's event (`false` at the end of input); `run_info()`; and a
//! `<format>::Writer<W: Write>` with `write_event(&Event, &RunInfo)` and
//! `finish(&RunInfo)`.
//!
//! [`open_reader`] opens a file by name, detects gzip and the format from the
//! content, and returns an [`AnyReader`]; [`create_writer`] makes an
//! [`AnyWriter`] writing to a file that is renamed into place only on success.

pub mod decimal;
pub mod delphes;
pub mod float;
pub mod gzblocks;
pub mod hepmc2;
pub mod hepmc3;
pub mod input;
pub mod jsonl;
pub mod lhe;
pub mod output;
pub mod pow10_table;
pub mod split;
pub mod text;

pub use float::FloatStyle;
pub use input::{Format, Input};
pub use output::Output;

use crate::error::{Error, Result};
use crate::event::{Event, RunInfo};
use std::io::BufRead;

/// Options shared by the writers.
#[derive(Debug, Clone, Copy, Default)]
pub struct WriteOptions {
    /// How floats are printed (shortest exact form by default).
    pub float_style: FloatStyle,
    /// Keep at most this many event weights (the first ones); `None`: all.
    pub max_weights: Option<usize>,
    /// Do not enforce Delphes' 16 KiB line limit in HepMC output (it is enforced by default:
    /// a longer line is an error that says which line and why).
    pub no_line_limit: bool,
}

/// Longest line Delphes' HepMC readers take (their buffer is 16 KiB).
pub const DELPHES_MAX_LINE: usize = 16383;

/// A reader of any supported input format, with the name and size of its input.
pub struct AnyReader {
    kind: ReaderKind,
    name: String,
    size: Option<u64>,
    bytes_read: std::sync::Arc<std::sync::atomic::AtomicU64>,
}

enum ReaderKind {
    Lhe(lhe::Reader<Box<dyn BufRead + Send>>),
    HepMC2(hepmc2::Reader<Box<dyn BufRead + Send>>),
    HepMC3(hepmc3::Reader<Box<dyn BufRead + Send>>),
}

/// A reader's state between events, from which readers of pieces of the
/// same input start ([`Fragments`]).
#[derive(Clone)]
pub enum ReaderState {
    /// HepMC2: the run information (the weight names of the latest `N` line).
    HepMC2(RunInfo),
    /// LHE: run information and weight slots.
    Lhe(lhe::reader::Snapshot),
    /// HepMC3: run information and listing state.
    HepMC3(hepmc3::reader::Snapshot),
}

/// A reader of pieces of an input ([`split::Piece`]) in a [`ReaderState`];
/// over `R`, of the rest of an input from where a piece would start
/// ([`Fragments::resume`]: where the input cannot be cut).
pub enum Fragments<R = std::io::Empty> {
    /// HepMC2.
    HepMC2(hepmc2::Reader<R>),
    /// LHE.
    Lhe(lhe::Reader<R>),
    /// HepMC3.
    HepMC3(hepmc3::Reader<R>),
}

impl Fragments {
    /// A reader of pieces of the input `source` in `state`.
    pub fn new(source: &str, state: &ReaderState) -> Self {
        match state {
            ReaderState::HepMC2(run) => {
                Fragments::HepMC2(hepmc2::Reader::fragments(source, run.clone()))
            }
            ReaderState::Lhe(s) => Fragments::Lhe(lhe::Reader::fragments(source, s)),
            ReaderState::HepMC3(s) => Fragments::HepMC3(hepmc3::Reader::fragments(source, s)),
        }
    }
}

impl<R: BufRead> Fragments<R> {
    /// A reader of `inner`, the rest of the input `source` from where a
    /// piece would start: `line` lines and `events` events into it, in
    /// `state`. Its events and errors are those of a reader of the whole input.
    pub fn resume(inner: R, source: &str, state: &ReaderState, line: u64, events: u64) -> Self {
        match state {
            ReaderState::HepMC2(run) => Fragments::HepMC2(hepmc2::Reader::resume(
                inner,
                source,
                run.clone(),
                line,
                events,
            )),
            ReaderState::Lhe(s) => {
                Fragments::Lhe(lhe::Reader::resume(inner, source, s, line, events))
            }
            ReaderState::HepMC3(s) => {
                Fragments::HepMC3(hepmc3::Reader::resume(inner, source, s, line, events))
            }
        }
    }

    /// The input of [`Fragments::resume`].
    pub fn get_ref(&self) -> &R {
        match self {
            Fragments::HepMC2(r) => r.get_ref(),
            Fragments::Lhe(r) => r.get_ref(),
            Fragments::HepMC3(r) => r.get_ref(),
        }
    }

    /// The input of [`Fragments::resume`], with the bytes read ahead and not
    /// yet parsed in front of it.
    pub fn into_inner(self) -> std::io::Chain<std::io::Cursor<Vec<u8>>, R> {
        match self {
            Fragments::HepMC2(r) => r.into_inner(),
            Fragments::Lhe(r) => r.into_inner(),
            Fragments::HepMC3(r) => r.into_inner(),
        }
    }

    /// Read `fragment` next, `events` events into the input (see
    /// [`hepmc2::Reader::reset_fragment`]).
    pub fn reset(&mut self, fragment: text::Fragment, events: u64) {
        match self {
            Fragments::HepMC2(r) => r.reset_fragment(fragment, events),
            Fragments::Lhe(r) => r.reset_fragment(fragment, events),
            Fragments::HepMC3(r) => r.reset_fragment(fragment, events),
        }
    }

    /// HepMC2: the run's processes (cross section of the latest `C` line) as
    /// the events before the piece left them; `None` for the other formats,
    /// whose run information no event changes.
    pub fn run_processes(&self) -> Option<&[crate::event::Process]> {
        match self {
            Fragments::HepMC2(r) => Some(&r.run_info().processes),
            _ => None,
        }
    }

    /// HepMC2: start the piece with these run processes (see [`Fragments::run_processes`]).
    pub fn set_run_processes(&mut self, processes: &[crate::event::Process]) {
        if let Fragments::HepMC2(r) = self {
            r.set_run_processes(processes);
        }
    }

    /// Bytes of the current piece read so far.
    pub fn consumed(&self) -> usize {
        match self {
            Fragments::HepMC2(r) => r.fragment_consumed(),
            Fragments::Lhe(r) => r.fragment_consumed(),
            Fragments::HepMC3(r) => r.fragment_consumed(),
        }
    }

    /// The buffer of the last piece.
    pub fn take(&mut self) -> Vec<u8> {
        match self {
            Fragments::HepMC2(r) => r.take_fragment(),
            Fragments::Lhe(r) => r.take_fragment(),
            Fragments::HepMC3(r) => r.take_fragment(),
        }
    }

    /// Lines of the input read so far.
    pub fn lines_consumed(&self) -> u64 {
        match self {
            Fragments::HepMC2(r) => r.lines_consumed(),
            Fragments::Lhe(r) => r.lines_consumed(),
            Fragments::HepMC3(r) => r.lines_consumed(),
        }
    }

    /// When the event last read changed the weight names in force: the
    /// names before it and where (see [`hepmc2::Reader::names_change`],
    /// [`hepmc3::Reader::names_change`]; `None` for LHE).
    pub fn names_change(&self) -> Option<(&[String], crate::error::Position)> {
        match self {
            Fragments::HepMC2(r) => r.names_change(),
            Fragments::Lhe(_) => None,
            Fragments::HepMC3(r) => r.names_change(),
        }
    }

    /// Changes whenever the weights known to the reader change.
    pub fn names_generation(&self) -> u64 {
        match self {
            Fragments::HepMC2(r) => r.names_generation(),
            Fragments::Lhe(r) => r.names_generation(),
            Fragments::HepMC3(r) => r.names_generation(),
        }
    }

    /// The reader's run information.
    pub fn run_info(&self) -> &RunInfo {
        match self {
            Fragments::HepMC2(r) => r.run_info(),
            Fragments::Lhe(r) => r.run_info(),
            Fragments::HepMC3(r) => r.run_info(),
        }
    }

    /// The state later pieces start from.
    pub fn state(&self) -> ReaderState {
        match self {
            Fragments::HepMC2(r) => ReaderState::HepMC2(r.run_info().clone()),
            Fragments::Lhe(r) => ReaderState::Lhe(r.snapshot()),
            Fragments::HepMC3(r) => ReaderState::HepMC3(r.snapshot()),
        }
    }

    /// Read the next event of the piece.
    pub fn read_event(&mut self, event: &mut Event) -> Result<bool> {
        match self {
            Fragments::HepMC2(r) => r.read_event(event),
            Fragments::Lhe(r) => r.read_event(event),
            Fragments::HepMC3(r) => r.read_event(event),
        }
    }
}

impl AnyReader {
    /// For reading the rest in pieces: the state after what was read, the
    /// lines read, how pieces start, and the rest of the input.
    pub fn into_pieces(
        self,
    ) -> Option<(
        ReaderState,
        u64,
        split::Boundary,
        Box<dyn std::io::Read + Send>,
    )> {
        match self.kind {
            ReaderKind::HepMC2(r) => Some((
                ReaderState::HepMC2(r.run_info().clone()),
                r.lines_consumed(),
                split::Boundary::IndentedELine,
                Box::new(r.into_inner()),
            )),
            ReaderKind::Lhe(r) => Some((
                ReaderState::Lhe(r.snapshot()),
                r.lines_consumed(),
                split::Boundary::Lhe,
                Box::new(r.into_inner()),
            )),
            ReaderKind::HepMC3(r) => Some((
                ReaderState::HepMC3(r.snapshot()),
                r.lines_consumed(),
                split::Boundary::ELine,
                Box::new(r.into_inner()),
            )),
        }
    }

    /// Open a reader on an already opened input of known format.
    pub fn new(input: Input, format: Format) -> Result<AnyReader> {
        let name = input.name.clone();
        let kind = match format {
            Format::Lhe => ReaderKind::Lhe(lhe::Reader::new(input.reader, &name)?),
            Format::HepMC2 => ReaderKind::HepMC2(hepmc2::Reader::new(input.reader, &name)?),
            Format::HepMC3 => ReaderKind::HepMC3(hepmc3::Reader::new(input.reader, &name)?),
            other => {
                return Err(Error::UnknownFormat {
                    path: name,
                    message: format!("{other} is not an event input format here"),
                })
            }
        };
        Ok(AnyReader {
            kind,
            name,
            size: input.size,
            bytes_read: input.bytes_read,
        })
    }

    /// The input's name as given (`-` for standard input).
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Size of the input file on disk, when known.
    pub fn size(&self) -> Option<u64> {
        self.size
    }

    /// Bytes of the input file consumed so far (compressed bytes for gzip).
    pub fn bytes_read(&self) -> u64 {
        self.bytes_read.load(std::sync::atomic::Ordering::Relaxed)
    }

    /// The format being read.
    pub fn format(&self) -> Format {
        match self.kind {
            ReaderKind::Lhe(_) => Format::Lhe,
            ReaderKind::HepMC2(_) => Format::HepMC2,
            ReaderKind::HepMC3(_) => Format::HepMC3,
        }
    }

    /// Run information read so far (complete for LHE and HepMC3 after the header;
    /// HepMC2 learns weight names and cross sections from its events).
    pub fn run_info(&self) -> &RunInfo {
        match &self.kind {
            ReaderKind::Lhe(r) => r.run_info(),
            ReaderKind::HepMC2(r) => r.run_info(),
            ReaderKind::HepMC3(r) => r.run_info(),
        }
    }

    /// When the event last read changed the weight names in force: the
    /// names before it and where (see [`Fragments::names_change`]).
    pub fn names_change(&self) -> Option<(&[String], crate::error::Position)> {
        match &self.kind {
            ReaderKind::Lhe(_) => None,
            ReaderKind::HepMC2(r) => r.names_change(),
            ReaderKind::HepMC3(r) => r.names_change(),
        }
    }

    /// Read the next event into `event`; `Ok(false)` at the end of input.
    pub fn read_event(&mut self, event: &mut Event) -> Result<bool> {
        match &mut self.kind {
            ReaderKind::Lhe(r) => r.read_event(event),
            ReaderKind::HepMC2(r) => r.read_event(event),
            ReaderKind::HepMC3(r) => r.read_event(event),
        }
    }
}

/// Open `path` (`-`: standard input), detecting gzip and the format from the content.
///
/// ```no_run
/// use quirk_merge::{io, Event};
/// let mut reader = io::open_reader("events.lhe.gz")?;
/// let mut event = Event::new();
/// while reader.read_event(&mut event)? {
///     println!("{} particles", event.particles.len());
/// }
/// # Ok::<(), quirk_merge::Error>(())
/// ```
pub fn open_reader(path: &str) -> Result<AnyReader> {
    let (input, format) = input::open_detect(path)?;
    AnyReader::new(input, format)
}

/// The context of an error about an event a writer cannot write: the
/// output's format, the event's place in the output (1-based) and its
/// number. One wording for the writers and for the pipeline, which names
/// the place that a worker's writer does not know.
pub fn output_event_context(format: Format, index: u64, number: i64) -> String {
    format!("{}{index} (number {number})", output_event_prefix(format))
}

/// `name` as the HepMC3 writer writes it, one word: HepMC3's reader splits
/// names at whitespace, so every whitespace character is written `_`.
pub(crate) fn hepmc3_weight_name(name: &str) -> String {
    name.chars()
        .map(|c| if c.is_whitespace() { '_' } else { c })
        .collect()
}

/// The first weight name given twice in `names`: the 0-based places of its
/// first and second copies. HepMC3 refuses a run with two weights of one name
/// (`GenRunInfo::set_weight_names` throws, for its HepMC3 and HepMC2 readers
/// alike, and so does pyhepmc), so the HepMC writers refuse to write such
/// names and our HepMC readers to read them. Called only when the names
/// change, never per event.
pub fn duplicate_weight_name<S: AsRef<str>>(names: &[S]) -> Option<(usize, usize)> {
    let mut seen = std::collections::HashMap::with_capacity(names.len());
    for (k, name) in names.iter().enumerate() {
        if let Some(first) = seen.insert(name.as_ref(), k) {
            return Some((first, k));
        }
    }
    None
}

/// What to do about a line too long for Delphes, by its kind (the line's
/// first letter): lines that hold the weights or their names (`E` in
/// HepMC2, `W`, `N`, `C`) get shorter with fewer weights; other lines
/// (attributes, vertices with many particles) only without the limit.
pub fn long_line_hint(kind: u8) -> &'static str {
    if matches!(kind, b'E' | b'W' | b'N' | b'C') {
        "keep fewer weights (--max-weights N) or allow long lines (--no-line-limit) if the file is not for Delphes"
    } else {
        "allow long lines (--no-line-limit) if the file is not for Delphes"
    }
}

/// How [`output_event_context`] begins for `format`.
pub fn output_event_prefix(format: Format) -> String {
    let title = match format {
        Format::HepMC2 => "HepMC2",
        Format::HepMC3 => "HepMC3",
        Format::Lhe => "LHE",
        _ => format.name(),
    };
    format!("{title} output, event ")
}

/// A writer of any output format.
pub enum AnyWriter {
    /// LHE.
    Lhe(lhe::Writer<Output>),
    /// HepMC2 IO_GenEvent.
    HepMC2(hepmc2::Writer<Output>),
    /// HepMC3 Asciiv3.
    HepMC3(hepmc3::Writer<Output>),
    /// JSON Lines.
    Jsonl(jsonl::Writer<Output>),
}

impl AnyWriter {
    /// A writer of `format` on an output.
    pub fn new(output: Output, format: Format, options: WriteOptions) -> Result<AnyWriter> {
        Ok(match format {
            Format::Lhe => AnyWriter::Lhe(lhe::Writer::new(output, options)),
            Format::HepMC2 => AnyWriter::HepMC2(hepmc2::Writer::new(output, options)),
            Format::HepMC3 => AnyWriter::HepMC3(hepmc3::Writer::new(output, options)),
            Format::Jsonl => AnyWriter::Jsonl(jsonl::Writer::new(output)),
            Format::Lhco => return Err(Error::Usage("LHCO is an input format only".into())),
        })
    }

    /// Write one event.
    pub fn write_event(&mut self, event: &Event, run: &RunInfo) -> Result<()> {
        let before = self.kept_events().map(|k| k.len());
        let result = match self {
            AnyWriter::Lhe(w) => w.write_event(event, run),
            AnyWriter::HepMC2(w) => w.write_event(event, run),
            AnyWriter::HepMC3(w) => w.write_event(event, run),
            AnyWriter::Jsonl(w) => w.write_event(event, run),
        };
        if result.is_err() {
            // no part of an event that failed stays among the kept ones
            if let (Some(n), Some(k)) = (before, self.kept_events()) {
                k.truncate(n);
            }
        }
        result.map_err(|e| self.named(e))
    }

    /// Keep formatted events in the writer's own buffer for
    /// [`AnyWriter::take_kept`] instead of writing them to the output (after
    /// [`AnyWriter::skip_header`]): no copy of each event into a batch buffer.
    pub fn keep_events(&mut self) {
        match self {
            AnyWriter::Lhe(w) => w.keep_events(),
            AnyWriter::HepMC2(w) => w.keep_events(),
            AnyWriter::HepMC3(w) => w.keep_events(),
            AnyWriter::Jsonl(w) => w.keep_events(),
        }
    }

    /// The writer's own buffer of kept events, when it keeps them.
    fn kept_events(&mut self) -> Option<&mut Vec<u8>> {
        match self {
            AnyWriter::Lhe(w) => w.kept(),
            AnyWriter::HepMC2(w) => w.kept(),
            AnyWriter::HepMC3(w) => w.kept(),
            AnyWriter::Jsonl(w) => w.kept(),
        }
    }

    /// Bytes of the events kept (0 unless [`AnyWriter::keep_events`]).
    pub fn kept_len(&mut self) -> usize {
        self.kept_events().map_or(0, |k| k.len())
    }

    /// The events kept, replaced by `buf` (emptied first; its capacity is
    /// kept, so a recycled buffer spares the allocation and page faults of a
    /// fresh one). Empty unless [`AnyWriter::keep_events`].
    pub fn take_kept(&mut self, mut buf: Vec<u8>) -> Vec<u8> {
        match self.kept_events() {
            Some(k) => {
                buf.clear();
                std::mem::replace(k, buf)
            }
            None => Vec::new(),
        }
    }

    /// Write the file header (and run information) now, if not yet written.
    pub fn write_header(&mut self, run: &RunInfo) -> Result<()> {
        let result = match self {
            AnyWriter::Lhe(w) => w.write_header(run),
            AnyWriter::HepMC2(w) => w.write_header(run),
            AnyWriter::HepMC3(w) => w.write_header(run),
            AnyWriter::Jsonl(w) => w.write_header(run),
        };
        result.map_err(|e| self.named(e))
    }

    /// The format writers write only to their output but do not know its
    /// name (they report I/O errors on "output"): put the file's name in.
    fn named(&mut self, e: Error) -> Error {
        match e {
            Error::Io { path, source } => {
                let name = self.output_mut().map(|o| o.name().to_string());
                Error::io(name.unwrap_or(path), source)
            }
            other => other,
        }
    }

    /// Treat the header as written, so that events are formatted alone: for
    /// workers that format events into memory for another writer's file.
    pub fn skip_header(&mut self) {
        match self {
            AnyWriter::Lhe(w) => w.skip_header(),
            AnyWriter::HepMC2(w) => w.skip_header(),
            AnyWriter::HepMC3(w) => w.skip_header(),
            AnyWriter::Jsonl(w) => w.skip_header(),
        }
    }

    /// The next event follows, in the output, events written with `run`
    /// (`None`: the output's first event). Call it before each stretch of
    /// events that a writer formats apart from the others (the pipeline's
    /// workers): HepMC3 declares weight names that grew with a `W` line
    /// between events, which depends on the events before (see
    /// [`hepmc3::Writer::continue_after`]); the other formats name weights
    /// in every event or in the header only.
    pub fn continue_after(&mut self, run: Option<&RunInfo>) {
        if let AnyWriter::HepMC3(w) = self {
            w.continue_after(run);
        }
    }

    /// Write now, to the output, the declaration of the weight names of
    /// `run` that the output has not declared (HepMC3: a `W` line; the
    /// other formats: nothing). For the pipeline's in-order writer, before
    /// a batch formatted apart (see [`AnyWriter::continue_after`]).
    pub fn declare_weight_names(&mut self, run: &RunInfo, context: String) -> Result<()> {
        match self {
            AnyWriter::HepMC3(w) => w.declare_weight_names(run, context),
            _ => Ok(()),
        }
    }

    /// The output underneath.
    pub fn output_mut(&mut self) -> Option<&mut Output> {
        Some(match self {
            AnyWriter::Lhe(w) => w.get_mut(),
            AnyWriter::HepMC2(w) => w.get_mut(),
            AnyWriter::HepMC3(w) => w.get_mut(),
            AnyWriter::Jsonl(w) => w.get_mut(),
        })
    }

    /// Append bytes formatted by another writer of the same format (with
    /// [`AnyWriter::skip_header`]) to this writer's output.
    pub fn write_raw(&mut self, bytes: &[u8]) -> Result<()> {
        use std::io::Write;
        match self.output_mut() {
            Some(o) => o.write_all(bytes).map_err(|e| Error::io(o.name(), e)),
            None => Ok(()),
        }
    }

    /// Write the footer, flush, and move the output to its final name.
    pub fn finish(mut self, run: &RunInfo) -> Result<()> {
        let name = self.output_mut().map(|o| o.name().to_string());
        let result = match self {
            AnyWriter::Lhe(w) => w.finish(run),
            AnyWriter::HepMC2(w) => w.finish(run),
            AnyWriter::HepMC3(w) => w.finish(run),
            AnyWriter::Jsonl(w) => w.finish(run),
        };
        let out = result.map_err(|e| match (e, name) {
            (Error::Io { source, .. }, Some(name)) => Error::io(name, source),
            (e, _) => e,
        })?;
        out.commit()
    }
}

/// Create a writer for `path` (`-`: standard output) in `format`.
pub fn create_writer(path: &str, format: Format, options: WriteOptions) -> Result<AnyWriter> {
    AnyWriter::new(Output::create(path, false)?, format, options)
}

/// A writer's buffer of formatted bytes. Each event is formatted into it and
/// then written to the output; once [`EventBuffer::keep`] is called the events
/// stay in it instead, one after the other, for [`AnyWriter::take_kept`] (the
/// parallel pipeline's workers: no copy of each event into a batch buffer).
#[derive(Debug, Default)]
pub(crate) struct EventBuffer {
    bytes: Vec<u8>,
    keep: bool,
}

impl EventBuffer {
    pub(crate) fn with_capacity(n: usize) -> Self {
        EventBuffer {
            bytes: Vec::with_capacity(n),
            keep: false,
        }
    }

    /// Keep the events from now on.
    pub(crate) fn keep(&mut self) {
        self.keep = true;
    }

    /// The events kept so far, when events are kept.
    pub(crate) fn kept(&mut self) -> Option<&mut Vec<u8>> {
        self.keep.then_some(&mut self.bytes)
    }

    /// Before formatting an event: the last one is forgotten, unless kept.
    #[inline]
    pub(crate) fn start_event(&mut self) {
        if !self.keep {
            self.bytes.clear();
        }
    }

    /// After formatting an event: it goes to `out`, unless kept.
    #[inline]
    pub(crate) fn end_event(&mut self, out: &mut impl std::io::Write) -> std::io::Result<()> {
        if self.keep {
            return Ok(());
        }
        out.write_all(&self.bytes)
    }
}

impl std::ops::Deref for EventBuffer {
    type Target = Vec<u8>;
    fn deref(&self) -> &Vec<u8> {
        &self.bytes
    }
}

impl std::ops::DerefMut for EventBuffer {
    fn deref_mut(&mut self) -> &mut Vec<u8> {
        &mut self.bytes
    }
}

/// Map an I/O error of an output to the library error, keeping the output's name.
pub(crate) fn out_err(name: &str) -> impl Fn(std::io::Error) -> Error + '_ {
    move |e| Error::io(name, e)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Events kept in a writer's buffer are the bytes a writer on a memory
    /// output gives, and an event that fails leaves nothing among them.
    #[test]
    fn kept_events_are_the_written_bytes_without_a_failed_event() {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/fixtures/quirk_pairs_m1000.lhe"
        );
        let mut r = open_reader(path).unwrap();
        let mut events = [Event::new(), Event::new()];
        for e in events.iter_mut() {
            assert!(r.read_event(e).unwrap());
        }
        let run = r.run_info().clone();
        // thousands of weights: a line longer than Delphes reads, an error in HepMC
        let mut bad = events[0].clone();
        bad.weights = vec![1.0; 5000];
        for format in [Format::HepMC2, Format::HepMC3, Format::Lhe, Format::Jsonl] {
            let options = WriteOptions::default();
            let mut plain = AnyWriter::new(Output::memory(), format, options).unwrap();
            plain.skip_header();
            let mut kept = AnyWriter::new(Output::memory(), format, options).unwrap();
            kept.skip_header();
            kept.keep_events();
            for (i, e) in events.iter().enumerate() {
                plain.write_event(e, &run).unwrap();
                kept.write_event(e, &run).unwrap();
                if i == 0 {
                    let failed = kept.write_event(&bad, &run).is_err();
                    assert_eq!(
                        failed,
                        matches!(format, Format::HepMC2 | Format::HepMC3),
                        "{format}"
                    );
                    if !failed {
                        plain.write_event(&bad, &run).unwrap();
                    }
                }
            }
            let want = plain.output_mut().unwrap().take_memory();
            assert_eq!(kept.kept_len(), want.len(), "{format}");
            assert!(!want.is_empty());
            let got = kept.take_kept(Vec::with_capacity(7));
            assert!(got == want, "{format}");
            assert_eq!(kept.kept_len(), 0);
            // the writer goes on in the buffer it was given
            kept.write_event(&events[1], &run).unwrap();
            assert!(kept
                .take_kept(Vec::new())
                .ends_with(&want[want.len() - 20..]));
        }
    }
}
