//! Conversion between formats (the library side of `quirk-convert`) and the
//! `--info` summary of a file.

use crate::error::{Error, Result};
use crate::event::{Event, Process, RunInfo};
use crate::io::{self, AnyWriter, Format, Output, WriteOptions};
use std::collections::BTreeMap;

mod pieces;

/// What to convert.
#[derive(Debug, Clone, Default)]
pub struct ConvertOptions {
    /// Output format (default: from the output name; standard output: HepMC2).
    pub to: Option<Format>,
    /// Skip this many events first (counted over all inputs).
    pub skip: u64,
    /// Write at most this many events.
    pub max_events: Option<u64>,
    /// Writer options.
    pub write: WriteOptions,
    /// Force gzip compression of the output (also implied by a `.gz` name).
    pub gzip: bool,
    /// Process only chunk I of N (1-based) of the selected events.
    pub chunk: Option<(u64, u64)>,
    /// Number the written events 1, 2, ... (for joins of independent runs whose numbers repeat).
    pub renumber: bool,
    /// Join inputs whose first event number is not above the last of the input
    /// before (independent runs, each numbered from 1); refused otherwise.
    pub any_order: bool,
    /// Threads in all: parsing (HepMC2, HepMC3 and LHE files, without `max_events`), formatting and compression (the bytes do not depend on it).
    pub threads: usize,
    /// Fail when an event read inside the selection was not written (the
    /// accounting check of [`ConvertSummary::dropped`]).
    pub strict: bool,
    /// With `threads > 1`: bytes of input per piece parsed by a worker (0: 1 MiB).
    /// The output does not depend on it (tests use small pieces).
    pub piece_bytes: usize,
    /// With `threads > 1`: bytes of input without an event boundary after
    /// which a piece is given up (0: [`io::split::MAX_PIECE`], 64 MiB; tests use less).
    pub max_piece_bytes: usize,
}

/// Turn `--skip`, `-n` and `--chunk I/N` into one range of event positions
/// `[skip, skip + max)`: the chunk splits what `--skip` and `-n` select, by
/// [`io::input::chunk_range`]. Counting the events needs a scan of the inputs
/// only when a chunk is asked for.
pub fn select_range(
    inputs: &[String],
    skip: u64,
    max: Option<u64>,
    chunk: Option<(u64, u64)>,
) -> Result<(u64, Option<u64>)> {
    select_range_counted(inputs, skip, max, chunk, io::input::count_events)
}

/// [`select_range`] with the events of each input counted by `count`
/// (quirk-observe counts inputs that are not event files). Standard input is
/// refused for a chunk: it cannot be read twice (once to count, once to use).
pub fn select_range_counted(
    inputs: &[String],
    skip: u64,
    max: Option<u64>,
    chunk: Option<(u64, u64)>,
    count: impl Fn(&str) -> Result<u64>,
) -> Result<(u64, Option<u64>)> {
    let Some((i, n)) = chunk else {
        return Ok((skip, max));
    };
    let mut total = 0u64;
    for path in inputs {
        if path == "-" {
            return Err(Error::Usage(
                "--chunk needs the number of events before reading: give files, not standard input (-)"
                    .into(),
            ));
        }
        total += count(path)?;
    }
    let mut selected = total.saturating_sub(skip);
    if let Some(m) = max {
        selected = selected.min(m);
    }
    let (a, b) = io::input::chunk_range(i, n, selected);
    Ok((skip + a, Some(b - a)))
}

/// [`select_range`], and where the reading stops: once that many events are written (merged),
/// or at the end of the inputs for `None`. Every chunk but the last stops after its last event;
/// the last reads on as the whole run does (to the end of the inputs, or to where `-n` ends
/// the whole selection), so that what only the end of the inputs holds (an LHE epilogue, an
/// error there) is read as by the single run, and chunks joined are the single run.
pub(crate) fn select_reading(
    inputs: &[String],
    skip: u64,
    max: Option<u64>,
    chunk: Option<(u64, u64)>,
) -> Result<(u64, Option<u64>, Option<u64>)> {
    let (first, count) = select_range(inputs, skip, max, chunk)?;
    let stop = match chunk {
        // the chunk starts `first - skip` events into the selection
        Some((i, n)) if i == n => max.map(|m| m.saturating_sub(first - skip)),
        _ => count,
    };
    Ok((first, count, stop))
}

