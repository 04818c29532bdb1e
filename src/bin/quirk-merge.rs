//! quirk-merge: quirk-pair production events in, the quirk signal (thermal
//! pions + annihilation jets following the diquirk momentum) out as HepMC.

// println!/eprintln! panic when the stream cannot be written (a closed pipe, 2>/dev/full):
// messages go through cli::stderr_line, outputs through io::Output.
#![deny(clippy::print_stdout, clippy::print_stderr)]

use clap::Parser;
use quirk_merge::cli;
use quirk_merge::io::{FloatStyle, Format, WriteOptions};
use quirk_merge::merge::MergeConfig;
use quirk_merge::pipeline::{self, MergeJob};
use quirk_merge::radiation::{Pi0Mode, RadiationConfig};

const EXAMPLES: &str = "\
Examples:
  quirk-merge signal.lhe --efrac 0.6 --jets scalar_gg.hepmc2.gz | DelphesHepMC2 card.tcl out.root
  quirk-merge signal.lhe --efrac 1 --jets scalar.hepmc.gz -o merged.hepmc3 --format hepmc3
  quirk-merge signal.lhe --efrac 0.2 --format lhe --pi0 stable -o for_pythia.lhe   (unshowered g g)
  quirk-merge pythia_pairs.hepmc --quirk-pid 8 --efrac 0.5 --jets jj.hepmc -n 1000 --seed 7 -o out.hepmc

Without --jets the scalar decays at parton level into two colour-connected gluons:
unshowered, meant for --format lhe and a shower program afterwards.
The invisible particle (id 4900021) carries the energy given to no pion.";

/// Merge quirk-pair production events with thermal pion radiation and annihilation jets; write HepMC for Delphes.
#[derive(Parser, Debug)]
#[command(name = "quirk-merge", version, after_help = EXAMPLES)]
struct Args {
    /// Quirk-pair production events (LHE, HepMC2 or HepMC3; gzip ok; `-` for standard input).
    production: String,
    /// Heavy-scalar-to-dijet events (HepMC or LHE) for the annihilation; the k-th production event takes the k-th.
    #[arg(long, value_name = "FILE")]
    jets: Option<String>,
    /// Start the jets file over when it runs out (each jets event is then reused with a new boost).
    #[arg(long)]
    recycle_jets: bool,
    /// Fraction of the pair's kinetic energy radiated as pions, in [0, 1].
    #[arg(long, value_name = "F", allow_negative_numbers = true)]
    efrac: f64,
    /// Temperature of the pion spectrum in GeV, in [0.001, 10].
    #[arg(
        long,
        value_name = "T",
        default_value_t = 0.150,
        allow_negative_numbers = true
    )]
    temperature: f64,
    /// Seed of the random streams (event i uses a stream derived from the seed and i).
    #[arg(long, value_name = "N", default_value_t = 1)]
    seed: u64,
    /// Output file (`-`: standard output); `.gz` compresses.
    #[arg(short = 'o', long = "output", value_name = "OUT", default_value = "-")]
    output: String,
    /// Output format: hepmc2, hepmc3, lhe or jsonl (default: from the output name; HepMC2 on standard output).
    #[arg(long, value_parser = parse_format)]
    format: Option<Format>,
    /// Quirk PDG id (default: detect the heavy non-Standard-Model +id/-id pair).
    #[arg(long, value_name = "ID", allow_negative_numbers = true)]
    quirk_pid: Option<i32>,
    /// Scalar PDG id in the jets file (default: detect the heaviest neutral decaying particle that is not a parton or hadron); id of the unshowered scalar (default 35).
    #[arg(long, value_name = "ID", allow_negative_numbers = true)]
    scalar_pid: Option<i32>,
    /// Neutral pions: decay (to two photons, or to gamma e+ e- in 1.18% of decays), or keep as stable (status 1).
    #[arg(long, value_enum, default_value_t = Pi0Arg::Decay)]
    pi0: Pi0Arg,
    /// Leave out the invisible particle (the annihilation vertex then does not conserve four-momentum).
    #[arg(long)]
    no_invisible: bool,
    /// Relative tolerance on the jets scalar mass against 2m before a warning.
    #[arg(
        long,
        value_name = "X",
        default_value_t = 0.05,
        allow_negative_numbers = true
    )]
    mass_tolerance: f64,
    /// Merge at most N events.
    #[arg(short = 'n', long = "events", value_name = "N")]
    events: Option<u64>,
    /// Skip the first N production events (and jets events).
    #[arg(long, value_name = "N", default_value_t = 0)]
    skip: u64,
    /// Process only chunk I of N of the selected events; event i keeps its random stream, so chunks join into the single run.
    #[arg(long, value_name = "I/N", value_parser = cli::parse_chunk)]
    chunk: Option<(u64, u64)>,
    /// Skip events that cannot be merged (no quirk pair, ...) and list them in the summary, instead of failing.
    #[arg(long)]
    skip_bad: bool,
    /// Fail on any event that is not merged, on scalar-mass warnings and on pion budgets reduced by a heavy jets scalar.
    #[arg(long, conflicts_with = "skip_bad")]
    strict: bool,
    /// Print floats with N digits after the point in scientific notation instead of the shortest exact form.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u8).range(1..=17))]
    precision: Option<u8>,
    /// Keep only the first K event weights.
    #[arg(long, value_name = "K")]
    max_weights: Option<usize>,
    /// Allow HepMC lines longer than Delphes' 16 KiB limit (a production event's many weights or long attributes).
    #[arg(long)]
    no_line_limit: bool,
    /// Worker threads for merging, formatting and compressing (the output bytes do not depend on it; 0: one per CPU this process may use, as nproc counts them).
    #[arg(long, value_name = "N", default_value_t = 1, value_parser = clap::value_parser!(u64).range(0..=quirk_merge::cli::MAX_THREADS as u64))]
    threads: u64,
    /// Print no summary.
    #[arg(short, long)]
    quiet: bool,
}

