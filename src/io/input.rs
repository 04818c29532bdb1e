//! Opening inputs: files or standard input (`-`), gzip detected from the
//! magic bytes (multi-member streams read to the end; zero bytes after the
//! last member, tape or block padding, end the input as they do for gzip),
//! and the event format detected from the content.

use crate::error::{Error, Result};
use std::fs::File;
use std::io::{self, BufRead, BufReader, Read};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;

/// Counts the bytes read from the raw (possibly compressed) stream, for progress bars.
struct Counting<R> {
    inner: R,
    count: Arc<AtomicU64>,
}

impl<R: Read> Read for Counting<R> {
    fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        let n = self.inner.read(buf)?;
        self.count.fetch_add(n as u64, Ordering::Relaxed);
        Ok(n)
    }
}

/// A multi-member gzip stream, decompressed: the members one after another,
/// as `flate2::bufread::MultiGzDecoder` reads them, except that zero bytes
/// after a complete member end the stream, as gzip, zcat and Python's gzip
/// module take them (padding left by tape or block copies; MultiGzDecoder
/// refuses them as an invalid header, after all the data). Any other bytes
/// there are an error: a member's header, or not gzip.
struct Members<R: BufRead> {
    /// The member being read; `None` at the end of the stream.
    member: Option<flate2::bufread::GzDecoder<R>>,
}

impl<R: BufRead> Members<R> {
    fn new(inner: R) -> Self {
        Members {
            member: Some(flate2::bufread::GzDecoder::new(inner)),
        }
    }
}

impl<R: BufRead> Read for Members<R> {
    fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        loop {
            let Some(member) = self.member.as_mut() else {
                return Ok(0);
            };
            let n = member.read(buf)?;
            if n > 0 || buf.is_empty() {
                return Ok(n);
            }
            // the member is complete (its trailer checked): what follows it?
            let Some(mut inner) = self.member.take().map(|m| m.into_inner()) else {
                return Ok(0);
            };
            let next = inner.fill_buf()?;
            if next.is_empty() {
                return Ok(0);
            }
            if next[0] == 0 {
                return zero_padding(&mut inner).map(|()| 0);
            }
            self.member = Some(flate2::bufread::GzDecoder::new(inner));
        }
    }
}

/// Read `inner` to its end, which must hold only zero bytes.
fn zero_padding(inner: &mut impl BufRead) -> io::Result<()> {
    loop {
        let bytes = match inner.fill_buf() {
            Ok(b) => b,
            Err(e) if e.kind() == io::ErrorKind::Interrupted => continue,
            Err(e) => return Err(e),
        };
        if bytes.is_empty() {
            return Ok(());
        }
        if bytes.iter().any(|&b| b != 0) {
            return Err(io::Error::new(
                io::ErrorKind::InvalidData,
                "invalid gzip header: bytes other than zero padding after the last gzip member",
            ));
        }
        let n = bytes.len();
        inner.consume(n);
    }
}

/// Buffer size of input readers: large enough for format detection and for
/// reading near disk speed.
pub const INPUT_BUFFER: usize = 256 << 10;

/// An opened input stream with its name and, when known, its size on disk.
pub struct Input {
    /// The buffered, decompressed stream.
    pub reader: Box<dyn BufRead + Send>,
    /// The name given by the user.
    pub name: String,
    /// Size of the file on disk (compressed size for gzip), when known.
    pub size: Option<u64>,
    /// True when the stream is gzip-compressed.
    pub gzip: bool,
    /// Bytes read so far from the file itself (compressed bytes for gzip).
    pub bytes_read: Arc<AtomicU64>,
}

/// Open `path` (`-` is standard input), decompressing gzip when the content starts with its magic bytes.
pub fn open(path: &str) -> Result<Input> {
    let (raw, size): (Box<dyn Read + Send>, Option<u64>) = if path == "-" {
        (Box::new(io::stdin()), None)
    } else {
        let f = File::open(path).map_err(|e| Error::io(path, e))?;
        let meta = f.metadata().map_err(|e| Error::io(path, e))?;
        if meta.is_dir() {
            return Err(Error::io(path, io::Error::other("is a directory")));
        }
        let size = meta.is_file().then_some(meta.len());
        (Box::new(f), size)
    };
    from_reader(raw, path, size)
}