/// Counts of a conversion, printed by the binary.
///
/// Every event read is either before the selection (`skipped`) or written:
/// a conversion drops no event ([`ConvertSummary::dropped`] is 0; a writer that
/// cannot write an event fails the run instead). Events after the end of the
/// selection (`-n`, `--chunk`) are not read at all (`stopped_early`).
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct ConvertSummary {
    /// Events read from all inputs.
    pub read: u64,
    /// Events written.
    pub written: u64,
    /// Events read and passed over before the selection (`--skip`, `--chunk`).
    pub skipped: u64,
    /// Input files opened.
    pub inputs: u64,
    /// Reading stopped at the end of the selection (`-n`, `--chunk`), before the end of the inputs.
    pub stopped_early: bool,
    /// The warning for a run written whose XWGTUP got another name than `Weight`
    /// ([`crate::io::lhe::xwgtup_warning`]), for the tool to print.
    pub xwgtup_warning: Option<String>,
}

impl ConvertSummary {
    /// Events read inside the selection but not written: always 0 (checked with `strict`).
    pub fn dropped(&self) -> u64 {
        self.read - self.skipped - self.written
    }

    /// The warning for a `--skip` that passes over every event of the inputs (`--skip 2000`
    /// of 1000 events): the output has no event, and the counts alone do not say why. `None`
    /// otherwise, also when `-n 0` stopped the reading before the end.
    pub fn skip_past_end(&self, skip: u64) -> Option<String> {
        if skip == 0 || self.stopped_early || self.read > skip {
            return None;
        }
        Some(format!(
            "warning: --skip {skip} passes over all {} events of the input{}: 0 events written",
            self.read,
            if self.inputs > 1 { "s" } else { "" }
        ))
    }
}

impl std::fmt::Display for ConvertSummary {
    /// `12 events read, 10 written, 2 skipped before the selection (--skip/--chunk), 0 dropped`,
    /// and `; stopped at the end of the selection (-n/--chunk), later events not read` when so.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} events read, {} written, {} skipped before the selection (--skip/--chunk), {} dropped",
            self.read,
            self.written,
            self.skipped,
            self.dropped()
        )?;
        if self.stopped_early {
            write!(
                f,
                "; stopped at the end of the selection (-n/--chunk), later events not read"
            )?;
        }
        Ok(())
    }
}

/// The output format for a name and an optional format option (`--to` in
/// quirk-convert, `--format` in quirk-merge: `option` names it in the error).
pub fn output_format(path: &str, to: Option<Format>, option: &str) -> Result<Format> {
    if let Some(f) = to {
        return Ok(f);
    }
    // standard output and devices (/dev/null, a FIFO): HepMC2, what Delphes reads from a pipe
    if path == "-" || std::fs::metadata(path).is_ok_and(|m| !m.is_file() && !m.is_dir()) {
        return Ok(Format::HepMC2);
    }
    Format::from_extension(path).ok_or_else(|| {
        Error::Usage(format!(
            "cannot tell the output format from '{path}': name it .lhe, .hepmc2, .hepmc3 or .jsonl (optionally .gz), or give {option}"
        ))
    })
}