#[derive(clap::ValueEnum, Clone, Copy, Debug)]
enum Pi0Arg {
    Decay,
    Stable,
}

fn parse_format(s: &str) -> Result<Format, String> {
    match Format::from_name(s) {
        Some(f @ (Format::HepMC2 | Format::HepMC3 | Format::Lhe | Format::Jsonl)) => Ok(f),
        _ => Err(format!(
            "unknown output format '{s}': expected hepmc2, hepmc3, lhe or jsonl"
        )),
    }
}

fn main() -> std::process::ExitCode {
    cli::install_signal_cleanup();
    let args: Args = cli::parse_args();
    cli::run("quirk-merge", || run(args))
}

fn run(args: Args) -> anyhow::Result<()> {
    let inputs = || {
        [args.production.as_str()]
            .into_iter()
            .chain(args.jets.as_deref())
    };
    cli::stdin_at_most_once(inputs())?;
    cli::output_is_not_input(&args.output, inputs())?;
    let format = quirk_merge::convert::output_format(&args.output, args.format, "--format")?;
    let job = MergeJob {
        production: args.production,
        jets: args.jets,
        recycle_jets: args.recycle_jets,
        jets_cache_particles: pipeline::JETS_CACHE_PARTICLES,
        output: args.output,
        format,
        write: WriteOptions {
            float_style: args
                .precision
                .map_or(FloatStyle::Shortest, FloatStyle::Scientific),
            max_weights: args.max_weights,
            no_line_limit: args.no_line_limit,
        },
        config: MergeConfig {
            efrac: args.efrac,
            radiation: RadiationConfig {
                temperature: args.temperature,
                pi0: match args.pi0 {
                    Pi0Arg::Decay => Pi0Mode::Decay,
                    Pi0Arg::Stable => Pi0Mode::Stable,
                },
            },
            quirk_pid: args.quirk_pid,
            scalar_pid: args.scalar_pid,
            invisible: !args.no_invisible,
            seed: args.seed,
            mass_tolerance: args.mass_tolerance,
            // (set by the pipeline for LHE output)
            lhe_output: false,
        },
        skip: args.skip,
        max_events: args.events,
        chunk: args.chunk,
        skip_bad: args.skip_bad,
        strict: args.strict,
        progress: !args.quiet,
        verbose: !args.quiet,
        threads: quirk_merge::cli::threads(args.threads),
    };
    job.config.validate()?;
    let stats = pipeline::run_merge(&job)?;
    if !args.quiet {
        cli::stderr_line(format_args!("quirk-merge: {stats}"));
        if let Some(warning) = stats.skip_past_end(args.skip) {
            cli::stderr_line(format_args!("quirk-merge: {warning}"));
        }
        if let Some(warning) = &stats.xwgtup_warning {
            cli::stderr_line(format_args!("quirk-merge: {warning}"));
        }
    }
    Ok(())
}
