//! Cutting the events of a HepMC2, HepMC3 or LHE input into pieces of whole events,
//! without parsing them, so that several threads can parse the pieces.
//!
//! A piece starts at an event's first line (an `E` line as the readers see
//! it, [`e_line`]: in HepMC3 `E` and a blank at the line start, in HepMC2
//! also after blanks; in
//! LHE `<event` at a line start, indented or not, after a line ending in
//! `</event>` and blank lines) and ends before
//! the next piece's. Its bytes are followed by a copy of the next piece's
//! first line, so that a reader of the piece sees what follows its last event
//! exactly as a reader of the whole input would (a truncated HepMC2 event is
//! reported at that `E` line, as it would be). Lines are not counted here
//! (the readers of the pieces count them); the number of events of a piece,
//! when asked for, is a prediction from its boundary lines (a reader of the
//! piece counts them for certain).
//!
//! Where no split point comes within [`Splitter::max_piece`] bytes (one
//! event that large, or lines that are no event starts), the splitter gives
//! up ([`NoBoundary`]) and hands back what it read in front of the rest of
//! the input ([`Splitter::into_rest`]), for a reader that takes the input as
//! it comes; a splitter may go on after it ([`Splitter::resume`]).

use crate::io::text::is_space;
use memchr::memmem;
use std::io::{BufRead, Read};

/// How a split point is recognised.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Boundary {
    /// A line starting with `E` and a blank (HepMC3, whose reader takes no blanks before it).
    ELine,
    /// The same, also after blanks (HepMC2, whose reader takes them).
    IndentedELine,
    /// A line starting with `<event` (then `>` or a blank), after a line ending in `</event>`.
    Lhe,
}

/// No split point within this many bytes: the input cannot be split (an
/// event that large, or event lines the splitter does not recognise). The
/// default of [`Splitter::max_piece`].
pub const MAX_PIECE: usize = 64 << 20;

const READ_STEP: usize = 256 << 10;

/// Reads past the target while no split point is found: small, so that a
/// piece's buffer ends a little after its last event rather than up to a
/// whole [`READ_STEP`] beyond it (pieces in flight are most of the memory
/// with `--threads`), growing with what was read so that a large event is
/// still read in [`READ_STEP`]s.
fn step_past(filled: usize) -> usize {
    (filled / 16).clamp(16 << 10, READ_STEP)
}

/// A piece of an input: whole events, then the next piece's first line.
pub struct Piece {
    /// The piece's bytes `bytes[..len]`, the next piece's first line
    /// `bytes[len..end]`, then room (initialised, for reuse).
    pub bytes: Vec<u8>,
    /// Bytes of the piece's own lines.
    pub len: usize,
    /// End of the next piece's first line.
    pub end: usize,
    /// Events the piece holds, predicted from its boundary lines (0 unless counted).
    pub events: u64,
    /// The piece ends with the input (there is no next line after it).
    pub last: bool,
    /// What reading the input raised after the piece's bytes (last pieces only).
    pub read_error: Option<ReadError>,
}

/// A read error, kept so that it can be raised again: a piece may be parsed twice.
#[derive(Debug, Clone)]
pub struct ReadError {
    pub kind: std::io::ErrorKind,
    pub message: String,
}

impl ReadError {
    /// The error to raise (its message is the original's).
    pub fn to_io(&self) -> std::io::Error {
        std::io::Error::new(self.kind, self.message.clone())
    }
}

/// [`Splitter::next_piece`] found no split point within [`Splitter::max_piece`]
/// bytes: the rest of the input ([`Splitter::into_rest`]) is to be read as
/// it comes, by a reader that decides where its events end.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct NoBoundary;

/// What is left of an input: bytes already read from it and handed back
/// ([`Rest::unread`]), then the input itself. Splitters and the readers of
/// [`NoBoundary`] stretches read through it, and hand back what they read
/// ahead into it, so that the input stays one layer deep however often it
/// changes hands.
pub struct Rest {
    head: Vec<u8>,
    pos: usize,
    inner: Box<dyn Read + Send>,
}

