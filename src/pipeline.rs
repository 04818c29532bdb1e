//! The event loop of `quirk-merge`: read production events (and jets events),
//! merge, write in order, account for every event.

use crate::error::{Error, Result};
use crate::event::{Event, RunInfo};
use crate::io::{self, AnyReader, AnyWriter, Format, Output, WriteOptions};
use crate::merge::{JetsEvent, MergeConfig, MergeStats, Merger};
use std::sync::Arc;

/// Everything a merge run needs.
#[derive(Debug, Clone)]
pub struct MergeJob {
    /// Production events file.
    pub production: String,
    /// Jets (annihilation) events file; `None`: unshowered gluons.
    pub jets: Option<String>,
    /// Start again at the first jets event when the jets file ends.
    pub recycle_jets: bool,
    /// With `recycle_jets`: the most jets particles kept in memory to recycle them without
    /// reading the file again ([`JETS_CACHE_PARTICLES`] normally). A jets file with more is
    /// read again from the start each time it runs out; the output does not depend on it.
    pub jets_cache_particles: usize,
    /// Output file (`-`: standard output).
    pub output: String,
    /// Output format.
    pub format: Format,
    /// Writer options.
    pub write: WriteOptions,
    /// Merge settings.
    pub config: MergeConfig,
    /// Skip the first N production events.
    pub skip: u64,
    /// Merge at most N events.
    pub max_events: Option<u64>,
    /// Process only chunk I of N (1-based) of the selected events.
    pub chunk: Option<(u64, u64)>,
    /// Skip (and count) events that cannot be merged instead of failing.
    pub skip_bad: bool,
    /// Treat skipped events and mass warnings as errors.
    pub strict: bool,
    /// Draw a progress bar on a terminal.
    pub progress: bool,
    /// Print what was detected (quirk and scalar ids) on standard error.
    pub verbose: bool,
    /// Worker threads for merging and formatting (1: all on this thread).
    /// The output bytes are the same for every value.
    pub threads: usize,
}

/// Jets events in order, optionally starting over at the end. While the file
/// is read the first time its events are also kept in memory (up to
/// [`MergeJob::jets_cache_particles`] particles in all), so recycling a small
/// jets file does not parse it again; a larger one is read again from the
/// start each time it runs out, so memory does not grow with the jets file.
struct JetsSource {
    path: String,
    reader: AnyReader,
    recycle: bool,
    position: u64,
    count: Option<u64>,
    /// Shared with the items that use them: recycling copies no event.
    cache: Option<Vec<Arc<Event>>>,
    cached_particles: usize,
    cache_limit: usize,
}

/// Largest number of jets particles kept in memory for recycling: about 30 MB, at the
/// 191 bytes a cached particle takes with its share of vertices and event (HepMC2 jets
/// events, measured as peak RSS with `/usr/bin/time -v`; 177 bytes from HepMC3, 139 from
/// LHE), well inside the 64 MB the tools aim at. The 50-event jets fixture (39 000
/// particles) fits many times over.
pub const JETS_CACHE_PARTICLES: usize = 160_000;

impl JetsSource {
    fn open(path: &str, recycle: bool, cache_limit: usize) -> Result<Self> {
        Ok(JetsSource {
            path: path.to_string(),
            reader: io::open_reader(path)?,
            recycle,
            position: 0,
            count: None,
            cache: recycle.then(Vec::new),
            cached_particles: 0,
            cache_limit,
        })
    }

    /// The 1-based position in the jets file of the event [`JetsSource::event_for`]
    /// gave for production position `index` (asked after it).
    fn position_of(&self, index: u64) -> u64 {
        match self.count {
            Some(n) if n > 0 => index % n + 1,
            _ => index + 1,
        }
    }

    /// The jets event that belongs to production position `index` (index
    /// modulo the file's event count when recycling), with its 1-based
    /// position in the jets file. `production` names the production event
    /// (as [`event_at`]) for the error when the jets file has none for it.
    fn event_with_position(
        &mut self,
        index: u64,
        production: &dyn Fn() -> String,
    ) -> Result<(Arc<Event>, u64)> {
        let event = self.event_for(index, production)?;
        Ok((event, self.position_of(index)))
    }

    /// A jets file that ends before the event a production event needs is bad input (exit 2),
    /// not a usage error: the two files do not fit together, whatever the flags. Named by the
    /// jets file alone (no line or event: the event is the one it lacks).
    fn input_error(&self, message: String) -> Error {
        Error::Parse {
            pos: crate::error::Position {
                source: self.path.as_str().into(),
                line: 0,
                event: 0,
            },
            message,
        }
    }

    /// The jets event that belongs to production position `index` (index
    /// modulo the file's event count when recycling).
    fn event_for(&mut self, index: u64, production: &dyn Fn() -> String) -> Result<Arc<Event>> {
        let target = match self.count {
            Some(n) if n > 0 => index % n,
            _ => index,
        };
        if let (Some(n), Some(cache)) = (self.count, self.cache.as_ref()) {
            if cache.len() as u64 == n {
                if let Some(e) = cache.get(target as usize) {
                    return Ok(Arc::clone(e));
                }
            }
        }
        let mut ev = Event::new();
        if target < self.position {
            if self.path == "-" {
                return Err(Error::Usage(format!(
                    "-: the jets events on standard input hold more than {} particles, too many to keep in memory for --recycle-jets, and standard input cannot be read again: give the jets as a file",
                    self.cache_limit
                )));
            }
            self.reader = io::open_reader(&self.path)?;
            self.position = 0;
        }
        loop {
            if !self.reader.read_event(&mut ev)? {
                if self.position == 0 {
                    return Err(self.input_error(format!(
                        "the jets file holds no events, and production event {} needs one",
                        production()
                    )));
                }
                if !self.recycle {
                    return Err(self.input_error(format!(
                        "the jets file ran out: it has {} events, and production event {} needs jets event {}; give --recycle-jets to reuse the jets events, or a jets file with more events",
                        self.position,
                        production(),
                        target + 1
                    )));
                }
                if self.count.is_none() {
                    self.count = Some(self.position);
                }
                return self.event_for(index, production);
            }
            self.position += 1;
            let is_target = self.position - 1 == target;
            let caching = self.count.is_none() && self.cache.is_some();
            if !(is_target || caching) {
                continue;
            }
            // the merge works in GeV and mm: converted here, once per event
            // read (cached events are kept converted)
            if let Err(message) = ev.to_gev_mm() {
                if is_target {
                    return Err(Error::Event {
                        context: event_at(&self.path, self.position, ev.number),
                        message,
                    });
                }
                // not used yet, perhaps never (it may belong to another
                // chunk): not cached either, so that it is an error only when
                // used, as when the file is read again
                self.cache = None;
                continue;
            }
            if caching {
                if let Some(cache) = self.cache.as_mut() {
                    self.cached_particles += ev.particles.len();
                    if self.cached_particles > self.cache_limit {
                        self.cache = None;
                    } else {
                        let shared = Arc::new(std::mem::take(&mut ev));
                        cache.push(Arc::clone(&shared));
                        if is_target {
                            return Ok(shared);
                        }
                        continue;
                    }
                }
            }
            if is_target {
                return Ok(Arc::new(ev));
            }
        }
    }
}

