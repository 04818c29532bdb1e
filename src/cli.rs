//! Shared command-line plumbing of the binaries: argument parsing with the
//! documented exit codes, error reporting, quiet exit on a closed pipe, the
//! summary printed on standard error, and the checks of option values.
//!
//! Exit codes (README, "Exit codes"): 0 success (also when the reader of our
//! standard output went away, `| head`); 1 usage error (bad flag or value);
//! 2 bad input (parse error, truncated file, unknown format); 3 an event that
//! cannot be processed (no quirk pair, `--strict` violations); 4 I/O error
//! (cannot open, disk full, cannot rename); 128 + the signal's number when
//! SIGINT, SIGTERM or SIGHUP ended the run ([`install_signal_cleanup`]).

use crate::error::Error;
use std::process::ExitCode;

/// Exit code for success.
pub const EXIT_OK: u8 = 0;
/// Exit code for usage errors.
pub const EXIT_USAGE: u8 = 1;

/// `eprint!` that never panics. `eprint!` panics when standard error cannot be written
/// (`2>/dev/full`, a closed pipe or terminal), turning a finished run into exit 101; a message
/// nobody can read must not change the outcome, so the write error is ignored.
pub fn stderr_write(args: std::fmt::Arguments<'_>) {
    use std::io::Write;
    let _ = std::io::stderr().lock().write_fmt(args);
}

/// `eprintln!` that never panics (see [`stderr_write`]): the message and its newline under
/// one lock of standard error, as `eprintln!` writes them.
pub fn stderr_line(args: std::fmt::Arguments<'_>) {
    use std::io::Write;
    let mut err = std::io::stderr().lock();
    let _ = err.write_fmt(args).and_then(|()| err.write_all(b"\n"));
}

/// Make SIGINT, SIGTERM and SIGHUP remove the outputs' temporary files (`.NAME.part-PID`) and
/// end the process with the shell's status for them, 128 + the signal's number (130, 143,
/// 129): ended by a signal, a process runs no destructor, and without this its temporary
/// files stay behind. For the binaries, called first thing in `main`; the library alone never
/// installs it. The signals arrive on a thread of their own through `signal-hook`'s safe
/// iterator. A signal that was ignored when the process started (`nohup` ignores SIGHUP, a
/// shell's background job SIGINT) stays ignored. SIGPIPE is left alone: a closed pipe is still
/// an error on the write that ends the run quietly (see [`run`]). Does nothing where signals
/// cannot be handled (not Unix, or the thread cannot start): the runs work as before.
pub fn install_signal_cleanup() {
    #[cfg(unix)]
    {
        use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM};
        let ignored = ignored_signals();
        let wanted: Vec<i32> = [SIGINT, SIGTERM, SIGHUP]
            .into_iter()
            .filter(|&s| !(1..=64).contains(&s) || ignored & (1u64 << (s - 1)) == 0)
            .collect();
        if wanted.is_empty() {
            return;
        }
        let Ok(mut signals) = signal_hook::iterator::Signals::new(&wanted) else {
            return;
        };
        let _ = std::thread::Builder::new()
            .name("signal-cleanup".into())
            .spawn(move || {
                if let Some(sig) = signals.forever().next() {
                    crate::io::output::remove_temporaries_then(|| std::process::exit(128 + sig))
                }
            });
    }
}

/// The signals ignored now, as a mask (bit `s - 1` for signal `s`), from `SigIgn` of
/// `/proc/self/status`; none where that cannot be read (not Linux). A child inherits them.
#[cfg(unix)]
pub fn ignored_signals() -> u64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|status| {
            let line = status.lines().find_map(|l| l.strip_prefix("SigIgn:"))?;
            u64::from_str_radix(line.trim(), 16).ok()
        })
        .unwrap_or(0)
}

/// Parse arguments with clap, mapping its errors to our exit codes: `--help`
/// and `--version` print and exit 0, anything else prints clap's message and exits 1.
pub fn parse_args<T: clap::Parser>() -> T {
    match T::try_parse() {
        Ok(v) => v,
        Err(e) => {
            let program = format!("{}: error", T::command().get_name());
            if let Some(code) = write_help_or_version(&e, &program) {
                std::process::exit(code);
            }
            let code = match e.kind() {
                clap::error::ErrorKind::DisplayHelp
                | clap::error::ErrorKind::DisplayVersion
                | clap::error::ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand => 0,
                _ => EXIT_USAGE as i32,
            };
            let _ = e.print();
            std::process::exit(code);
        }
    }
}

