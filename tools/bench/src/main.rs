//! quirk-bench: reading and writing speed of quirk-merge against the hepmc2
//! and lhef crates, pyhepmc and pylhe, and the machine's limits (`cat` for
//! reading; for writing, the time just to format the same numbers with
//! zmij + itoa, the fastest shortest-float printer, and with ryu + itoa), all
//! in one run. Prints a markdown table with MB/s, events/s and ratios, then the
//! issue-5 targets with PASS/MISS. Each input is also read compressed (as
//! `gzip -6` writes it), beside our inflate alone (flate2 with zlib-rs), the
//! inflate flate2 uses by default (miniz_oxide) and `gzip -dc`.
//!
//! The machine may be shared: every measurement records wall time and CPU
//! time (user + system, getrusage), and the rates and ratios are computed
//! from CPU time, with the wall-time ratio beside them.
//!
//! `--quick` (for CI) builds small inputs, runs every tool once and checks
//! that they all read the same events and that what our writers write reads
//! back to the same particles (with our reader, the hepmc2 crate and
//! pyhepmc); it prints no timings. Exit status 1 when a check fails.
//!
//! Usage: quirk-bench [--size-mb N] [--repeats N] [--workdir DIR]
//!        [--hepmc-source FILE] [--lhe-source FILE] [--only hepmc2,hepmc3,lhe]
//!        [--no-python] [--quick] [--profile read|write] [--build-inputs]

use anyhow::{anyhow, bail, ensure, Context, Result};
use quirk_merge::event::{Event, RunInfo};
use quirk_merge::io::{self, FloatStyle, Format, WriteOptions};
use std::fs::File;
use std::io::{BufReader, BufWriter, Read, Write};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Instant;

/// Distinct events kept in memory for the writing benchmarks (they are written in cycles).
const MAX_DISTINCT_EVENTS: usize = 2000;

const USAGE: &str = "usage: quirk-bench [--size-mb N] [--repeats N] [--workdir DIR] \
[--hepmc-source FILE] [--lhe-source FILE] [--only hepmc2,hepmc3,lhe] [--no-python] [--quick] [--profile read|write] [--build-inputs]";

struct Opts {
    size_mb: f64,
    repeats: usize,
    workdir: PathBuf,
    hepmc_source: PathBuf,
    lhe_source: PathBuf,
    only: Vec<String>,
    python: bool,
    quick: bool,
    /// `read` or `write`: time only our reader or writer (for a profiler), no table.
    profile: Option<String>,
    /// Only build the inputs and print their paths.
    build_inputs: bool,
}

fn parse_opts() -> Result<Opts> {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..");
    let mut o = Opts {
        size_mb: 200.0,
        repeats: 5,
        workdir: root.join("target/bench"),
        hepmc_source: root.join("fixtures/scalar_m2000_gg.hepmc2.gz"),
        lhe_source: root.join("fixtures/quirk_pairs_m1000.lhe"),
        only: vec!["hepmc2".into(), "hepmc3".into(), "lhe".into()],
        python: true,
        quick: false,
        profile: None,
        build_inputs: false,
    };
    let mut size_given = false;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        let mut value = || {
            args.next()
                .ok_or_else(|| anyhow!("{a} needs a value\n{USAGE}"))
        };
        match a.as_str() {
            "--size-mb" => {
                o.size_mb = value()?.parse().context("--size-mb N")?;
                size_given = true;
            }
            "--repeats" => o.repeats = value()?.parse().context("--repeats N")?,
            "--workdir" => o.workdir = value()?.into(),
            "--hepmc-source" => o.hepmc_source = value()?.into(),
            "--lhe-source" => o.lhe_source = value()?.into(),
            "--only" => o.only = value()?.split(',').map(String::from).collect(),
            "--no-python" => o.python = false,
            "--quick" => o.quick = true,
            "--profile" => o.profile = Some(value()?),
            "--build-inputs" => o.build_inputs = true,
            "-h" | "--help" => {
                println!("{USAGE}");
                std::process::exit(0);
            }
            other => bail!("unknown argument {other}\n{USAGE}"),
        }
    }
    if o.quick {
        o.repeats = 1;
        if !size_given {
            o.size_mb = 2.0;
        }
    }
    ensure!(
        o.size_mb > 0.0 && o.repeats > 0,
        "--size-mb and --repeats must be positive"
    );
    Ok(o)
}

// ---------------------------------------------------------------- timing

/// Wall and CPU (user + system) seconds of one measurement; for best-of-N, the minimum of each.
#[derive(Clone, Copy, Debug)]
struct Timing {
    wall: f64,
    cpu: f64,
}

impl Timing {
    fn min(self, other: Timing) -> Timing {
        Timing {
            wall: self.wall.min(other.wall),
            cpu: self.cpu.min(other.cpu),
        }
    }
}

fn rusage_seconds(who: libc::c_int) -> f64 {
    // SAFETY: getrusage only writes the struct it is given.
    let mut u: libc::rusage = unsafe { std::mem::zeroed() };
    let rc = unsafe { libc::getrusage(who, &mut u) };
    if rc != 0 {
        return f64::NAN;
    }
    let tv = |t: libc::timeval| t.tv_sec as f64 + t.tv_usec as f64 * 1e-6;
    tv(u.ru_utime) + tv(u.ru_stime)
}

/// Best of `repeats` runs of `f` (in this process; the benchmark is single-threaded).
fn best_of<T>(repeats: usize, mut f: impl FnMut() -> Result<T>) -> Result<(Timing, T)> {
    best_of_rounds(repeats, &mut [&mut f])?
        .pop()
        .context("no run")
}

/// Several tools timed in turns: round r runs each once, in order, so that a
/// slow spell of a shared machine falls on every tool alike rather than on
/// the one that happened to be running; the best of the rounds for each.
fn best_of_rounds<T>(
    repeats: usize,
    tools: &mut [&mut dyn FnMut() -> Result<T>],
) -> Result<Vec<(Timing, T)>> {
    let mut best: Vec<Option<(Timing, T)>> = tools.iter().map(|_| None).collect();
    for _ in 0..repeats {
        for (f, b) in tools.iter_mut().zip(best.iter_mut()) {
            let (w0, c0) = (Instant::now(), rusage_seconds(libc::RUSAGE_SELF));
            let r = f()?;
            let t = Timing {
                wall: w0.elapsed().as_secs_f64(),
                cpu: rusage_seconds(libc::RUSAGE_SELF) - c0,
            };
            *b = Some(match b.take() {
                Some((bt, _)) => (bt.min(t), r),
                None => (t, r),
            });
        }
    }
    Ok(best.into_iter().flatten().collect())
}

/// Best of `repeats` runs of `cmd... path > /dev/null` (`cat`, `gzip -dc`),
/// CPU time of the child from RUSAGE_CHILDREN.
fn child_time(cmd: &[&str], path: &Path, repeats: usize) -> Result<Timing> {
    let mut best: Option<Timing> = None;
    for _ in 0..repeats {
        let (w0, c0) = (Instant::now(), rusage_seconds(libc::RUSAGE_CHILDREN));
        let status = Command::new(cmd[0])
            .args(&cmd[1..])
            .arg(path)
            .stdout(File::create("/dev/null")?)
            .status()
            .with_context(|| format!("running {}", cmd[0]))?;
        ensure!(
            status.success(),
            "{} {} failed",
            cmd.join(" "),
            path.display()
        );
        let t = Timing {
            wall: w0.elapsed().as_secs_f64(),
            cpu: rusage_seconds(libc::RUSAGE_CHILDREN) - c0,
        };
        best = Some(best.map_or(t, |b| b.min(t)));
    }
    best.ok_or_else(|| anyhow!("no run"))
}

fn cat_time(path: &Path, repeats: usize) -> Result<Timing> {
    child_time(&["cat"], path, repeats)
}

