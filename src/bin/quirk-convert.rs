//! quirk-convert: convert event files between LHE, HepMC2, HepMC3 and JSON Lines.

// println!/eprintln! panic when the stream cannot be written (a closed pipe, 2>/dev/full):
// messages go through cli::stderr_line, outputs through io::Output.
#![deny(clippy::print_stdout, clippy::print_stderr)]

use anyhow::Context;
use clap::Parser;
use quirk_merge::cli;
use quirk_merge::convert::{self, ConvertOptions};
use quirk_merge::io::{FloatStyle, Format, Output, WriteOptions};
use std::io::Write;

const EXAMPLES: &str = "\
Examples:
  quirk-convert events.lhe.gz events.hepmc2          LHE to HepMC2 (format from the name)
  quirk-convert events.hepmc - --to hepmc3 | less     HepMC2 to HepMC3 on standard output
  quirk-convert a.hepmc3 b.hepmc3 joined.hepmc3.gz    join files, gzip the output
  quirk-convert big.hepmc2 head.hepmc2 -n 100 --skip 10
  quirk-convert in.lhe dump.jsonl                     one JSON object per event
  quirk-convert --info events.lhe                     format, events, weights, cross sections

The input format is detected from the content; gzip from the magic bytes; '-' is standard input/output.";

/// Convert event files between LHE, HepMC2 (IO_GenEvent), HepMC3 (Asciiv3) and JSON Lines, without loss.
#[derive(Parser, Debug)]
#[command(name = "quirk-convert", version, after_help = EXAMPLES)]
struct Args {
    /// Input files, then the output file (`-` for standard input/output). With --info: files to describe.
    #[arg(required = true, value_name = "IN... OUT")]
    files: Vec<String>,
    /// Output format (default: from the output name; HepMC2 on standard output).
    #[arg(long, value_parser = parse_format)]
    to: Option<Format>,
    /// Write at most N events.
    #[arg(short = 'n', long = "events", value_name = "N")]
    events: Option<u64>,
    /// Skip the first N events.
    #[arg(long, value_name = "N", default_value_t = 0)]
    skip: u64,
    /// Describe the files instead of converting: format, events, weights, cross sections, mean particle count.
    #[arg(long)]
    info: bool,
    /// With --info: print JSON.
    #[arg(long, requires = "info")]
    json: bool,
    /// Print floats with N digits after the point in scientific notation instead of the shortest exact form.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u8).range(1..=17))]
    precision: Option<u8>,
    /// Keep only the first K event weights.
    #[arg(long, value_name = "K")]
    max_weights: Option<usize>,
    /// Allow HepMC lines longer than Delphes' 16 KiB limit.
    #[arg(long)]
    no_line_limit: bool,
    /// gzip the output even without a .gz name (e.g. on standard output).
    #[arg(long)]
    gzip: bool,
    /// Process only chunk I of N of the selected events (contiguous shares; see README "Chunks").
    #[arg(long, value_name = "I/N", value_parser = cli::parse_chunk)]
    chunk: Option<(u64, u64)>,
    /// Number the written events 1, 2, ... (joins of independent runs).
    #[arg(long)]
    renumber: bool,
    /// Join inputs whose first event number is not above the last of the input before
    /// (independent runs whose numbering restarts; the chunks of one run go in order, each once).
    #[arg(long)]
    any_order: bool,
    /// Threads in all: for parsing (HepMC2, HepMC3 and LHE files, without -n/--chunk), formatting and compression (the output bytes do not depend on it; 0: one per CPU this process may use, as nproc counts them).
    #[arg(long, value_name = "N", default_value_t = 1, value_parser = clap::value_parser!(u64).range(0..=quirk_merge::cli::MAX_THREADS as u64))]
    threads: u64,
    /// Fail unless every event read is written or skipped by --skip/--chunk (quirk-convert drops
    /// no event; the summary counts them all). For scripts that pass --strict to both tools.
    #[arg(long)]
    strict: bool,
    /// Print nothing on standard error but errors.
    #[arg(short, long)]
    quiet: bool,
}

fn parse_format(s: &str) -> Result<Format, String> {
    match Format::from_name(s) {
        Some(f) if f != Format::Lhco => Ok(f),
        _ => Err(format!(
            "unknown format '{s}': expected hepmc2, hepmc3, lhe or jsonl"
        )),
    }
}

fn main() -> std::process::ExitCode {
    cli::install_signal_cleanup();
    let args: Args = cli::parse_args();
    cli::run("quirk-convert", || run(args))
}

fn run(args: Args) -> anyhow::Result<()> {
    if args.info {
        cli::stdin_at_most_once(args.files.iter().map(String::as_str))?;
        // Through an Output as every other output: a closed pipe is an I/O error that ends the
        // run quietly (cli::run), a full disk one that exits 4; println! would panic on both.
        let mut out = Output::create("-", false)?;
        for path in &args.files {
            let fi = convert::info(path)?;
            let text = if args.json {
                format!("{}\n", serde_json::to_string(&fi)?)
            } else {
                format!("{fi}\n\n")
            };
            // each file's description as soon as it is known
            out.write_all(text.as_bytes())
                .and_then(|()| out.flush())
                .map_err(|e| quirk_merge::Error::io("-", e))?;
        }
        out.commit()?;
        return Ok(());
    }
    if args.files.len() < 2 {
        return Err(quirk_merge::Error::Usage(
            "give an input and an output file (or --info FILE); see --help".into(),
        )
        .into());
    }
    let (inputs, output) = args.files.split_at(args.files.len() - 1);
    let output = &output[0];
    cli::stdin_at_most_once(inputs.iter().map(String::as_str))?;
    cli::output_is_not_input(output, inputs.iter().map(String::as_str))?;
    let opts = ConvertOptions {
        to: args.to,
        skip: args.skip,
        max_events: args.events,
        write: WriteOptions {
            float_style: args
                .precision
                .map_or(FloatStyle::Shortest, FloatStyle::Scientific),
            max_weights: args.max_weights,
            no_line_limit: args.no_line_limit,
        },
        gzip: args.gzip,
        chunk: args.chunk,
        renumber: args.renumber,
        any_order: args.any_order,
        threads: quirk_merge::cli::threads(args.threads),
        strict: args.strict,
        piece_bytes: 0,
        max_piece_bytes: 0,
    };
    let summary = convert::convert(inputs, output, &opts)
        .with_context(|| format!("converting into {output}"))?;
    if !args.quiet {
        cli::stderr_line(format_args!("quirk-convert: {summary}"));
        if let Some(warning) = summary.skip_past_end(args.skip) {
            cli::stderr_line(format_args!("quirk-convert: {warning}"));
        }
        if let Some(warning) = &summary.xwgtup_warning {
            cli::stderr_line(format_args!("quirk-convert: {warning}"));
        }
    }
    Ok(())
}