/// For clap's `--help` and `--version`: write the text on standard output through an
/// [`Output`](crate::io::Output), as every other output, and return the exit code: 0, also
/// when the reader went away (`| head`); 4 on a write error (`> /dev/full`), printed after
/// `prefix` (`quirk-convert: error`). clap's own printing ignores write errors, so `--help >
/// /dev/full` exited 0 with nothing written. `None` for every other clap error.
pub fn write_help_or_version(e: &clap::Error, prefix: &str) -> Option<i32> {
    use clap::error::ErrorKind;
    use std::io::{IsTerminal, Write};
    if !matches!(e.kind(), ErrorKind::DisplayHelp | ErrorKind::DisplayVersion) {
        return None;
    }
    let text = e.render();
    let text = if std::io::stdout().is_terminal() {
        text.ansi().to_string()
    } else {
        text.to_string()
    };
    let written = crate::io::Output::create("-", false).and_then(|mut out| {
        out.write_all(text.as_bytes())
            .map_err(|err| Error::io("-", err))?;
        out.commit()
    });
    Some(match written {
        Ok(()) => 0,
        Err(err) if err.is_broken_pipe() => 0,
        Err(err) => {
            stderr_line(format_args!("{prefix}: {err}"));
            err.exit_code()
        }
    })
}

/// Run a binary's body: print errors as `<program>: error: ...` with their
/// causes, end quietly on a broken pipe, and return the exit code.
pub fn run(program: &str, body: impl FnOnce() -> anyhow::Result<()>) -> ExitCode {
    match body() {
        Ok(()) => ExitCode::from(EXIT_OK),
        Err(err) => {
            if is_broken_pipe(&err) {
                return ExitCode::from(EXIT_OK);
            }
            // Our own errors already name file, line and cause: print the
            // context chain down to the first of them and stop there.
            let mut msg = String::new();
            for (i, cause) in err.chain().enumerate() {
                if i > 0 {
                    msg.push_str(": ");
                }
                msg.push_str(&cause.to_string());
                if cause.downcast_ref::<Error>().is_some() {
                    break;
                }
            }
            stderr_line(format_args!("{program}: error: {msg}"));
            ExitCode::from(exit_code(&err))
        }
    }
}

fn is_broken_pipe(err: &anyhow::Error) -> bool {
    err.chain().any(|c| {
        if let Some(e) = c.downcast_ref::<Error>() {
            return e.is_broken_pipe();
        }
        if let Some(e) = c.downcast_ref::<std::io::Error>() {
            return e.kind() == std::io::ErrorKind::BrokenPipe;
        }
        false
    })
}

fn exit_code(err: &anyhow::Error) -> u8 {
    for c in err.chain() {
        if let Some(e) = c.downcast_ref::<Error>() {
            return e.exit_code() as u8;
        }
        if c.downcast_ref::<std::io::Error>().is_some() {
            return 4;
        }
    }
    2
}

/// The threads `--threads N` asks for: N, or with 0 one per CPU this process
/// may run on (`nproc`: the affinity mask and cgroup quota, so a batch job
/// gets the cores it was given), at most 256, as `xz -T0` and `zstd -T0` do.
pub fn threads(n: u64) -> usize {
    match n {
        0 => std::thread::available_parallelism()
            .map_or(1, |c| c.get())
            .min(MAX_THREADS),
        n => usize::try_from(n).unwrap_or(MAX_THREADS).min(MAX_THREADS),
    }
}

/// The most threads `--threads` takes.
pub const MAX_THREADS: usize = 256;

/// Parse `I/N` of `--chunk` (1-based I, 1 <= I <= N).
pub fn parse_chunk(s: &str) -> Result<(u64, u64), String> {
    let (i, n) = s
        .split_once('/')
        .ok_or_else(|| format!("expected I/N, found '{s}'"))?;
    let i: u64 = i
        .trim()
        .parse()
        .map_err(|_| format!("chunk index '{i}' is not a whole number"))?;
    let n: u64 = n
        .trim()
        .parse()
        .map_err(|_| format!("chunk count '{n}' is not a whole number"))?;
    if n == 0 || i == 0 || i > n {
        return Err(format!("chunk {i}/{n}: need 1 <= I <= N"));
    }
    Ok((i, n))
}

