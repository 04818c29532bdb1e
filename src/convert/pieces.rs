//! `quirk-convert --threads N` on HepMC2, HepMC3 and LHE files: the reading thread
//! only cuts the input into pieces of whole events ([`io::split`]); the
//! workers parse and format them. Parsing is most of a conversion's work, so
//! it has to be spread over the threads for them to pay off.
//!
//! A piece is parsed in the context predicted for it by the reading thread
//! (its position in the input, the weight names known by then). The commit
//! sees the pieces in input order and checks each prediction against the
//! context the pieces before it left; a piece parsed in a context that
//! turned out otherwise (an event that met a new weight name, an event line
//! the splitter did not count) is parsed again before it is written. The
//! output, the errors and their positions are those of the sequential
//! conversion.
//!
//! Where the splitter finds no event boundary within its bound (one event
//! of more than 64 MiB, or lines that start no event: [`NoBoundary`]), the
//! reading thread waits until everything before is written, then reads on
//! from there itself with a reader of the rest of the input, in the exact
//! context the commits left, and hands its events to the workers as the
//! conversion of a pipe does ([`Stretch`]); past the bytes the splitter
//! held, it cuts pieces again. An event of any size converts as on one
//! thread, and an input that is no event file fails with the error of one
//! thread, after bounded memory (the bound, and a line of at most 64 MiB).

use super::{
    begin_run, check_join_order, first_run, init_at, prepare_event, update_run, write_as_read,
    ConvertOptions, ConvertSummary,
};
use crate::error::{Error, Result};
use crate::event::{Event, RunInfo};
use crate::io::split::{Boundary, NoBoundary, Piece, Rest, Splitter};
use crate::io::text::Fragment;
use crate::io::{self, Format, Fragments, ReaderState};
use crate::pipeline::ordered;
use std::io::BufRead;
use std::sync::{Arc, Mutex};

/// Bytes per piece: about 1 MB of output, a millisecond or two of parsing.
const PIECE_BYTES: usize = 1 << 20;

/// The input bytes of the pieces the pipeline may hold at once (its window):
/// with more than 6 threads, pieces are made smaller than [`PIECE_BYTES`] to
/// stay within it (each piece held also has its output, about as large), so
/// that memory grows by little more than each thread's own buffers.
const IN_FLIGHT_BYTES: usize = 16 << 20;

/// Pieces are never made smaller than this: a piece of 64 KiB takes about 0.1 ms
/// to parse, several times its commit and hand-over. Down to it the window's
/// input stays within [`IN_FLIGHT_BYTES`] up to 126 threads (from 256 KiB: 30).
const MIN_PIECE_BYTES: usize = 64 << 10;

/// The size pieces are cut to with `threads` threads.
fn piece_bytes(threads: usize) -> usize {
    let window = usize::try_from(ordered::window(threads.max(1))).unwrap_or(usize::MAX);
    (IN_FLIGHT_BYTES / window).clamp(MIN_PIECE_BYTES, PIECE_BYTES)
}

/// The input formats when every input can be read in pieces: regular files
/// of HepMC2, HepMC3 or LHE (not standard input or a pipe such as
/// `<(zcat ..)`, which the format check would consume).
pub(super) fn applicable(inputs: &[String]) -> Option<Vec<Format>> {
    if inputs.is_empty() {
        return None;
    }
    inputs
        .iter()
        .map(|path| {
            if path == "-" || !std::fs::metadata(path).is_ok_and(|m| m.is_file()) {
                return None;
            }
            let (_, f) = io::input::open_detect(path).ok()?;
            matches!(f, Format::HepMC2 | Format::HepMC3 | Format::Lhe).then_some(f)
        })
        .collect()
}

/// What pieces are parsed with: the reader's state, and the run information
/// written with the events (`None` before the first event written).
struct Known {
    reader: ReaderState,
    run: Option<Arc<RunInfo>>,
}