/// Convert `inputs` (read in order, as one stream) into `output`.
///
/// The run information written is that of the first input; weight names must
/// agree between inputs (an error otherwise, since weights would be mislabelled).
/// It is taken from the reader at the first event written, its processes (the
/// cross sections: HepMC2's latest `C` line) at the first event selected by
/// `--skip`: a chunk writes those of the whole conversion, so that chunks
/// joined are the single run. So does an LHE output's synthesised init (its
/// beams and the process of an input without processes, such as HepMC3's
/// `GenCrossSection`: [`crate::io::lhe::writer::synthesised_init`]).
pub fn convert(inputs: &[String], output: &str, opts: &ConvertOptions) -> Result<ConvertSummary> {
    if opts.threads > 1 {
        return convert_parallel(inputs, output, opts);
    }
    let format = output_format(output, opts.to, "--to")?;
    let (skip, _, stop) = select_reading(inputs, opts.skip, opts.max_events, opts.chunk)?;
    let mut summary = ConvertSummary::default();
    let mut event = Event::new();
    let mut writer: Option<AnyWriter> = None;
    let mut join = if inputs.len() > 1 {
        joined_run(inputs)?
    } else {
        Join::default()
    };
    let mut run: Option<RunInfo> = None;
    let mut processes = join.processes.clone();
    let mut init = None;
    let mut last_number = None;
    'inputs: for (k, path) in inputs.iter().enumerate() {
        let mut reader = join.open(path)?;
        summary.inputs += 1;
        loop {
            let full = stop.is_some_and(|n| summary.written >= n);
            let on = full && {
                let input = reader.format();
                reads_on_for_init(opts, format, input, summary.read, summary.written)
            };
            if full && !on {
                let r = run.get_or_insert_with(|| {
                    begin_run(reader.run_info(), processes.as_deref(), init.as_ref())
                });
                // the end of the input is not read: no epilogue
                r.take_epilogue_of(None);
                summary.stopped_early = true;
                break 'inputs;
            }
            if !reader.read_event(&mut event)? {
                break;
            }
            summary.read += 1;
            let numbered = reader.format() != Format::Lhe;
            check_join_order(
                inputs,
                k,
                event.number,
                numbered,
                opts.any_order,
                &mut last_number,
            )?;
            if summary.read > opts.skip && processes.is_none() {
                processes = Some(reader.run_info().processes.clone());
            }
            if summary.read == opts.skip + 1 {
                init = init_at(format, reader.run_info(), processes.as_deref(), &event);
                if let Some(r) = run.as_mut() {
                    init_here(r, format, &event);
                }
            }
            if summary.skipped < skip || full {
                summary.skipped += 1;
                continue;
            }
            if run.is_none() {
                run = Some(begin_run(
                    reader.run_info(),
                    processes.as_deref(),
                    init.as_ref(),
                ));
            }
            update_run(
                &mut run,
                reader.run_info(),
                processes.as_deref(),
                path,
                reader.names_change(),
            )?;
            prepare_event(
                &mut event,
                join.cross_section,
                opts.renumber,
                summary.written,
            );
            if writer.is_none() {
                let out = Output::create(output, opts.gzip)?;
                writer = Some(AnyWriter::new(out, format, opts.write)?);
            }
            if let (Some(w), Some(r)) = (writer.as_mut(), run.as_ref()) {
                w.write_event(&event, r)?;
            }
            summary.written += 1;
        }
        input_ended(
            &mut run,
            reader.run_info(),
            processes.as_deref(),
            init.as_ref(),
        );
    }
    let run = run.unwrap_or_default();
    let writer = match writer {
        Some(w) => w,
        None => AnyWriter::new(Output::create(output, opts.gzip)?, format, opts.write)?,
    };
    check_accounting(&summary, opts)?;
    writer.finish(&run)?;
    summary.xwgtup_warning = io::lhe::xwgtup_warning(&run, format);
    Ok(summary)
}

/// What a join changes in an event before it is written: the combined cross
/// section, and with `--renumber` the number (`written` events came before it).
fn prepare_event(event: &mut Event, combined_xs: Option<(f64, f64)>, renumber: bool, written: u64) {
    if let Some((xs, err)) = combined_xs {
        event.cross_section = Some(crate::event::CrossSection {
            value: vec![xs],
            error: vec![err],
            accepted_events: -1,
            attempted_events: -1,
        });
    }
    if renumber {
        event.number = written as i64 + 1;
    }
}

/// A join takes the chunks of one run in order, each once: the first event
/// number of an input must be above the last one read before it (`last`, the
/// number and its input), else chunks were given out of order (a shell glob
/// sorts chunk_10 before chunk_2) or twice, and would be joined silently into
/// a file numbered `1 2 19 .. 24 3 ..`. Numbers inside one input are not
/// checked (HepMC allows any), nor those of LHE (`numbered` false: it has
/// none, its events are numbered by position); `--any-order` is for
/// independent runs whose numbering restarts, and for the chunks of one
/// input whose own numbers restart (concatenated runs numbered 1 2 3 1 2 3:
/// a chunk boundary may fall where they restart, which the check cannot
/// tell from chunks out of order, so the message names both). The wording
/// is that of `quirk-observe join`.
fn check_join_order(
    inputs: &[String],
    input: usize,
    number: i64,
    numbered: bool,
    any_order: bool,
    last: &mut Option<(i64, usize)>,
) -> Result<()> {
    if !numbered {
        *last = None;
        return Ok(());
    }
    if let Some((previous, k)) = *last {
        if k != input && number <= previous && !any_order {
            return Err(Error::Parse {
                pos: crate::error::Position {
                    source: inputs[input].as_str().into(),
                    line: 0,
                    event: 1,
                },
                message: format!(
                    "event number {number} after event {previous}, the last of {}: a join takes the chunks of one run in order (1/N .. N/N), each once: give them in order (e.g. `ls chunk_* | sort -V`); if they are in order, the event numbers restart within the input they were made from (concatenated runs, each numbered from 1) or these are independent runs: --any-order joins them",
                    inputs[k]
                ),
            });
        }
    }
    *last = Some((number, input));
    Ok(())
}

