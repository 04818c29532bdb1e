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

use super::{prepare_event, update_run, write_as_read, ConvertOptions, ConvertSummary};
use crate::error::{Error, Position, Result};
use crate::event::{Event, RunInfo};
use crate::io::split::{Piece, Splitter};
use crate::io::text::Fragment;
use crate::io::{self, Format, Fragments, ReaderState};
use crate::pipeline::ordered;
use std::sync::{Arc, Mutex};

/// Bytes per piece: about 1 MB of output, a millisecond or two of parsing.
const PIECE_BYTES: usize = 1 << 20;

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

/// A thread's reader of pieces, for the (input, version) it was made for.
struct Local {
    reader: Option<((usize, u64), Fragments)>,
    event: Event,
}

struct Pieces<'a> {
    inputs: &'a [String],
    combined_xs: Option<(f64, f64)>,
    renumber: bool,
    /// Per input: event positions are in the events written (LHE numbers
    /// its events by position), not only in error messages.
    numbered: Vec<bool>,
    /// The context the last piece written left.
    latest: Mutex<Option<Ctx>>,
    end_run: &'a Mutex<Option<Arc<RunInfo>>>,
    spare: Mutex<Vec<Vec<u8>>>,
    /// Pieces parsed again at the commit.
    redone: std::sync::atomic::AtomicU64,
}

impl Pieces<'_> {
    fn parse(
        &self,
        local: &mut Local,
        piece: &mut Piece,
        at: &mut Ctx,
        emit: &mut dyn FnMut(&Event, &RunInfo) -> Result<()>,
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
                    return Ok(());
                }
                at.events += 1;
                at.read += 1;
                if at.skip_left > 0 {
                    at.skip_left -= 1;
                    continue;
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
                    update_run(&mut run, reader.run_info(), path, reader.names_change())?;
                    if run.as_ref() != at.known.run.as_deref() {
                        at.version += 1;
                        at.known = Arc::new(Known {
                            reader: reader.state(),
                            run: run.map(Arc::new),
                        });
                    }
                }
                prepare_event(event, self.combined_xs, self.renumber, at.written);
                if let Some(run) = &at.known.run {
                    emit(event, run)?;
                }
                at.written += 1;
            }
        })();
        at.line = reader.lines_consumed();
        if let Some(p) = reader.run_processes() {
            if at.processes.as_deref().is_none_or(|q| q != p) {
                at.processes = Some(Arc::new(p.to_vec()));
                at.saw_processes = true;
            }
        }
        piece.bytes = reader.take();
        if result.is_ok() && piece.last && at.known.run.is_none() {
            // nothing written from this input or before: the run is its reader's at its end
            at.used_processes = true;
            at.version += 1;
            at.known = Arc::new(Known {
                reader: reader.state(),
                run: Some(Arc::new(reader.run_info().clone())),
            });
        }
        if result.is_err() || at.version != key.1 {
            // the reader is no longer in the state of `key`
            local.reader = None;
        }
        result
    }

    /// See [`ordered::Chunks::rebase`].
    fn rebase_on(&self, assumed: &Ctx, after: &Ctx, now: &Ctx, ok: bool) -> Option<Ctx> {
        if assumed.input != now.input {
            // an input's first piece: handed out after a barrier, from what
            // the inputs before it left (exact)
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
        emit: &mut dyn FnMut(&Event, &RunInfo) -> Result<()>,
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
            if s.len() < 8 {
                s.push(chunk.bytes);
            }
        }
    }
}

/// The conversion of [`super::convert`] with `--threads N` when
/// [`applicable`] and without `-n`/`--chunk`; also how many pieces were
/// parsed again at the commit.
pub(super) fn convert(
    inputs: &[String],
    output: &str,
    opts: &ConvertOptions,
    format: Format,
    skip: u64,
    input_formats: &[Format],
) -> Result<(ConvertSummary, u64)> {
    let (_, combined_xs) = if inputs.len() > 1 {
        super::joined_run(inputs)?
    } else {
        (None, None)
    };
    let end_run: Mutex<Option<Arc<RunInfo>>> = Mutex::new(None);
    let numbered = input_formats.iter().map(|&f| f == Format::Lhe).collect();
    let pieces = Pieces {
        inputs,
        combined_xs,
        renumber: opts.renumber,
        numbered,
        latest: Mutex::new(None),
        end_run: &end_run,
        spare: Mutex::new(Vec::new()),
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
    // the context predicted for the next piece
    let mut next: Option<Ctx> = None;
    let mut first_piece = false;
    let mut waited_for_input = false;
    // an event was (predicted to be) written
    let mut writing = skip == 0;
    let mut barrier = false;
    let mut sync = false;
    let source = |_: Event| -> Result<Option<ordered::Source<Piece, Ctx>>> {
        loop {
            if std::mem::take(&mut barrier) {
                sync = true;
                return Ok(Some(ordered::Source::Barrier));
            }
            if std::mem::take(&mut sync) {
                // after a barrier: what the commits left is exact
                if let Some(c) = pieces.latest.lock().ok().and_then(|g| g.clone()) {
                    next = Some(c);
                }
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
                let (state, lines, boundary, rest) = reader.into_pieces().ok_or_else(|| {
                    Error::Usage(format!("internal: {path} cannot be read in pieces"))
                })?;
                let header_processes = match &state {
                    ReaderState::HepMC2(run) => Some(Arc::new(run.processes.clone())),
                    _ => None,
                };
                let before = next.as_ref();
                next = Some(Ctx {
                    input: next_input,
                    line: lines,
                    version: 0,
                    events: 0,
                    read: before.map_or(0, |c| c.read),
                    written: before.map_or(0, |c| c.written),
                    skip_left: before.map_or(skip, |c| c.skip_left),
                    known: Arc::new(Known {
                        reader: state,
                        run: before.and_then(|c| c.known.run.clone()),
                    }),
                    processes: header_processes,
                    saw_processes: false,
                    used_processes: false,
                });
                // events are predicted only where positions matter for more than errors
                let count = pieces.numbered[next_input] || opts.renumber || skip > 0;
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
                (false, 0) => PIECE_BYTES,
                (false, n) => n,
            };
            let piece = split
                .next_piece(target, spare)
                .map_err(|message| Error::Parse {
                    pos: Position {
                        source: Arc::from(inputs[next_input].as_str()),
                        line: 0,
                        event: 0,
                    },
                    message,
                })?;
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
    };
    Ok((summary, pieces.redone.into_inner()))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(input: &str, opts: ConvertOptions) -> (ConvertSummary, u64) {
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
}
