//! quirk-observe: the track observables, dijet selection, yields and plots of
//! the quirk search, from truth-level event files or Delphes-like text.

// println!/eprintln! panic when the stream cannot be written (a closed pipe, 2>/dev/full):
// messages go through cli::stderr_line, outputs through io::Output.
#![deny(clippy::print_stdout, clippy::print_stderr)]

use clap::parser::ValueSource;
use clap::{ArgMatches, Args, CommandFactory, FromArgMatches, Parser, Subcommand, ValueEnum};
use quirk_merge::cli::{self, check_number, check_numbers, Bounds};
use quirk_merge::io::float::{push_f64, push_int, FloatStyle};
use quirk_merge::io::Output;
use quirk_merge::observe::analysis::{
    self, PlotConfig, PlotCuts, SampleSpec, SelectConfig, SignalSpec,
};
use quirk_merge::observe::csv::{ObservablesReader, ObservablesWriter};
use quirk_merge::observe::model::{
    alpha_s, landau_pole, model_warnings, table_csv, table_text, ModelPoint,
};
use quirk_merge::observe::plot::{csv_rows, svg, CSV_HEADER};
use quirk_merge::observe::{
    source, AntiKt, EventInputs, EventSource, Observable, Observables, ObserveOptions, Observer,
    Preselection, Window,
};
use quirk_merge::{Error, Result};
use std::io::Write;

const EXAMPLES: &str = "\
Examples:
  # per-event observables of a truth-level sample (anti-kt R = 1.0 jets, tracks pT > 0.5 GeV, |eta| < 2.5)
  quirk-observe observe signal_m1500_efrac1.hepmc -o signal.csv

  # the yield table (paper's Table I) of two signals against a dijet background, 140 fb^-1,
  # both in one signal region: the 68% window of the E_frac = 1 signal (--efrac)
  quirk-observe select --signal sig_efrac1.csv --signal sig_efrac02.csv --mass 1500 --efrac 1,0.2 \\
      --background dijet.csv --background-xsec 1.2e6 --csv table.csv

  # the 68% signal region of one sample, then the same window for another
  W=$(quirk-observe window sig_efrac1.csv --mass 1500)
  quirk-observe select --signal sig_efrac02.csv --window $W --background dijet.csv

  # normalised histograms of every observable after the preselection
  quirk-observe plot --signal sig.csv --background dijet.csv --cuts preselection -o plots/

  # a big sample in 4 chunks (e.g. a Slurm array), joined, and its rows used as one sample
  quirk-observe observe dijet.hepmc --chunk 2/4 -o dijet_2.csv        # ... 1/4 .. 4/4
  quirk-observe join dijet_1.csv dijet_2.csv dijet_3.csv dijet_4.csv -o dijet.csv
  quirk-observe select --signal sig.csv --mass 1500 --background dijet_*.csv --background-xsec 1.2e6

  # branching ratio and pion multiplicity on a grid
  quirk-observe model --masses 750,1000,1500 --lambdas 10,50,200 --efrac 0.2,1

Inputs: LHE, HepMC2, HepMC3 (truth level, gzip allowed), a particle CSV
(event,px,py,pz,e[,pdg_id,status,charge,weight]), Delphes-like text (LHCO, object
tables, TTree::Scan dumps), and for select/plot the CSV written by `observe`.
Exit codes: 0 success, 1 usage, 2 malformed input, 3 invalid event, 4 I/O error.";

#[derive(Parser)]
#[command(
    name = "quirk-observe",
    version,
    about = "Track observables, dijet selection, yields and plots of the quirk search",
    after_help = EXAMPLES
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Per-event observables as CSV, one row per event (m_jj, y*, jets, N_tracks, track shapes)
    Observe(ObserveCmd),
    /// Join observables CSVs (e.g. the chunks of `observe --chunk`) into one, in order; an
    /// input whose first event number is not above the last of the input before is refused
    Join(JoinCmd),
    /// Anti-kt jets and their constituents per event as JSON lines (for cross-checks)
    Jets(JetsCmd),
    /// Preselection, signal region, N_tracks cuts, expected S, B and S/sqrt(B) (Table I)
    Select(SelectCmd),
    /// The signal-region window of a signal sample by the 68% rule, printed as LO:HI (GeV)
    Window(WindowCmd),
    /// Normalised histograms of every observable, signal against background (SVG and CSV)
    Plot(PlotCmd),
    /// Br(q'q'bar -> jj) and the expected pion multiplicity on a grid of (m, Lambda')
    Model(ModelCmd),
}