/// With `--strict`, every event read must be written or skipped by the selection.
fn check_accounting(summary: &ConvertSummary, opts: &ConvertOptions) -> Result<()> {
    if opts.strict && summary.dropped() > 0 {
        return Err(Error::Event {
            context: "quirk-convert".to_string(),
            message: format!(
                "{} of the {} events read were neither skipped nor written (--strict)",
                summary.dropped(),
                summary.read
            ),
        });
    }
    Ok(())
}

/// [`convert`] on worker threads: this thread reads and parses, workers
/// format, one thread writes in order. Same bytes as the sequential run.
fn convert_parallel(
    inputs: &[String],
    output: &str,
    opts: &ConvertOptions,
) -> Result<ConvertSummary> {
    use crate::pipeline::ordered;
    use std::sync::{Arc, Mutex};
    let format = output_format(output, opts.to, "--to")?;
    let (skip, max_events, stop) = select_reading(inputs, opts.skip, opts.max_events, opts.chunk)?;
    let in_pieces = max_events
        .is_none()
        .then(|| pieces::applicable(inputs))
        .flatten();
    if let Some(input_formats) = in_pieces {
        // parsing in the workers too
        let (summary, _) = pieces::convert(inputs, output, opts, format, skip, &input_formats)?;
        check_accounting(&summary, opts)?;
        return Ok(summary);
    }
    let mut join = if inputs.len() > 1 {
        joined_run(inputs)?
    } else {
        Join::default()
    };
    let mut run: Option<RunInfo> = None;
    let mut processes = join.processes.clone();
    let mut init = None;
    let mut summary = ConvertSummary::default();
    let mut current: Option<Arc<RunInfo>> = None;
    let end_run: Mutex<Option<Arc<RunInfo>>> = Mutex::new(None);
    let mut input_index = 0usize;
    let mut last_number = None;
    let mut reader: Option<io::AnyReader> = None;
    let spec = ordered::OutputSpec {
        path: output,
        format,
        write: opts.write,
        threads: opts.threads,
        gzip: opts.gzip,
        // about 1 MB of output a batch, whatever the size of the events
        batch_particles: 8192,
    };
    let source = |mut event: Event| -> Result<Option<ordered::Item>> {
        loop {
            let full = stop.is_some_and(|n| summary.written >= n);
            let on = full
                && reader.as_ref().is_none_or(|r| {
                    reads_on_for_init(opts, format, r.format(), summary.read, summary.written)
                });
            if full && !on {
                if run.is_none() {
                    if let Some(r) = reader.as_ref() {
                        run = Some(begin_run(r.run_info(), processes.as_deref(), init.as_ref()));
                    } else if let Some(path) = inputs.get(input_index) {
                        let r = join.open(path)?;
                        run = Some(begin_run(r.run_info(), processes.as_deref(), init.as_ref()));
                    }
                }
                // the end of the input is not read: no epilogue (as on one thread)
                if let Some(r) = run.as_mut() {
                    r.take_epilogue_of(None);
                }
                if let Ok(mut g) = end_run.lock() {
                    *g = Some(Arc::new(run.clone().unwrap_or_default()));
                }
                summary.stopped_early = true;
                return Ok(None);
            }
            if reader.is_none() {
                let Some(path) = inputs.get(input_index) else {
                    if let Ok(mut g) = end_run.lock() {
                        *g = Some(Arc::new(run.clone().unwrap_or_default()));
                    }
                    return Ok(None);
                };
                reader = Some(join.open(path)?);
                summary.inputs += 1;
                // (whether it reads on depends on its format)
                continue;
            }
            let Some(r) = reader.as_mut() else { continue };
            if !r.read_event(&mut event)? {
                input_ended(&mut run, r.run_info(), processes.as_deref(), init.as_ref());
                reader = None;
                input_index += 1;
                continue;
            }
            summary.read += 1;
            let numbered = r.format() != Format::Lhe;
            check_join_order(
                inputs,
                input_index,
                event.number,
                numbered,
                opts.any_order,
                &mut last_number,
            )?;
            if summary.read > opts.skip && processes.is_none() {
                processes = Some(r.run_info().processes.clone());
            }
            if summary.read == opts.skip + 1 {
                init = init_at(format, r.run_info(), processes.as_deref(), &event);
                if let Some(x) = run.as_mut() {
                    init_here(x, format, &event);
                }
            }
            if summary.skipped < skip || full {
                summary.skipped += 1;
                continue;
            }
            if run.is_none() {
                run = Some(begin_run(r.run_info(), processes.as_deref(), init.as_ref()));
            }
            let before = run.as_ref().map(|x| x.weight_names.len());
            update_run(
                &mut run,
                r.run_info(),
                processes.as_deref(),
                &inputs[input_index],
                r.names_change(),
            )?;
            let after = run.as_ref().map(|x| x.weight_names.len());
            if current.is_none() || before != after {
                current = Some(Arc::new(run.clone().unwrap_or_default()));
            }
            prepare_event(
                &mut event,
                join.cross_section,
                opts.renumber,
                summary.written,
            );
            summary.written += 1;
            let item = ordered::Item {
                index: summary.read - 1,
                event,
                jets: None,
                run: current.clone().unwrap_or_default(),
            };
            return Ok(Some(item));
        }
    };
    ordered::run(
        &spec,
        source,
        || Ok(()),
        write_as_read,
        |_| false,
        |_| Ok(()),
        &end_run,
    )?;
    summary.xwgtup_warning = end_run.lock().ok().and_then(|g| {
        g.as_deref()
            .and_then(|r| io::lhe::xwgtup_warning(r, format))
    });
    Ok(summary)
}