/// The values an option's number may take; every one must also be finite.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Bounds {
    /// Any finite number.
    Finite,
    /// Above 0.
    Positive,
    /// 0 or above.
    NonNegative,
    /// In `[lo, hi]`.
    Closed(f64, f64),
    /// In `(lo, hi]`.
    LeftOpen(f64, f64),
}

impl Bounds {
    /// True when the finite `v` lies within the bounds.
    fn contains(self, v: f64) -> bool {
        match self {
            Bounds::Finite => true,
            Bounds::Positive => v > 0.0,
            Bounds::NonNegative => v >= 0.0,
            Bounds::Closed(lo, hi) => lo <= v && v <= hi,
            Bounds::LeftOpen(lo, hi) => lo < v && v <= hi,
        }
    }

    /// What the bounds ask for, as the messages say it (`unit`: `GeV`, or empty).
    fn describe(self, unit: &str) -> String {
        let of_unit = if unit.is_empty() {
            String::new()
        } else {
            format!(" of {unit}")
        };
        let unit = if unit.is_empty() {
            String::new()
        } else {
            format!(" {unit}")
        };
        match self {
            Bounds::Finite => format!("a finite number{of_unit}"),
            Bounds::Positive => format!("a positive number{of_unit}"),
            Bounds::NonNegative => format!("a number{of_unit} >= 0"),
            Bounds::Closed(lo, hi) => {
                format!("in [{}, {}]{unit}", show_number(lo), show_number(hi))
            }
            Bounds::LeftOpen(lo, hi) => {
                format!("in ({}, {}]{unit}", show_number(lo), show_number(hi))
            }
        }
    }
}

/// The one check of every floating-point option of the binaries: `value` is finite and within
/// `bounds`, else a usage error (exit 1) `{flag} must be {bounds}, found {value}`, e.g.
/// `--efrac must be in [0, 1], found 2` or `--mass must be a positive number of GeV, found 0`
/// (`unit`: `GeV`, or empty). NaN and infinities fail every bound, so no option lets a NaN
/// into a result.
pub fn check_number(flag: &str, value: f64, bounds: Bounds, unit: &str) -> Result<f64, Error> {
    if value.is_finite() && bounds.contains(value) {
        return Ok(value);
    }
    Err(Error::Usage(format!(
        "{flag} must be {}, found {}",
        bounds.describe(unit),
        show_number(value)
    )))
}

/// [`check_number`] on each of a list's values (`--eff-b 0.02,0.0005`).
pub fn check_numbers(flag: &str, values: &[f64], bounds: Bounds, unit: &str) -> Result<(), Error> {
    for &v in values {
        check_number(flag, v, bounds, unit)?;
    }
    Ok(())
}

/// A number as a message shows it: the shortest form that reads back exactly (`-1`, `0.5`),
/// with an exponent when that would be long (`1e-315`, not 300 zeros).
fn show_number(v: f64) -> String {
    let plain = v.to_string();
    if plain.len() > 16 {
        format!("{v:e}")
    } else {
        plain
    }
}

/// Refuse standard input (`-`) given more than once among a run's inputs, before anything is
/// read: the second reader would start in the middle of the stream and report an unknown
/// format, not the mistake.
pub fn stdin_at_most_once<'a>(inputs: impl IntoIterator<Item = &'a str>) -> Result<(), Error> {
    if inputs.into_iter().filter(|p| *p == "-").count() > 1 {
        return Err(Error::Usage(
            "standard input ('-') is given twice: it can be read only once".into(),
        ));
    }
    Ok(())
}