/// Wrap any reader: detect gzip and buffer it.
pub fn from_reader(raw: Box<dyn Read + Send>, name: &str, size: Option<u64>) -> Result<Input> {
    let bytes_read = Arc::new(AtomicU64::new(0));
    let raw = Counting {
        inner: raw,
        count: bytes_read.clone(),
    };
    // Read the two magic bytes however the input delivers them (a pipe may give one
    // byte at a time), then put them back in front of the rest.
    let mut raw = raw;
    let mut magic = Vec::with_capacity(2);
    (&mut raw)
        .take(2)
        .read_to_end(&mut magic)
        .map_err(|e| Error::io(name, e))?;
    let gzip = magic == [0x1f, 0x8b];
    let buffered = BufReader::with_capacity(INPUT_BUFFER, io::Cursor::new(magic).chain(raw));
    let reader: Box<dyn BufRead + Send> = if gzip {
        let dec = Members::new(buffered);
        Box::new(BufReader::with_capacity(INPUT_BUFFER, dec))
    } else {
        Box::new(buffered)
    };
    Ok(Input {
        reader,
        name: name.to_string(),
        size,
        gzip,
        bytes_read,
    })
}

impl Input {
    /// The first `n` bytes of the (decompressed) stream, or all of it when it
    /// is shorter, without consuming them. Reads as often as needed: a pipe
    /// from a generator may deliver its first line alone, and format
    /// detection must see more than that.
    pub fn peek(&mut self, n: usize) -> io::Result<&[u8]> {
        self.peek_until(n, |_| false)
    }

    /// Like [`Input::peek`], but stop reading as soon as `enough` holds for
    /// the bytes seen (so a slow producer is not waited for longer than needed).
    pub fn peek_until(&mut self, n: usize, enough: impl Fn(&[u8]) -> bool) -> io::Result<&[u8]> {
        let have = loop {
            match self.reader.fill_buf() {
                Ok(b) if b.len() >= n || enough(b) => return self.reader.fill_buf(),
                Ok(b) => break b.len(),
                Err(e) if e.kind() == io::ErrorKind::Interrupted => continue,
                Err(e) => return Err(e),
            }
        };
        if have == 0 {
            return Ok(&[]);
        }
        let mut rest = std::mem::replace(&mut self.reader, Box::new(io::empty()));
        let mut head = Vec::with_capacity(n);
        let result = loop {
            let chunk = match rest.fill_buf() {
                Ok(c) => c,
                Err(e) if e.kind() == io::ErrorKind::Interrupted => continue,
                Err(e) => break Err(e),
            };
            if chunk.is_empty() {
                break Ok(());
            }
            let take = chunk.len().min(n - head.len());
            head.extend_from_slice(&chunk[..take]);
            rest.consume(take);
            if head.len() >= n || enough(&head) {
                break Ok(());
            }
        };
        // Put what was read back in front of the rest, also on an error (the
        // caller reports it; nothing is lost).
        self.reader = Box::new(io::Cursor::new(head).chain(rest));
        result?;
        self.reader.fill_buf()
    }
}

/// True when `head` shows the marker that settles its event format (the
/// HepMC start lines, the LHE root tag).
fn has_format_marker(head: &[u8]) -> bool {
    [
        &b"HepMC::Asciiv3-START_EVENT_LISTING"[..],
        b"HepMC::GenEvent-START_EVENT_LISTING",
        b"HepMC::IO_GenEvent-START_EVENT_LISTING",
        b"<LesHouchesEvents",
    ]
    .iter()
    .any(|m| memchr::memmem::find(head, m).is_some())
}

/// Peek at the start of a buffered stream: what one fill of its buffer gives
/// (at most the buffer, fewer when the underlying read returned a short
/// chunk, as pipes do; `n` is not enforced). Does not consume. Use
/// [`Input::peek`] to see a given number of bytes.
pub fn fill_at_least<R: BufRead + ?Sized>(r: &mut R, n: usize) -> io::Result<&[u8]> {
    // BufReader returns what it has; one fill is enough for n well below its capacity
    // unless the underlying read returned a short chunk (pipes). We cannot
    // re-fill a BufReader without consuming, so callers use small n.
    let _ = n;
    loop {
        match r.fill_buf() {
            Ok(_) => break,
            Err(e) if e.kind() == io::ErrorKind::Interrupted => continue,
            Err(e) => return Err(e),
        }
    }
    r.fill_buf()
}