/// The pipeline's processing for a conversion: the event is written as read,
/// swapped in, not copied (the worker's last event goes back to the reading
/// thread with the item).
fn write_as_read(
    _: &mut (),
    item: &mut crate::pipeline::ordered::Item,
    out: &mut Event,
) -> Result<()> {
    std::mem::swap(out, &mut item.event);
    Ok(())
}

/// What a join of several inputs changes in the run written: the processes
/// with the cross sections of all inputs combined (independent runs of the same
/// processes whose cross sections differ), and the total the events carry.
/// The run itself is taken as for one input, from the reader at the first event
/// written (HepMC2 has its cross section only from the events' `C` lines), on
/// one thread and in pieces alike.
#[derive(Default)]
pub struct Join {
    /// The first input's processes, combined: the run written has them.
    pub processes: Option<Vec<Process>>,
    /// The combined total (pb, error pb) every event carries.
    pub cross_section: Option<(f64, f64)>,
    /// Standard input's reader, opened to read its run information: the
    /// conversion reads on from it, since standard input can be read only once.
    stdin: Option<io::AnyReader>,
}

impl Join {
    /// The reader of input `path`: for standard input the one opened by
    /// [`joined_run`], if any, else a new one.
    fn open(&mut self, path: &str) -> Result<io::AnyReader> {
        match self.stdin.take() {
            Some(r) if path == "-" => Ok(r),
            kept => {
                self.stdin = kept;
                io::open_reader(path)
            }
        }
    }
}

/// The run written from the reader's run `this_run`, the first taken: with
/// `processes` in place of its own when given (those of a join, combined, or
/// of the selection's first event, see [`convert`]).
fn first_run(this_run: &RunInfo, processes: Option<&[Process]>) -> RunInfo {
    let mut run = this_run.clone();
    if let Some(p) = processes {
        run.processes = p.to_vec();
    }
    run
}

/// The beams and processes of an LHE output's synthesised init ([`init_at`]).
pub(crate) type Init = (Vec<crate::event::Beam>, Vec<Process>);