/// The share of `path`'s pages in the page cache, as mincore(2) reports it on
/// a mapping that is never touched (so that asking does not load them).
///
/// The timings assume a warm page cache, and this machine does not keep one
/// by itself: a DAMON pageout scheme reclaims file pages left unread for
/// about a minute, and a read that finds them gone pays the disk in CPU time
/// too (0.13 s of system time instead of 0.04 s for 192 MB of HepMC2 with a
/// twentieth of it evicted). Printed after the warm-up and after the rounds.
fn resident_share(path: &Path) -> Result<f64> {
    use std::os::fd::AsRawFd;
    let file = File::open(path)?;
    let len = file.metadata()?.len() as usize;
    if len == 0 {
        return Ok(1.0);
    }
    // SAFETY: sysconf has no memory effects.
    let page = unsafe { libc::sysconf(libc::_SC_PAGESIZE) }.max(1) as usize;
    let pages = len.div_ceil(page);
    // SAFETY: a fresh read-only shared mapping of an open file; it is only
    // passed to mincore and munmap, never read through.
    let addr = unsafe {
        libc::mmap(
            std::ptr::null_mut(),
            len,
            libc::PROT_READ,
            libc::MAP_SHARED,
            file.as_raw_fd(),
            0,
        )
    };
    ensure!(addr != libc::MAP_FAILED, "mmap {}", path.display());
    let mut vec = vec![0u8; pages];
    // SAFETY: `vec` has one byte per page of the mapping, as mincore writes.
    let rc = unsafe { libc::mincore(addr, len, vec.as_mut_ptr()) };
    // SAFETY: the mapping made above, of `len` bytes.
    unsafe { libc::munmap(addr, len) };
    ensure!(rc == 0, "mincore {}", path.display());
    Ok(vec.iter().filter(|&&b| b & 1 == 1).count() as f64 / pages as f64)
}

/// A line saying how much of `path` is in the page cache at `when`.
fn print_residency(path: &Path, when: &str) {
    match resident_share(path) {
        Ok(r) => eprintln!(
            "page cache {when}: {:.1}% of {} resident{}",
            100.0 * r,
            path.display(),
            if r < 0.999 {
                " (some reads went to the disk: the times may be high)"
            } else {
                ""
            }
        ),
        Err(e) => eprintln!("page cache {when}: not known ({e:#})"),
    }
}

// ---------------------------------------------------------------- inputs

/// A benchmark input: its path, size and event count.
struct BenchInput {
    path: PathBuf,
    bytes: u64,
    events: u64,
    /// Events in one copy of the source (the distinct events).
    distinct: u64,
}

/// Where the events of a text event file begin and end, and how many there are.
struct Body {
    start: usize,
    end: usize,
    events: u64,
}

fn starts_event(line: &[u8], format: Format) -> bool {
    match format {
        Format::Lhe => {
            let t = line.trim_ascii_start();
            t.starts_with(b"<event") && matches!(t.get(6), Some(b'>' | b' ' | b'\t'))
        }
        _ => line.starts_with(b"E "),
    }
}

fn lines_with_offsets(text: &[u8]) -> impl Iterator<Item = (usize, &[u8])> {
    let mut pos = 0;
    std::iter::from_fn(move || {
        if pos >= text.len() {
            return None;
        }
        let start = pos;
        let end = text[start..]
            .iter()
            .position(|&b| b == b'\n')
            .map_or(text.len(), |i| start + i + 1);
        pos = end;
        Some((start, &text[start..end]))
    })
}

/// Find the event records of `text` (header before them, footer after).
fn find_body(text: &[u8], format: Format) -> Result<Body> {
    let mut start = None;
    let mut end = text.len();
    let mut events = 0;
    for (at, line) in lines_with_offsets(text) {
        if starts_event(line, format) {
            start.get_or_insert(at);
            events += 1;
        } else if start.is_some() {
            let footer = match format {
                Format::Lhe => line.trim_ascii_start().starts_with(b"</LesHouchesEvents"),
                _ => line.starts_with(b"HepMC::"),
            };
            if footer {
                end = at;
                break;
            }
        }
    }
    let start = start.ok_or_else(|| anyhow!("no events found"))?;
    Ok(Body { start, end, events })
}

/// The text of `source` in `format`: decompressed as is when it is already in
/// that format (so the benchmark reads what the generator wrote), else
/// converted with our writer (HepMC3 with `%.16e`-like floats, as HepMC3 writes).
fn source_text(source: &Path, format: Format) -> Result<Vec<u8>> {
    let name = source.to_str().context("source path is not UTF-8")?;
    let (mut input, found) = io::input::open_detect(name)?;
    if found == format {
        let mut text = Vec::new();
        input.reader.read_to_end(&mut text)?;
        return Ok(text);
    }
    let mut reader = io::AnyReader::new(input, found)?;
    let mut events = Vec::new();
    let mut ev = Event::new();
    while reader.read_event(&mut ev)? {
        events.push(ev.clone());
    }
    let run = reader.run_info().clone();
    let options = WriteOptions {
        float_style: match format {
            Format::HepMC3 | Format::HepMC2 => FloatStyle::Scientific(16),
            _ => FloatStyle::Shortest,
        },
        ..WriteOptions::default()
    };
    let text = match format {
        Format::HepMC2 => {
            let mut w = io::hepmc2::Writer::new(Vec::new(), options);
            for e in &events {
                w.write_event(e, &run)?;
            }
            w.finish(&run)?
        }
        Format::HepMC3 => {
            let mut w = io::hepmc3::Writer::new(Vec::new(), options);
            for e in &events {
                w.write_event(e, &run)?;
            }
            w.finish(&run)?
        }
        Format::Lhe => {
            let mut w = io::lhe::Writer::new(Vec::new(), options);
            for e in &events {
                w.write_event(e, &run)?;
            }
            w.finish(&run)?
        }
        other => bail!("cannot build a {other} input"),
    };
    Ok(text)
}

/// Where the key an input was built with is kept: `NAME.stamp` beside `NAME`.
fn stamp_of(out: &Path) -> PathBuf {
    let mut name = out.as_os_str().to_owned();
    name.push(".stamp");
    PathBuf::from(name)
}

/// Build (or reuse) an input of at least `size` bytes: the source's header, its
/// events repeated (HepMC events renumbered 1, 2, ...), its footer.
fn build_input(source: &Path, format: Format, size: u64, out: &Path) -> Result<BenchInput> {
    let meta =
        std::fs::metadata(source).with_context(|| format!("bench source {}", source.display()))?;
    let key = format!(
        "v2 source={} len={} size={size} format={format}",
        source.canonicalize()?.display(),
        meta.len()
    );
    let stamp = stamp_of(out);
    if let (Ok(s), Ok(m)) = (std::fs::read_to_string(&stamp), std::fs::metadata(out)) {
        let mut lines = s.lines();
        if lines.next() == Some(key.as_str()) {
            let nums: Vec<u64> = lines
                .next()
                .unwrap_or("")
                .split_whitespace()
                .filter_map(|x| x.parse().ok())
                .collect();
            if let [events, distinct, bytes] = nums[..] {
                if bytes == m.len() {
                    return Ok(BenchInput {
                        path: out.into(),
                        bytes,
                        events,
                        distinct,
                    });
                }
            }
        }
    }
    let text = source_text(source, format)
        .with_context(|| format!("reading bench source {}", source.display()))?;
    let body =
        find_body(&text, format).with_context(|| format!("bench source {}", source.display()))?;
    let mut w = BufWriter::with_capacity(1 << 20, File::create(out)?);
    w.write_all(&text[..body.start])?;
    let mut written = body.start as u64;
    let mut events = 0u64;
    let mut ib = itoa::Buffer::new();
    let body_text = &text[body.start..body.end];
    while written < size {
        if format == Format::Lhe {
            w.write_all(body_text)?;
            written += body_text.len() as u64;
            events += body.events;
            continue;
        }
        for (_, line) in lines_with_offsets(body_text) {
            if starts_event(line, format) {
                // E <number> <rest>: renumber
                events += 1;
                let rest = &line[2..];
                let skip = rest
                    .iter()
                    .position(|&b| b == b' ' || b == b'\n')
                    .unwrap_or(rest.len());
                let num = ib.format(events).as_bytes();
                w.write_all(b"E ")?;
                w.write_all(num)?;
                w.write_all(&rest[skip..])?;
                written += (2 + num.len() + rest.len() - skip) as u64;
            } else {
                w.write_all(line)?;
                written += line.len() as u64;
            }
        }
    }
    if !body_text.ends_with(b"\n") {
        w.write_all(b"\n")?;
    }
    w.write_all(&text[body.end..])?;
    // on disk before anything is timed: the kernel writing back a fresh 200 MB
    // file took a second core and slowed the first timings by up to 2x
    w.into_inner()
        .map_err(|e| anyhow!("writing {}: {}", out.display(), e.error()))?
        .sync_all()?;
    let bytes = std::fs::metadata(out)?.len();
    std::fs::write(&stamp, format!("{key}\n{events} {} {bytes}\n", body.events))?;
    Ok(BenchInput {
        path: out.into(),
        bytes,
        events,
        distinct: body.events,
    })
}