/// Where a piece is and what is known there.
#[derive(Clone)]
struct Ctx {
    input: usize,
    /// Stretches of this input read on the reading thread before the piece
    /// (a piece after one is predicted exactly, as an input's first).
    segment: u64,
    /// Lines of this input before the piece.
    line: u64,
    /// Changes of `known` within this input.
    version: u64,
    /// Events of this input before the piece.
    events: u64,
    /// Events of all inputs before it, and of them written.
    read: u64,
    written: u64,
    /// Events still to pass over (`--skip`).
    skip_left: u64,
    /// The last event number read and its input (the order of a join:
    /// [`check_join_order`]); only an input's first piece, exact, checks it.
    last_number: Option<(i64, usize)>,
    known: Arc<Known>,
    /// HepMC2: the run's processes as the latest `C` line before the piece
    /// left them (history, not state: they change with every event, and
    /// matter only where the run written is taken from the reader).
    processes: Option<Arc<Vec<crate::event::Process>>>,
    /// After a piece: it had a `C` line (so `processes` is its own).
    saw_processes: bool,
    /// After a piece: the run written was taken from the reader's processes
    /// without a `C` line of the event itself.
    used_processes: bool,
}

/// An input read on from where no piece could be cut ([`NoBoundary`]):
/// the reading thread reads its events and hands them on (for the workers
/// to format), until it is past the bytes the splitter held.
struct Stretch {
    reader: Fragments<Rest>,
    /// Events read (it goes back to pieces only after one).
    events: u64,
}

/// What the conversion does with the event just read.
enum Step {
    /// None came: the piece or the input ended.
    End,
    /// Passed over (`--skip`).
    Skipped,
    /// To be written (prepared), with the run `Ctx::known`'s.
    Write,
}

/// A thread's reader of pieces, for the (input, version) it was made for.
struct Local {
    reader: Option<((usize, u64), Fragments)>,
    event: Event,
}

struct Pieces<'a> {
    inputs: &'a [String],
    /// The output format (an LHE output's run keeps the init of the first
    /// event written, see [`super::init_at`]).
    format: Format,
    combined_xs: Option<(f64, f64)>,
    /// A join's processes, combined: the run written has them (see [`super::Join`]).
    combined_processes: Option<Vec<crate::event::Process>>,
    renumber: bool,
    /// `--any-order`: a join's inputs may restart their numbering.
    any_order: bool,
    /// Per input: event positions are in the events written (LHE numbers
    /// its events by position), not only in error messages.
    numbered: Vec<bool>,
    /// The context the last piece written left.
    latest: Mutex<Option<Ctx>>,
    end_run: &'a Mutex<Option<Arc<RunInfo>>>,
    spare: Mutex<Vec<Vec<u8>>>,
    /// The most buffers `spare` keeps: as many as the window holds pieces, so
    /// that every piece's buffer comes back (a new one costs its page faults).
    spare_max: usize,
    /// Pieces parsed again at the commit.
    redone: std::sync::atomic::AtomicU64,
}