/// The beams and processes of an LHE output's synthesised init at the first
/// event selected (`event`; `this_run` its reader's, `processes` those taken
/// there): the run written keeps them ([`begin_run`]), so that a chunk, whose
/// first event written is not the single run's, writes the single run's init
/// (HepMC3 has its cross sections in the events, HepMC2 without `C` lines
/// none: the init was the chunk's own first event's). `None` for other
/// outputs (whose run written stays the reader's) and for a run read from
/// LHE (its init is its own).
fn init_at(
    format: Format,
    this_run: &RunInfo,
    processes: Option<&[Process]>,
    event: &Event,
) -> Option<Init> {
    if format != Format::Lhe || this_run.lhe.is_some() {
        return None;
    }
    io::lhe::writer::synthesised_init(&first_run(this_run, processes), event)
}

/// [`first_run`], with the init taken at the first event selected ([`init_at`]).
fn begin_run(this_run: &RunInfo, processes: Option<&[Process]>, init: Option<&Init>) -> RunInfo {
    with_init(first_run(this_run, processes), init)
}

/// At the end of an input read to its end (`this_run` its reader's): the run written begins
/// there if no event began it, else takes that input's LHE epilogue (the epilogue written is
/// the last input's).
fn input_ended(
    run: &mut Option<RunInfo>,
    this_run: &RunInfo,
    processes: Option<&[Process]>,
    init: Option<&Init>,
) {
    match run {
        Some(r) => r.take_epilogue_of(Some(this_run)),
        None => *run = Some(begin_run(this_run, processes, init)),
    }
}

/// `run` with the beams and processes of `init` ([`init_at`]), when there is one (quirk-merge
/// takes its init the same way).
pub(crate) fn with_init(mut run: RunInfo, init: Option<&Init>) -> RunInfo {
    if let Some((beams, processes)) = init {
        run.beams.clone_from(beams);
        run.processes.clone_from(processes);
    }
    run
}

/// The run written, taken at the end of an input that `--skip` passed over, given the init
/// an LHE output's writer synthesises for it at the first event selected (`event`; it has
/// the same with any first event then): a chunk's first event written is not that one, and
/// a chunk that selects none has no event at all (it wrote beams 0).
fn init_here(run: &mut RunInfo, format: Format, event: &Event) {
    if format != Format::Lhe {
        return;
    }
    if let Some((beams, processes)) = io::lhe::writer::synthesised_init(run, event) {
        run.beams = beams;
        run.processes = processes;
    }
}

/// Whether a chunk that has written all it selects (none: more chunks than events) reads on
/// to the first event selected, passing over it: an LHE output's init synthesised from
/// another format is made there ([`init_at`]), and a chunk that selects no event writes the
/// init of the others too (it wrote one made without an event, beams 0 and a process of
/// cross section 0, and a join of the chunks refused its process as another's). `read`
/// events were read, `written` written, the input's format `input`.
fn reads_on_for_init(
    opts: &ConvertOptions,
    format: Format,
    input: Format,
    read: u64,
    written: u64,
) -> bool {
    opts.chunk.is_some()
        && format == Format::Lhe
        && input != Format::Lhe
        && written == 0
        && read <= opts.skip
}