// ---------------------------------------------------------------- readers

/// Events and particles read.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Counts {
    events: u64,
    particles: u64,
}

fn path_str(p: &Path) -> Result<&str> {
    p.to_str().context("path is not UTF-8")
}

fn ours_read(path: &Path) -> Result<Counts> {
    let mut r = io::open_reader(path_str(path)?)?;
    let mut ev = Event::new();
    let mut c = Counts {
        events: 0,
        particles: 0,
    };
    while r.read_event(&mut ev)? {
        c.events += 1;
        c.particles += ev.particles.len() as u64;
    }
    Ok(c)
}

fn hepmc2_crate_read(path: &Path) -> Result<Counts> {
    let f = BufReader::with_capacity(256 << 10, File::open(path)?);
    let mut c = Counts {
        events: 0,
        particles: 0,
    };
    for ev in hepmc2::Reader::new(f) {
        let ev = ev.map_err(|e| anyhow!("hepmc2 crate: {e}"))?;
        c.events += 1;
        c.particles += ev
            .vertices
            .iter()
            .map(|v| v.particles_out.len() + v.particles_in.len())
            .sum::<usize>() as u64;
    }
    Ok(c)
}

fn lhef_crate_read(path: &Path) -> Result<Counts> {
    let f = BufReader::with_capacity(256 << 10, File::open(path)?);
    let mut r = lhef::Reader::new(f).map_err(|e| anyhow!("lhef crate: {e}"))?;
    let mut c = Counts {
        events: 0,
        particles: 0,
    };
    while let Some(ev) = r.hepeup().map_err(|e| anyhow!("lhef crate: {e}"))? {
        c.events += 1;
        c.particles += ev.NUP as u64;
    }
    Ok(c)
}

// ---------------------------------------------------------------- parsing floor

/// Every number of the first bytes of a file, as (offset, length, is a float)
/// into `text`: the work of converting them, without finding them, for the
/// reading floor (the analogue of the formatting floor of the writers).
struct Numbers {
    text: Vec<u8>,
    tokens: Vec<(u32, u8, bool)>,
}

/// How much of the input the parsing floor samples (it repeats the sample to
/// the input's size: the inputs are a few distinct events repeated).
const NUMBERS_SAMPLE: u64 = 32 << 20;

fn numbers_of(path: &Path) -> Result<Numbers> {
    let mut text = Vec::new();
    File::open(path)?
        .take(NUMBERS_SAMPLE)
        .read_to_end(&mut text)?;
    if let Some(end) = text.iter().rposition(|&b| b == b'\n') {
        text.truncate(end + 1);
    }
    let mut tokens = Vec::new();
    let mut i = 0;
    while i < text.len() {
        while i < text.len() && text[i] <= b' ' {
            i += 1;
        }
        let start = i;
        while i < text.len() && text[i] > b' ' {
            i += 1;
        }
        let tok = &text[start..i];
        if tok.is_empty() || tok.len() > 255 {
            continue;
        }
        let digits = tok.strip_prefix(b"-").unwrap_or(tok);
        let is_int = !digits.is_empty() && digits.iter().all(u8::is_ascii_digit);
        if is_int || fast_float2::parse::<f64, _>(tok).is_ok() {
            tokens.push((start as u32, tok.len() as u8, !is_int));
        }
    }
    Ok(Numbers { text, tokens })
}

/// Convert the numbers of `bytes` bytes of input: the sample's numbers as many
/// times as the sample fits, then those of the part of it that is left; floats
/// with `float`, integers with a byte loop. Returns the bytes covered
/// (in `events`) and the numbers converted (in `particles`).
fn parse_numbers(n: &Numbers, bytes: u64, float: fn(&[u8]) -> Option<f64>) -> Counts {
    let sample = n.text.len().max(1) as u64;
    let mut ints: u64 = 0;
    let mut floats = 0.0f64;
    let mut count = 0u64;
    let mut convert = |tokens: &[(u32, u8, bool)]| {
        for &(o, len, is_float) in tokens {
            let tok = &n.text[o as usize..o as usize + len as usize];
            if is_float {
                floats += float(tok).unwrap_or(0.0);
            } else {
                let (neg, d) = match tok.split_first() {
                    Some((b'-', d)) => (true, d),
                    _ => (false, tok),
                };
                let v = d.iter().fold(0u64, |v, &b| {
                    v.wrapping_mul(10).wrapping_add(u64::from(b - b'0'))
                });
                ints = ints.wrapping_add(if neg { v.wrapping_neg() } else { v });
            }
        }
        count += tokens.len() as u64;
    };
    for _ in 0..bytes / sample {
        convert(&n.tokens);
    }
    let rest = bytes % sample;
    let k = n.tokens.partition_point(|t| u64::from(t.0) < rest);
    convert(&n.tokens[..k]);
    std::hint::black_box((ints, floats));
    Counts {
        events: bytes,
        particles: count,
    }
}

// ---------------------------------------------------------------- gzip

/// The input compressed as `gzip -6` writes it (one member, a plain 10-byte
/// header), built once and reused while the plain input is unchanged.
fn gzip_input(input: &BenchInput, out: &Path) -> Result<PathBuf> {
    let meta = std::fs::metadata(&input.path)?;
    let mtime = meta
        .modified()?
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos());
    let key = format!(
        "v1 gzip level 6 of {} ({} bytes, modified {mtime})",
        input.path.display(),
        meta.len()
    );
    let stamp = stamp_of(out);
    if out.exists() && std::fs::read_to_string(&stamp).is_ok_and(|s| s == key) {
        return Ok(out.into());
    }
    let mut src = File::open(&input.path)?;
    let mut enc = flate2::write::GzEncoder::new(
        BufWriter::with_capacity(1 << 20, File::create(out)?),
        flate2::Compression::new(6),
    );
    std::io::copy(&mut src, &mut enc)?;
    enc.finish()?
        .into_inner()
        .map_err(|e| anyhow!("writing {}: {}", out.display(), e.error()))?
        .sync_all()?;
    std::fs::write(&stamp, key)?;
    Ok(out.into())
}

/// Inflate only, through our input layer (`io::input::open`: flate2 with the
/// zlib-rs backend, CRC checked), into a 1 MiB buffer as our readers read:
/// the bytes of text.
fn inflate_ours(path: &Path) -> Result<Counts> {
    let mut input = io::input::open(path_str(path)?)?;
    ensure!(input.gzip, "{} is not gzip", path.display());
    let mut buf = vec![0u8; 1 << 20];
    let mut n = 0u64;
    loop {
        match input.reader.read(&mut buf)? {
            0 => break,
            k => n += k as u64,
        }
    }
    Ok(Counts {
        events: n,
        particles: 0,
    })
}