impl Pieces<'_> {
    fn parse(
        &self,
        local: &mut Local,
        piece: &mut Piece,
        at: &mut Ctx,
        emit: &mut dyn FnMut(&Event, &Arc<RunInfo>) -> Result<()>,
    ) -> Result<()> {
        let path = &self.inputs[at.input];
        let key = (at.input, at.version);
        let reader = match &mut local.reader {
            Some((k, r)) if *k == key => r,
            slot => &mut slot.insert((key, Fragments::new(path, &at.known.reader))).1,
        };
        let fragment = Fragment {
            bytes: std::mem::take(&mut piece.bytes),
            len: piece.len,
            end: piece.end,
            line: at.line,
            read_error: piece.read_error.as_ref().map(|e| e.to_io()),
        };
        reader.reset(fragment, at.events);
        if let Some(p) = &at.processes {
            reader.set_run_processes(p);
        }
        at.saw_processes = false;
        at.used_processes = false;
        let event = &mut local.event;
        let result = (|| -> Result<()> {
            loop {
                if !piece.last && reader.consumed() >= piece.len {
                    return Ok(());
                }
                match self.step(reader, event, at)? {
                    Step::End => return Ok(()),
                    Step::Skipped => {}
                    Step::Write => {
                        if let Some(run) = &at.known.run {
                            emit(event, run)?;
                        }
                        at.written += 1;
                    }
                }
            }
        })();
        self.leave(reader, at, result.is_ok() && piece.last);
        piece.bytes = reader.take();
        if result.is_err() || at.version != key.1 {
            // the reader is no longer in the state of `key`
            local.reader = None;
        }
        result
    }

    /// Read the next event of input `at.input` into `event` and do with it
    /// what the sequential conversion does, `at` following.
    #[inline]
    fn step<R: BufRead>(
        &self,
        reader: &mut Fragments<R>,
        event: &mut Event,
        at: &mut Ctx,
    ) -> Result<Step> {
        let before = reader.names_generation();
        let more = reader.read_event(event)?;
        if reader.names_generation() != before {
            // the reader's state changed (weights; HepMC3 run lines and markers
            // between events, also after a piece's last event): later pieces
            // start from here
            at.version += 1;
            at.known = Arc::new(Known {
                reader: reader.state(),
                run: at.known.run.clone(),
            });
        }
        if !more {
            return Ok(Step::End);
        }
        // (LHE, whose events are numbered by position, carries no numbers of its own)
        let own_numbers = !self.numbered[at.input];
        check_join_order(
            self.inputs,
            at.input,
            event.number,
            own_numbers,
            self.any_order,
            &mut at.last_number,
        )?;
        at.events += 1;
        at.read += 1;
        if at.skip_left > 0 {
            at.skip_left -= 1;
            return Ok(Step::Skipped);
        }
        if at.known.run.is_none() && event.cross_section.is_none() {
            // the run written gets the processes of an earlier C line
            at.used_processes = true;
        }
        let known_names = at.known.run.as_ref().map(|r| &r.weight_names);
        if known_names.is_none_or(|n| *n != reader.run_info().weight_names) {
            // what the sequential conversion does for every event (a no-op
            // when the names are those already known)
            let mut run = at.known.run.as_deref().cloned();
            if run.is_none() {
                // the first event written is the first selected (no chunk here)
                let this_run = reader.run_info();
                let processes = self.combined_processes.as_deref();
                let init = init_at(self.format, this_run, processes, event);
                run = Some(begin_run(this_run, processes, init.as_ref()));
            }
            let path = &self.inputs[at.input];
            update_run(
                &mut run,
                reader.run_info(),
                self.combined_processes.as_deref(),
                path,
                reader.names_change(),
            )?;
            if run.as_ref() != at.known.run.as_deref() {
                at.version += 1;
                at.known = Arc::new(Known {
                    reader: reader.state(),
                    run: run.map(Arc::new),
                });
            }
        }
        prepare_event(event, self.combined_xs, self.renumber, at.written);
        Ok(Step::Write)
    }

    /// `at` where `reader` stopped reading (`ended`: at the end of the input, without an error).
    fn leave<R: BufRead>(&self, reader: &Fragments<R>, at: &mut Ctx, ended: bool) {
        at.line = reader.lines_consumed();
        if let Some(p) = reader.run_processes() {
            if at.processes.as_deref().is_none_or(|q| q != p) {
                at.processes = Some(Arc::new(p.to_vec()));
                at.saw_processes = true;
            }
        }
        if ended && at.known.run.is_none() {
            // nothing written from this input or before: the run is its reader's at its end
            at.used_processes = true;
            at.version += 1;
            at.known = Arc::new(Known {
                reader: reader.state(),
                run: Some(Arc::new(first_run(
                    reader.run_info(),
                    self.combined_processes.as_deref(),
                ))),
            });
        } else if let Some(known) = at.known.run.as_deref().filter(|_| ended) {
            // the LHE epilogue, read at the input's end, goes to the run written (as on one
            // thread: the last input's); the commit of this piece makes it the run the
            // output ends with (`end_run`)
            let mut run = known.clone();
            run.take_epilogue_of(Some(reader.run_info()));
            if run != *known {
                at.version += 1;
                at.known = Arc::new(Known {
                    reader: reader.state(),
                    run: Some(Arc::new(run)),
                });
            }
        }
    }

    /// See [`ordered::Chunks::rebase`].
    fn rebase_on(&self, assumed: &Ctx, after: &Ctx, now: &Ctx, ok: bool) -> Option<Ctx> {
        if (assumed.input, assumed.segment) != (now.input, now.segment) {
            // an input's first piece: handed out after a barrier, from what
            // the inputs before it left (exact); so is the first after a
            // stretch read on the reading thread (what `now` is, the commit
            // may not know: events handed on, or none)
            return Some(after.clone());
        }
        // the weights known, and which events are passed over
        if (assumed.version, assumed.skip_left) != (now.version, now.skip_left) {
            return None;
        }
        // positions: lines and events in errors, events in LHE event numbers
        // (lines are never predicted: a piece that failed is parsed again)
        if !ok && (assumed.line, assumed.events) != (now.line, now.events) {
            return None;
        }
        if self.numbered[now.input] && assumed.events != now.events {
            return None;
        }
        if self.renumber && assumed.written != now.written {
            return None;
        }
        if after.used_processes && assumed.processes != now.processes {
            return None;
        }
        Some(Ctx {
            line: now.line + (after.line - assumed.line),
            events: now.events + (after.events - assumed.events),
            read: now.read + (after.read - assumed.read),
            written: now.written + (after.written - assumed.written),
            last_number: if after.read > assumed.read {
                after.last_number
            } else {
                now.last_number
            },
            processes: if after.saw_processes {
                after.processes.clone()
            } else {
                now.processes.clone()
            },
            ..after.clone()
        })
    }
}