impl Rest {
    /// All of `inner`.
    pub fn new(inner: Box<dyn Read + Send>) -> Self {
        Rest {
            head: Vec::new(),
            pos: 0,
            inner,
        }
    }

    /// Put `bytes` back in front of what is left (they were read from it).
    pub fn unread(&mut self, mut bytes: Vec<u8>) {
        if self.pos < self.head.len() {
            bytes.extend_from_slice(&self.head[self.pos..]);
        }
        self.head = bytes;
        self.pos = 0;
    }

    /// Bytes handed back and not read again yet.
    pub fn unread_len(&self) -> usize {
        self.head.len() - self.pos
    }

    /// Once the bytes handed back are read, their memory goes (a piece's worth of them).
    fn drop_read_head(&mut self) {
        if self.pos == self.head.len() && !self.head.is_empty() {
            self.head = Vec::new();
            self.pos = 0;
        }
    }
}

impl Read for Rest {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        if self.pos < self.head.len() {
            let n = buf.len().min(self.head.len() - self.pos);
            buf[..n].copy_from_slice(&self.head[self.pos..self.pos + n]);
            self.pos += n;
            self.drop_read_head();
            return Ok(n);
        }
        self.inner.read(buf)
    }
}

impl BufRead for Rest {
    fn fill_buf(&mut self) -> std::io::Result<&[u8]> {
        if self.pos == self.head.len() {
            // (the readers read blocks into buffers of their own: not the usual way)
            let mut block = vec![0; 64 << 10];
            let n = loop {
                match self.inner.read(&mut block) {
                    Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
                    r => break r?,
                }
            };
            block.truncate(n);
            self.head = block;
            self.pos = 0;
        }
        Ok(&self.head[self.pos..])
    }

    fn consume(&mut self, n: usize) {
        self.pos = (self.pos + n).min(self.head.len());
        self.drop_read_head();
    }
}

/// Cuts an input into [`Piece`]s.
pub struct Splitter {
    inner: Rest,
    boundary: Boundary,
    /// Bytes read and not yet handed out, `carry[..filled]`; they start at
    /// a line start. The rest of `carry` is initialised room for reads (it
    /// is not zeroed again for every read).
    carry: Vec<u8>,
    filled: usize,
    eof: bool,
    error: Option<ReadError>,
    done: bool,
    count: bool,
    /// See [`Splitter::max_piece`].
    max_piece: usize,
}

impl Splitter {
    /// Split what `inner` still holds (it starts at a line start); with
    /// `count`, predict the events of each piece.
    pub fn new(inner: Box<dyn Read + Send>, boundary: Boundary, count: bool) -> Self {
        Self::resume(Rest::new(inner), boundary, count)
    }

    /// [`Splitter::new`] on what is left of an input (it starts at a line start).
    pub fn resume(inner: Rest, boundary: Boundary, count: bool) -> Self {
        Splitter {
            inner,
            boundary,
            carry: Vec::new(),
            filled: 0,
            eof: false,
            error: None,
            done: false,
            count,
            max_piece: MAX_PIECE,
        }
    }

    /// Give up after `bytes` without a split point instead of [`MAX_PIECE`]
    /// (tests use less, so that their inputs are small).
    pub fn max_piece(mut self, bytes: usize) -> Self {
        self.max_piece = bytes;
        self
    }

    /// After [`NoBoundary`]: the rest of the input, the bytes read and not
    /// handed out in pieces first (they start at a line start).
    pub fn into_rest(mut self) -> Rest {
        let mut carry = std::mem::take(&mut self.carry);
        carry.truncate(self.filled);
        self.inner.unread(carry);
        self.inner
    }