/// Inflate only with miniz_oxide (the backend flate2 uses by default),
/// streaming from 256 KiB reads into a 1 MiB buffer, the CRC and length of
/// the trailer checked as flate2 checks them: the bytes of text. Reads the
/// one-member files of [`gzip_input`].
fn inflate_miniz(path: &Path) -> Result<Counts> {
    use miniz_oxide::inflate::stream::{inflate, InflateState};
    use miniz_oxide::{DataFormat, MZError, MZFlush, MZStatus};
    use std::io::{Seek, SeekFrom};
    let mut f = File::open(path)?;
    let mut head = [0u8; 10];
    f.read_exact(&mut head)?;
    ensure!(
        head[..4] == [0x1f, 0x8b, 8, 0],
        "{}: not a gzip member with a plain 10-byte header",
        path.display()
    );
    let mut trailer = [0u8; 8];
    f.seek(SeekFrom::End(-8))?;
    f.read_exact(&mut trailer)?;
    f.seek(SeekFrom::Start(10))?;
    let mut state = InflateState::new_boxed(DataFormat::Raw);
    let mut inbuf = vec![0u8; 256 << 10];
    let mut out = vec![0u8; 1 << 20];
    let mut crc = crc32fast::Hasher::new();
    let (mut lo, mut hi, mut eof) = (0usize, 0usize, false);
    let mut total = 0u64;
    loop {
        if lo == hi && !eof {
            hi = f.read(&mut inbuf)?;
            lo = 0;
            eof = hi == 0;
        }
        let r = inflate(&mut state, &inbuf[lo..hi], &mut out, MZFlush::None);
        lo += r.bytes_consumed;
        crc.update(&out[..r.bytes_written]);
        total += r.bytes_written as u64;
        match r.status {
            Ok(MZStatus::StreamEnd) => break,
            Ok(_) => {}
            Err(MZError::Buf) if lo == hi && !eof => {}
            Err(e) => bail!(
                "miniz_oxide: {e:?} after {total} bytes of {}",
                path.display()
            ),
        }
        ensure!(
            !(eof && r.bytes_written == 0 && r.bytes_consumed == 0),
            "{}: truncated deflate stream",
            path.display()
        );
    }
    let want_crc = u32::from_le_bytes(trailer[..4].try_into()?);
    let want_len = u32::from_le_bytes(trailer[4..].try_into()?);
    ensure!(
        crc.finalize() == want_crc && total as u32 == want_len,
        "{}: CRC or length does not match the gzip trailer",
        path.display()
    );
    Ok(Counts {
        events: total,
        particles: 0,
    })
}

/// True when a `gzip` program runs here (for the `gzip -dc` row).
fn have_gzip() -> bool {
    Command::new("gzip")
        .arg("--version")
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success())
}

// ---------------------------------------------------------------- python

const PY_SCRIPT: &str = r#"
import sys, time

def read(path, fmt, count_particles):
    n = npart = 0
    t, c = time.perf_counter(), time.process_time()
    if fmt == "lhe":
        import pylhe
        for ev in pylhe.LHEFile.fromfile(path).events:
            n += 1
            if count_particles:
                npart += len(ev.particles)
    else:
        import pyhepmc
        with pyhepmc.open(path) as f:
            for ev in f:
                n += 1
                if count_particles:
                    npart += len(ev.particles)
    print(time.perf_counter() - t, time.process_time() - c, n, npart)

def write(path, k, cycles, fmt, out):
    import pyhepmc
    evs = []
    with pyhepmc.open(path) as f:
        for ev in f:
            evs.append(ev)
            if len(evs) >= k:
                break
    W = pyhepmc.io.WriterAsciiHepMC2 if fmt == "hepmc2" else pyhepmc.io.WriterAscii
    t, c = time.perf_counter(), time.process_time()
    n = 0
    with W(out) as w:
        for _ in range(cycles):
            for ev in evs:
                w.write(ev)
                n += 1
    print(time.perf_counter() - t, time.process_time() - c, n, 0)

if sys.argv[1] == "read":
    read(sys.argv[2], sys.argv[3], sys.argv[4] == "1")
else:
    write(sys.argv[2], int(sys.argv[3]), int(sys.argv[4]), sys.argv[5], sys.argv[6])
"#;

/// Run the Python helper `repeats` times; best wall and CPU time (measured inside Python,
/// so the interpreter start is not counted), and the counts of the last run.
fn python(script: &Path, args: &[&str], repeats: usize) -> Result<(Timing, Counts)> {
    let mut best: Option<Timing> = None;
    let mut counts = Counts {
        events: 0,
        particles: 0,
    };
    for _ in 0..repeats {
        let out = Command::new("python3")
            .arg(script)
            .args(args)
            .stderr(Stdio::piped())
            .output()
            .context("running python3")?;
        ensure!(
            out.status.success(),
            "python3 {} failed: {}",
            args.join(" "),
            String::from_utf8_lossy(&out.stderr)
        );
        // HepMC3 prints warnings on standard output: the numbers are the last line
        let s = String::from_utf8_lossy(&out.stdout);
        let f: Vec<&str> = s.lines().last().unwrap_or("").split_whitespace().collect();
        ensure!(f.len() == 4, "unexpected python output '{s}'");
        let t = Timing {
            wall: f[0].parse()?,
            cpu: f[1].parse()?,
        };
        counts = Counts {
            events: f[2].parse()?,
            particles: f[3].parse()?,
        };
        best = Some(best.map_or(t, |b| b.min(t)));
    }
    Ok((best.ok_or_else(|| anyhow!("no run"))?, counts))
}

// ---------------------------------------------------------------- writers

/// The first `k` events of `path` (at most [`MAX_DISTINCT_EVENTS`]) and the run information.
fn first_events(path: &Path, k: usize) -> Result<(Vec<Event>, RunInfo)> {
    let k = k.min(MAX_DISTINCT_EVENTS);
    let mut r = io::open_reader(path_str(path)?)?;
    let mut events = Vec::with_capacity(k);
    let mut ev = Event::new();
    while events.len() < k && r.read_event(&mut ev)? {
        events.push(ev.clone());
    }
    Ok((events, r.run_info().clone()))
}

/// A sink that only counts bytes (the writers' own formatting is what is measured).
#[derive(Default)]
struct Counter(u64);

impl Write for Counter {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.0 += buf.len() as u64;
        Ok(buf.len())
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

/// What the writers write through: a 256 KiB buffer, like a file output.
fn sink() -> BufWriter<Counter> {
    BufWriter::with_capacity(256 << 10, Counter::default())
}

fn ours_write<W: Write>(
    format: Format,
    events: &[Event],
    run: &RunInfo,
    cycles: u64,
    out: W,
) -> Result<W> {
    let options = WriteOptions::default();
    Ok(match format {
        Format::HepMC2 => {
            let mut w = io::hepmc2::Writer::new(out, options);
            for _ in 0..cycles {
                for e in events {
                    w.write_event(e, run)?;
                }
            }
            w.finish(run)?
        }
        Format::HepMC3 => {
            let mut w = io::hepmc3::Writer::new(out, options);
            for _ in 0..cycles {
                for e in events {
                    w.write_event(e, run)?;
                }
            }
            w.finish(run)?
        }
        other => bail!("no writing benchmark for {other}"),
    })
}

/// The formatting floor: every number a writer prints for the events (floats
/// with ryu, integers with itoa, a separator each, line tags and ends), into
/// one reused buffer, nothing else (no write order, no barcodes, no checks).
struct Floor {
    buf: Vec<u8>,
    /// zmij (the fastest shortest-float printer) rather than ryu.
    zmij: bool,
    z: zmij::Buffer,
    r: ryu::Buffer,
    i: itoa::Buffer,
    bytes: u64,
}

impl Floor {
    fn new(zmij: bool) -> Floor {
        Floor {
            buf: Vec::with_capacity(1 << 20),
            zmij,
            z: zmij::Buffer::new(),
            r: ryu::Buffer::new(),
            i: itoa::Buffer::new(),
            bytes: 0,
        }
    }
    #[inline]
    fn f(&mut self, x: f64) {
        self.buf.push(b' ');
        let text = if self.zmij {
            self.z.format(x)
        } else {
            self.r.format(x)
        };
        self.buf.extend_from_slice(text.as_bytes());
    }
    #[inline]
    fn n<I: itoa::Integer>(&mut self, x: I) {
        self.buf.push(b' ');
        self.buf.extend_from_slice(self.i.format(x).as_bytes());
    }
    #[inline]
    fn line(&mut self, tag: &[u8]) {
        self.buf.push(b'\n');
        self.buf.extend_from_slice(tag);
    }
    fn end_event(&mut self) {
        self.buf.push(b'\n');
        self.bytes += self.buf.len() as u64;
        self.buf.clear();
    }