impl ordered::Chunks for Pieces<'_> {
    type Chunk = Piece;
    type Ctx = Ctx;
    type Local = Local;

    fn local(&self) -> Local {
        Local {
            reader: None,
            event: Event::new(),
        }
    }

    fn expand(
        &self,
        local: &mut Local,
        chunk: &mut Piece,
        ctx: &Ctx,
        emit: &mut dyn FnMut(&Event, &Arc<RunInfo>) -> Result<()>,
    ) -> (Ctx, Result<()>) {
        let mut at = ctx.clone();
        let result = self.parse(local, chunk, &mut at, emit);
        (at, result)
    }

    fn rebase(&self, assumed: &Ctx, after: &Ctx, now: &Ctx, ok: bool) -> Option<Ctx> {
        let rebased = self.rebase_on(assumed, after, now, ok);
        if rebased.is_none() {
            self.redone
                .fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        }
        rebased
    }

    fn committed(&self, ctx: &Ctx) {
        if let Some(run) = &ctx.known.run {
            if let Ok(mut g) = self.end_run.lock() {
                if !g.as_ref().is_some_and(|r| Arc::ptr_eq(r, run)) {
                    *g = Some(Arc::clone(run));
                }
            }
        }
        if let Ok(mut g) = self.latest.lock() {
            *g = Some(ctx.clone());
        }
    }

    fn recycle(&self, chunk: Piece) {
        if let Ok(mut s) = self.spare.lock() {
            if s.len() < self.spare_max {
                s.push(chunk.bytes);
                return;
            }
        }
        // (freed whole, a piece's buffer would raise glibc's mmap threshold and
        // leave later pieces resident in the arenas: see `ordered::release`)
        ordered::release(chunk.bytes);
    }
}

/// How [`convert`] went about it (for tests).
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct Work {
    /// Pieces parsed again at the commit.
    pub redone: u64,
    /// Stretches read on the reading thread ([`Stretch`]), and their events.
    pub stretches: u64,
    pub stretch_events: u64,
}