/// How events become jets and tracks.
#[derive(Args, Clone)]
struct ObserveArgs {
    /// Anti-kt radius
    #[arg(long, default_value_t = 1.0, help_heading = "Jets and tracks")]
    jet_r: f64,
    /// Jet acceptance: |eta| below this
    #[arg(long, default_value_t = 2.5, help_heading = "Jets and tracks")]
    jet_eta_max: f64,
    /// Jets below this pT (GeV) are not counted and cannot be leading jets
    #[arg(long, default_value_t = 20.0, help_heading = "Jets and tracks")]
    jet_pt_min: f64,
    /// Tracks: charged final-state particles above this pT (GeV)
    #[arg(long, default_value_t = 0.5, help_heading = "Jets and tracks")]
    track_pt_min: f64,
    /// Tracks: |eta| below this
    #[arg(long, default_value_t = 2.5, help_heading = "Jets and tracks")]
    track_eta_max: f64,
}

impl ObserveArgs {
    /// The ids and flags of the options above.
    const FLAGS: [(&'static str, &'static str); 5] = [
        ("jet_r", "--jet-r"),
        ("jet_eta_max", "--jet-eta-max"),
        ("jet_pt_min", "--jet-pt-min"),
        ("track_pt_min", "--track-pt-min"),
        ("track_eta_max", "--track-eta-max"),
    ];

    /// The flags of the options given on the command line of subcommand `m` (not their
    /// defaults): an observables CSV refuses them (see `analysis::SelectConfig::observe_given`).
    fn given(m: Option<&ArgMatches>) -> Vec<String> {
        let Some(m) = m else { return Vec::new() };
        Self::FLAGS
            .iter()
            .filter(|(id, _)| m.value_source(id) == Some(ValueSource::CommandLine))
            .map(|(_, flag)| flag.to_string())
            .collect()
    }

    fn options(&self) -> Result<ObserveOptions> {
        let o = ObserveOptions {
            jet_r: self.jet_r,
            jet_eta_max: self.jet_eta_max,
            jet_pt_min: self.jet_pt_min,
            track_pt_min: self.track_pt_min,
            track_eta_max: self.track_eta_max,
        };
        o.validate()?;
        Ok(o)
    }
}

/// The preselection cuts.
#[derive(Args, Clone)]
struct PreselArgs {
    /// Preselection: both leading jets above this pT (GeV)
    #[arg(long, default_value_t = 150.0, help_heading = "Preselection")]
    presel_jet_pt: f64,
    /// Preselection: |y*| = |y1 - y2|/2 below this
    #[arg(long, default_value_t = 0.6, help_heading = "Preselection")]
    ystar_max: f64,
    /// Preselection: m_jj above this (GeV)
    #[arg(long, default_value_t = 1300.0, help_heading = "Preselection")]
    mjj_min: f64,
}

impl PreselArgs {
    fn preselection(&self) -> Result<Preselection> {
        let p = Preselection {
            jet_pt_min: self.presel_jet_pt,
            ystar_max: self.ystar_max,
            mjj_min: self.mjj_min,
        };
        p.validate()?;
        Ok(p)
    }
}

#[derive(Args)]
struct ObserveCmd {
    /// Input event files (`-`: standard input); several are read one after the other as one sample
    #[arg(required = true)]
    inputs: Vec<String>,
    /// Output CSV (`-`: standard output; `.gz`: compressed)
    #[arg(short, long, default_value = "-")]
    output: String,
    /// Cross section of the sample in pb, written in every row (overrides the files')
    #[arg(long)]
    xsec: Option<f64>,
    /// Stop after this many events
    #[arg(long)]
    max_events: Option<u64>,
    /// Process only chunk I of N of the events (contiguous shares of all inputs together, after
    /// --max-events: events floor((I-1)T/N) .. floor(IT/N) of T; see README "Chunks")
    #[arg(long, value_name = "I/N", value_parser = cli::parse_chunk)]
    chunk: Option<(u64, u64)>,
    #[command(flatten)]
    observe: ObserveArgs,
}

#[derive(Args)]
struct JoinCmd {
    /// Observables CSVs written by `observe`, in order
    #[arg(required = true)]
    inputs: Vec<String>,
    /// Output CSV (`-`: standard output; `.gz`: compressed)
    #[arg(short, long, default_value = "-")]
    output: String,
    /// Accept an input whose first event number is not above the last one of the input
    /// before (a run whose event files number their events independently)
    #[arg(long)]
    any_order: bool,
}