    /// The numbers of a HepMC2 event: E, N, U, C, F, V and P lines.
    fn hepmc2(&mut self, e: &Event) {
        self.line(b"E");
        self.n(e.number);
        self.n(e.mpi.unwrap_or(-1));
        for v in [e.scale, e.alpha_qcd, e.alpha_qed] {
            self.f(v.unwrap_or(-1.0));
        }
        for v in [e.process_id.unwrap_or(0), 0, e.vertices.len() as i32, 0, 0] {
            self.n(v);
        }
        self.n(e.random_states.len());
        for &r in &e.random_states {
            self.n(r);
        }
        self.n(e.weights.len());
        for &w in &e.weights {
            self.f(w);
        }
        self.line(b"U GEV MM");
        if let Some(xs) = &e.cross_section {
            self.line(b"C");
            self.f(xs.value.first().copied().unwrap_or(0.0));
            self.f(xs.error.first().copied().unwrap_or(0.0));
        }
        if let Some(pdf) = &e.pdf {
            self.line(b"F");
            self.n(pdf.parton_id[0]);
            self.n(pdf.parton_id[1]);
            for v in [pdf.x[0], pdf.x[1], pdf.scale, pdf.xf[0], pdf.xf[1]] {
                self.f(v);
            }
            if let Some(ids) = pdf.pdf_id {
                self.n(ids[0]);
                self.n(ids[1]);
            }
        }
        for v in &e.vertices {
            self.line(b"V");
            self.n(v.barcode);
            self.n(v.status);
            for x in [v.position.px, v.position.py, v.position.pz, v.position.e] {
                self.f(x);
            }
            self.n(v.incoming.len());
            self.n(v.outgoing.len());
            self.n(v.weights.len());
            for &w in &v.weights {
                self.f(w);
            }
        }
        for p in &e.particles {
            self.line(b"P");
            self.n(p.barcode);
            self.n(p.pdg_id);
            let m = &p.momentum;
            for x in [m.px, m.py, m.pz, m.e, p.mass] {
                self.f(x);
            }
            self.n(p.status);
            self.f(p.theta);
            self.f(p.phi);
            self.n(p.end_vertex.map_or(0, |v| v.0 as i32 + 1));
            self.n(p.flows.len());
            for &(i, v) in &p.flows {
                self.n(i);
                self.n(v);
            }
        }
        self.end_event();
    }

    /// The numbers of a HepMC3 event: E, U, W, the event attributes, the
    /// particle attributes (flows, angles), P and V lines.
    fn hepmc3(&mut self, e: &Event) {
        self.line(b"E");
        self.n(e.number);
        self.n(e.vertices.len());
        self.n(e.particles.len());
        self.line(b"U GEV MM");
        if !e.weights.is_empty() {
            self.line(b"W");
            for &w in &e.weights {
                self.f(w);
            }
        }
        if let Some(xs) = &e.cross_section {
            self.line(b"A 0 GenCrossSection");
            self.f(xs.value.first().copied().unwrap_or(0.0));
            self.f(xs.error.first().copied().unwrap_or(0.0));
            self.n(xs.accepted_events);
            self.n(xs.attempted_events);
        }
        if let Some(pdf) = &e.pdf {
            self.line(b"A 0 GenPdfInfo");
            self.n(pdf.parton_id[0]);
            self.n(pdf.parton_id[1]);
            for v in [pdf.x[0], pdf.x[1], pdf.scale, pdf.xf[0], pdf.xf[1]] {
                self.f(v);
            }
            let ids = pdf.pdf_id.unwrap_or([0, 0]);
            self.n(ids[0]);
            self.n(ids[1]);
        }
        for (name, v) in [
            (&b"A 0 alphaQCD"[..], e.alpha_qcd),
            (b"A 0 alphaQED", e.alpha_qed),
            (b"A 0 event_scale", e.scale),
        ] {
            if let Some(v) = v {
                self.line(name);
                self.f(v);
            }
        }
        if let Some(mpi) = e.mpi {
            self.line(b"A 0 mpi");
            self.n(mpi);
        }
        if let Some(id) = e.process_id {
            self.line(b"A 0 signal_process_id");
            self.n(id);
        }
        for (k, p) in e.particles.iter().enumerate() {
            for &(i, v) in &p.flows {
                self.line(b"A");
                self.n(k + 1);
                self.buf.extend_from_slice(b" flow");
                self.buf.extend_from_slice(self.i.format(i).as_bytes());
                self.n(v);
            }
            for (name, v) in [(&b" theta"[..], p.theta), (b" phi", p.phi)] {
                if v.to_bits() != 0 {
                    self.line(b"A");
                    self.n(k + 1);
                    self.buf.extend_from_slice(name);
                    self.f(v);
                }
            }
        }
        for (k, p) in e.particles.iter().enumerate() {
            self.line(b"P");
            self.n(k + 1);
            self.n(p.production_vertex.map_or(0, |v| -(v.0 as i64) - 1));
            self.n(p.pdg_id);
            let m = &p.momentum;
            for x in [m.px, m.py, m.pz, m.e, p.mass] {
                self.f(x);
            }
            self.n(p.status);
        }
        for (k, v) in e.vertices.iter().enumerate() {
            self.line(b"V");
            self.n(-(k as i64) - 1);
            self.n(v.status);
            self.buf.extend_from_slice(b" [");
            for (j, p) in v.incoming.iter().enumerate() {
                if j > 0 {
                    self.buf.push(b',');
                }
                self.buf
                    .extend_from_slice(self.i.format(p.0 + 1).as_bytes());
            }
            self.buf.push(b']');
            let pos = &v.position;
            if [pos.px, pos.py, pos.pz, pos.e]
                .iter()
                .any(|c| c.to_bits() != 0)
            {
                self.buf.extend_from_slice(b" @");
                for x in [pos.px, pos.py, pos.pz, pos.e] {
                    self.f(x);
                }
            }
        }
        self.end_event();
    }
}

fn floor_write(format: Format, events: &[Event], cycles: u64, zmij: bool) -> u64 {
    let mut f = Floor::new(zmij);
    for _ in 0..cycles {
        for e in events {
            match format {
                Format::HepMC2 => f.hepmc2(e),
                _ => f.hepmc3(e),
            }
        }
    }
    std::hint::black_box(&f.buf);
    f.bytes
}

fn hepmc2_crate_write(events: &[hepmc2::Event], cycles: u64) -> Result<u64> {
    let mut out = sink();
    {
        let mut w = hepmc2::Writer::new(&mut out).map_err(|e| anyhow!("hepmc2 crate: {e}"))?;
        for _ in 0..cycles {
            for e in events {
                w.write(e).map_err(|e| anyhow!("hepmc2 crate: {e}"))?;
            }
        }
        w.finish().map_err(|e| anyhow!("hepmc2 crate: {e}"))?;
    }
    Ok(out.into_inner().map_err(|e| anyhow!("{e}"))?.0)
}

// ---------------------------------------------------------------- checks (--quick)

/// Particles of an event as sortable tuples (pdg, status, momentum and mass bits), order-free.
fn fingerprint(e: &Event) -> Vec<(i32, i32, [u64; 5])> {
    let mut v: Vec<_> = e
        .particles
        .iter()
        .map(|p| {
            let m = &p.momentum;
            (
                p.pdg_id,
                p.status,
                [m.px, m.py, m.pz, m.e, p.mass].map(f64::to_bits),
            )
        })
        .collect();
    v.sort_unstable();
    v
}

/// Read `path` with our reader and check it holds `events` repeated `cycles` times.
fn check_round_trip(path: &Path, events: &[Event], cycles: u64) -> Result<()> {
    let mut r = io::open_reader(path_str(path)?)?;
    let mut ev = Event::new();
    let expected: Vec<_> = events.iter().map(fingerprint).collect();
    let mut n = 0usize;
    while r.read_event(&mut ev)? {
        let want = expected
            .get(n % expected.len().max(1))
            .ok_or_else(|| anyhow!("{}: more events than written", path.display()))?;
        ensure!(
            &fingerprint(&ev) == want,
            "{}: event {} reads back with different particles",
            path.display(),
            n + 1
        );
        n += 1;
    }
    ensure!(
        n as u64 == events.len() as u64 * cycles,
        "{}: {n} events read back, {} written",
        path.display(),
        events.len() as u64 * cycles
    );
    Ok(())
}

// ---------------------------------------------------------------- report

struct Row {
    task: String,
    tool: String,
    events: u64,
    bytes: u64,
    t: Timing,
}

struct Report {
    rows: Vec<Row>,
    checks: Vec<(String, bool)>,
}

impl Report {
    fn add(&mut self, task: &str, tool: &str, events: u64, bytes: u64, t: Timing) {
        if !std::env::var_os("QUIRK_BENCH_VERBOSE").is_none_or(|v| v.is_empty()) {
            eprintln!(
                "  {task:14} {tool:38} cpu {:.3} s wall {:.3} s",
                t.cpu, t.wall
            );
        }
        self.rows.push(Row {
            task: task.into(),
            tool: tool.into(),
            events,
            bytes,
            t,
        });
    }