/// Run a merge job; returns the totals (also printed by the binary).
pub fn run_merge(job: &MergeJob) -> Result<MergeStats> {
    if job.threads > 1 {
        run_parallel(job)
    } else {
        run_sequential(job)
    }
}

/// Announce what was detected, once.
fn announce(job: &MergeJob, report: &crate::merge::EventReport) {
    crate::cli::stderr_line(format_args!(
        "quirk-merge: quirk pair {}/{} with m = {:.4} GeV{}; scalar mass {:.4} GeV{}",
        report.quirk_pid,
        -report.quirk_pid,
        report.quirk_mass,
        if job.config.quirk_pid.is_some() {
            ""
        } else {
            " (detected)"
        },
        report.scalar_mass,
        match (&job.jets, job.config.scalar_pid) {
            (Some(_), None) => format!(" (id {}, detected in the jets file)", report.scalar_pid),
            (Some(_), Some(_)) => format!(" (id {} in the jets file)", report.scalar_pid),
            (None, _) => " (unshowered g g)".to_string(),
        },
    ));
}

/// The `--strict` check of a merged event: a scalar-mass warning or a pion
/// budget reduced by a heavy scalar is an error naming both events.
fn strict_check(job: &MergeJob, context: &str, report: &crate::merge::EventReport) -> Result<()> {
    if !job.strict {
        return Ok(());
    }
    match report.strict_problem(job.config.mass_tolerance) {
        Some(message) => Err(Error::Event {
            context: match &job.jets {
                Some(path) if report.jets_position > 0 => crate::merge::jets_context(
                    context,
                    path,
                    report.jets_position,
                    report.jets_number,
                ),
                _ => context.to_string(),
            },
            message,
        }),
        None => Ok(()),
    }
}

/// The jets event of an item, named for messages.
fn named_jets<'a>(job: &'a MergeJob, jets: &'a Option<(Arc<Event>, u64)>) -> Option<JetsEvent<'a>> {
    jets.as_ref().map(|(event, position)| {
        JetsEvent::new(event, job.jets.as_deref().unwrap_or("-"), *position)
    })
}

/// Convert production event `ev` to GeV and mm, the units the merge
/// computes in; the merged event, a copy of it, is then written in GeV and mm
/// too. Done where the event is merged (on a worker with `--threads`), so an
/// event that cannot be converted fails, or is skipped with `--skip-bad`, as
/// one that cannot be merged.
fn to_gev_mm(ev: &mut Event, context: &str) -> Result<()> {
    ev.to_gev_mm().map_err(|message| Error::Event {
        context: context.to_string(),
        message,
    })
}

/// How messages name an event: its file, its position there (from 1) and its number.
fn event_at(path: &str, position: u64, number: i64) -> String {
    format!("{path} (event {position}, number {number})")
}

fn event_context(job: &MergeJob, index: u64, number: i64) -> String {
    event_at(&job.production, index + 1, number)
}

/// What both runs start from: the range of production positions (`--skip`,
/// `-n`, `--chunk`), a merger (which checks the configuration), the production
/// reader and the jets source, set up in this order.
struct Start {
    skip: u64,
    /// Where the reading stops ([`crate::convert::select_reading`]: the last chunk's is the
    /// whole run's).
    max_events: Option<u64>,
    merger: Merger,
    reader: AnyReader,
    jets: Option<JetsSource>,
}

/// The job's merge settings, with [`MergeConfig::lhe_output`] set for LHE
/// output: LHE has no status for a jets tree's shower history.
fn merger_config(job: &MergeJob) -> crate::merge::MergeConfig {
    crate::merge::MergeConfig {
        lhe_output: job.config.lhe_output || job.format == Format::Lhe,
        ..job.config
    }
}

fn start(job: &MergeJob) -> Result<Start> {
    // (a last chunk reads on as the whole run does: select_reading)
    let (skip, _, max_events) = crate::convert::select_reading(
        std::slice::from_ref(&job.production),
        job.skip,
        job.max_events,
        job.chunk,
    )?;
    let merger = Merger::new(merger_config(job))?;
    let reader = io::open_reader(&job.production)?;
    let jets = match &job.jets {
        Some(p) => Some(JetsSource::open(
            p,
            job.recycle_jets,
            job.jets_cache_particles,
        )?),
        None => None,
    };
    Ok(Start {
        skip,
        max_events,
        merger,
        reader,
        jets,
    })
}

fn run_sequential(job: &MergeJob) -> Result<MergeStats> {
    let Start {
        skip,
        max_events,
        mut merger,
        mut reader,
        mut jets,
    } = start(job)?;
    let mut writer: Option<AnyWriter> = None;
    let mut stats = MergeStats::default();
    let mut prod = Event::new();
    let mut out = Event::new();
    let mut progress = crate::cli::Progress::new(reader.size(), job.progress);
    let mut index: u64 = 0;
    let mut announced = false;
    let mut run = RunInfo::default();
    let mut ended = false;
    let mut init: InitOf = None;
    loop {
        if max_events.is_some_and(|n| stats.events_out + stats.n_skipped >= n) {
            read_on_for_init(job, &mut reader, &mut index, &mut prod, &mut init)?;
            break;
        }
        if !reader.read_event(&mut prod)? {
            ended = true;
            stats.production_events = Some(index);
            break;
        }
        let i = index;
        index += 1;
        init_of(job, i, reader.run_info(), &prod, &mut init);
        if i < skip {
            continue;
        }
        stats.events_in += 1;
        let context = event_context(job, i, prod.number);
        let jets_event = match jets.as_mut() {
            Some(j) => Some(j.event_with_position(i, &|| event_context(job, i, prod.number))?),
            None => None,
        };
        let merged = to_gev_mm(&mut prod, &context).and_then(|()| {
            merger.merge_event(i, &prod, named_jets(job, &jets_event), &mut out, &context)
        });
        match merged {
            Ok(report) => {
                strict_check(job, &context, &report)?;
                if !announced && job.verbose {
                    announced = true;
                    announce(job, &report);
                }
                stats.add(&report);
                if writer.is_none() {
                    run = crate::convert::with_init(reader.run_info().clone(), init.as_ref());
                    let o = Output::create(&job.output, false)?;
                    writer = Some(AnyWriter::new(o, job.format, job.write)?);
                } else if grew(&run, reader.run_info()) {
                    run = crate::convert::with_init(reader.run_info().clone(), init.as_ref());
                }
                if let Some(w) = writer.as_mut() {
                    w.write_event(&out, &run)?;
                }
            }
            Err(e @ Error::Event { .. }) if job.skip_bad && !job.strict => {
                stats.skip(i + 1, e.to_string());
            }
            Err(e) => return Err(e),
        }
        progress.update(reader.bytes_read(), stats.events_in);
    }
    progress.finish();
    if writer.is_none() {
        run = crate::convert::with_init(reader.run_info().clone(), init.as_ref());
    }
    // the production's LHE epilogue, read after its last event, when it was read to its end
    // (a chunk but the last: not; see RunInfo::take_epilogue_of)
    run.take_epilogue_of(ended.then(|| reader.run_info()));
    let w = match writer {
        Some(w) => w,
        None => AnyWriter::new(Output::create(&job.output, false)?, job.format, job.write)?,
    };
    w.finish(&run)?;
    stats.xwgtup_warning = crate::io::lhe::xwgtup_warning(&run, job.format);
    Ok(stats)
}