    /// Read up to `n` more bytes into the carry; false at the end of input
    /// (or at a read error, kept for the last piece).
    fn read_more(&mut self, n: usize) -> bool {
        if self.eof {
            return false;
        }
        let old = self.filled;
        let need = old + n;
        if self.carry.len() < need {
            // growth by an eighth, not doubling: a piece's buffer is kept (and
            // reused) at the size it reached, and doubling would hold up to twice
            // that in every piece of the window; an eighth still bounds the copies
            // of a piece read on step by step (a large event) to a few times its size
            let cap = self.carry.capacity();
            if need > cap {
                self.carry
                    .reserve_exact(need.max(cap + cap / 8) - self.carry.len());
            }
            self.carry.resize(need, 0);
        }
        loop {
            match self.inner.read(&mut self.carry[old..old + n]) {
                Ok(0) => {
                    self.eof = true;
                    return false;
                }
                Ok(k) => {
                    self.filled += k;
                    return true;
                }
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
                Err(e) => {
                    self.eof = true;
                    self.error = Some(ReadError {
                        kind: e.kind(),
                        message: e.to_string(),
                    });
                    return false;
                }
            }
        }
    }

    /// The first split point at or after `from` (and after 0), if the carry shows one.
    fn find_split(&self, from: usize) -> Option<usize> {
        let carry = &self.carry[..self.filled];
        match self.boundary {
            Boundary::ELine | Boundary::IndentedELine => {
                let indented = self.boundary == Boundary::IndentedELine;
                let start = from.max(1) - 1;
                for i in memchr::memchr_iter(b'\n', carry.get(start..)?) {
                    let line = start + i + 1;
                    match e_line(&carry[line..], indented, false) {
                        Some(true) => return Some(line),
                        Some(false) => {}
                        None => return None, // decided by bytes not read yet
                    }
                }
                None
            }
            Boundary::Lhe => {
                // the tag may be indented (MadGraph 2.0 writes "  <event>"), and blank
                // lines may come between events
                let start = from.max(1);
                for i in memmem::find_iter(carry.get(start..)?, b"<event") {
                    let tag = start + i;
                    let Some(&b) = carry.get(tag + 6) else {
                        return None; // the tag's next byte is not read yet
                    };
                    if !is_tag_end(b) {
                        continue;
                    }
                    let Some(line) = line_start(carry, tag) else {
                        continue;
                    };
                    if line >= from
                        && line > 0
                        && carry[..line].trim_ascii_end().ends_with(b"</event>")
                    {
                        return Some(line);
                    }
                }
                None
            }
        }
    }

    /// Where to search for an `E` line again once more bytes are read, when
    /// [`Splitter::find_split`] found none from `from`: the start of the
    /// carry's last line if its bytes so far (a few blanks, perhaps then
    /// `E`) leave it open, else the end of the carry. (A line open after
    /// more than [`OPEN_LINE`] blanks is given up: the split point is only
    /// missed, the piece grows, and the search stays linear.)
    fn e_line_resume(&self, from: usize) -> usize {
        let carry = &self.carry[..self.filled];
        let start = from.max(1) - 1;
        let Some(i) = carry.get(start..).and_then(|c| memchr::memrchr(b'\n', c)) else {
            return self.filled.max(from);
        };
        let line = start + i + 1;
        let indented = self.boundary == Boundary::IndentedELine;
        if self.filled - line <= OPEN_LINE && e_line(&carry[line..], indented, false).is_none() {
            line
        } else {
            self.filled
        }
    }

    /// Events that start in `bytes` (a piece), by their first lines.
    fn count_events(&self, bytes: &[u8]) -> u64 {
        if !self.count {
            return 0;
        }
        match self.boundary {
            Boundary::ELine | Boundary::IndentedELine => {
                let indented = self.boundary == Boundary::IndentedELine;
                // (a piece ends at a line end, or with the input)
                let starts =
                    std::iter::once(0).chain(memchr::memchr_iter(b'\n', bytes).map(|i| i + 1));
                starts
                    .filter(|&line| {
                        line < bytes.len() && e_line(&bytes[line..], indented, true) == Some(true)
                    })
                    .count() as u64
            }
            Boundary::Lhe => memmem::find_iter(bytes, b"<event")
                .filter(|&i| {
                    bytes.get(i + 6).is_some_and(|&b| is_tag_end(b))
                        && line_start(bytes, i).is_some()
                })
                .count() as u64,
        }
    }