    fn check(&mut self, what: String, ok: bool) {
        if !ok {
            eprintln!("CHECK FAILED: {what}");
        }
        self.checks.push((what, ok));
    }

    fn get(&self, task: &str, tool: &str) -> Option<&Row> {
        self.rows.iter().find(|r| r.task == task && r.tool == tool)
    }

    /// How many times less time (per event, or per byte without events) quirk-merge needs than `r`.
    fn speedup(&self, r: &Row) -> Option<(f64, f64)> {
        let ours = self.get(&r.task, OURS)?;
        let by_event = r.events > 0 && ours.events > 0;
        let per = |x: &Row, t: f64| {
            if by_event {
                t / x.events as f64
            } else {
                t / x.bytes as f64
            }
        };
        Some((
            per(r, r.t.cpu) / per(ours, ours.t.cpu),
            per(r, r.t.wall) / per(ours, ours.t.wall),
        ))
    }
}

const OURS: &str = "**quirk-merge**";
const CAT: &str = "`cat > /dev/null` (limit)";
const FLOOR: &str = "zmij + itoa, numbers only (floor)";
const FLOOR_RYU: &str = "ryu + itoa, numbers only";
const PARSE_FLOOR: &str = "fast-float2 + byte loop, numbers only (floor)";
const OUR_CONVERSION: &str = "quirk-merge's decimal + byte loop, numbers only";
const INFLATE_OURS: &str = "inflate only: our input layer, flate2 + zlib-rs (limit)";
const INFLATE_MINIZ: &str = "inflate only: miniz_oxide (flate2's default backend)";
const GZIP_DC: &str = "`gzip -dc > /dev/null`";

fn ff2_parse(tok: &[u8]) -> Option<f64> {
    fast_float2::parse::<f64, _>(tok).ok()
}

fn machine_facts() -> String {
    let cpus = std::thread::available_parallelism().map_or(1, |n| n.get());
    let model = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split(':').nth(1))
                .map(|m| m.trim().to_string())
        })
        .unwrap_or_else(|| "unknown CPU".into());
    let load = std::fs::read_to_string("/proc/loadavg")
        .map(|s| s.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
        .unwrap_or_default();
    format!("{cpus} CPUs, {model}; load average {load}")
}

fn main() {
    if let Err(e) = run() {
        eprintln!("quirk-bench: {e:#}");
        std::process::exit(1);
    }
}