/// An LHE output's init made from a production run without one (HepMC): taken at the
/// whole run's first production event (position `job.skip`), as quirk-convert takes it,
/// so that every chunk writes the single run's init (HepMC3's cross section is each
/// event's own; a chunk's first event is not the run's). See
/// [`crate::io::lhe::writer::synthesised_init`].
type InitOf = Option<crate::convert::Init>;

fn init_of(job: &MergeJob, i: u64, run: &RunInfo, prod: &Event, init: &mut InitOf) {
    if job.format == Format::Lhe && i == job.skip && init.is_none() {
        *init = crate::io::lhe::writer::synthesised_init(run, prod);
    }
}

/// A chunk that selects no production event (more chunks than events) reads on to the
/// run's first one for [`init_of`], so that its LHE init is the others' too (it had one
/// made without an event, with beams 0, which a join refused), as quirk-convert's does.
/// Reading from position `index`; only LHE output of a production without an init reads.
fn read_on_for_init(
    job: &MergeJob,
    reader: &mut AnyReader,
    index: &mut u64,
    prod: &mut Event,
    init: &mut InitOf,
) -> Result<()> {
    while job.format == Format::Lhe
        && init.is_none()
        && *index <= job.skip
        && reader.run_info().lhe.is_none()
    {
        if !reader.read_event(prod)? {
            break;
        }
        init_of(job, *index, reader.run_info(), prod, init);
        *index += 1;
    }
    Ok(())
}

/// The production reader met weight names after those of `run` (LHE
/// weight ids first met in the middle of the file): the events written from
/// now on carry them, named.
fn grew(run: &RunInfo, now: &RunInfo) -> bool {
    now.weight_names.len() > run.weight_names.len()
}

/// The parallel merge: this thread reads production (and jets) events, the
/// ordered pipeline merges and formats them on workers and writes them in
/// input order; the accounting runs in order too, so output and summary are
/// those of the sequential run.
fn run_parallel(job: &MergeJob) -> Result<MergeStats> {
    // (the workers make their own mergers; this one only checked the configuration)
    let Start {
        skip,
        max_events,
        mut reader,
        mut jets,
        ..
    } = start(job)?;
    let spec = ordered::OutputSpec {
        path: &job.output,
        format: job.format,
        write: job.write,
        threads: job.threads,
        gzip: false,
        batch_particles: 0,
    };
    let mut progress = crate::cli::Progress::new(reader.size(), job.progress);
    let mut index: u64 = 0;
    let mut processed: u64 = 0;
    let mut production_events = None;
    let mut run: Option<std::sync::Arc<RunInfo>> = None;
    let end_run = std::sync::Mutex::new(None);
    let mut init: InitOf = None;
    let source = |mut prod: Event| -> Result<Option<ordered::Item>> {
        loop {
            let at_end = max_events.is_some_and(|n| processed >= n) || {
                let more = reader.read_event(&mut prod)?;
                if more {
                    let i = index;
                    index += 1;
                    init_of(job, i, reader.run_info(), &prod, &mut init);
                    if i < skip {
                        continue;
                    }
                    processed += 1;
                    let jets_event = match jets.as_mut() {
                        Some(j) => {
                            Some(j.event_with_position(i, &|| event_context(job, i, prod.number))?)
                        }
                        None => None,
                    };
                    if run.as_deref().is_none_or(|r| grew(r, reader.run_info())) {
                        let r = crate::convert::with_init(reader.run_info().clone(), init.as_ref());
                        run = Some(std::sync::Arc::new(r));
                    }
                    let r = run.clone().unwrap_or_default();
                    progress.update(reader.bytes_read(), processed);
                    return Ok(Some(ordered::Item {
                        index: i,
                        event: prod,
                        jets: jets_event,
                        run: r,
                    }));
                }
                production_events = Some(index);
                true
            };
            if at_end {
                if production_events.is_none() {
                    read_on_for_init(job, &mut reader, &mut index, &mut prod, &mut init)?;
                }
                progress.finish();
                let mut end = crate::convert::with_init(reader.run_info().clone(), init.as_ref());
                // the epilogue only when read to the end (as in run_sequential)
                if production_events.is_none() {
                    end.take_epilogue_of(None);
                }
                if let Ok(mut g) = end_run.lock() {
                    *g = Some(std::sync::Arc::new(end));
                }
                return Ok(None);
            }
        }
    };
    let mut stats = MergeStats::default();
    let mut announced = false;
    let process = |merger: &mut Merger, item: &mut ordered::Item, out: &mut Event| {
        let context = event_context(job, item.index, item.event.number);
        to_gev_mm(&mut item.event, &context)?;
        merger
            .merge_event(
                item.index,
                &item.event,
                named_jets(job, &item.jets),
                out,
                &context,
            )
            .map(|r| (r, context))
    };
    let account = |outcome: ordered::Outcome<(crate::merge::EventReport, String)>| -> Result<()> {
        stats.events_in += 1;
        match outcome {
            ordered::Outcome::Done((report, context)) => {
                strict_check(job, &context, &report)?;
                if !announced && job.verbose {
                    announced = true;
                    announce(job, &report);
                }
                stats.add(&report);
                Ok(())
            }
            ordered::Outcome::Skipped(n, why) => {
                stats.skip(n, why);
                Ok(())
            }
        }
    };
    let skippable = |e: &Error| matches!(e, Error::Event { .. }) && job.skip_bad && !job.strict;
    ordered::run(
        &spec,
        source,
        || Merger::new(merger_config(job)),
        process,
        skippable,
        account,
        &end_run,
    )?;
    stats.production_events = production_events;
    stats.xwgtup_warning = end_run.lock().ok().and_then(|g| {
        g.as_deref()
            .and_then(|r| crate::io::lhe::xwgtup_warning(r, job.format))
    });
    Ok(stats)
}

/// An ordered parallel pipeline on exactly `threads` threads: the calling
/// thread reads items and hands them out in batches to `threads - 1` worker
/// threads, and processes a batch itself whenever the queue is full; each
/// thread has its own state and memory writer. Whichever thread finishes the
/// batch that is next in input order writes it (and the finished batches
/// behind it) and runs the accounting, in order. The bytes written are those
/// a single thread would write.
///
/// There is no reading or writing thread of its own: on a virtual machine a
/// thread's wake-up costs tens of microseconds, and with a reader and a writer
/// beside the workers (five wake-ups per batch) the pipeline spent 5-7% more
/// CPU than the sequential run and left the cores 6% idle.
pub(crate) mod ordered {
    use super::*;
    use std::collections::BTreeMap;
    use std::sync::atomic::{AtomicBool, Ordering};
    use std::sync::mpsc::{sync_channel, Receiver, TrySendError};
    use std::sync::{Arc, Condvar, Mutex};

    // Events per batch; with the queue bound below it caps the bytes in flight
    // (merged events are a few hundred kB each).
    const BATCH: usize = 4;