/// The event file formats.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Format {
    /// Les Houches Event file.
    Lhe,
    /// HepMC2 IO_GenEvent.
    HepMC2,
    /// HepMC3 Asciiv3.
    HepMC3,
    /// JSON Lines dump of the event model (output only).
    Jsonl,
    /// LHC Olympics text (root2lhco).
    Lhco,
}

impl Format {
    /// The name used on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Format::Lhe => "lhe",
            Format::HepMC2 => "hepmc2",
            Format::HepMC3 => "hepmc3",
            Format::Jsonl => "jsonl",
            Format::Lhco => "lhco",
        }
    }

    /// Parse a command-line name.
    pub fn from_name(s: &str) -> Option<Format> {
        Some(match s.to_ascii_lowercase().as_str() {
            "lhe" | "lhef" => Format::Lhe,
            "hepmc2" | "hepmc" | "io_genevent" => Format::HepMC2,
            "hepmc3" | "asciiv3" => Format::HepMC3,
            "jsonl" | "json" => Format::Jsonl,
            "lhco" => Format::Lhco,
            _ => return None,
        })
    }

    /// Guess an output format from a file name (`.lhe`, `.hepmc3`, `.hepmc2`, `.hepmc`, `.jsonl`, optionally `.gz`).
    pub fn from_extension(path: &str) -> Option<Format> {
        let p = path
            .strip_suffix(".gz")
            .unwrap_or(path)
            .to_ascii_lowercase();
        let ext = p.rsplit('.').next()?;
        Some(match ext {
            "lhe" | "lhef" => Format::Lhe,
            "hepmc3" => Format::HepMC3,
            "hepmc2" | "hepmc" | "hep" => Format::HepMC2,
            "jsonl" | "json" => Format::Jsonl,
            "lhco" => Format::Lhco,
            _ => return None,
        })
    }
}