#[derive(Args)]
struct JetsCmd {
    /// Input event file (`-`: standard input)
    input: String,
    /// Output JSON lines (`-`: standard output)
    #[arg(short, long, default_value = "-")]
    output: String,
    /// Anti-kt radius
    #[arg(long, default_value_t = 1.0)]
    jet_r: f64,
    /// Only jets above this pT (GeV)
    #[arg(long, default_value_t = 0.0)]
    ptmin: f64,
    /// Also write the clustered particles (px, py, pz, E) of each event
    #[arg(long)]
    with_inputs: bool,
}

#[derive(Args)]
struct SelectCmd {
    /// Signal sample: one or several files read as one sample (event files or observables CSVs,
    /// e.g. the chunks of one run); repeat --signal for several columns
    #[arg(long, required = true, num_args = 1.., value_name = "FILE", help_heading = "Samples")]
    signal: Vec<String>,
    /// Labels of the signals, in the order of --signal (default: file names)
    #[arg(long, help_heading = "Samples")]
    label: Vec<String>,
    /// Quirk mass m in GeV for the 68% rule: one for all signals or one per signal. The signals
    /// of one mass share one region: the 68% window of the one with E_frac = 1 (--efrac), or
    /// without --efrac of the first --signal of that mass
    #[arg(long, value_delimiter = ',', help_heading = "Samples")]
    mass: Vec<f64>,
    /// E_frac of the signals, in the order of --signal (one for all or one per signal): picks
    /// the E_frac = 1 signal whose 68% window is the region of its mass
    #[arg(long, value_delimiter = ',', help_heading = "Samples")]
    efrac: Vec<f64>,
    /// Signal region LO:HI in GeV instead of the 68% rule: one for all or one per signal
    #[arg(long, value_parser = parse_window, help_heading = "Samples")]
    window: Vec<Window>,
    /// Signal cross sections in pb, in the order of --signal (default: from the files)
    #[arg(long, value_delimiter = ',', help_heading = "Samples")]
    signal_xsec: Vec<f64>,
    /// Background sample: one or several files read as one sample; repeat --background for
    /// several samples, added with their cross sections
    #[arg(long, required = true, num_args = 1.., value_name = "FILE", help_heading = "Samples")]
    background: Vec<String>,
    /// Labels of the backgrounds
    #[arg(long, help_heading = "Samples")]
    background_label: Vec<String>,
    /// Background cross sections in pb, in the order of --background (default: from the files)
    #[arg(long, value_delimiter = ',', help_heading = "Samples")]
    background_xsec: Vec<f64>,
    /// Integrated luminosity in fb^-1
    #[arg(long, default_value_t = 140.0)]
    lumi: f64,
    /// Background efficiencies of the N_tracks cuts, each in (0, 1]
    #[arg(long, value_delimiter = ',', default_values_t = [0.02, 0.0005])]
    eff_b: Vec<f64>,
    /// Fraction of the signal below the upper edge of the window, in (0, 1]
    #[arg(long, default_value_t = 0.68)]
    fraction: f64,
    /// Also write the table as CSV here (`-`: standard output, instead of the text table)
    #[arg(long)]
    csv: Option<String>,
    #[command(flatten)]
    presel: PreselArgs,
    #[command(flatten)]
    observe: ObserveArgs,
}

#[derive(Args)]
struct WindowCmd {
    /// Signal sample (event files or observables CSVs, read one after the other as one sample)
    #[arg(required = true)]
    signal: Vec<String>,
    /// Quirk mass m in GeV
    #[arg(long)]
    mass: f64,
    /// Fraction of the signal below the upper edge, in (0, 1]
    #[arg(long, default_value_t = 0.68)]
    fraction: f64,
    #[command(flatten)]
    presel: PreselArgs,
    #[command(flatten)]
    observe: ObserveArgs,
}

#[derive(Clone, Copy, ValueEnum)]
enum CutsArg {
    /// Every event
    None,
    /// Events passing the preselection
    Preselection,
    /// Preselected events inside --window
    Window,
}

/// The most bins `plot --bins` takes: 0 was silently taken as 1, and a huge count allocated its
/// histograms (11 observables, two sums per bin and sample) until memory ran out.
const MAX_BINS: u64 = 10_000;