    /// The next piece of about `target` bytes or more (the buffer `spare` is
    /// reused for what follows it); `None` after the last piece.
    /// [`NoBoundary`] when no split point comes within
    /// [`Splitter::max_piece`] bytes (the piece is not cut, its bytes are
    /// kept for [`Splitter::into_rest`]).
    pub fn next_piece(
        &mut self,
        target: usize,
        mut spare: Vec<u8>,
    ) -> std::result::Result<Option<Piece>, NoBoundary> {
        if self.done {
            return Ok(None);
        }
        let mut from = target.max(1);
        // (reads of at most the bound, so that a bound lowered below a read is
        // met where it says: tests of events beyond it stay small)
        let step = READ_STEP.min(self.max_piece.max(1));
        while self.filled < from && self.read_more(step.max(from - self.filled)) {}
        loop {
            if let Some(at) = self.find_split(from) {
                // the next piece's first line, complete
                if let Some(nl) = memchr::memchr(b'\n', &self.carry[at..self.filled]) {
                    let end = at + nl + 1;
                    // what follows the piece starts the next carry (`spare` keeps its
                    // initialised length: only growth is zeroed)
                    let rest = self.filled - at;
                    if spare.len() < rest {
                        spare.resize(rest, 0);
                    }
                    spare[..rest].copy_from_slice(&self.carry[at..self.filled]);
                    let bytes = std::mem::replace(&mut self.carry, spare);
                    self.filled = rest;
                    return Ok(Some(Piece {
                        events: self.count_events(&bytes[..at]),
                        bytes,
                        len: at,
                        end,
                        last: false,
                        read_error: None,
                    }));
                }
                from = at; // found again once the rest of its line is read
            } else {
                // search again from a little before the bytes still to come
                // (E lines: from the start of the last line when what it
                // holds so far does not decide whether it is one)
                from = match self.boundary {
                    Boundary::Lhe => self.filled.saturating_sub(16).max(from),
                    Boundary::ELine | Boundary::IndentedELine => self.e_line_resume(from),
                };
            }
            if self.eof {
                self.done = true;
                let bytes = std::mem::take(&mut self.carry);
                let end = std::mem::take(&mut self.filled);
                return Ok(Some(Piece {
                    events: self.count_events(&bytes[..end]),
                    bytes,
                    len: end,
                    end,
                    last: true,
                    read_error: self.error.take(),
                }));
            }
            if self.filled > self.max_piece {
                // (never at the end of input: that is the last piece, above)
                return Err(NoBoundary);
            }
            self.read_more(step_past(self.filled).min(step));
        }
    }
}

/// Blanks before an `E` line's letter that [`Splitter::e_line_resume`] waits for.
const OPEN_LINE: usize = 4096;

/// Whether the line starting at `s[0]` is an event's `E` line as the HepMC
/// readers take it: `E` then a blank or the line's end, after blanks when
/// `indented` (HepMC2's reader trims them; HepMC3's does not). `None` when
/// `s` ends before that is decided, unless `complete` (the input ends there,
/// and so does the line). The blanks are those of [`is_space`], as the
/// readers' (`\r` among them: `E\r\n` is a line `E`).
///
/// ```
/// use quirk_merge::io::split::e_line;
/// assert_eq!(e_line(b"E 1 0 0\n", false, false), Some(true));
/// assert_eq!(e_line(b"  E\t1 0 0\n", true, false), Some(true));
/// assert_eq!(e_line(b"  E 1 0 0\n", false, false), Some(false));
/// assert_eq!(e_line(b"Ex\n", true, false), Some(false));
/// assert_eq!(e_line(b"   ", true, false), None);
/// assert_eq!(e_line(b"  E", true, true), Some(true));
/// ```
pub fn e_line(s: &[u8], indented: bool, complete: bool) -> Option<bool> {
    let mut i = 0;
    if indented {
        while s.get(i).is_some_and(|&b| is_space(b)) {
            i += 1;
        }
    }
    match s.get(i) {
        Some(b'E') => match s.get(i + 1) {
            Some(&b) => Some(b == b'\n' || is_space(b)),
            None => complete.then_some(true),
        },
        Some(_) => Some(false),
        None => complete.then_some(false),
    }
}