/// What a join of `inputs` changes in the run written ([`Join`]): when the
/// process cross sections of the inputs differ, per process the
/// inverse-variance weighted mean, or the event-count weighted mean when an
/// error is zero. Standard input (`-`) is read once: its reader is kept for
/// the conversion.
pub fn joined_run(inputs: &[String]) -> Result<Join> {
    let mut join = Join::default();
    let mut runs = Vec::with_capacity(inputs.len());
    for path in inputs {
        let reader = io::open_reader(path)?;
        runs.push(reader.run_info().clone());
        if path == "-" {
            join.stdin = Some(reader);
        }
    }
    let Some(first) = runs.first() else {
        return Ok(join);
    };
    if runs.iter().all(|r| r.processes == first.processes) {
        return Ok(join);
    }
    let ids: Vec<i32> = first.processes.iter().map(|p| p.id).collect();
    for (r, path) in runs.iter().zip(inputs) {
        let these: Vec<i32> = r.processes.iter().map(|p| p.id).collect();
        if these != ids {
            return Err(Error::Usage(format!(
                "{path}: its processes {these:?} differ from the first input's {ids:?}; cannot combine the cross sections"
            )));
        }
    }
    let mut processes = first.processes.clone();
    let mut counts: Option<Vec<u64>> = None;
    for (k, proc_) in processes.iter_mut().enumerate() {
        let all: Vec<(f64, f64)> = runs
            .iter()
            .map(|r| (r.processes[k].cross_section, r.processes[k].error))
            .collect();
        if all.iter().all(|&(_, e)| e > 0.0) {
            let wsum: f64 = all.iter().map(|&(_, e)| 1.0 / (e * e)).sum();
            proc_.cross_section = all.iter().map(|&(x, e)| x / (e * e)).sum::<f64>() / wsum;
            proc_.error = (1.0 / wsum).sqrt();
        } else {
            // the events of every input are counted (once, and only here)
            let counts = match &mut counts {
                Some(c) => c,
                slot => slot.insert(count_joined(inputs)?),
            };
            let n: f64 = counts.iter().map(|&c| c as f64).sum::<f64>().max(1.0);
            let pairs = all.iter().zip(counts.iter());
            proc_.cross_section = pairs.clone().map(|(&(x, _), &c)| x * c as f64).sum::<f64>() / n;
            proc_.error = pairs
                .map(|(&(_, e), &c)| (e * c as f64).powi(2))
                .sum::<f64>()
                .sqrt()
                / n;
        }
        proc_.max_weight = runs
            .iter()
            .map(|r| r.processes[k].max_weight)
            .fold(f64::NEG_INFINITY, f64::max);
    }
    let total = RunInfo {
        processes: processes.clone(),
        ..Default::default()
    }
    .total_cross_section();
    join.processes = Some(processes);
    join.cross_section = total;
    Ok(join)
}

/// The events of each input of a join, for cross sections weighted by them:
/// standard input cannot be counted before it is converted.
fn count_joined(inputs: &[String]) -> Result<Vec<u64>> {
    inputs
        .iter()
        .map(|p| {
            if p == "-" {
                return Err(Error::Usage(
                    "the inputs' cross sections differ and some have no error: combining them weights each input by its events, which standard input (-) cannot be counted for before it is read; give it as a file".into(),
                ));
            }
            io::input::count_events(p)
        })
        .collect()
}

/// Keep the run information of the first input (the first taken, with
/// `processes` in place of its own when given); HepMC2 learns weight names
/// from its events, so names that extend the known ones are taken up. Other
/// names are refused: where the reader's names changed at this event
/// (`change`: the names before it, and where), as bad input there; else
/// (another input's names) as a join that cannot be made.
fn update_run(
    run: &mut Option<RunInfo>,
    this_run: &RunInfo,
    processes: Option<&[Process]>,
    path: &str,
    change: Option<(&[String], crate::error::Position)>,
) -> Result<()> {
    match run {
        None => *run = Some(first_run(this_run, processes)),
        Some(r) => {
            let (known, new) = (&r.weight_names, &this_run.weight_names);
            if known != new && !new.is_empty() {
                if new.len() > known.len() && new[..known.len()] == known[..] {
                    r.weight_names = new.clone();
                } else if !(known.len() > new.len() && known[..new.len()] == new[..]) {
                    if let Some((before, pos)) = change {
                        return Err(Error::Parse {
                            pos,
                            message: format!(
                                "the weight names changed from {before:?} to {new:?} at this event: the events written before it have {known:?}, and one output cannot name its weights both ways"
                            ),
                        });
                    }
                    return Err(Error::Usage(format!(
                        "{path}: its weight names {new:?} differ from those of the first input {known:?}; cannot join them into one file"
                    )));
                }
            }
        }
    }
    Ok(())
}