    /// At most this many events in a batch of small events (see [`OutputSpec::batch_particles`]).
    const BATCH_MAX: usize = 4096;

    /// Input events kept for reuse: about what is in flight, and at most
    /// room for this many particles (~9 MB).
    const EVENTS_KEPT: usize = 4 * BATCH_MAX;
    const PARTICLES_KEPT: usize = 1 << 16;

    /// How far the reading thread may run ahead of the output: batch `seq` is
    /// handed out only once at most `window` batches, itself included, are not
    /// yet written (every batch before `seq + 1 - window` is).
    /// Without this bound, one slow batch (a huge event) let the reading
    /// thread process the batches after it itself, and each finished batch
    /// waited in memory for its turn: a 245 MB file with one 44 MB event took
    /// 229-304 MB on two threads (as the timing went) against 102 MB on one.
    /// With it, 162 MB (the big piece's own output is kept whole until it is
    /// written), and what waits besides is at most this many batches (each
    /// about 1 MiB of input, or 4 merged events).
    pub(crate) fn window(threads: usize) -> u64 {
        2 * threads as u64 + 4
    }

    /// Events per batch where batches close by count (`batch_particles` 0,
    /// the merge) with `threads` threads: [`BATCH`], or fewer once the window
    /// holds more than 16 batches, so that the merged events held at once
    /// (about 64, each a few hundred kB of output and its particles) do not
    /// grow with the threads. It changes no output byte: each event's random
    /// stream comes from its position, not its batch.
    fn batch_events(threads: usize) -> usize {
        let window = usize::try_from(window(threads)).unwrap_or(usize::MAX);
        (16 * BATCH / window).clamp(1, BATCH)
    }