/// A byte that may follow a tag's name.
fn is_tag_end(b: u8) -> bool {
    matches!(b, b'>' | b' ' | b'\t' | b'\r' | b'\n')
}

/// The start of the line holding `s[at]` when only blanks come before it on the line.
fn line_start(s: &[u8], at: usize) -> Option<usize> {
    let mut k = at;
    while k > 0 {
        match s[k - 1] {
            b'\n' => return Some(k),
            b' ' | b'\t' | b'\r' | b'\x0c' => k -= 1,
            _ => return None,
        }
    }
    Some(0)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A reader that hands out at most `step` bytes per read.
    struct Trickle(Vec<u8>, usize, usize);
    impl Read for Trickle {
        fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
            let n = buf.len().min(self.2).min(self.0.len() - self.1);
            buf[..n].copy_from_slice(&self.0[self.1..self.1 + n]);
            self.1 += n;
            Ok(n)
        }
    }

    fn pieces(text: &[u8], boundary: Boundary, target: usize, step: usize) -> Vec<Piece> {
        let mut s = Splitter::new(Box::new(Trickle(text.to_vec(), 0, step)), boundary, true);
        let mut out = Vec::new();
        while let Some(p) = s.next_piece(target, Vec::new()).unwrap() {
            out.push(p);
        }
        out
    }

    #[test]
    fn pieces_cover_the_input_at_event_starts_with_the_next_line_after_them() {
        let mut text = Vec::new();
        for e in 0..50 {
            text.extend_from_slice(format!("E {e} 1 2\nN 1 \"w\"\n").as_bytes());
            for p in 0..(e % 7) {
                text.extend_from_slice(format!("P {p} 21 1.5 2.5 E 3\n").as_bytes());
            }
        }
        text.extend_from_slice(b"HepMC::IO_GenEvent-END_EVENT_LISTING\n");
        for target in [1, 10, 100, 1000, 1 << 20] {
            for step in [1, 7, 4096] {
                let ps = pieces(&text, Boundary::ELine, target, step);
                let mut joined = Vec::new();
                let mut events = 0;
                for (k, p) in ps.iter().enumerate() {
                    assert_eq!(p.last, k + 1 == ps.len());
                    let own = &p.bytes[..p.len];
                    if !p.last {
                        let next = &p.bytes[p.len..p.end];
                        assert!(next.starts_with(b"E ") && next.ends_with(b"\n"));
                        assert_eq!(next.iter().filter(|&&b| b == b'\n').count(), 1);
                        assert!(own.len() >= target);
                    } else {
                        assert_eq!(p.end, p.len);
                    }
                    assert!(own.starts_with(b"E "));
                    events += p.events;
                    joined.extend_from_slice(own);
                }
                assert_eq!(joined, text, "target {target} step {step}");
                assert_eq!(events, 50);
            }
        }
    }

    /// HepMC2's reader takes an `E` line after blanks, HepMC3's does not:
    /// HepMC2 pieces start at indented `E` lines too (a file whose every `E`
    /// line is indented is cut as any other, not refused for want of a
    /// boundary), HepMC3 pieces never do (the line is an error there, which
    /// its reader must meet inside the event before it, as in one piece).
    /// Both take a tab after the `E`, and count what they cut at.
    #[test]
    fn hepmc2_pieces_start_at_indented_e_lines_hepmc3_pieces_do_not() {
        let mut text = Vec::new();
        for (e, lead) in ["", "  ", "", "\t", &" ".repeat(300), " \x0b"]
            .iter()
            .enumerate()
        {
            text.extend_from_slice(format!("{lead}E\t{e} 1 2\nP {e} 21 1.5\nP 7 E 3\n").as_bytes());
        }
        for step in [1, 3, 4096] {
            let ps = pieces(&text, Boundary::IndentedELine, 1, step);
            assert_eq!(ps.len(), 6, "step {step}");
            assert!(ps.iter().all(|p| p.events == 1));
            for p in &ps {
                let own = &p.bytes[..p.len];
                let blanks = own.iter().take_while(|&&b| is_space(b)).count();
                assert!(own[blanks..].starts_with(b"E\t"), "{own:?}");
            }
            let qs = pieces(&text, Boundary::ELine, 1, step);
            assert_eq!(qs.len(), 2, "step {step}");
            assert_eq!(qs.iter().map(|q| q.events).collect::<Vec<_>>(), [1, 1]);
            assert!(qs[1].bytes.starts_with(b"E\t2 "));
        }
        // every E line indented, far beyond the most a piece may hold before a boundary
        struct Indented(u64);
        impl Read for Indented {
            fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
                let line = format!("  E {} -1 -1 -1 -1 0 0 0 0 0 0 0\n", self.0);
                self.0 += 1;
                let n = line.len().min(buf.len());
                buf[..n].copy_from_slice(&line.as_bytes()[..n]);
                Ok(n)
            }
        }
        let mut s = Splitter::new(Box::new(Indented(0)), Boundary::IndentedELine, false);
        for _ in 0..3 {
            let p = s.next_piece(MAX_PIECE / 2, Vec::new()).unwrap().unwrap();
            assert!(p.len >= MAX_PIECE / 2 && p.len < MAX_PIECE / 2 + 100);
        }
    }

    #[test]
    fn lhe_pieces_start_only_after_a_closed_event() {
        let text = b"<event>\n1 2\n</event>\n<!--\n<event>\n-->\n<event x='1'>\n3\n</event>\r\n<event>\n4\n</event>\n<eventgroup>\n</LesHouchesEvents>\n";
        let ps = pieces(text, Boundary::Lhe, 1, 3);
        // indented tags and blank lines between events (MadGraph 2.0, hand-edited files)
        let indented =
            b"  <event>\n1\n  </event>\n\n  <event>\n2\n  </event>\n\t<event x='1'>\n3\n</event>\n";
        let qs = pieces(indented, Boundary::Lhe, 1, 2);
        assert_eq!(qs.len(), 3);
        assert_eq!(&qs[0].bytes[qs[0].len..qs[0].end], b"  <event>\n");
        assert!(qs[2].bytes.starts_with(b"\t<event x='1'>"));
        assert_eq!(qs.iter().map(|q| q.events).collect::<Vec<_>>(), [1, 1, 1]);
        let starts: Vec<&[u8]> = ps.iter().map(|p| &p.bytes[..p.len.min(12)]).collect();
        assert_eq!(ps.len(), 2, "{starts:?}");
        assert!(ps[0].bytes[..ps[0].len].ends_with(b"</event>\r\n"));
        assert_eq!(&ps[0].bytes[ps[0].len..ps[0].end], b"<event>\n");
        assert!(ps[1].bytes.starts_with(b"<event>\n4"));
        // the tag inside the comment is counted (a prediction the reader corrects)
        assert_eq!(ps[0].events, 3);
        assert_eq!(ps[1].events, 1);
    }

    /// A piece's buffer ends a little after its last event, not a whole
    /// read step beyond it: the pieces in flight are most of the memory that
    /// `--threads` uses.
    #[test]
    fn pieces_are_read_little_beyond_their_target() {
        let mut text = Vec::new();
        for i in 0..100_000 {
            text.extend_from_slice(
                format!("E {i}\nP 1 2 3 4 5 6 7 8 9 10 11 12 13 14\n").as_bytes(),
            );
        }
        let target = 1 << 20;
        let mut s = Splitter::new(Box::new(std::io::Cursor::new(text)), Boundary::ELine, false);
        for _ in 0..3 {
            let p = s.next_piece(target, Vec::new()).unwrap().unwrap();
            assert!(
                !p.last && p.len >= target && p.len < target + 100,
                "{}",
                p.len
            );
            assert!(
                p.bytes.len() <= target + (80 << 10),
                "a piece of {} read {} bytes",
                p.len,
                p.bytes.len()
            );
        }
    }

    #[test]
    fn read_errors_end_the_last_piece() {
        struct Fails(bool);
        impl Read for Fails {
            fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
                if std::mem::replace(&mut self.0, true) {
                    return Err(std::io::Error::other("disk on fire"));
                }
                buf[..6].copy_from_slice(b"E 1\nP ");
                Ok(6)
            }
        }
        let mut s = Splitter::new(Box::new(Fails(false)), Boundary::ELine, true);
        let p = s.next_piece(1 << 20, Vec::new()).unwrap().unwrap();
        assert!(p.last && &p.bytes[..p.end] == b"E 1\nP " && p.events == 1);
        assert_eq!(p.read_error.unwrap().to_io().to_string(), "disk on fire");
        assert!(s.next_piece(1, Vec::new()).unwrap().is_none());
    }

    /// No split point within the bound (an event of 30 kB here, pieces of at
    /// most 10 kB): nothing is cut, and the rest of the input comes back
    /// whole, what the splitter read in front; a reader of it hands back
    /// what it read ahead, and a splitter goes on from there.
    #[test]
    fn no_boundary_hands_back_the_rest_of_the_input() {
        let mut text = b"E 1\nP 1\n".to_vec();
        for _ in 0..5000 {
            text.extend_from_slice(b"P 2 3\n");
        }
        let first = text.len();
        text.extend_from_slice(b"E 2\nP 3\nE 3\nP 4\n");
        let split = |step: usize| {
            let input = Box::new(Trickle(text.clone(), 0, step));
            let mut s = Splitter::new(input, Boundary::ELine, true).max_piece(10_000);
            assert_eq!(s.next_piece(1, Vec::new()).err(), Some(NoBoundary));
            s.into_rest()
        };
        // (reads of fewer bytes than the event: a read that holds it and the
        // next line finds the boundary, bound or not)
        for step in [1, 7, 4096] {
            let mut rest = split(step);
            assert!(rest.unread_len() > 10_000, "step {step}");
            let mut all = Vec::new();
            rest.read_to_end(&mut all).unwrap();
            assert!(all == text, "step {step}");

            let mut rest = split(step);
            let mut read = vec![0; first + 3];
            rest.read_exact(&mut read).unwrap();
            assert_eq!(&read[first..], b"E 2");
            rest.unread(read[first..].to_vec());
            let mut s = Splitter::resume(rest, Boundary::ELine, true);
            let p = s.next_piece(1, Vec::new()).unwrap().unwrap();
            assert_eq!(&p.bytes[..p.end], b"E 2\nP 3\nE 3\n");
            assert_eq!((p.len, p.events, p.last), (8, 1, false));
            let p = s.next_piece(1, Vec::new()).unwrap().unwrap();
            assert_eq!(&p.bytes[..p.end], b"E 3\nP 4\n");
            assert!(p.last);
            assert!(s.next_piece(1, Vec::new()).unwrap().is_none());
        }
        // read as a buffered reader
        let mut rest = split(4096);
        let mut lines = 0;
        let mut line = String::new();
        while std::io::BufRead::read_line(&mut rest, &mut line).unwrap() > 0 {
            lines += 1;
        }
        assert_eq!(lines, 5006);
    }
}