#[derive(Args)]
struct PlotCmd {
    /// Signal sample: one or several files read as one sample; repeat for several (each its own
    /// histogram)
    #[arg(long, num_args = 1.., value_name = "FILE", help_heading = "Samples")]
    signal: Vec<String>,
    /// Labels of the signals
    #[arg(long, help_heading = "Samples")]
    label: Vec<String>,
    /// Background sample: one or several files read as one sample; repeat for several (summed
    /// into one histogram with their cross sections)
    #[arg(long, num_args = 1.., value_name = "FILE", help_heading = "Samples")]
    background: Vec<String>,
    /// Labels of the backgrounds
    #[arg(long, help_heading = "Samples")]
    background_label: Vec<String>,
    /// Background cross sections in pb (needed to add several backgrounds)
    #[arg(long, value_delimiter = ',', help_heading = "Samples")]
    background_xsec: Vec<f64>,
    /// Output directory: one SVG per observable and histograms.csv
    #[arg(short, long, default_value = "plots")]
    output: String,
    /// Bins per histogram, 1 to 10000 (more would only fill memory and the SVGs)
    #[arg(long, default_value_t = 40, value_parser = clap::value_parser!(u64).range(1..=MAX_BINS))]
    bins: u64,
    /// Which events to histogram
    #[arg(long, value_enum, default_value_t = CutsArg::None)]
    cuts: CutsArg,
    /// Signal region LO:HI (GeV) for --cuts window
    #[arg(long, value_parser = parse_window)]
    window: Option<Window>,
    #[command(flatten)]
    presel: PreselArgs,
    #[command(flatten)]
    observe: ObserveArgs,
}

#[derive(Args)]
struct ModelCmd {
    /// Quirk masses m in GeV
    #[arg(long, value_delimiter = ',', required = true)]
    masses: Vec<f64>,
    /// Dark confinement scales Lambda' in GeV
    #[arg(long, value_delimiter = ',', required = true)]
    lambdas: Vec<f64>,
    /// Shares E_frac of the kinetic energy given to pions
    #[arg(long, value_delimiter = ',', default_values_t = [0.2, 1.0])]
    efrac: Vec<f64>,
    /// Kinetic energy E_kin = M - 2m of the pair in GeV (default: --ekin-over-m times m)
    #[arg(long)]
    ekin: Option<f64>,
    /// E_kin as a fraction of m when --ekin is not given (0.3: typical of pair production near threshold)
    #[arg(long, default_value_t = 0.3)]
    ekin_over_m: f64,
    /// Write CSV here instead of the text table (`-`: standard output)
    #[arg(long)]
    csv: Option<String>,
}

fn parse_window(s: &str) -> std::result::Result<Window, String> {
    Window::parse(s).ok_or_else(|| format!("expected LO:HI in GeV with LO < HI, got '{s}'"))
}

fn main() {
    cli::install_signal_cleanup();
    let parsed = Cli::command()
        .try_get_matches()
        .and_then(|m| Cli::from_arg_matches(&m).map(|cli| (cli, m)));
    let (cli, matches) = match parsed {
        Ok(c) => c,
        Err(e) => {
            if let Some(code) = cli::write_help_or_version(&e, "quirk-observe") {
                std::process::exit(code);
            }
            let code = if e.use_stderr() { 1 } else { 0 };
            let _ = e.print();
            std::process::exit(code);
        }
    };
    let code = match run(cli, &matches) {
        Ok(()) => 0,
        Err(e) if e.is_broken_pipe() => 0,
        Err(e) => {
            cli::stderr_line(format_args!("quirk-observe: {e}"));
            e.exit_code()
        }
    };
    std::process::exit(code);
}

/// The files of each occurrence of a sample option (`--signal a b --signal c`:
/// `[[a, b], [c]]`): one sample per occurrence.
fn samples(m: Option<&ArgMatches>, id: &str) -> Vec<Vec<String>> {
    m.and_then(|m| m.get_occurrences::<String>(id))
        .map(|occ| occ.map(|files| files.cloned().collect()).collect())
        .unwrap_or_default()
}