fn run() -> Result<()> {
    let o = parse_opts()?;
    std::fs::create_dir_all(&o.workdir)?;
    let size = (o.size_mb * 1e6) as u64;
    let script = o.workdir.join("bench_python.py");
    std::fs::write(&script, PY_SCRIPT)?;
    let mut rep = Report {
        rows: Vec::new(),
        checks: Vec::new(),
    };
    let repeats = o.repeats;
    eprintln!("machine: {}", machine_facts());

    for fmt in &o.only {
        let (source, format) = match fmt.as_str() {
            "hepmc2" => (&o.hepmc_source, Format::HepMC2),
            "hepmc3" => (&o.hepmc_source, Format::HepMC3),
            "lhe" => (&o.lhe_source, Format::Lhe),
            other => bail!("unknown format {other} (hepmc2, hepmc3, lhe)"),
        };
        let t0 = Instant::now();
        let input = build_input(
            source,
            format,
            size,
            &o.workdir.join(format!("bench.{fmt}")),
        )?;
        eprintln!(
            "{fmt}: {} ({:.1} MB, {} events, {} distinct, from {}) ready in {:.1} s",
            input.path.display(),
            input.bytes as f64 / 1e6,
            input.events,
            input.distinct,
            source.display(),
            t0.elapsed().as_secs_f64()
        );
        let path = &input.path;
        let path_s = path_str(path)?.to_string();
        let task = format!("read {fmt}");
        if o.build_inputs {
            println!("{}", path.display());
            continue;
        }

        match o.profile.as_deref() {
            None => {}
            Some("read") => {
                cat_time(path, 1)?;
                let (t, c) = best_of(repeats, || ours_read(path))?;
                eprintln!("{task}: {c:?} cpu {:.3} s wall {:.3} s", t.cpu, t.wall);
                continue;
            }
            Some("write") if format != Format::Lhe => {
                let (events, run) = first_events(path, input.distinct as usize)?;
                let cycles = size.div_ceil(
                    ours_write(format, &events, &run, 1, Counter::default())?
                        .0
                        .max(1),
                );
                let (t, ()) = best_of(repeats, || {
                    ours_write(format, &events, &run, cycles, sink()).map(drop)
                })?;
                eprintln!("write {fmt}: cpu {:.3} s wall {:.3} s", t.cpu, t.wall);
                continue;
            }
            Some(other) => bail!("--profile {other}: read or write (HepMC)"),
        }

        // reading: warm the page cache, then cat, ours, the crates, Python
        cat_time(path, 1)?;
        print_residency(path, "after the warm-up");
        let t = cat_time(path, repeats)?;
        rep.add(&task, CAT, 0, input.bytes, t);
        // ours and the crate in turns (see best_of_rounds)
        let mut ours_f = || ours_read(path);
        let mut crate_f = || match format {
            Format::HepMC2 => hepmc2_crate_read(path),
            _ => lhef_crate_read(path),
        };
        // the parsing floor: the file's numbers converted, from a list made beforehand
        let numbers = numbers_of(path)?;
        let mut floor_f = || Ok(parse_numbers(&numbers, input.bytes, ff2_parse));
        // the same conversions with our own converter: how much of our reading
        // is converting numbers at all
        let mut conv_f = || {
            Ok(parse_numbers(
                &numbers,
                input.bytes,
                quirk_merge::io::decimal::parse,
            ))
        };
        let has_crate = matches!(format, Format::HepMC2 | Format::Lhe);
        let mut tools: Vec<&mut dyn FnMut() -> Result<Counts>> =
            vec![&mut ours_f, &mut floor_f, &mut conv_f];
        if has_crate {
            tools.push(&mut crate_f);
        }
        let mut timed = best_of_rounds(repeats, &mut tools)?;
        print_residency(path, "after the rounds");
        let crate_timed = if has_crate { timed.pop() } else { None };
        // the two conversion rows: every number of the input's bytes converted
        for (row, what) in [
            (OUR_CONVERSION, "our converter converts the floor's numbers"),
            (PARSE_FLOOR, "the parsing floor converts numbers"),
        ] {
            let (t, c) = timed.pop().context("no run")?;
            rep.add(&task, row, 0, c.events, t);
            rep.check(
                format!("{task}: {what} ({} in {} bytes)", c.particles, c.events),
                c.particles > 0 && c.events == input.bytes,
            );
        }
        let (t, ours) = timed.pop().context("no run")?;
        rep.add(&task, OURS, ours.events, input.bytes, t);
        rep.check(
            format!(
                "{task}: quirk-merge reads {} of {} events",
                ours.events, input.events
            ),
            ours.events == input.events,
        );
        match format {
            Format::HepMC2 => {
                let (t, c) = crate_timed.context("no run")?;
                rep.add(&task, "hepmc2 crate 0.7", c.events, input.bytes, t);
                rep.check(
                    format!("{task}: hepmc2 crate reads {c:?}, quirk-merge {ours:?}"),
                    c == ours,
                );
            }
            Format::Lhe => {
                let (t, c) = crate_timed.context("no run")?;
                rep.add(&task, "lhef crate 0.6", c.events, input.bytes, t);
                rep.check(
                    format!(
                        "{task}: lhef crate reads {} events, quirk-merge {}",
                        c.events, ours.events
                    ),
                    c.events == ours.events,
                );
            }
            _ => {}
        }
        if o.python {
            let (tool, fmt_arg) = match format {
                Format::Lhe => ("pylhe 2.1", "lhe"),
                _ => ("pyhepmc 2.16", "hepmc"),
            };
            let count = if o.quick { "1" } else { "0" };
            let (t, c) = python(&script, &["read", &path_s, fmt_arg, count], repeats)?;
            rep.add(&task, tool, c.events, input.bytes, t);
            rep.check(
                format!(
                    "{task}: {tool} reads {} events, quirk-merge {}",
                    c.events, ours.events
                ),
                c.events == ours.events,
            );
            if o.quick && format != Format::Lhe {
                rep.check(
                    format!(
                        "{task}: {tool} reads {} particles, quirk-merge {}",
                        c.particles, ours.particles
                    ),
                    c.particles == ours.particles,
                );
            }
        }

        // reading gzip: the same input as `gzip -6` writes it; ours (inflate and
        // parse), our inflate alone, miniz_oxide's, and `gzip -dc`
        let gz = gzip_input(&input, &o.workdir.join(format!("bench.{fmt}.gz")))?;
        let task = format!("read {fmt}.gz");
        let mut ours_f = || ours_read(&gz);
        let mut zlib_f = || inflate_ours(&gz);
        let mut miniz_f = || inflate_miniz(&gz);
        let mut timed =
            best_of_rounds(repeats, &mut [&mut ours_f, &mut zlib_f, &mut miniz_f])?.into_iter();
        let (t, c) = timed.next().context("no run")?;
        rep.add(&task, OURS, c.events, input.bytes, t);
        rep.check(
            format!(
                "{task}: quirk-merge reads {} of {} events",
                c.events, input.events
            ),
            c == ours,
        );
        for (row, name) in [
            (INFLATE_OURS, "our input layer"),
            (INFLATE_MINIZ, "miniz_oxide"),
        ] {
            let (t, c) = timed.next().context("no run")?;
            rep.add(&task, row, 0, c.events, t);
            rep.check(
                format!(
                    "{task}: {name} inflates {} of {} bytes",
                    c.events, input.bytes
                ),
                c.events == input.bytes,
            );
        }
        if have_gzip() {
            let t = child_time(&["gzip", "-dc"], &gz, repeats)?;
            rep.add(&task, GZIP_DC, 0, input.bytes, t);
        } else {
            eprintln!("NOTICE: no gzip program: the `gzip -dc` row is left out");
        }

        if format == Format::Lhe {
            continue;
        }
        // writing: the distinct events in memory, written in cycles to about the input's size
        let task = format!("write {fmt}");
        let k = (input.distinct as usize).min(MAX_DISTINCT_EVENTS);
        let (events, run) = first_events(path, k)?;
        let one_cycle = ours_write(format, &events, &run, 1, Counter::default())?.0;
        let cycles = size.div_ceil(one_cycle.max(1)).max(1);
        let n_w = cycles * events.len() as u64;
        // the hepmc2 crate's writer needs the events in its own form
        let hev = if format == Format::HepMC2 {
            let f = BufReader::new(File::open(path)?);
            hepmc2::Reader::new(f)
                .take(k)
                .collect::<Result<Vec<_>, _>>()
                .map_err(|e| anyhow!("hepmc2 crate: {e}"))?
        } else {
            Vec::new()
        };
        // ours, the floors and the crate's writer in turns (see best_of_rounds)
        let mut ours_f = || {
            let out = ours_write(format, &events, &run, cycles, sink())?;
            Ok(out.into_inner().map_err(|e| anyhow!("{e}"))?.0)
        };
        let mut floor_f = || Ok(floor_write(format, &events, cycles, true));
        let mut ryu_f = || Ok(floor_write(format, &events, cycles, false));
        let mut crate_f = || hepmc2_crate_write(&hev, cycles);
        let mut timed = if format == Format::HepMC2 {
            best_of_rounds(
                repeats,
                &mut [&mut ours_f, &mut floor_f, &mut ryu_f, &mut crate_f],
            )?
        } else {
            best_of_rounds(repeats, &mut [&mut ours_f, &mut floor_f, &mut ryu_f])?
        };
        let crate_timed = if format == Format::HepMC2 {
            timed.pop()
        } else {
            None
        };
        let mut timed = timed.into_iter();
        let (t, bytes) = timed.next().context("no run")?;
        rep.add(&task, OURS, n_w, bytes, t);
        let (t, fbytes) = timed.next().context("no run")?;
        rep.add(&task, FLOOR, n_w, fbytes, t);
        let (t, fbytes) = timed.next().context("no run")?;
        rep.add(&task, FLOOR_RYU, n_w, fbytes, t);
        if o.quick {
            let out = o.workdir.join(format!("ours.{fmt}"));
            ours_write(
                format,
                &events,
                &run,
                cycles,
                BufWriter::new(File::create(&out)?),
            )?
            .flush()?;
            let ok = check_round_trip(&out, &events, cycles);
            rep.check(
                format!("{task}: our output reads back to the same particles ({ok:?})"),
                ok.is_ok(),
            );
        }
        if let Some((t, b)) = crate_timed {
            rep.add(&task, "hepmc2 crate 0.7", hev.len() as u64 * cycles, b, t);
            if o.quick {
                let out = o.workdir.join(format!("ours.{fmt}"));
                let c = hepmc2_crate_read(&out)?;
                let want = ours_read(&out)?;
                rep.check(
                    format!("{task}: hepmc2 crate reads our output as {c:?}, quirk-merge {want:?}"),
                    c == want && c.events == n_w,
                );
            }
        }
        if o.python {
            let out = if o.quick {
                o.workdir.join(format!("pyhepmc.{fmt}"))
            } else {
                PathBuf::from("/dev/null")
            };
            let (t, c) = python(
                &script,
                &[
                    "write",
                    &path_s,
                    &k.to_string(),
                    &cycles.to_string(),
                    fmt,
                    path_str(&out)?,
                ],
                repeats,
            )?;
            // pyhepmc writes %.16e floats: its own byte count
            let b = if o.quick {
                std::fs::metadata(&out)?.len()
            } else {
                0
            };
            rep.add(&task, "pyhepmc 2.16", c.events, b, t);
            if o.quick {
                let theirs = ours_read(&out)?;
                rep.check(
                    format!(
                        "{task}: pyhepmc output reads back as {} events, {n_w} written",
                        theirs.events
                    ),
                    theirs.events == n_w,
                );
                let ours_out = o.workdir.join(format!("ours.{fmt}"));
                let (_, c) = python(&script, &["read", path_str(&ours_out)?, "hepmc", "1"], 1)?;
                let want = ours_read(&ours_out)?;
                rep.check(
                    format!("{task}: pyhepmc reads our output as {c:?}, quirk-merge {want:?}"),
                    c == want,
                );
            }
        }
    }

    if o.build_inputs || o.profile.is_some() {
        return Ok(());
    }
    let failed: Vec<_> = rep.checks.iter().filter(|c| !c.1).collect();
    if o.quick {
        for row in &rep.rows {
            eprintln!("ran: {} / {}", row.task, row.tool);
        }
        if failed.is_empty() {
            println!(
                "quirk-bench --quick: {} tool runs, {} checks: {} passed, 0 failed (no timings in quick mode)",
                rep.rows.len(),
                rep.checks.len(),
                rep.checks.len()
            );
            return Ok(());
        }
        bail!("{} of {} checks failed", failed.len(), rep.checks.len());
    }
    print_table(&rep, &o);
    ensure!(
        failed.is_empty(),
        "{} of {} consistency checks failed",
        failed.len(),
        rep.checks.len()
    );
    Ok(())
}