/// The conversion of [`super::convert`] with `--threads N` when
/// [`applicable`] and without `-n`/`--chunk`; also how it went about it.
pub(super) fn convert(
    inputs: &[String],
    output: &str,
    opts: &ConvertOptions,
    format: Format,
    skip: u64,
    input_formats: &[Format],
) -> Result<(ConvertSummary, Work)> {
    // (no input is standard input here: none is kept open)
    let join = if inputs.len() > 1 {
        super::joined_run(inputs)?
    } else {
        super::Join::default()
    };
    let end_run: Mutex<Option<Arc<RunInfo>>> = Mutex::new(None);
    let numbered = input_formats.iter().map(|&f| f == Format::Lhe).collect();
    let pieces = Pieces {
        inputs,
        format,
        combined_xs: join.cross_section,
        combined_processes: join.processes,
        renumber: opts.renumber,
        any_order: opts.any_order,
        numbered,
        latest: Mutex::new(None),
        end_run: &end_run,
        spare: Mutex::new(Vec::new()),
        spare_max: usize::try_from(ordered::window(opts.threads.max(1))).unwrap_or(usize::MAX),
        redone: Default::default(),
    };
    let spec = ordered::OutputSpec {
        path: output,
        format,
        write: opts.write,
        threads: opts.threads,
        gzip: opts.gzip,
        batch_particles: 8192,
    };
    let max_piece = match opts.max_piece_bytes {
        0 => crate::io::split::MAX_PIECE,
        n => n,
    };
    let mut opened = 0u64;
    let mut next_input = 0usize;
    let mut splitter: Option<Splitter> = None;
    // how the current input is cut, and whether its events are counted
    let (mut boundary, mut count) = (Boundary::ELine, false);
    // the rest of the input after a piece that could not be cut (read once
    // what was handed out before is written), and its reading
    let mut uncut: Option<Rest> = None;
    let mut stretch: Option<Stretch> = None;
    // the context predicted for the next piece (exact in a stretch)
    let mut next: Option<Ctx> = None;
    let mut first_piece = false;
    let mut waited_for_input = false;
    // an event was (predicted to be) written
    let mut writing = skip == 0;
    let mut barrier = false;
    let mut sync = false;
    let mut work = Work::default();
    let source = |mut event: Event| -> Result<Option<ordered::Source<Piece, Ctx>>> {
        loop {
            if std::mem::take(&mut barrier) {
                sync = true;
                return Ok(Some(ordered::Source::Barrier));
            }
            if std::mem::take(&mut sync) {
                // after a barrier: what the commits left is exact (unless no piece of
                // this input was written: then it is what was known when it was opened)
                if let Some(c) = pieces.latest.lock().ok().and_then(|g| g.clone()) {
                    if next.as_ref().is_none_or(|n| n.input == c.input) {
                        next = Some(c);
                    }
                }
            }
            if let Some(rest) = uncut.take() {
                let Some(ctx) = next.as_ref() else {
                    return Err(Error::Usage("internal: a stretch without context".into()));
                };
                let path = &inputs[ctx.input];
                let mut reader =
                    Fragments::resume(rest, path, &ctx.known.reader, ctx.line, ctx.events);
                if let Some(p) = &ctx.processes {
                    reader.set_run_processes(p);
                }
                stretch = Some(Stretch { reader, events: 0 });
                work.stretches += 1;
                continue;
            }
            if let Some(s) = stretch.as_mut() {
                let Some(ctx) = next.as_mut() else {
                    return Err(Error::Usage("internal: a stretch without context".into()));
                };
                if s.events > 0 && s.reader.get_ref().unread_len() == 0 {
                    // past the bytes the splitter held (and so past the event it could
                    // not cut): pieces again, from what the stretch left (exact)
                    let Some(s) = stretch.take() else { continue };
                    pieces.leave(&s.reader, ctx, false);
                    ctx.segment += 1;
                    ctx.version += 1;
                    ctx.known = Arc::new(Known {
                        reader: s.reader.state(),
                        run: ctx.known.run.clone(),
                    });
                    ordered::Chunks::committed(&pieces, ctx);
                    let (ahead, mut rest) = s.reader.into_inner().into_inner();
                    let at = ahead.position() as usize;
                    let mut ahead = ahead.into_inner();
                    ahead.drain(..at.min(ahead.len()));
                    rest.unread(ahead);
                    splitter = Some(Splitter::resume(rest, boundary, count).max_piece(max_piece));
                    continue;
                }
                match pieces.step(&mut s.reader, &mut event, ctx)? {
                    Step::End => {
                        pieces.leave(&s.reader, ctx, true);
                        ordered::Chunks::committed(&pieces, ctx);
                        stretch = None;
                        next_input += 1;
                    }
                    Step::Skipped => {
                        s.events += 1;
                        work.stretch_events += 1;
                    }
                    Step::Write => {
                        s.events += 1;
                        work.stretch_events += 1;
                        writing = true;
                        let run = ctx.known.run.clone().unwrap_or_default();
                        ctx.written += 1;
                        return Ok(Some(ordered::Source::Item(ordered::Item {
                            index: ctx.read - 1,
                            event,
                            jets: None,
                            run,
                        })));
                    }
                }
                continue;
            }
            let Some(split) = splitter.as_mut() else {
                let Some(path) = inputs.get(next_input) else {
                    return Ok(None);
                };
                if next_input > 0 && !std::mem::replace(&mut waited_for_input, true) {
                    // the next input starts from the run the previous ones left
                    barrier = true;
                    continue;
                }
                waited_for_input = false;
                let reader = io::open_reader(path)?;
                opened += 1;
                let (state, lines, cut, rest) = reader.into_pieces().ok_or_else(|| {
                    Error::Usage(format!("internal: {path} cannot be read in pieces"))
                })?;
                boundary = cut;
                let header_processes = match &state {
                    ReaderState::HepMC2(run) => Some(Arc::new(run.processes.clone())),
                    _ => None,
                };
                let before = next.as_ref();
                next = Some(Ctx {
                    input: next_input,
                    segment: 0,
                    line: lines,
                    version: 0,
                    events: 0,
                    read: before.map_or(0, |c| c.read),
                    written: before.map_or(0, |c| c.written),
                    skip_left: before.map_or(skip, |c| c.skip_left),
                    last_number: before.and_then(|c| c.last_number),
                    known: Arc::new(Known {
                        reader: state,
                        run: before.and_then(|c| c.known.run.clone()),
                    }),
                    processes: header_processes,
                    saw_processes: false,
                    used_processes: false,
                });
                // events are predicted only where positions matter for more than errors
                count = pieces.numbered[next_input] || opts.renumber || skip > 0;
                splitter = Some(Splitter::new(rest, boundary, count).max_piece(max_piece));
                first_piece = true;
                continue;
            };
            let spare = pieces
                .spare
                .lock()
                .ok()
                .and_then(|mut s| s.pop())
                .unwrap_or_default();
            // The first piece of an input is its first event alone: what it leaves
            // (the run written, the weight names) is known exactly, through a
            // barrier, before the other pieces are handed out.
            let target = match (first_piece, opts.piece_bytes) {
                (true, _) => 1,
                (false, 0) => piece_bytes(opts.threads),
                (false, n) => n,
            };
            let piece = match split.next_piece(target, spare) {
                Ok(piece) => piece,
                Err(NoBoundary) => {
                    // read on from here on this thread once the pieces before are
                    // written (their context is then exact)
                    uncut = splitter.take().map(Splitter::into_rest);
                    first_piece = false;
                    barrier = true;
                    continue;
                }
            };
            let Some(piece) = piece else {
                splitter = None;
                next_input += 1;
                continue;
            };
            let Some(ctx) = next.as_mut() else {
                return Err(Error::Usage("internal: a piece without context".into()));
            };
            if let Some(latest) = pieces.latest.lock().ok().and_then(|g| g.clone()) {
                // a weight name met meanwhile: the pieces from now on know it
                if latest.input == ctx.input && latest.version > ctx.version {
                    ctx.version = latest.version;
                    ctx.known = latest.known;
                }
            }
            let assumed = ctx.clone();
            let piece_events = piece.events;
            let passed = piece.events.min(ctx.skip_left);
            ctx.skip_left -= passed;
            ctx.events += piece.events;
            ctx.read += piece.events;
            ctx.written += piece.events - passed;
            // and so is the piece where writing starts after --skip (its first
            // event written sets the run written)
            let starts_writing = !writing && assumed.skip_left < piece_events;
            writing |= starts_writing;
            if std::mem::take(&mut first_piece) || starts_writing {
                barrier = true;
            }
            return Ok(Some(ordered::Source::Chunk(piece, assumed)));
        }
    };
    // (no event is read on this thread: items never come)
    ordered::run_chunked(
        &spec,
        source,
        || Ok(()),
        write_as_read,
        |_| false,
        |_: ordered::Outcome<()>| Ok(()),
        &pieces,
        &end_run,
    )?;
    let last = pieces.latest.lock().ok().and_then(|g| g.clone());
    let (read, written) = last.map_or((0, 0), |c| (c.read, c.written));
    let summary = ConvertSummary {
        read,
        written,
        skipped: read - written,
        inputs: opened,
        stopped_early: false,
        xwgtup_warning: end_run.lock().ok().and_then(|g| {
            g.as_deref()
                .and_then(|r| crate::io::lhe::xwgtup_warning(r, format))
        }),
    };
    work.redone = pieces.redone.into_inner();
    Ok((summary, work))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Up to 6 threads pieces are 1 MiB; beyond, the window's pieces hold at
    /// most `IN_FLIGHT_BYTES` of input, until pieces reach their minimum.
    #[test]
    fn pieces_shrink_with_many_threads_to_bound_what_is_held() {
        for threads in 1..=6 {
            assert_eq!(piece_bytes(threads), PIECE_BYTES, "{threads} threads");
        }
        let mut last = PIECE_BYTES;
        for threads in 7..=200 {
            let p = piece_bytes(threads);
            let held = p * ordered::window(threads) as usize;
            assert!(p <= last, "{threads} threads: pieces grew");
            assert!(
                held <= IN_FLIGHT_BYTES || p == MIN_PIECE_BYTES,
                "{threads} threads: {held} bytes held in pieces of {p}"
            );
            last = p;
        }
        assert!(piece_bytes(8) < PIECE_BYTES);
        assert_eq!(piece_bytes(200), MIN_PIECE_BYTES);
    }

    fn run(input: &str, opts: ConvertOptions) -> (ConvertSummary, u64) {
        let (s, work) = run_work(input, opts);
        (s, work.redone)
    }

    fn run_work(input: &str, opts: ConvertOptions) -> (ConvertSummary, Work) {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("out.hepmc3");
        let opts = ConvertOptions {
            threads: 2,
            piece_bytes: 700,
            ..opts
        };
        let inputs = [input.to_string()];
        let formats = applicable(&inputs).unwrap();
        convert(
            &inputs,
            out.to_str().unwrap(),
            &opts,
            Format::HepMC3,
            opts.skip,
            &formats,
        )
        .unwrap()
    }

    /// Predictions hold on a plain input (no piece is parsed twice), and a
    /// wrong one is caught (the bytes are checked in tests/parallel.rs).
    #[test]
    fn pieces_are_parsed_again_only_when_the_prediction_fails() {
        let fixtures = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures");
        let plain = fixtures.join("qcd_dijet.hepmc2.gz");
        let plain = plain.to_str().unwrap();
        for opts in [
            ConvertOptions::default(),
            ConvertOptions {
                skip: 5,
                renumber: true,
                ..Default::default()
            },
        ] {
            let (s, redone) = run(plain, opts);
            assert_eq!((s.read, redone), (50, 0));
        }
        let lhe = fixtures.join("quirk_pairs_m1000.lhe");
        let (s, redone) = run(lhe.to_str().unwrap(), ConvertOptions::default());
        assert_eq!((s.read, redone), (1000, 0));

        // HepMC2 event lines indented, which the reader takes: the splitter sees
        // them too, and the events counted for --renumber are right (the
        // pieces after an indented E line were parsed again)
        let mut text = String::new();
        use std::io::Read;
        flate2::read::MultiGzDecoder::new(std::fs::File::open(plain).unwrap())
            .read_to_string(&mut text)
            .unwrap();
        let at = text.match_indices("\nE ").nth(10).unwrap().0;
        text.insert_str(at + 1, "  ");
        let dir = tempfile::tempdir().unwrap();
        let odd = dir.path().join("odd.hepmc2");
        std::fs::write(&odd, &text).unwrap();
        let renumber = || ConvertOptions {
            renumber: true,
            ..Default::default()
        };
        let (s, redone) = run(odd.to_str().unwrap(), renumber());
        assert_eq!((s.read, redone), (50, 0));
        let every = dir.path().join("every.hepmc2");
        std::fs::write(&every, text.replace("\nE ", "\n\t E\t")).unwrap();
        let (s, redone) = run(every.to_str().unwrap(), renumber());
        assert_eq!((s.read, redone), (50, 0));

        // an event tag the splitter counts and the reader does not (in an LHE
        // comment): the events after it are numbered one more, which
        // --renumber writes
        let text = std::fs::read_to_string(&lhe).unwrap();
        let at = text.match_indices("</event>\n").nth(10).unwrap().0 + 9;
        let commented = dir.path().join("commented.lhe");
        std::fs::write(
            &commented,
            format!("{}<!--\n<event>\n-->\n{}", &text[..at], &text[at..]),
        )
        .unwrap();
        let (s, redone) = run(commented.to_str().unwrap(), renumber());
        assert_eq!(s.read, 1000);
        assert!(redone > 0);
    }

    /// An event larger than a piece may be (10 000 particles, about 1 MB,
    /// where the bound is lowered to 64 kB) is read on the reading thread,
    /// alone: pieces end before it and go on after it (the bytes are
    /// checked in tests/parallel.rs).
    #[test]
    fn an_event_larger_than_a_piece_alone_is_read_on_the_reading_thread() {
        let fixtures = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures");
        let text = std::fs::read_to_string(fixtures.join("quirk_pairs_m1000.lhe")).unwrap();
        let at = text.match_indices("<event>\n").nth(499).unwrap().0 + 8;
        let end = at + text[at..].find("</event>").unwrap();
        let (head, particles) = text[at..end].split_once('\n').unwrap();
        let (n, rest) = head.trim_start().split_once(' ').unwrap();
        let mut big = format!(
            " {} {rest}\n{particles}",
            n.parse::<u32>().unwrap() + 10_000
        );
        for k in 0..10_000 {
            big.push_str(&format!(
                " 211 1 1 2 0 0 {} 0.2 0.3 1.0 0.13957 0 9\n",
                0.1 + f64::from(k) * 1e-3
            ));
        }
        let dir = tempfile::tempdir().unwrap();
        let input = dir.path().join("big.lhe");
        std::fs::write(&input, format!("{}{big}{}", &text[..at], &text[end..])).unwrap();
        let opts = ConvertOptions {
            max_piece_bytes: 64 << 10,
            ..Default::default()
        };
        let (s, work) = run_work(input.to_str().unwrap(), opts);
        assert_eq!(s.read, 1000);
        assert_eq!(
            (work.stretches, work.stretch_events, work.redone),
            (1, 1, 0),
            "{work:?}"
        );
    }
}