/// Every file of the samples, for [`cli::stdin_at_most_once`].
fn all_files<'a>(samples: &'a [&'a [Vec<String>]]) -> impl Iterator<Item = &'a str> {
    samples
        .iter()
        .flat_map(|s| s.iter().flatten().map(String::as_str))
}

fn run(cli: Cli, matches: &ArgMatches) -> Result<()> {
    match cli.command {
        Command::Observe(c) => {
            cli::stdin_at_most_once(c.inputs.iter().map(String::as_str))?;
            cli::output_is_not_input(&c.output, c.inputs.iter().map(String::as_str))?;
            observe(c)
        }
        Command::Join(c) => {
            cli::stdin_at_most_once(c.inputs.iter().map(String::as_str))?;
            cli::output_is_not_input(&c.output, c.inputs.iter().map(String::as_str))?;
            join(c)
        }
        Command::Jets(c) => {
            cli::output_is_not_input(&c.output, [c.input.as_str()])?;
            jets(c)
        }
        Command::Select(c) => {
            let m = matches.subcommand_matches("select");
            let (signal, background) = (samples(m, "signal"), samples(m, "background"));
            cli::stdin_at_most_once(all_files(&[&signal, &background]))?;
            if let Some(csv) = &c.csv {
                cli::output_is_not_input(csv, all_files(&[&signal, &background]))?;
            }
            select(c, &signal, &background, ObserveArgs::given(m))
        }
        Command::Window(c) => {
            cli::stdin_at_most_once(c.signal.iter().map(String::as_str))?;
            window(c, ObserveArgs::given(matches.subcommand_matches("window")))
        }
        Command::Plot(c) => {
            let m = matches.subcommand_matches("plot");
            let (signal, background) = (samples(m, "signal"), samples(m, "background"));
            cli::stdin_at_most_once(all_files(&[&signal, &background]))?;
            for path in plot_files(&c.output) {
                cli::output_is_not_input(&path, all_files(&[&signal, &background]))?;
            }
            plot(c, &signal, &background, ObserveArgs::given(m))
        }
        Command::Model(c) => model(c),
    }
}

fn write_text(path: &str, text: &str) -> Result<()> {
    let mut out = Output::create(path, false)?;
    out.write_all(text.as_bytes())
        .map_err(|e| Error::io(path, e))?;
    out.commit()
}

fn observe(c: ObserveCmd) -> Result<()> {
    let options = c.observe.options()?;
    if let Some(x) = c.xsec {
        check_number("--xsec", x, Bounds::Positive, "pb")?;
    }
    // The events [first, end) of all inputs together that this run observes.
    let (first, count) = quirk_merge::convert::select_range_counted(
        &c.inputs,
        0,
        c.max_events,
        c.chunk,
        source::count_events,
    )?;
    let end = count.map_or(u64::MAX, |n| first + n);
    let mut observer = Observer::new(options);
    let mut inputs = EventInputs::new();
    let mut row = Observables::default();
    let mut writer = ObservablesWriter::new(Output::create(&c.output, false)?, &c.output);
    let mut position = 0u64;
    let mut n = 0u64;
    for path in &c.inputs {
        if position >= end {
            break;
        }
        let mut source = EventSource::open(path)?;
        while position < end {
            let Some(meta) = source.read(&mut inputs, &options)? else {
                break;
            };
            position += 1;
            if position <= first {
                continue;
            }
            observer.compute(&inputs, &mut row);
            row.event = meta.number;
            row.weight = meta.weight;
            row.cross_section_pb = c.xsec.unwrap_or(meta.cross_section_pb);
            writer.write(&row)?;
            n += 1;
        }
    }
    writer.finish()?.commit()?;
    if let Some((i, k)) = c.chunk {
        cli::stderr_line(format_args!(
            "quirk-observe: chunk {i}/{k}: events {}..{} of the inputs, {n} observed -> {}",
            first + 1,
            first + n,
            c.output
        ));
        if n != end - first {
            return Err(Error::Usage(format!(
                "chunk {i}/{k}: expected {} events, the inputs gave {n} (did a file change since it was counted?)",
                end - first
            )));
        }
    } else if c.output != "-" {
        cli::stderr_line(format_args!("quirk-observe: {n} events -> {}", c.output));
    }
    Ok(())
}

/// Concatenate observables CSVs: one header, the rows of every input in order,
/// each row checked and written back in the canonical form (for files written
/// by `observe` the bytes are unchanged, so joining chunks gives the single run).
///
/// Chunks given out of order or twice (`join p2.csv p1.csv`, `join p1.csv p1.csv`, a shell
/// glob that sorts part_10 before part_2) were joined silently. The event numbers are those
/// of the event files, so inside one file they may go down (several inputs, each numbered
/// from 0) and are taken as they are; but where one input ends and the next begins, a first
/// event number not above the last one is refused unless `any_order` says the run's own
/// numbering restarts there.
fn join(c: JoinCmd) -> Result<()> {
    let mut writer = ObservablesWriter::new(Output::create(&c.output, false)?, &c.output);
    let mut row = Observables::default();
    let mut total = 0u64;
    let mut per_file = Vec::with_capacity(c.inputs.len());
    // (event number, file) of the last row of the inputs so far that have an event column
    let mut last: Option<(i64, &str)> = None;
    for path in &c.inputs {
        let input = quirk_merge::io::input::open(path)?;
        let mut reader = ObservablesReader::new(input.reader, path)?;
        let numbered = reader.has_event_column();
        if !numbered {
            last = None;
        }
        let mut rows = 0u64;
        while reader.read(&mut row)? {
            if let (0, Some((previous, file)), false) = (rows, last, c.any_order) {
                if row.event <= previous {
                    return Err(reader.error(format!(
                        "event number {} after event {previous}, the last of {file}: join takes the chunks of one run in order (1/N .. N/N), each once; if the run's own event numbers restart here, give --any-order",
                        row.event
                    )));
                }
            }
            writer.write(&row)?;
            rows += 1;
            if numbered {
                last = Some((row.event, path.as_str()));
            }
        }
        per_file.push(rows);
        total += rows;
    }
    writer.finish()?.commit()?;
    let parts: Vec<String> = per_file.iter().map(|r| r.to_string()).collect();
    cli::stderr_line(format_args!(
        "quirk-observe: joined {} files ({} rows) -> {total} rows in {}",
        c.inputs.len(),
        parts.join(" + "),
        c.output
    ));
    Ok(())
}

fn push_vector(buf: &mut Vec<u8>, v: [f64; 4]) {
    buf.push(b'[');
    for (k, x) in v.iter().enumerate() {
        if k > 0 {
            buf.push(b',');
        }
        push_json_f64(buf, *x);
    }
    buf.push(b']');
}

fn push_json_f64(buf: &mut Vec<u8>, x: f64) {
    if x.is_finite() {
        push_f64(buf, x, FloatStyle::Shortest);
    } else {
        buf.extend_from_slice(b"null");
    }
}

fn jets(c: JetsCmd) -> Result<()> {
    let options = ObserveOptions {
        jet_r: c.jet_r,
        ..ObserveOptions::default()
    };
    options.validate()?;
    check_number("--ptmin", c.ptmin, Bounds::NonNegative, "GeV")?;
    let mut source = EventSource::open(&c.input)?;
    let mut out = Output::create(&c.output, false)?;
    let mut inputs = EventInputs::new();
    let mut antikt = AntiKt::new(c.jet_r);
    let mut buf = Vec::with_capacity(1 << 16);
    while let Some(meta) = source.read(&mut inputs, &options)? {
        if inputs.jets_given {
            return Err(Error::Usage(format!(
                "{}: reconstructed input holds jets already; `jets` clusters particles",
                c.input
            )));
        }
        antikt.cluster(&inputs.particles);
        buf.clear();
        buf.extend_from_slice(b"{\"event\":");
        push_int(&mut buf, meta.number);
        buf.extend_from_slice(b",\"weight\":");
        push_json_f64(&mut buf, meta.weight);
        if c.with_inputs {
            buf.extend_from_slice(b",\"inputs\":[");
            for (k, p) in inputs.particles.iter().enumerate() {
                if k > 0 {
                    buf.push(b',');
                }
                push_vector(&mut buf, [p.px, p.py, p.pz, p.e]);
            }
            buf.push(b']');
        }
        buf.extend_from_slice(b",\"jets\":[");
        let mut first = true;
        for jet in antikt.jets().iter().filter(|j| j.momentum.pt() >= c.ptmin) {
            if !first {
                buf.push(b',');
            }
            first = false;
            let p = jet.momentum;
            buf.extend_from_slice(b"{\"p\":");
            push_vector(&mut buf, [p.px, p.py, p.pz, p.e]);
            buf.extend_from_slice(b",\"constituents\":[");
            for (k, i) in antikt.constituents_of(jet).iter().enumerate() {
                if k > 0 {
                    buf.push(b',');
                }
                push_int(&mut buf, *i);
            }
            buf.extend_from_slice(b"]}");
        }
        buf.extend_from_slice(b"]}\n");
        out.write_all(&buf).map_err(|e| Error::io(&c.output, e))?;
    }
    out.commit()
}

/// Pick the k-th of values given once for all or once per sample.
fn aligned<T: Clone>(values: &[T], k: usize, n: usize, what: &str) -> Result<Option<T>> {
    match values.len() {
        0 => Ok(None),
        1 => Ok(values.first().cloned()),
        m if m == n => Ok(values.get(k).cloned()),
        m => Err(Error::Usage(format!(
            "{m} values of {what} for {n} samples: give one, or one per sample"
        ))),
    }
}

fn specs(
    samples: &[Vec<String>],
    labels: &[String],
    xsecs: &[f64],
    what: &str,
) -> Result<Vec<SampleSpec>> {
    if labels.len() > samples.len() {
        return Err(Error::Usage(format!("more labels than {what} samples")));
    }
    if !xsecs.is_empty() && xsecs.len() != samples.len() {
        return Err(Error::Usage(format!(
            "{} cross sections for {} {what} samples: give one per sample, in order",
            xsecs.len(),
            samples.len()
        )));
    }
    Ok(samples
        .iter()
        .enumerate()
        .map(|(k, files)| {
            let mut s = SampleSpec::of_files(files);
            if let Some(l) = labels.get(k) {
                s.label = l.clone();
            }
            s.cross_section_pb = xsecs.get(k).copied();
            s
        })
        .collect())
}

fn select(
    c: SelectCmd,
    signal: &[Vec<String>],
    background: &[Vec<String>],
    observe_given: Vec<String>,
) -> Result<()> {
    check_numbers("--mass", &c.mass, Bounds::Positive, "GeV")?;
    check_numbers("--efrac", &c.efrac, Bounds::Closed(0.0, 1.0), "")?;
    check_numbers("--signal-xsec", &c.signal_xsec, Bounds::Positive, "pb")?;
    check_numbers(
        "--background-xsec",
        &c.background_xsec,
        Bounds::Positive,
        "pb",
    )?;
    check_number("--lumi", c.lumi, Bounds::Positive, "fb^-1")?;
    check_numbers("--eff-b", &c.eff_b, Bounds::LeftOpen(0.0, 1.0), "")?;
    check_number("--fraction", c.fraction, Bounds::LeftOpen(0.0, 1.0), "")?;
    let config = SelectConfig {
        observe: c.observe.options()?,
        preselection: c.presel.preselection()?,
        lumi_fb: c.lumi,
        efficiencies: c.eff_b.clone(),
        window_fraction: c.fraction,
        observe_given,
    };
    let n = signal.len();
    let mut signals = Vec::new();
    for (k, sample) in specs(signal, &c.label, &c.signal_xsec, "signal")?
        .into_iter()
        .enumerate()
    {
        signals.push(SignalSpec {
            sample,
            mass: aligned(&c.mass, k, n, "--mass")?,
            window: aligned(&c.window, k, n, "--window")?,
            efrac: aligned(&c.efrac, k, n, "--efrac")?,
        });
    }
    let backgrounds = specs(
        background,
        &c.background_label,
        &c.background_xsec,
        "background",
    )?;
    let table = analysis::yield_table(&config, &signals, &backgrounds)?;
    // The window in full, reusable as --window (the table rounds it to GeV).
    for col in &table.columns {
        cli::stderr_line(format_args!(
            "quirk-observe: {}: signal region {}:{} GeV ({})",
            col.label, col.window.lo, col.window.hi, col.window_rule
        ));
    }
    match c.csv.as_deref() {
        Some("-") => write_text("-", &table.to_csv()),
        Some(path) => {
            write_text(path, &table.to_csv())?;
            write_text("-", &table.to_text())
        }
        None => write_text("-", &table.to_text()),
    }
}

fn window(c: WindowCmd, observe_given: Vec<String>) -> Result<()> {
    check_number("--mass", c.mass, Bounds::Positive, "GeV")?;
    check_number("--fraction", c.fraction, Bounds::LeftOpen(0.0, 1.0), "")?;
    let config = SelectConfig {
        observe: c.observe.options()?,
        preselection: c.presel.preselection()?,
        window_fraction: c.fraction,
        observe_given,
        ..SelectConfig::default()
    };
    let sample = analysis::read_signal(&SampleSpec::of_files(&c.signal), &config, false)?;
    let w = analysis::signal_window(&sample, c.mass, c.fraction)?;
    cli::stderr_line(format_args!(
        "quirk-observe: {} preselected of {} events; {}% below {} GeV",
        sample.selected.len(),
        sample.totals.events,
        c.fraction * 100.0,
        w.hi
    ));
    write_text("-", &format!("{}:{}\n", w.lo, w.hi))
}

/// The file `name` in plot's output directory `dir`.
fn plot_file(dir: &str, name: &str) -> String {
    format!("{}/{name}", dir.trim_end_matches('/'))
}

/// Every file `plot` writes into `dir`: one SVG per observable and histograms.csv.
fn plot_files(dir: &str) -> impl Iterator<Item = String> + '_ {
    Observable::ALL
        .iter()
        .map(move |obs| plot_file(dir, &format!("{}.svg", obs.name())))
        .chain(std::iter::once(plot_file(dir, "histograms.csv")))
}