impl std::fmt::Display for Format {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Detect the event format from the first bytes of a (decompressed) stream.
///
/// Looks for the HepMC listing markers and the LHE root tag in the first
/// buffer; leading blank lines, comments and an `<?xml?>` line are skipped.
///
/// ```
/// use quirk_merge::io::input::{detect, Format};
/// assert_eq!(detect(b"\nHepMC::Version 2.06.09\nHepMC::IO_GenEvent-START_EVENT_LISTING\n"), Some(Format::HepMC2));
/// assert_eq!(detect(b"<?xml version=\"1.0\"?>\n<LesHouchesEvents version=\"3.0\">"), Some(Format::Lhe));
/// ```
pub fn detect(head: &[u8]) -> Option<Format> {
    let find = |needle: &[u8]| memchr::memmem::find(head, needle);
    let asciiv3 = find(b"HepMC::Asciiv3-START_EVENT_LISTING")
        .or(find(b"HepMC::GenEvent-START_EVENT_LISTING"));
    let genevent = find(b"HepMC::IO_GenEvent-START_EVENT_LISTING");
    let lhe = find(b"<LesHouchesEvents");
    let mut best: Option<(usize, Format)> = None;
    for (pos, f) in [
        (asciiv3, Format::HepMC3),
        (genevent, Format::HepMC2),
        (lhe, Format::Lhe),
    ] {
        if let Some(p) = pos {
            if best.is_none_or(|(b, _)| p < b) {
                best = Some((p, f));
            }
        }
    }
    if let Some((_, f)) = best {
        return Some(f);
    }
    // Headerless streams: judge by the first significant line.
    let first = head
        .split(|&b| b == b'\n')
        .map(|l| l.trim_ascii())
        .find(|l| !l.is_empty())?;
    if first.starts_with(b"HepMC::Version") {
        // version line alone: decide on the major version number
        let v = first[14..].trim_ascii();
        return Some(if v.starts_with(b"3") {
            Format::HepMC3
        } else {
            Format::HepMC2
        });
    }
    if first.starts_with(b"E ") {
        return Some(Format::HepMC2);
    }
    if first.starts_with(b"#") && (head.windows(3).any(|w| w == b"\n0 ")) {
        return Some(Format::Lhco);
    }
    if first.starts_with(b"0 ") {
        return Some(Format::Lhco);
    }
    None
}

/// Open `path` and detect its format. Errors name the file when the format is not recognised.
pub fn open_detect(path: &str) -> Result<(Input, Format)> {
    let mut input = open(path)?;
    let gzip = input.gzip;
    let head = input
        .peek_until(4096, has_format_marker)
        .map_err(|e| first_read_error(path, gzip, e))?;
    match detect(head) {
        Some(f) => Ok((input, f)),
        None => {
            if head.is_empty() {
                Err(Error::UnknownFormat {
                    path: path.to_string(),
                    message: "the input is empty".into(),
                })
            } else {
                let first = head.split(|&b| b == b'\n').next().unwrap_or(head);
                Err(Error::UnknownFormat {
                    path: path.to_string(),
                    message: format!(
                        "expected LHE (<LesHouchesEvents>), HepMC2 (IO_GenEvent) or HepMC3 (Asciiv3); the first line is '{}'",
                        super::text::show(first)
                    ),
                })
            }
        }
    }
}

/// The error of the first read of an input. For gzip, an error that is not
/// the operating system's is the decoder's (a cut or corrupt gzip header or
/// stream): bad input at line 1, as the readers report it later in the file.
pub(crate) fn first_read_error(path: &str, gzip: bool, e: io::Error) -> Error {
    if gzip && e.raw_os_error().is_none() {
        Error::Parse {
            pos: crate::error::Position {
                source: path.into(),
                line: 1,
                event: 0,
            },
            message: format!("read error: corrupt or truncated gzip stream: {e}"),
        }
    } else {
        Error::io(path, e)
    }
}

/// Count the events of a file quickly, without parsing them: lines that
/// start an event (in HepMC the `E` lines as the readers take them,
/// [`super::split::e_line`]: `E` and a blank, in HepMC2 also after blanks;
/// for LHE see [`crate::io::lhe::reader::count_events`]). Used to split a
/// file into chunks when its event count is not known in advance; the readers
/// decide what an event is, this scan only has to agree on valid files, and
/// never count fewer than a reader reads (the last chunk would lose them).
pub fn count_events(path: &str) -> Result<u64> {
    let (mut input, format) = open_detect(path)?;
    if format == Format::Lhe {
        return crate::io::lhe::reader::count_events(input.reader, path);
    }
    count_e_lines(&mut *input.reader, path, format == Format::HepMC2)
}

/// The `E` lines of a HepMC stream ([`super::split::e_line`]; `indented`:
/// HepMC2, whose reader takes blanks before the letter), whatever the
/// reads cut: a line start that the bytes read so far leave open is carried
/// over as what decides it (nothing or blanks so far, or `E`).
fn count_e_lines(reader: &mut dyn BufRead, path: &str, indented: bool) -> Result<u64> {
    use super::split::e_line;
    let mut count = 0u64;
    // at an open line start: what of it was read (`None`: inside a line already decided)
    let mut open: Option<&'static [u8]> = Some(b"");
    loop {
        let buf = match reader.fill_buf() {
            Ok(b) => b,
            Err(e) if e.kind() == io::ErrorKind::Interrupted => continue,
            Err(e) => return Err(Error::io(path, e)),
        };
        if buf.is_empty() {
            break;
        }
        let n = buf.len();
        let mut pos = 0;
        while pos < n {
            if let Some(head) = open {
                let decided = if head.is_empty() {
                    e_line(&buf[pos..], indented, false)
                } else {
                    // `E` ended the last read: its next byte decides
                    Some(buf[pos] == b'\n' || super::text::is_space(buf[pos]))
                };
                match decided {
                    Some(yes) => {
                        count += u64::from(yes);
                        open = None;
                    }
                    None => {
                        // only blanks to the end of the read, perhaps then `E`
                        open = Some(if buf[n - 1] == b'E' { b"E" } else { b"" });
                        break;
                    }
                }
            }
            match memchr::memchr(b'\n', &buf[pos..]) {
                Some(i) => {
                    pos += i + 1;
                    open = Some(b"");
                }
                None => pos = n,
            }
        }
        reader.consume(n);
    }
    if open == Some(b"E") {
        count += 1; // the last line, `E` alone
    }
    Ok(count)
}

/// The events `[start, end)` of chunk `i` of `n` (1-based) out of `total`:
/// contiguous shares `floor((i-1) total / n) .. floor(i total / n)`, so every
/// event belongs to exactly one chunk and the chunks are in order.
pub fn chunk_range(i: u64, n: u64, total: u64) -> (u64, u64) {
    let share = |k: u64| ((k as u128 * total as u128) / n as u128) as u64;
    (share(i - 1), share(i))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Zero bytes after the last gzip member (tape or block padding) end the
    /// input, as for gzip and Python's gzip (MultiGzDecoder refused them as
    /// an invalid header, and the conversion failed after all the data);
    /// other bytes after a member, or after the padding, stay an error.
    #[test]
    fn zero_padding_after_the_last_gzip_member_ends_the_input() {
        use std::io::Write;
        let member = |text: &str| {
            let mut enc = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast());
            enc.write_all(text.as_bytes()).unwrap();
            enc.finish().unwrap()
        };
        let read = |bytes: Vec<u8>| -> io::Result<String> {
            let mut input = from_reader(Box::new(io::Cursor::new(bytes)), "in.gz", None).unwrap();
            assert!(input.gzip);
            let mut out = String::new();
            input.reader.read_to_string(&mut out).map(|_| out)
        };
        let two = [member("first\n"), member("second\n")].concat();
        assert_eq!(read(two.clone()).unwrap(), "first\nsecond\n");
        for zeros in [1, 512, 300_000] {
            let padded = [two.clone(), vec![0; zeros]].concat();
            assert_eq!(read(padded).unwrap(), "first\nsecond\n", "{zeros} zeros");
        }
        for tail in [&b"x"[..], b"not gzip at all", b"\x1f\x8b", b"\0\0\0x"] {
            let bad = [two.clone(), tail.to_vec()].concat();
            let e = read(bad).expect_err(&format!("{tail:?}"));
            assert!(
                tail[0] != 0 || e.to_string().contains("zero padding"),
                "{e}"
            );
        }
    }