/// The `--info` summary of one file.
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct FileInfo {
    /// File name.
    pub path: String,
    /// Detected format.
    pub format: String,
    /// gzip-compressed.
    pub gzip: bool,
    /// Number of events.
    pub events: u64,
    /// Weight names.
    pub weight_names: Vec<String>,
    /// Process cross sections from the run information (id, pb, error pb).
    pub processes: Vec<(i32, f64, f64)>,
    /// Last cross section carried by the events (pb, error pb).
    pub event_cross_section: Option<(f64, f64)>,
    /// Mean number of particles per event.
    pub mean_particles: f64,
    /// Mean number of final-state (status 1) particles per event.
    pub mean_final_state: f64,
    /// Mean number of vertices per event.
    pub mean_vertices: f64,
    /// Sum of the nominal weights.
    pub sum_weights: f64,
    /// Particle ids by count of final-state particles, the 10 most common.
    pub top_final_state_ids: Vec<(i32, u64)>,
    /// Generators and tools.
    pub tools: Vec<String>,
    /// Beams (id, energy GeV).
    pub beams: Vec<(i32, f64)>,
}

/// Read a whole file and summarise it.
pub fn info(path: &str) -> Result<FileInfo> {
    let (input, format) = io::input::open_detect(path)?;
    let gzip = input.gzip;
    let mut reader = io::AnyReader::new(input, format)?;
    let mut event = Event::new();
    let mut fi = FileInfo {
        path: path.to_string(),
        format: format.name().to_string(),
        gzip,
        ..Default::default()
    };
    let (mut np, mut nf, mut nv) = (0u64, 0u64, 0u64);
    let mut ids: BTreeMap<i32, u64> = BTreeMap::new();
    while reader.read_event(&mut event)? {
        fi.events += 1;
        np += event.particles.len() as u64;
        nv += event.vertices.len() as u64;
        for p in event.final_state() {
            nf += 1;
            *ids.entry(p.pdg_id).or_default() += 1;
        }
        fi.sum_weights += event.weight();
        if let Some(xs) = &event.cross_section {
            if let (Some(&v), Some(&e)) = (xs.value.first(), xs.error.first()) {
                fi.event_cross_section = Some((v, e));
            }
        }
    }
    let run = reader.run_info();
    let n = fi.events.max(1) as f64;
    fi.mean_particles = np as f64 / n;
    fi.mean_final_state = nf as f64 / n;
    fi.mean_vertices = nv as f64 / n;
    fi.weight_names = run.weight_names.clone();
    fi.processes = run
        .processes
        .iter()
        .map(|p| (p.id, p.cross_section, p.error))
        .collect();
    fi.tools = run
        .tools
        .iter()
        .map(|t| format!("{} {}", t.name, t.version).trim().to_string())
        .collect();
    fi.beams = run.beams.iter().map(|b| (b.pdg_id, b.energy)).collect();
    let mut top: Vec<(i32, u64)> = ids.into_iter().collect();
    top.sort_by(|a, b| b.1.cmp(&a.1).then(a.0.cmp(&b.0)));
    top.truncate(10);
    fi.top_final_state_ids = top;
    Ok(fi)
}

impl std::fmt::Display for FileInfo {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(f, "file:              {}", self.path)?;
        writeln!(
            f,
            "format:            {}{}",
            self.format,
            if self.gzip { " (gzip)" } else { "" }
        )?;
        writeln!(f, "events:            {}", self.events)?;
        if !self.tools.is_empty() {
            writeln!(f, "generators:        {}", self.tools.join(", "))?;
        }
        if !self.beams.is_empty() {
            let b: Vec<String> = self
                .beams
                .iter()
                .map(|(id, e)| format!("{id} at {e} GeV"))
                .collect();
            writeln!(f, "beams:             {}", b.join(", "))?;
        }
        for (id, xs, err) in &self.processes {
            writeln!(f, "process {id:<10} {xs:e} +- {err:e} pb")?;
        }
        if let Some((xs, err)) = self.event_cross_section {
            writeln!(
                f,
                "cross section:     {xs:e} +- {err:e} pb (from the events)"
            )?;
        }
        writeln!(
            f,
            "weights:           {} {:?}",
            self.weight_names.len(),
            self.weight_names
        )?;
        writeln!(f, "sum of weights:    {}", self.sum_weights)?;
        writeln!(
            f,
            "particles/event:   {:.2} ({:.2} final state)",
            self.mean_particles, self.mean_final_state
        )?;
        writeln!(f, "vertices/event:    {:.2}", self.mean_vertices)?;
        let ids: Vec<String> = self
            .top_final_state_ids
            .iter()
            .map(|(i, n)| format!("{i}:{n}"))
            .collect();
        write!(f, "final-state ids:   {}", ids.join(" "))
    }
}