fn plot(
    c: PlotCmd,
    signal: &[Vec<String>],
    background: &[Vec<String>],
    observe_given: Vec<String>,
) -> Result<()> {
    check_numbers(
        "--background-xsec",
        &c.background_xsec,
        Bounds::Positive,
        "pb",
    )?;
    let cuts = match (c.cuts, c.window) {
        (CutsArg::None, _) => PlotCuts::None,
        (CutsArg::Preselection, _) => PlotCuts::Preselection,
        (CutsArg::Window, Some(w)) => PlotCuts::SignalRegion(w),
        (CutsArg::Window, None) => {
            return Err(Error::Usage("--cuts window needs --window LO:HI".into()))
        }
    };
    let config = PlotConfig {
        observe: c.observe.options()?,
        preselection: c.presel.preselection()?,
        cuts,
        bins: c.bins as usize,
        observe_given,
    };
    let signals = specs(signal, &c.label, &[], "signal")?;
    let backgrounds = specs(
        background,
        &c.background_label,
        &c.background_xsec,
        "background",
    )?;
    let plots = analysis::histograms(&config, &signals, &backgrounds)?;
    make_plot_dir(&c.output)?;
    let title = match cuts {
        PlotCuts::None => "all events".to_string(),
        PlotCuts::Preselection => "after preselection".to_string(),
        PlotCuts::SignalRegion(w) => format!("after preselection, {} < m_jj < {} GeV", w.lo, w.hi),
    };
    let mut table = String::from(CSV_HEADER);
    for (obs, series) in &plots {
        let path = plot_file(&c.output, &format!("{}.svg", obs.name()));
        write_text(&path, &svg(*obs, series, &title))?;
        csv_rows(*obs, series, &mut table);
    }
    write_text(&plot_file(&c.output, "histograms.csv"), &table)?;
    cli::stderr_line(format_args!(
        "quirk-observe: {} plots and histograms.csv in {}",
        plots.len(),
        c.output
    ));
    Ok(())
}