    /// Where and how the pipeline writes.
    pub(crate) struct OutputSpec<'a> {
        pub path: &'a str,
        pub format: Format,
        pub write: WriteOptions,
        pub threads: usize,
        pub gzip: bool,
        /// 0: batches of [`BATCH`] events (work per event is large, as in a
        /// merge). Otherwise a batch closes once its input events hold this many
        /// particles: a batch of 8 LHE events is a few microseconds of work, and
        /// handing it over would cost more than that.
        pub batch_particles: usize,
    }

    /// One input event with its position, optional jets event, and the run
    /// information in force when it was read.
    pub(crate) struct Item {
        pub index: u64,
        pub event: Event,
        /// The jets event and its 1-based position in the jets file.
        pub jets: Option<(Arc<Event>, u64)>,
        pub run: Arc<RunInfo>,
    }

    /// What the reading thread hands the pipeline.
    // (an item moves once, into its batch: boxing it would cost an allocation per event)
    #[allow(clippy::large_enum_variant)]
    pub(crate) enum Source<C, X> {
        /// An event it read.
        Item(Item),
        /// Raw input for a worker to parse ([`Chunks`]) in the context
        /// predicted for it: a batch of its own.
        Chunk(C, X),
        /// Wait until everything handed out so far is written (the reading
        /// thread then knows the context the commits left, [`Chunks::committed`]).
        Barrier,
    }

    /// Pieces of raw input that workers parse themselves. A piece is parsed in
    /// the context the reading thread predicts for it (where it is in the
    /// input, what the reader knows by then); the commit, which sees the
    /// pieces in order, checks the prediction against the context the pieces
    /// before it actually left, and parses the piece again on the committing
    /// thread when they differ. So the bytes are those of parsing the input in
    /// one go, however the prediction fared.
    pub(crate) trait Chunks: Sync {
        type Chunk: Send;
        /// What parsing a chunk depends on and changes.
        type Ctx: Send;
        /// A thread's own state (readers, buffers).
        type Local;
        fn local(&self) -> Self::Local;
        /// Parse `chunk` in `ctx`, handing each event to write to `emit`;
        /// returns the context after it (as far as parsing went) and how it ended.
        fn expand(
            &self,
            local: &mut Self::Local,
            chunk: &mut Self::Chunk,
            ctx: &Self::Ctx,
            emit: &mut dyn FnMut(&Event, &Arc<RunInfo>) -> Result<()>,
        ) -> (Self::Ctx, Result<()>);
        /// A chunk parsed in `assumed` left `after` (`ok`: without an error);
        /// the chunks before it actually left `now`. The context after the
        /// chunk, or `None` when parsing it in `now` may give other events or
        /// errors (it is then parsed again).
        fn rebase(
            &self,
            assumed: &Self::Ctx,
            after: &Self::Ctx,
            now: &Self::Ctx,
            ok: bool,
        ) -> Option<Self::Ctx>;
        /// The commit accepted `ctx` as the context after the latest chunk.
        fn committed(&self, ctx: &Self::Ctx);
        /// The chunk is written: its buffers may be reused.
        fn recycle(&self, chunk: Self::Chunk);
    }

    /// No chunks (every event is read by the reading thread).
    pub(crate) struct NoChunks;

    impl Chunks for NoChunks {
        type Chunk = std::convert::Infallible;
        type Ctx = ();
        type Local = ();
        fn local(&self) {}
        fn expand(
            &self,
            _: &mut (),
            chunk: &mut Self::Chunk,
            _: &(),
            _: &mut dyn FnMut(&Event, &Arc<RunInfo>) -> Result<()>,
        ) -> ((), Result<()>) {
            match *chunk {}
        }
        fn rebase(&self, _: &(), _: &(), _: &(), _: bool) -> Option<()> {
            Some(())
        }
        fn committed(&self, _: &()) {}
        fn recycle(&self, chunk: Self::Chunk) {
            match chunk {}
        }
    }

    /// What happened to an item, in input order.
    pub(crate) enum Outcome<R> {
        /// Processed and written, with the processing's report.
        Done(R),
        /// Skipped: (1-based event position, reason).
        Skipped(u64, String),
    }

    struct Batch<C: Chunks> {
        seq: u64,
        items: Vec<Item>,
        chunk: Option<(C::Chunk, C::Ctx)>,
    }

    /// Written buffers kept for reuse by each thread: two up to 8 threads, then
    /// one (a thread whose own are gone takes another's, see
    /// [`Shared::swap_memory`]). Each holds a batch's output, up to a few MB:
    /// two each on 16 / 32 threads held quirk-merge at 72 / 130 MB, one each at
    /// 60 / 100 MB, with the same CPU time.
    fn pool_size(threads: usize) -> usize {
        if threads <= 8 {
            2
        } else {
            1
        }
    }

    /// Drop a written buffer so that its memory leaves the process.
    ///
    /// glibc serves blocks above its mmap threshold (128 KiB at start) with
    /// mappings of their own, given back to the kernel when freed; but freeing
    /// such a block raises the threshold to its size (up to 32 MiB), and from
    /// then on blocks of that size come from the per-thread arenas, where what
    /// is freed stays resident. A merge's batch outputs (1-4 MB each, on every
    /// thread) then kept 85 MB resident on 8 threads for 10 000 events (96 MB
    /// for 50 000: growing with the input), where 40-56 MB were in use.
    /// Shrunk to a page first, the block freed is below the threshold, which
    /// therefore stays where it is. With other allocators this is one cheap
    /// reallocation.
    pub(crate) fn release(mut buf: Vec<u8>) {
        buf.clear();
        buf.shrink_to(4096);
    }

    struct Finished<R, C: Chunks> {
        seq: u64,
        /// The chunk parsed, the context assumed and the one it left.
        chunk: Option<(C::Chunk, C::Ctx, C::Ctx)>,
        /// The thread that filled `bytes`.
        owner: usize,
        bytes: Vec<u8>,
        outcomes: Vec<Outcome<R>>,
        failure: Option<Error>,
        header: Option<Vec<u8>>,
        /// What went into `bytes`.
        wrote: Wrote,
    }

    /// What a batch wrote, for what only the in-order commit knows (a
    /// worker's writer sees the events of its batch only): the runs of its
    /// first and last event (weight names that grew at the first are
    /// declared before it; the last's are in force after it), how many
    /// events, and the number of the event the writer refused (named then
    /// by its place in the output, as the sequential writer names it).
    #[derive(Default)]
    struct Wrote {
        runs: Option<(Arc<RunInfo>, Arc<RunInfo>)>,
        first_number: i64,
        events: u64,
        refused: Option<i64>,
    }

    impl Wrote {
        /// An event of `run` was written after the others.
        fn event(&mut self, ev: &Event, run: &Arc<RunInfo>) {
            match &mut self.runs {
                None => {
                    self.runs = Some((Arc::clone(run), Arc::clone(run)));
                    self.first_number = ev.number;
                }
                Some((_, last)) if !Arc::ptr_eq(last, run) => *last = Arc::clone(run),
                Some(_) => {}
            }
            self.events += 1;
        }
    }

    /// Format one event into a worker's memory writer; with `want_header`,
    /// also return the header a fresh writer puts before this event (some
    /// formats build it from the first event), so the file starts exactly as
    /// the sequential run's.
    fn format_event(
        mem: &mut AnyWriter,
        ev: &Event,
        run: &RunInfo,
        want_header: bool,
        spec: &OutputSpec,
    ) -> Result<Option<Vec<u8>>> {
        if !want_header {
            mem.write_event(ev, run)?;
            return Ok(None);
        }
        if matches!(spec.format, Format::HepMC2 | Format::HepMC3) {
            // their header is the run's alone: the event is formatted once (a
            // first event of 1.5 M particles formatted twice cost 130 MB)
            let mut fresh = AnyWriter::new(Output::memory(), spec.format, spec.write)?;
            fresh.write_header(run)?;
            let header = fresh
                .output_mut()
                .map(|o| o.take_memory())
                .unwrap_or_default();
            mem.write_event(ev, run)?;
            return Ok(Some(header));
        }
        let mut fresh = AnyWriter::new(Output::memory(), spec.format, spec.write)?;
        fresh.write_event(ev, run)?;
        let with_header = fresh
            .output_mut()
            .map(|o| o.take_memory())
            .unwrap_or_default();
        let before = mem.kept_len();
        mem.write_event(ev, run)?;
        let after = mem.kept_len();
        let event_len = after - before;
        Ok(Some(
            with_header[..with_header.len().saturating_sub(event_len)].to_vec(),
        ))
    }

    /// The in-order end of the pipeline, behind one lock: finished batches
    /// waiting for their turn, the output (opened with the first bytes), the
    /// accounting, written buffers for reuse, and the first error.
    struct Commit<R, A, C: Chunks> {
        pending: BTreeMap<u64, Finished<R, C>>,
        next: u64,
        writer: Option<AnyWriter>,
        /// Written buffers by the thread that filled them: a thread gets its own
        /// back, still in its core's cache, not one the other core just wrote.
        pools: Vec<Vec<Vec<u8>>>,
        account: A,
        error: Option<Error>,
        /// The context the last chunk written left.
        ctx: Option<C::Ctx>,
        /// The run of the last event written.
        run: Option<Arc<RunInfo>>,
        /// Events written.
        events: u64,
    }

    /// Input events processed, for the reading thread to read into again, and
    /// the particles they have room for (to bound the memory kept).
    #[derive(Default)]
    struct EventPool {
        events: Vec<Event>,
        particles: usize,
    }

    /// What every thread of the pipeline shares.
    struct Shared<'a, S, R, A, P, K, C: Chunks> {
        spec: &'a OutputSpec<'a>,
        process: &'a P,
        skippable: &'a K,
        chunks: &'a C,
        commit: &'a Mutex<Commit<R, A, C>>,
        header_done: AtomicBool,
        /// Set by the first error: nobody takes new work.
        stop: AtomicBool,
        events: Mutex<EventPool>,
        /// Signalled when batches were written while the reading thread waits
        /// for the window ([`Shared::wait_window`]).
        written: Condvar,
        window_waiting: AtomicBool,
        state: std::marker::PhantomData<fn(&mut S)>,
    }

    /// One thread's state: the caller's (a merger) and a memory writer.
    struct Local<S, L> {
        id: usize,
        state: S,
        mem: AnyWriter,
        out: Event,
        chunk: L,
    }

    impl<S, L> Local<S, L> {
        fn new(id: usize, state: S, chunk: L, spec: &OutputSpec) -> Result<Self> {
            let mut mem = AnyWriter::new(Output::memory(), spec.format, spec.write)?;
            mem.skip_header();
            // batches stay in the writer's buffer: formatted once, never copied
            mem.keep_events();
            Ok(Local {
                id,
                state,
                mem,
                out: Event::new(),
                chunk,
            })
        }
    }

    /// Parse `chunk` in `ctx` and format its events into `mem` (with the
    /// header a fresh writer puts first, when `want_header`).
    fn expand_chunk<C: Chunks>(
        chunks: &C,
        local: &mut C::Local,
        mem: &mut AnyWriter,
        chunk: &mut C::Chunk,
        ctx: &C::Ctx,
        want_header: bool,
        spec: &OutputSpec,
    ) -> (C::Ctx, Option<Vec<u8>>, Option<Error>, Wrote) {
        let mut header = None;
        let mut wrote = Wrote::default();
        mem.continue_after(None);
        let (after, result) = chunks.expand(local, chunk, ctx, &mut |ev, run| match format_event(
            mem,
            ev,
            run,
            want_header && header.is_none(),
            spec,
        ) {
            Ok(h) => {
                if h.is_some() {
                    header = h;
                }
                wrote.event(ev, run);
                Ok(())
            }
            Err(e) => {
                wrote.refused = Some(ev.number);
                Err(e)
            }
        });
        (after, header, result.err(), wrote)
    }

    impl<S, R, A, P, K, C> Shared<'_, S, R, A, P, K, C>
    where
        A: FnMut(Outcome<R>) -> Result<()>,
        P: Fn(&mut S, &mut Item, &mut Event) -> Result<R>,
        K: Fn(&Error) -> bool,
        C: Chunks,
    {
        fn stopped(&self) -> bool {
            self.stop.load(Ordering::Relaxed)
        }

        /// Record an error (the first one wins) and stop the pipeline.
        fn fail(&self, e: Error) {
            self.stop.store(true, Ordering::Relaxed);
            if let Ok(mut c) = self.commit.lock() {
                c.error.get_or_insert(e);
            }
            self.written.notify_all();
        }

        /// The reading thread, before it hands out batch `seq`: wait until it
        /// is within the [`window`] of the output, running queued batches
        /// (earlier ones) meanwhile rather than sleeping.
        fn wait_window(
            &self,
            seq: u64,
            queue: &Mutex<Receiver<Batch<C>>>,
            local: &mut Local<S, C::Local>,
        ) {
            let window = window(self.spec.threads);
            let within = |c: &Commit<R, A, C>| seq < c.next + window || c.error.is_some();
            loop {
                match self.commit.lock() {
                    Ok(c) if !self.stopped() && !within(&c) => {}
                    _ => return,
                }
                // (a worker waiting for work holds the queue's lock, but then it is empty)
                let queued = queue.try_lock().ok().and_then(|q| q.try_recv().ok());
                if let Some(batch) = queued {
                    self.run_batch(local, batch);
                    continue;
                }
                self.window_waiting.store(true, Ordering::SeqCst);
                if let Ok(c) = self.commit.lock() {
                    if !self.stopped() && !within(&c) {
                        // (the timeout only guards the loop's other exits: a stop
                        // without an error)
                        let _ = self
                            .written
                            .wait_timeout(c, std::time::Duration::from_millis(1));
                    }
                }
                self.window_waiting.store(false, Ordering::SeqCst);
            }
        }

        /// The written buffer this thread gets to fill next, and the filled one.
        fn swap_memory(&self, local: &mut Local<S, C::Local>) -> Vec<u8> {
            let recycled = self
                .commit
                .lock()
                .ok()
                .and_then(|mut c| {
                    let own = c.pools.get_mut(local.id).and_then(|p| p.pop());
                    // none of its own left (beyond 8 threads it keeps one): another
                    // thread's rather than a new buffer, whose pages fault in again
                    own.or_else(|| c.pools.iter_mut().find_map(|p| p.pop()))
                })
                .unwrap_or_default();
            local.mem.take_kept(recycled)
        }

        /// Process a batch on this thread and commit it.
        fn run_batch(&self, local: &mut Local<S, C::Local>, mut batch: Batch<C>) {
            let want_header = !self.header_done.load(Ordering::Relaxed);
            if let Some((mut chunk, ctx)) = batch.chunk.take() {
                let (after, header, failure, wrote) = expand_chunk(
                    self.chunks,
                    &mut local.chunk,
                    &mut local.mem,
                    &mut chunk,
                    &ctx,
                    want_header,
                    self.spec,
                );
                let bytes = self.swap_memory(local);
                return self.commit(
                    local,
                    Finished {
                        seq: batch.seq,
                        chunk: Some((chunk, ctx, after)),
                        owner: local.id,
                        bytes,
                        outcomes: Vec::new(),
                        failure,
                        header,
                        wrote,
                    },
                );
            }
            let mut header = None;
            let mut outcomes = Vec::with_capacity(batch.items.len());
            let mut failure = None;
            let mut wrote = Wrote::default();
            local.mem.continue_after(None);
            for item in &mut batch.items {
                match (self.process)(&mut local.state, item, &mut local.out) {
                    Ok(r) => match format_event(
                        &mut local.mem,
                        &local.out,
                        &item.run,
                        want_header && header.is_none(),
                        self.spec,
                    ) {
                        Ok(h) => {
                            if h.is_some() {
                                header = h;
                            }
                            wrote.event(&local.out, &item.run);
                            outcomes.push(Outcome::Done(r));
                        }
                        Err(e) => {
                            wrote.refused = Some(local.out.number);
                            failure = Some(e);
                            break;
                        }
                    },
                    Err(e) if (self.skippable)(&e) => {
                        outcomes.push(Outcome::Skipped(item.index + 1, e.to_string()))
                    }
                    Err(e) => {
                        failure = Some(e);
                        break;
                    }
                }
            }
            // the input events go back to the reading thread, allocations and all
            // (about as many as are in flight: the queue, one batch per thread, a few waiting)
            let keep = (3 * self.spec.threads.max(1) * batch.items.len()).min(EVENTS_KEPT);
            if let Ok(mut pool) = self.events.lock() {
                for item in batch.items {
                    let room = item.event.particles.capacity();
                    if pool.events.len() < keep && pool.particles + room <= PARTICLES_KEPT {
                        pool.particles += room;
                        pool.events.push(item.event);
                    }
                }
            }
            let bytes = self.swap_memory(local);
            self.commit(
                local,
                Finished {
                    seq: batch.seq,
                    chunk: None,
                    owner: local.id,
                    bytes,
                    outcomes,
                    failure,
                    header,
                    wrote,
                },
            );
        }

        /// Queue a finished batch and write every batch that is now next in order.
        fn commit(&self, local: &mut Local<S, C::Local>, done: Finished<R, C>) {
            let Ok(mut guard) = self.commit.lock() else {
                self.stop.store(true, Ordering::Relaxed);
                return;
            };
            let c = &mut *guard;
            if c.error.is_some() {
                return;
            }
            c.pending.insert(done.seq, done);
            let before = c.next;
            while let Some(d) = c.pending.remove(&c.next) {
                c.next += 1;
                if let Err(e) = self.write_one(c, d, local) {
                    c.error = Some(e);
                    c.pending.clear();
                    self.stop.store(true, Ordering::Relaxed);
                    self.written.notify_all();
                    return;
                }
            }
            if c.next != before && self.window_waiting.load(Ordering::SeqCst) {
                self.written.notify_all();
            }
        }

        fn write_one(
            &self,
            c: &mut Commit<R, A, C>,
            mut d: Finished<R, C>,
            local: &mut Local<S, C::Local>,
        ) -> Result<()> {
            if let Some((mut chunk, assumed, after)) = d.chunk.take() {
                let rebased = c.ctx.as_ref().map(|now| {
                    self.chunks
                        .rebase(&assumed, &after, now, d.failure.is_none())
                });
                let after = match (&c.ctx, rebased) {
                    (Some(now), Some(None)) => {
                        // parsed in a context that turned out otherwise: again, in the right one
                        // (into this thread's memory writer, empty between batches)
                        let (after, header, failure, wrote) = expand_chunk(
                            self.chunks,
                            &mut local.chunk,
                            &mut local.mem,
                            &mut chunk,
                            now,
                            c.writer.is_none(),
                            self.spec,
                        );
                        let redone = local.mem.take_kept(Vec::new());
                        d.owner = local.id;
                        release(std::mem::replace(&mut d.bytes, redone));
                        d.header = header;
                        d.failure = failure;
                        d.wrote = wrote;
                        after
                    }
                    (_, Some(Some(rebased))) => rebased,
                    _ => after,
                };
                self.chunks.committed(&after);
                c.ctx = Some(after);
                self.chunks.recycle(chunk);
            } else if !d.outcomes.is_empty() {
                c.ctx = None;
            }
            for o in d.outcomes {
                (c.account)(o)?;
            }
            if c.writer.is_none() && !d.bytes.is_empty() {
                let spec = self.spec;
                let o = Output::create_with_threads(spec.path, spec.gzip, spec.threads)?;
                let mut w = AnyWriter::new(o, spec.format, spec.write)?;
                w.skip_header();
                let header = d.header.as_deref().ok_or_else(|| {
                    Error::Usage("internal: the first written batch came without its header".into())
                })?;
                w.write_raw(header)?;
                self.header_done.store(true, Ordering::Relaxed);
                c.writer = Some(w);
            }
            if let Some(w) = c.writer.as_mut() {
                if let (Some(before), Some((first, _))) = (&c.run, &d.wrote.runs) {
                    // weight names that grew at the batch's first event
                    w.continue_after(Some(before));
                    let context = crate::io::output_event_context(
                        self.spec.format,
                        c.events + 1,
                        d.wrote.first_number,
                    );
                    w.declare_weight_names(first, context)?;
                }
                w.write_raw(&d.bytes)?;
            }
            if let (Some(number), Some(Error::Event { context, .. })) =
                (d.wrote.refused, d.failure.as_mut())
            {
                // the writer's refusal, named by the event's place in the output
                if context.starts_with(&crate::io::output_event_prefix(self.spec.format)) {
                    *context = crate::io::output_event_context(
                        self.spec.format,
                        c.events + d.wrote.events + 1,
                        number,
                    );
                }
            }
            c.events += d.wrote.events;
            if let Some((_, last)) = d.wrote.runs {
                c.run = Some(last);
            }
            let kept = pool_size(self.spec.threads);
            match c.pools.get_mut(d.owner) {
                Some(p) if p.len() < kept => p.push(d.bytes),
                _ => release(d.bytes),
            }
            match d.failure {
                Some(e) => Err(e),
                None => Ok(()),
            }
        }

        /// Wait until the batches before `seq` are written (or the run stopped).
        /// The workers empty the queue meanwhile; this is rare (once or twice
        /// an input), so a short sleep does.
        fn wait_written(&self, seq: u64) {
            while !self.stopped() {
                match self.commit.lock() {
                    Ok(c) if c.next < seq && c.error.is_none() => {}
                    _ => return,
                }
                std::thread::sleep(std::time::Duration::from_micros(50));
            }
        }

        /// A worker thread: batches from the queue until it closes or the run stops.
        fn work(&self, queue: &Mutex<Receiver<Batch<C>>>, local: &mut Local<S, C::Local>) {
            while !self.stopped() {
                let batch = {
                    let Ok(guard) = queue.lock() else {
                        return;
                    };
                    match guard.recv() {
                        Ok(b) => b,
                        Err(_) => return,
                    }
                };
                self.run_batch(local, batch);
            }
        }
    }

    /// Run the pipeline: `source` yields items (on this thread), `process`
    /// turns an item into the event to write (in `out`) and a report, with a
    /// per-thread state from `make_state`; errors for which `skippable` holds
    /// are accounted as skipped; `account` sees every outcome in input order;
    /// an error from it stops the run.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn run<S, R: Send>(
        spec: &OutputSpec,
        mut source: impl FnMut(Event) -> Result<Option<Item>>,
        make_state: impl Fn() -> Result<S> + Sync,
        process: impl Fn(&mut S, &mut Item, &mut Event) -> Result<R> + Sync,
        skippable: impl Fn(&Error) -> bool + Sync,
        account: impl FnMut(Outcome<R>) -> Result<()> + Send,
        end_run: &Mutex<Option<Arc<RunInfo>>>,
    ) -> Result<()> {
        run_chunked(
            spec,
            |ev| Ok(source(ev)?.map(Source::Item)),
            make_state,
            process,
            skippable,
            account,
            &NoChunks,
            end_run,
        )
    }

    /// [`run`] where the source may also hand out raw [`Chunks`] for the
    /// workers to parse, and barriers.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn run_chunked<S, R: Send, C: Chunks>(
        spec: &OutputSpec,
        mut source: impl FnMut(Event) -> Result<Option<Source<C::Chunk, C::Ctx>>>,
        make_state: impl Fn() -> Result<S> + Sync,
        process: impl Fn(&mut S, &mut Item, &mut Event) -> Result<R> + Sync,
        skippable: impl Fn(&Error) -> bool + Sync,
        account: impl FnMut(Outcome<R>) -> Result<()> + Send,
        chunks: &C,
        end_run: &Mutex<Option<Arc<RunInfo>>>,
    ) -> Result<()> {
        let threads = spec.threads.max(1);
        // Deep enough that the workers never starve while this thread processes a batch.
        let (work_tx, work_rx) = sync_channel::<Batch<C>>(threads);
        let queue = Mutex::new(work_rx);
        let commit = Mutex::new(Commit {
            pending: BTreeMap::new(),
            next: 0,
            writer: None,
            pools: vec![Vec::new(); threads],
            account,
            error: None,
            ctx: None,
            run: None,
            events: 0,
        });
        let shared = Shared {
            spec,
            process: &process,
            skippable: &skippable,
            chunks,
            commit: &commit,
            header_done: AtomicBool::new(false),
            stop: AtomicBool::new(false),
            events: Mutex::new(EventPool::default()),
            written: Condvar::new(),
            window_waiting: AtomicBool::new(false),
            state: std::marker::PhantomData,
        };
        let mut last_run: Option<Arc<RunInfo>> = None;
        std::thread::scope(|scope| -> Result<()> {
            let mut workers = Vec::new();
            for id in 1..threads {
                let (shared, queue, make_state) = (&shared, &queue, &make_state);
                workers.push(scope.spawn(move || {
                    match make_state().and_then(|st| Local::new(id, st, chunks.local(), spec)) {
                        Ok(mut local) => {
                            // a panic must stop the run, not leave the others waiting
                            // for its batch (the reading thread may be at a barrier)
                            let run =
                                std::panic::AssertUnwindSafe(|| shared.work(queue, &mut local));
                            if std::panic::catch_unwind(run).is_err() {
                                shared.fail(Error::Usage(
                                    "internal: a worker thread panicked".into(),
                                ));
                            }
                        }
                        Err(e) => shared.fail(e),
                    }
                }));
            }
            let mut local = Local::new(0, make_state()?, chunks.local(), spec)?;
            let batch_events = batch_events(threads);
            let read_result = (|| -> Result<u64> {
                let mut seq = 0u64;
                let mut items = Vec::with_capacity(BATCH);
                let mut particles = 0usize;
                let hand_out = |items: Vec<Item>,
                                chunk: Option<(C::Chunk, C::Ctx)>,
                                seq: u64,
                                local: &mut Local<S, C::Local>| {
                    let batch = Batch { seq, items, chunk };
                    if threads == 1 {
                        // no worker: a queued batch would wait for the end, and every
                        // batch after it with it
                        return shared.run_batch(local, batch);
                    }
                    shared.wait_window(batch.seq, &queue, local);
                    match work_tx.try_send(batch) {
                        Ok(()) => {}
                        // queue full (or no worker left): this thread's turn
                        Err(TrySendError::Full(b) | TrySendError::Disconnected(b)) => {
                            shared.run_batch(local, b)
                        }
                    }
                };
                while !shared.stopped() {
                    let recycled = shared
                        .events
                        .lock()
                        .ok()
                        .and_then(|mut pool| {
                            let ev = pool.events.pop()?;
                            pool.particles -= ev.particles.capacity();
                            Some(ev)
                        })
                        .unwrap_or_default();
                    let next = match source(recycled) {
                        Ok(next) => next,
                        Err(e) => {
                            // what was read before the error is processed first, as one
                            // thread processes it: an error of an earlier event (a merge
                            // that fails, a line too long) is the one reported, not this
                            if !items.is_empty() && !shared.stopped() {
                                hand_out(std::mem::take(&mut items), None, seq, &mut local);
                            }
                            return Err(e);
                        }
                    };
                    let item = match next {
                        None => break,
                        Some(Source::Item(item)) => item,
                        Some(other) => {
                            // what was read before goes first, in a batch of its own
                            if !items.is_empty() {
                                particles = 0;
                                let full = std::mem::replace(&mut items, Vec::with_capacity(BATCH));
                                hand_out(full, None, seq, &mut local);
                                seq += 1;
                            }
                            match other {
                                Source::Chunk(c, ctx) => {
                                    // the run written at the end is the commits' again
                                    // (`end_run`), not that of the items before it
                                    last_run = None;
                                    hand_out(Vec::new(), Some((c, ctx)), seq, &mut local);
                                    seq += 1;
                                }
                                Source::Barrier => shared.wait_written(seq),
                                Source::Item(_) => unreachable!("handled above"),
                            }
                            continue;
                        }
                    };
                    last_run = Some(Arc::clone(&item.run));
                    particles += item.event.particles.len();
                    items.push(item);
                    let full = if spec.batch_particles == 0 {
                        items.len() == batch_events
                    } else {
                        particles >= spec.batch_particles || items.len() == BATCH_MAX
                    };
                    if full {
                        particles = 0;
                        let full = std::mem::replace(&mut items, Vec::with_capacity(BATCH));
                        hand_out(full, None, seq, &mut local);
                        seq += 1;
                    }
                }
                if !items.is_empty() && !shared.stopped() {
                    hand_out(items, None, seq, &mut local);
                    seq += 1;
                }
                Ok(seq)
            })();
            // What is still queued: this thread helps until the queue is empty. Also after a
            // read error: the batches before it may hold an earlier error, which wins (below).
            drop(work_tx);
            shared.work(&queue, &mut local);
            for w in workers {
                if w.join().is_err() {
                    shared.fail(Error::Usage("internal: a worker thread panicked".into()));
                }
            }
            // The output is committed only here, when reading also went to the
            // end: after an error the writer is dropped with its temporary file.
            let mut c = commit
                .lock()
                .map_err(|_| Error::Usage("internal: the writer panicked".into()))?;
            // the first error in input order: an event's, committed in order, comes before
            // a read error, which is met only after every event handed out
            if let Some(e) = c.error.take() {
                return Err(e);
            }
            let batches = read_result?;
            if c.next != batches {
                return Err(Error::Usage(format!(
                    "internal: {} of {batches} batches written",
                    c.next
                )));
            }
            // the run of the last item written when items came last, else what the
            // chunks and the input's end left; the LHE epilogue is what the input's end left
            // (it is read after the last event)
            let end = end_run.lock().ok().and_then(|g| g.clone());
            let mut run = last_run.or_else(|| end.clone()).unwrap_or_default();
            if let Some(end) = end.filter(|e| !Arc::ptr_eq(e, &run)) {
                Arc::make_mut(&mut run).take_epilogue_of(Some(&end));
            }
            let w = match c.writer.take() {
                Some(w) => w,
                None => AnyWriter::new(
                    Output::create_with_threads(spec.path, spec.gzip, spec.threads)?,
                    spec.format,
                    spec.write,
                )?,
            };
            w.finish(&run)
        })
    }

    #[cfg(test)]
    mod tests {
        use super::*;
        use std::sync::atomic::AtomicU64;

        /// Batches of merged events are `BATCH` events up to 6 threads, then
        /// smaller, so that the window holds about as many events.
        #[test]
        fn batches_shrink_with_many_threads_to_bound_what_is_held() {
            for threads in 1..=6 {
                assert_eq!(batch_events(threads), BATCH, "{threads} threads");
            }
            for threads in 7..=64 {
                let b = batch_events(threads);
                let held = b as u64 * window(threads);
                assert!((1..BATCH).contains(&b), "{threads} threads: {b}");
                assert!(
                    held <= 16 * BATCH as u64 || b == 1,
                    "{threads} threads: {held} events held"
                );
            }
        }

        /// One slow batch (the first: a huge event, say) must not let the
        /// reading thread run ahead without bound while the batches it
        /// finishes wait in memory: every item is processed at most
        /// `window` batches ahead of the output.
        #[test]
        fn a_slow_batch_does_not_let_the_reading_thread_run_ahead() {
            const ITEMS: u64 = 400;
            let dir = std::env::temp_dir().join(format!("quirk-window-{}", std::process::id()));
            std::fs::create_dir_all(&dir).unwrap();
            let path = dir.join("out.hepmc3");
            let path_s = path.to_str().unwrap().to_string();
            for threads in [2usize, 3, 8] {
                let spec = OutputSpec {
                    path: &path_s,
                    format: Format::HepMC3,
                    write: WriteOptions::default(),
                    threads,
                    gzip: false,
                    batch_particles: 0,
                };
                let run_info = Arc::new(RunInfo::default());
                let mut next = 0u64;
                let source = |mut ev: Event| -> Result<Option<Item>> {
                    if next == ITEMS {
                        return Ok(None);
                    }
                    ev.clear();
                    ev.number = next as i64 + 1;
                    next += 1;
                    Ok(Some(Item {
                        index: next - 1,
                        event: ev,
                        jets: None,
                        run: Arc::clone(&run_info),
                    }))
                };
                let written = AtomicU64::new(0);
                let ahead = AtomicU64::new(0);
                let process = |_: &mut (), item: &mut Item, out: &mut Event| -> Result<()> {
                    if item.index == 0 {
                        std::thread::sleep(std::time::Duration::from_millis(300));
                    }
                    let lead = item.index - written.load(Ordering::SeqCst).min(item.index);
                    ahead.fetch_max(lead, Ordering::SeqCst);
                    std::mem::swap(out, &mut item.event);
                    Ok(())
                };
                let account = |_: Outcome<()>| -> Result<()> {
                    written.fetch_add(1, Ordering::SeqCst);
                    Ok(())
                };
                run(
                    &spec,
                    source,
                    || Ok(()),
                    process,
                    |_| false,
                    account,
                    &Mutex::new(None),
                )
                .unwrap();
                assert_eq!(written.load(Ordering::SeqCst), ITEMS, "threads {threads}");
                let bound = (window(threads) + 1) * batch_events(threads) as u64;
                let lead = ahead.load(Ordering::SeqCst);
                assert!(
                    lead <= bound,
                    "threads {threads}: an item processed {lead} items ahead of the output (bound {bound})"
                );
                let text = std::fs::read_to_string(&path).unwrap();
                assert_eq!(
                    text.matches("\nE ").count() as u64,
                    ITEMS,
                    "threads {threads}"
                );
            }
            std::fs::remove_dir_all(&dir).unwrap();
        }
    }
}