/// Refuse an output that is the same regular file as one of the inputs, before anything is
/// written: a usage error (exit 1) `the output 'OUT' is the input 'IN'; write to another file`.
/// Writing it would replace the input with its own conversion on success (the output is renamed
/// over the input), which is almost always a slip of the command line; GNU `sort` and `cp` refuse
/// it too. Files are compared by device and inode after following symlinks, so `./in`, a symlink
/// or a hard link to an input is caught as well. Only an output that exists already and is a
/// regular file can be an input: standard output (`-`), `/dev/null`, FIFOs and other special
/// files given as both are left alone, and so are inputs that cannot be looked at (their own
/// error comes when they are opened).
pub fn output_is_not_input<'a>(
    output: &str,
    inputs: impl IntoIterator<Item = &'a str>,
) -> Result<(), Error> {
    if output == "-" {
        return Ok(());
    }
    let Some(out) = regular_file_id(output) else {
        return Ok(());
    };
    for input in inputs {
        if input != "-" && regular_file_id(input) == Some(out) {
            return Err(Error::Usage(format!(
                "the output '{output}' is the input '{input}'; write to another file"
            )));
        }
    }
    Ok(())
}

/// What identifies the regular file `path` names (after following symlinks): device and inode;
/// `None` for anything else (missing, a directory, a device, a FIFO).
#[cfg(unix)]
fn regular_file_id(path: &str) -> Option<(u64, u64)> {
    use std::os::unix::fs::MetadataExt;
    let meta = std::fs::metadata(path).ok()?;
    meta.is_file().then(|| (meta.dev(), meta.ino()))
}

/// Without inodes: the canonical path of the regular file `path` names.
#[cfg(not(unix))]
fn regular_file_id(path: &str) -> Option<std::path::PathBuf> {
    let meta = std::fs::metadata(path).ok()?;
    if !meta.is_file() {
        return None;
    }
    std::fs::canonicalize(path).ok()
}

/// True when standard error is a terminal (progress bars are drawn only then).
pub fn stderr_is_terminal() -> bool {
    use std::io::IsTerminal;
    std::io::stderr().is_terminal()
}

/// A progress line on standard error, redrawn at most a few times per second.
pub struct Progress {
    total: Option<u64>,
    last: std::time::Instant,
    enabled: bool,
}

impl Progress {
    /// A progress indicator; drawn only when standard error is a terminal and `enabled`.
    pub fn new(total: Option<u64>, enabled: bool) -> Self {
        Progress {
            total,
            last: std::time::Instant::now(),
            enabled: enabled && stderr_is_terminal(),
        }
    }

    /// Report `done` units (bytes when total is a file size) and `events` so far.
    pub fn update(&mut self, done: u64, events: u64) {
        if !self.enabled || self.last.elapsed().as_millis() < 200 {
            return;
        }
        self.last = std::time::Instant::now();
        match self.total {
            Some(t) if t > 0 => {
                let frac = (done as f64 / t as f64).min(1.0);
                let width = 30;
                let filled = (frac * width as f64) as usize;
                stderr_write(format_args!(
                    "\r[{}{}] {:5.1}% {events} events",
                    "#".repeat(filled),
                    " ".repeat(width - filled),
                    100.0 * frac
                ));
            }
            _ => stderr_write(format_args!("\r{events} events")),
        }
    }

    /// Clear the progress line.
    pub fn finish(&mut self) {
        if self.enabled {
            stderr_write(format_args!("\r{}\r", " ".repeat(60)));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_are_checked_and_shown_short() {
        let msg = |v, b, unit| check_number("--x", v, b, unit).unwrap_err().to_string();
        assert_eq!(
            msg(1e-315, Bounds::Closed(1e-3, 10.0), "GeV"),
            "--x must be in [0.001, 10] GeV, found 1e-315"
        );
        assert_eq!(
            msg(-1.0, Bounds::Positive, "GeV"),
            "--x must be a positive number of GeV, found -1"
        );
        assert_eq!(
            msg(f64::NAN, Bounds::Finite, ""),
            "--x must be a finite number, found NaN"
        );
        assert_eq!(
            msg(-0.5, Bounds::NonNegative, ""),
            "--x must be a number >= 0, found -0.5"
        );
        assert_eq!(
            msg(0.0, Bounds::LeftOpen(0.0, 1.0), ""),
            "--x must be in (0, 1], found 0"
        );
        assert!(check_number("--x", f64::INFINITY, Bounds::NonNegative, "").is_err());
        assert_eq!(
            check_number("--x", 0.0, Bounds::NonNegative, "").ok(),
            Some(0.0)
        );
        assert!(check_numbers("--x", &[0.5, 2.0], Bounds::Closed(0.0, 1.0), "").is_err());
    }
}