fn model(c: ModelCmd) -> Result<()> {
    check_numbers("--masses", &c.masses, Bounds::Positive, "GeV")?;
    check_numbers("--lambdas", &c.lambdas, Bounds::Positive, "GeV")?;
    check_numbers("--efrac", &c.efrac, Bounds::Closed(0.0, 1.0), "")?;
    if let Some(e) = c.ekin {
        check_number("--ekin", e, Bounds::NonNegative, "GeV")?;
    }
    check_number("--ekin-over-m", c.ekin_over_m, Bounds::NonNegative, "")?;
    // alpha_s has no value at and below its one-loop Landau pole: the model (Br(jj)) is
    // undefined there, and a row of nan would read as numbers
    let pole = landau_pole();
    if let Some(&m) = c
        .masses
        .iter()
        .find(|&&m| m <= pole || !alpha_s(m).is_finite())
    {
        return Err(Error::Usage(format!(
            "--masses must be above the Landau pole of the one-loop alpha_s, {pole:.4} GeV (alpha_s has no value below it), found {m}"
        )));
    }
    let mut points = Vec::new();
    for &m in &c.masses {
        for &l in &c.lambdas {
            for &f in &c.efrac {
                let e_kin = c.ekin.unwrap_or(c.ekin_over_m * m);
                points.push(ModelPoint::new(m, l, e_kin, f));
            }
        }
    }
    for warning in model_warnings(&points) {
        cli::stderr_line(format_args!("quirk-observe: warning: {warning}"));
    }
    match c.csv.as_deref() {
        Some(path) => write_text(path, &table_csv(&points)),
        None => {
            let mut text = table_text(&points);
            text.push_str(
                "\nalpha_s: one loop from alpha_s(m_Z) = 0.118, n_f = 5 up to m_t = 172.69 GeV, 6 above; \
                 alpha_D: 1/alpha_D(mu) = (11/(2 pi)) ln(mu/Lambda'), both at mu = m.\n\
                 glueballs closed (6 Lambda' > m): Br(jj) = 1. N_pions = 2.00673 E_pi/GeV + 0.62578, E_pi = E_frac E_kin (0 below two pion masses).\n",
            );
            write_text("-", &text)
        }
    }
}

/// Create the plot directory `dir` itself (an existing one is reused), but not its
/// parents: a missing parent is refused as for every other output, since it is
/// more likely a typo than a wish for new directories.
fn make_plot_dir(dir: &str) -> Result<()> {
    let path = std::path::Path::new(dir);
    if path.is_dir() {
        return Ok(());
    }
    let parent = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(std::path::Path::new("."));
    if !parent.is_dir() {
        return Err(Error::io(
            dir,
            std::io::Error::new(
                std::io::ErrorKind::NotFound,
                format!(
                    "the plot directory's parent '{}' does not exist",
                    parent.display()
                ),
            ),
        ));
    }
    std::fs::create_dir(path).map_err(|e| Error::io(dir, e))
}