    /// The counter behind `--chunk` finds the events the readers read,
    /// however the reads cut the lines: HepMC2 `E` lines indented (by a
    /// long run of blanks too), followed by a tab or alone at the end;
    /// HepMC3 `E` lines followed by a tab. (It took only lines starting
    /// with `E ` and lost the others' events.)
    #[test]
    fn e_lines_are_counted_as_the_readers_read_them() {
        let empty = |e: u64| format!("E {e} -1 -1 -1 -1 0 0 0 0 0 0 0");
        let mut h2 =
            String::from("HepMC::Version 2.06.09\nHepMC::IO_GenEvent-START_EVENT_LISTING\n");
        for (e, lead) in ["", " ", "\t", &" ".repeat(300), "\x0b \r"]
            .iter()
            .enumerate()
        {
            h2.push_str(&format!(
                "{lead}{}\n",
                empty(e as u64).replacen(' ', "\t", 1)
            ));
            h2.push_str(&format!("{lead}{}\n\n", empty(10 + e as u64)));
        }
        h2.push_str("  E 99 -1 -1 -1 -1 0 0 0 0 0 0 0\r\nHepMC::IO_GenEvent-END_EVENT_LISTING\n");
        let h3 = "HepMC::Version 3.02.06\nHepMC::Asciiv3-START_EVENT_LISTING\n\
                  E 1 0 0\nU GEV MM\nE\t2 0 0\nE 3 0 0\r\n\nE\t\t4 0 0\nHepMC::Asciiv3-END_EVENT_LISTING\n";
        for (text, indented, events) in [(h2.as_str(), true, 11u64), (h3, false, 4)] {
            let mut read = 0;
            let mut event = crate::Event::new();
            if indented {
                let mut r = crate::io::hepmc2::Reader::new(text.as_bytes(), "t").unwrap();
                while r.read_event(&mut event).unwrap() {
                    read += 1;
                }
            } else {
                let mut r = crate::io::hepmc3::Reader::new(text.as_bytes(), "t").unwrap();
                while r.read_event(&mut event).unwrap() {
                    read += 1;
                }
            }
            assert_eq!(read, events);
            for capacity in [1, 2, 3, 7, 64, 1 << 16] {
                let mut r = BufReader::with_capacity(capacity, text.as_bytes());
                assert_eq!(
                    count_e_lines(&mut r, "t", indented).unwrap(),
                    events,
                    "reads of {capacity} bytes"
                );
            }
        }
        // the last line `E` alone, cut from its blanks by a read
        let mut r = BufReader::with_capacity(2, &b"  E"[..]);
        assert_eq!(count_e_lines(&mut r, "t", true).unwrap(), 1);
        let mut r = BufReader::with_capacity(2, &b"  Ex\n \n"[..]);
        assert_eq!(count_e_lines(&mut r, "t", true).unwrap(), 0);
    }
}