fn print_table(rep: &Report, o: &Opts) {
    println!();
    println!(
        "Machine: {}. Inputs >= {} MB each, page cache warm, best of {}.",
        machine_facts(),
        o.size_mb,
        o.repeats
    );
    println!("Rates from CPU time (user + system; the machine is shared), wall-time ratio in the last column.");
    println!();
    println!("| task | tool | events | MB | CPU s | wall s | MB/s | events/s | quirk-merge faster (CPU) | (wall) |");
    println!("|---|---|---:|---:|---:|---:|---:|---:|---:|---:|");
    for r in &rep.rows {
        let (mb, mbs) = if r.bytes > 0 {
            (
                format!("{:.1}", r.bytes as f64 / 1e6),
                format!("{:.0}", r.bytes as f64 / r.t.cpu / 1e6),
            )
        } else {
            ("-".into(), "-".into())
        };
        let evs = if r.events > 0 {
            format!("{:.0}", r.events as f64 / r.t.cpu)
        } else {
            "-".into()
        };
        let (rc, rw) = match (r.tool.as_str(), rep.speedup(r)) {
            (OURS, _) => ("1".into(), "1".into()),
            (_, Some((c, w))) => (format!("{c:.2}x"), format!("{w:.2}x")),
            _ => ("-".into(), "-".into()),
        };
        let events = if r.events > 0 {
            r.events.to_string()
        } else {
            "-".into()
        };
        println!(
            "| {} | {} | {events} | {mb} | {:.3} | {:.3} | {mbs} | {evs} | {rc} | {rw} |",
            r.task, r.tool, r.t.cpu, r.t.wall
        );
    }
    println!();
    println!("Targets (issue 5), from CPU time:");
    let target = |task: &str, tool: &str, min: f64, what: &str| {
        if let Some(r) = rep.get(task, tool) {
            if let Some((c, w)) = rep.speedup(r) {
                let ok = c >= min;
                println!(
                    "- {task}: {what} {c:.2}x (wall {w:.2}x), target >= {min}x: {}",
                    if ok { "PASS" } else { "MISS" }
                );
            }
        }
    };
    target(
        "read hepmc2",
        "hepmc2 crate 0.7",
        3.0,
        "quirk-merge vs hepmc2 crate",
    );
    target(
        "read hepmc2",
        "pyhepmc 2.16",
        10.0,
        "quirk-merge vs pyhepmc",
    );
    target(
        "read hepmc3",
        "pyhepmc 2.16",
        10.0,
        "quirk-merge vs pyhepmc",
    );
    target(
        "read lhe",
        "lhef crate 0.6",
        3.0,
        "quirk-merge vs lhef crate",
    );
    target("read lhe", "pylhe 2.1", 10.0, "quirk-merge vs pylhe");
    target(
        "write hepmc2",
        "hepmc2 crate 0.7",
        2.0,
        "quirk-merge vs hepmc2 crate writer",
    );
    target(
        "write hepmc2",
        "pyhepmc 2.16",
        5.0,
        "quirk-merge vs pyhepmc writer",
    );
    target(
        "write hepmc3",
        "pyhepmc 2.16",
        5.0,
        "quirk-merge vs pyhepmc writer",
    );
    for fmt in ["hepmc2", "hepmc3", "lhe"] {
        let task = format!("read {fmt}");
        if let (Some(ours), Some(cat)) = (rep.get(&task, OURS), rep.get(&task, CAT)) {
            let rate = ours.bytes as f64 / ours.t.cpu / 1e6;
            println!(
                "- {task}: {rate:.0} MB/s (aim 600: {}); {:.1}x the time of `cat` (CPU), {:.1}x (wall)",
                if rate >= 600.0 { "PASS" } else { "MISS" },
                ours.t.cpu / cat.t.cpu,
                ours.t.wall / cat.t.wall
            );
        }
        if let (Some(ours), Some(cat), Some(fl)) = (
            rep.get(&task, OURS),
            rep.get(&task, CAT),
            rep.get(&task, PARSE_FLOOR),
        ) {
            println!(
                "- {task}: {:.2}x the time of `cat` plus converting its numbers with fast-float2 (the reading floor, CPU), {:.2}x (wall)",
                ours.t.cpu / (cat.t.cpu + fl.t.cpu),
                ours.t.wall / (cat.t.wall + fl.t.wall)
            );
            if let Some(conv) = rep.get(&task, OUR_CONVERSION) {
                println!(
                    "- {task}: converting the numbers alone takes {:.0}% of our reading time (CPU) with our converter ({:.2}x the time fast-float2 takes), `cat` {:.0}%: the rest, {:.0}%, is finding the fields and building the events",
                    100.0 * conv.t.cpu / ours.t.cpu,
                    conv.t.cpu / fl.t.cpu,
                    100.0 * cat.t.cpu / ours.t.cpu,
                    100.0 * (1.0 - (conv.t.cpu + cat.t.cpu) / ours.t.cpu)
                );
            }
        }
        let task = format!("read {fmt}.gz");
        if let (Some(ours), Some(z), Some(m)) = (
            rep.get(&task, OURS),
            rep.get(&task, INFLATE_OURS),
            rep.get(&task, INFLATE_MINIZ),
        ) {
            println!(
                "- {task}: {:.0} MB/s of text; inflating alone takes {:.0}% of that time (CPU); our inflate (zlib-rs) is {:.2}x as fast as miniz_oxide, flate2's default backend",
                ours.bytes as f64 / ours.t.cpu / 1e6,
                100.0 * z.t.cpu / ours.t.cpu,
                m.t.cpu / z.t.cpu
            );
        }
        let task = format!("write {fmt}");
        if let (Some(ours), Some(fl)) = (rep.get(&task, OURS), rep.get(&task, FLOOR)) {
            let x = ours.t.cpu / fl.t.cpu;
            println!(
                "- {task}: {x:.2}x the formatting floor's time (CPU), {:.2}x (wall), target <= 1.5x: {}",
                ours.t.wall / fl.t.wall,
                if x <= 1.5 { "PASS" } else { "MISS" }
            );
        }
    }
    println!("- read hepmc3: no Rust crate reads HepMC3 Asciiv3 (the hepmc2 crate reads IO_GenEvent only): pyhepmc is the baseline.");
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::os::fd::AsRawFd;

    /// mincore's answer follows the page cache: none of a file once it is
    /// dropped from the cache, all of it once it is read again.
    #[test]
    fn residency_follows_the_page_cache() {
        let dir = std::env::temp_dir().join(format!("quirk-bench-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("resident.bin");
        let data = vec![b'x'; 4 << 20];
        {
            let mut f = File::create(&path).unwrap();
            f.write_all(&data).unwrap();
            f.sync_all().unwrap();
        }
        let f = File::open(&path).unwrap();
        // SAFETY: fadvise only changes the kernel's caching of an open file.
        let rc = unsafe { libc::posix_fadvise(f.as_raw_fd(), 0, 0, libc::POSIX_FADV_DONTNEED) };
        assert_eq!(rc, 0);
        let dropped = resident_share(&path).unwrap();
        assert!(dropped < 0.5, "{dropped} of a dropped file resident");
        assert_eq!(std::fs::read(&path).unwrap().len(), data.len());
        let read = resident_share(&path).unwrap();
        assert!(read > 0.999, "{read} of a file just read resident");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
