//! Line-oriented reading shared by every text reader: a line reader that
//! counts lines, bounds line length and can push one line back; a
//! whitespace tokenizer; fast, strict number parsing with positioned errors.

use crate::error::{Error, Position, Result};
use std::io::BufRead;
use std::sync::Arc;

/// Lines longer than this are an error rather than an unbounded allocation.
pub const MAX_LINE_LEN: usize = 64 << 20;

/// The line buffer's size. Reads ask for at least [`READ_AT_LEAST`] bytes, as
/// much as the input's `BufReader` holds, so that it hands them over without
/// copying them into its own buffer first.
const LINE_BUFFER: usize = 1 << 20;
const READ_AT_LEAST: usize = crate::io::input::INPUT_BUFFER;

/// A piece of a larger input for a reader to read on its own
/// ([`LineReader::reset_fragment`]): it starts at a line start, `line` lines
/// into the input; `bytes[..len]` is the piece, `bytes[len..end]` the next
/// piece's first line (seen, never started on), and after `end` comes
/// `read_error` if the input raised one there, else the end of input.
pub struct Fragment {
    pub bytes: Vec<u8>,
    pub len: usize,
    pub end: usize,
    pub line: u64,
    pub read_error: Option<std::io::Error>,
}

/// Reads lines from a buffer of its own, filled in large reads; a line is a
/// slice of that buffer, never copied (only a line that crosses the end of
/// the buffer is moved to its start). Counts lines, bounds line length, can
/// push one line back, strips `\n` and every `\r` before it.
pub struct LineReader<R> {
    inner: R,
    buf: Vec<u8>,
    /// Unread bytes are `buf[pos..end]`; `buf[pos..scanned]` holds no `\n`.
    pos: usize,
    end: usize,
    scanned: usize,
    /// The current line: `buf[line_start..line_end]`.
    line_start: usize,
    line_end: usize,
    line: u64,
    pushed_back: bool,
    /// The inner reader is exhausted.
    eof: bool,
    terminated: bool,
    source: Arc<str>,
    /// Event number used in error positions (set by the format reader).
    pub event: u64,
    /// A read error met after the bytes in the buffer (fragments: see
    /// [`LineReader::reset_fragment`]), raised where the input would raise it.
    pending_error: Option<std::io::Error>,
    /// Lines starting here belong to the next piece (fragments only).
    fragment_len: usize,
    newline: NewlineFinder,
}

/// Finds line ends. Most lines of event files are short (20-200 bytes), so
/// the cost of a search is mostly that of reaching the search: on x86_64
/// with AVX2 the searcher is chosen once here instead of at every call.
#[derive(Clone, Copy)]
struct NewlineFinder {
    #[cfg(target_arch = "x86_64")]
    avx2: Option<memchr::arch::x86_64::avx2::memchr::One>,
}

impl NewlineFinder {
    fn new() -> Self {
        NewlineFinder {
            #[cfg(target_arch = "x86_64")]
            avx2: memchr::arch::x86_64::avx2::memchr::One::new(b'\n'),
        }
    }

    #[inline]
    fn find(&self, s: &[u8]) -> Option<usize> {
        #[cfg(target_arch = "x86_64")]
        if let Some(f) = &self.avx2 {
            return f.find(s);
        }
        memchr::memchr(b'\n', s)
    }
}

impl<R: BufRead> LineReader<R> {
    /// Wrap a buffered reader; `source` names it in errors.
    pub fn new(inner: R, source: impl Into<Arc<str>>) -> Self {
        LineReader {
            inner,
            buf: Vec::new(),
            pos: 0,
            end: 0,
            scanned: 0,
            line_start: 0,
            line_end: 0,
            line: 0,
            pushed_back: false,
            eof: false,
            terminated: false,
            source: source.into(),
            event: 0,
            pending_error: None,
            fragment_len: usize::MAX,
            newline: NewlineFinder::new(),
        }
    }

    /// Read `fragment` instead of the inner reader, which is not read again:
    /// lines are numbered from `fragment.line + 1`, the read error comes
    /// where the whole input would raise it, lines from `len` on belong to
    /// the next piece ([`LineReader::beyond_fragment`]). The buffer is used
    /// as it is (no copy); [`LineReader::take_fragment`] gives it back.
    pub fn reset_fragment(&mut self, fragment: Fragment) {
        let Fragment {
            bytes,
            len,
            end,
            line,
            read_error,
        } = fragment;
        debug_assert!(len <= end && end <= bytes.len());
        self.end = end.min(bytes.len());
        self.fragment_len = len;
        self.buf = bytes;
        self.pos = 0;
        self.scanned = 0;
        self.line_start = 0;
        self.line_end = 0;
        self.line = line;
        self.pushed_back = false;
        self.eof = true;
        self.terminated = false;
        self.pending_error = read_error;
    }

    /// Number the lines from `line + 1`: the inner reader starts `line`
    /// lines into the input (a reader of the rest of an input, from a piece
    /// boundary on).
    pub fn set_lines_before(&mut self, line: u64) {
        self.line = line;
    }

    /// True when the current line is the next piece's (see [`LineReader::reset_fragment`]):
    /// a reader of the piece sees it, but must not start an event there.
    pub fn beyond_fragment(&self) -> bool {
        self.line_start >= self.fragment_len
    }

    /// The buffer of the last fragment, for reuse.
    pub fn take_fragment(&mut self) -> Vec<u8> {
        self.fragment_len = usize::MAX;
        self.end = 0;
        self.pos = 0;
        self.scanned = 0;
        self.line_start = 0;
        self.line_end = 0;
        std::mem::take(&mut self.buf)
    }

    /// Bytes of the buffer taken by the lines returned so far and not pushed back.
    pub fn bytes_consumed(&self) -> usize {
        if self.pushed_back {
            self.line_start
        } else {
            self.pos
        }
    }

    /// Lines returned so far and not pushed back.
    pub fn lines_consumed(&self) -> u64 {
        self.line - u64::from(self.pushed_back)
    }

    /// The name of the input.
    pub fn source(&self) -> &Arc<str> {
        &self.source
    }

    /// The 1-based number of the line last returned.
    pub fn line_number(&self) -> u64 {
        self.line
    }

    /// The position of the line last returned, for errors.
    pub fn position(&self) -> Position {
        Position {
            source: self.source.clone(),
            line: self.line,
            event: self.event,
        }
    }

    /// A parse error at the current line.
    pub fn error(&self, message: impl Into<String>) -> Error {
        Error::Parse {
            pos: self.position(),
            message: message.into(),
        }
    }

    /// A truncation error at the current line.
    pub fn truncated(&self, message: impl Into<String>) -> Error {
        Error::Truncated {
            pos: self.position(),
            message: message.into(),
        }
    }

    /// The error for text of the current line that is kept as text but is not UTF-8
    /// ([`not_utf8`]). Call it while that line is current, so that the error names it.
    pub fn not_utf8(&self) -> Error {
        self.error(not_utf8(self.current()))
    }

    /// Make the next call to [`LineReader::next_line`] return the current line again.
    pub fn push_back(&mut self) {
        debug_assert!(!self.pushed_back);
        self.pushed_back = true;
    }

    /// True when the line last returned ended with a line end; false for a
    /// last line that the end of input cut off (or that was written without
    /// a final newline: the two cannot be told apart).
    pub fn line_terminated(&self) -> bool {
        self.terminated
    }

    /// The current line (the one last returned).
    pub fn current(&self) -> &[u8] {
        &self.buf[self.line_start..self.line_end]
    }

    /// The bytes after the lines returned so far that are already in the
    /// buffer (empty while a line is pushed back). A reader that parses the
    /// next line where it stands finds its end on the way and hands the line
    /// over with [`LineReader::take_found_line`]: one pass over its bytes
    /// instead of a search for the line end, then the parse.
    #[inline]
    pub fn unread(&self) -> &[u8] {
        if self.pushed_back {
            &[]
        } else {
            &self.buf[self.pos..self.end]
        }
    }

    /// Take the next line as [`LineReader::next_line`] would, its `\n` being
    /// `unread()[nl]`; false (nothing taken) when that is not a `\n` or the
    /// line is too long, for [`LineReader::next_line`] to decide.
    #[inline]
    pub fn take_found_line(&mut self, nl: usize) -> bool {
        let stop = self.pos + nl;
        if self.pushed_back || nl > MAX_LINE_LEN || stop >= self.end || self.buf[stop] != b'\n' {
            return false;
        }
        self.terminated = true;
        self.take_line(stop, stop + 1);
        true
    }

    /// The next line without its line end, or `None` at the end of input.
    pub fn next_line(&mut self) -> Result<Option<&[u8]>> {
        if self.pushed_back {
            self.pushed_back = false;
            return Ok(Some(&self.buf[self.line_start..self.line_end]));
        }
        loop {
            if let Some(i) = self.newline.find(&self.buf[self.scanned..self.end]) {
                let stop = self.scanned + i;
                if stop - self.pos > MAX_LINE_LEN {
                    return Err(self.too_long());
                }
                self.terminated = true;
                return Ok(Some(self.take_line(stop, stop + 1)));
            }
            self.scanned = self.end;
            if let Some(e) = self.pending_error.take() {
                return Err(self.io_error(e));
            }
            if self.eof {
                if self.pos == self.end {
                    self.line_start = self.end;
                    self.line_end = self.end;
                    return Ok(None);
                }
                // a last line without a line end
                if self.end - self.pos > MAX_LINE_LEN {
                    return Err(self.too_long());
                }
                self.terminated = false;
                return Ok(Some(self.take_line(self.end, self.end)));
            }
            if self.end - self.pos > MAX_LINE_LEN {
                return Err(self.too_long());
            }
            self.fill()?;
        }
    }

    fn too_long(&mut self) -> Error {
        self.line += 1;
        self.error(format!("line longer than {} MiB", MAX_LINE_LEN >> 20))
    }

    /// The line `buf[pos..stop]` (every `\r` before its end stripped); the
    /// next one starts at `next`.
    fn take_line(&mut self, stop: usize, next: usize) -> &[u8] {
        // Every \r before the \n belongs to the line end: CRLF, and the \r\r\n of files
        // converted twice. Stripping only one left a \r in text kept verbatim (LHE headers),
        // which the writers' \n line ends then turned into a shorter line on every pass.
        let start = self.pos;
        let mut stop = stop;
        while stop > start && self.buf[stop - 1] == b'\r' {
            stop -= 1;
        }
        self.line_start = start;
        self.line_end = stop;
        self.pos = next;
        self.scanned = next;
        self.line += 1;
        &self.buf[start..stop]
    }

    /// Read more input behind the unread bytes (moved to the front first).
    fn fill(&mut self) -> Result<()> {
        if self.buf.is_empty() {
            self.buf = vec![0; LINE_BUFFER];
        }
        if self.pos > 0 {
            self.buf.copy_within(self.pos..self.end, 0);
            self.end -= self.pos;
            self.scanned -= self.pos;
            self.pos = 0;
            // the current line was there: it is no longer needed (push_back
            // only repeats a line before the next read)
            self.line_start = 0;
            self.line_end = 0;
        }
        if self.buf.len() - self.end < READ_AT_LEAST {
            // a line longer than the buffer: a larger one
            let len = (self.buf.len() * 2).max(self.end + READ_AT_LEAST);
            self.buf.resize(len, 0);
        }
        loop {
            match self.inner.read(&mut self.buf[self.end..]) {
                Ok(0) => {
                    self.eof = true;
                    return Ok(());
                }
                Ok(n) => {
                    self.end += n;
                    return Ok(());
                }
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
                Err(e) => return Err(self.io_error(e)),
            }
        }
    }

    fn io_error(&self, e: std::io::Error) -> Error {
        // Corrupt gzip streams surface as InvalidData/InvalidInput from the decoder.
        Error::Parse {
            pos: Position {
                source: self.source.clone(),
                line: self.line + 1,
                event: self.event,
            },
            message: format!("read error: {e}"),
        }
    }

    /// The underlying reader (bytes already read into the line buffer are not in it).
    pub fn get_ref(&self) -> &R {
        &self.inner
    }

    /// Give back the underlying reader, with the bytes read ahead but not yet
    /// returned as lines (a line pushed back included) in front of it.
    pub fn into_inner(self) -> std::io::Chain<std::io::Cursor<Vec<u8>>, R> {
        use std::io::Read;
        let mut rest = self.buf;
        rest.truncate(self.end);
        rest.drain(
            ..if self.pushed_back {
                self.line_start
            } else {
                self.pos
            },
        );
        std::io::Cursor::new(rest).chain(self.inner)
    }
}

/// True for the separators of text event formats (space, tab).
#[inline]
pub fn is_space(b: u8) -> bool {
    b == b' ' || b == b'\t' || b == b'\r' || b == 0x0b || b == 0x0c
}

/// Split a line into whitespace-separated tokens.
#[derive(Clone)]
pub struct Fields<'a> {
    rest: &'a [u8],
}

impl<'a> Fields<'a> {
    /// Tokens of `line`.
    pub fn new(line: &'a [u8]) -> Self {
        Fields { rest: line }
    }

    /// What is left of the line (leading whitespace skipped).
    pub fn rest(&self) -> &'a [u8] {
        let mut r = self.rest;
        while let Some((&b, tail)) = r.split_first() {
            if !is_space(b) {
                break;
            }
            r = tail;
        }
        r
    }

    /// The next token, or `None` at the end of the line.
    #[inline]
    pub fn next_token(&mut self) -> Option<&'a [u8]> {
        let r = self.rest;
        let mut i = 0;
        while i < r.len() && is_space(r[i]) {
            i += 1;
        }
        if i == r.len() {
            self.rest = &r[i..];
            return None;
        }
        let start = i;
        while i < r.len() && !is_space(r[i]) {
            i += 1;
        }
        self.rest = &r[i..];
        Some(&r[start..i])
    }
}

impl<'a> Iterator for Fields<'a> {
    type Item = &'a [u8];
    fn next(&mut self) -> Option<&'a [u8]> {
        self.next_token()
    }
}

/// Parse a decimal integer (optional sign), strictly: the whole token.
#[inline]
pub fn parse_i64(tok: &[u8]) -> Option<i64> {
    let (neg, digits) = match tok.first()? {
        b'-' => (true, &tok[1..]),
        b'+' => (false, &tok[1..]),
        _ => (false, tok),
    };
    if digits.is_empty() || digits.len() > 19 {
        return None;
    }
    let mut v: i64 = 0;
    for &b in digits {
        let d = b.wrapping_sub(b'0');
        if d > 9 {
            return None;
        }
        v = v.checked_mul(10)?.checked_add(d as i64)?;
    }
    Some(if neg { -v } else { v })
}

/// Parse an i32 strictly.
#[inline]
pub fn parse_i32(tok: &[u8]) -> Option<i32> {
    parse_i64(tok).and_then(|v| i32::try_from(v).ok())
}

/// `s` without its leading bytes <= b' ' (blanks and control bytes), eight
/// at a time: the padding of fixed-width columns (LHE) costs one step.
#[inline(always)]
pub fn skip_blanks(mut s: &[u8]) -> &[u8] {
    while let Some(chunk) = s.get(..8) {
        let v = u64::from_le_bytes(chunk.try_into().unwrap());
        // the high bit of each byte >= 0x21, exactly (no carries between bytes)
        let m = (((v & 0x7F7F_7F7F_7F7F_7F7F) + 0x5F5F_5F5F_5F5F_5F5F) | v) & 0x8080_8080_8080_8080;
        if m != 0 {
            return &s[(m.trailing_zeros() / 8) as usize..];
        }
        s = &s[8..];
    }
    let n = s.iter().take_while(|&&b| b <= b' ').count();
    &s[n..]
}

/// Parse a float strictly (the whole token; C/C++ syntax, `nan` and `inf` accepted).
#[inline]
pub fn parse_f64(tok: &[u8]) -> Option<f64> {
    super::decimal::parse(tok)
}

/// Parse a Fortran-style float: `D`/`d` exponents and exponents without a
/// letter (`0.1-100`), besides everything [`parse_f64`] takes.
pub fn parse_fortran_f64(tok: &[u8]) -> Option<f64> {
    if let Some(v) = parse_f64(tok) {
        return Some(v);
    }
    let mut s: Vec<u8> = tok.to_vec();
    for b in s.iter_mut() {
        if *b == b'D' || *b == b'd' {
            *b = b'E';
        }
    }
    if let Some(v) = parse_f64(&s) {
        return Some(v);
    }
    // Exponent sign without a letter: insert an E before the last sign that
    // follows a digit or a decimal point.
    let pos = s
        .iter()
        .enumerate()
        .skip(1)
        .rev()
        .find(|&(i, &b)| {
            (b == b'-' || b == b'+') && (s[i - 1].is_ascii_digit() || s[i - 1] == b'.')
        })
        .map(|(i, _)| i)?;
    s.insert(pos, b'E');
    parse_f64(&s)
}

/// A cursor over one line's tokens that turns parse failures into positioned
/// errors naming the field that was expected.
pub struct LineFields<'a> {
    fields: Fields<'a>,
    pos: &'a dyn Fn(String) -> Error,
}

impl<'a> LineFields<'a> {
    /// Tokens of `line`; `err` builds an error for a message.
    pub fn new(line: &'a [u8], err: &'a dyn Fn(String) -> Error) -> Self {
        LineFields {
            fields: Fields::new(line),
            pos: err,
        }
    }

    /// Next token or an error naming `what`.
    pub fn token(&mut self, what: &str) -> Result<&'a [u8]> {
        self.fields
            .next_token()
            .ok_or_else(|| (self.pos)(format!("missing field: expected {what}")))
    }

    /// Next token if any.
    pub fn opt_token(&mut self) -> Option<&'a [u8]> {
        self.fields.next_token()
    }

    /// Next token as f64.
    pub fn f64(&mut self, what: &str) -> Result<f64> {
        let t = self.token(what)?;
        parse_f64(t)
            .ok_or_else(|| (self.pos)(format!("expected {what} (a number), found '{}'", show(t))))
    }

    /// Next token as i32.
    pub fn i32(&mut self, what: &str) -> Result<i32> {
        let t = self.token(what)?;
        parse_i32(t)
            .ok_or_else(|| (self.pos)(format!("expected {what} (an integer), found '{}'", show(t))))
    }

    /// Next token as i64.
    pub fn i64(&mut self, what: &str) -> Result<i64> {
        let t = self.token(what)?;
        parse_i64(t)
            .ok_or_else(|| (self.pos)(format!("expected {what} (an integer), found '{}'", show(t))))
    }

    /// Next token as a count (non-negative integer).
    pub fn count(&mut self, what: &str) -> Result<usize> {
        let t = self.token(what)?;
        match parse_i64(t) {
            Some(v) if v >= 0 => Ok(v as usize),
            _ => Err((self.pos)(format!(
                "expected {what} (a count >= 0), found '{}'",
                show(t)
            ))),
        }
    }

    /// The rest of the line.
    pub fn rest(&self) -> &'a [u8] {
        self.fields.rest()
    }

    /// The underlying tokenizer.
    pub fn fields(&mut self) -> &mut Fields<'a> {
        &mut self.fields
    }
}

/// The message for a line whose text is kept as text (headers, comments, attributes,
/// names) but is not UTF-8, e.g. Latin-1. The event model holds text as UTF-8 strings, so
/// such bytes could only be replaced (U+FFFD) and the output would differ from the input
/// without a word: the input is refused instead. `line` is the whole line (columns count
/// from its start, 1-based, in bytes); the first byte that is not UTF-8 is named.
pub fn not_utf8(line: &[u8]) -> String {
    match std::str::from_utf8(line) {
        Err(e) => format!(
            "the line is not UTF-8 (byte 0x{:02X} at column {}): expected UTF-8 text (convert the file first, e.g. `iconv -f latin1 -t utf-8`)",
            line[e.valid_up_to()],
            e.valid_up_to() + 1
        ),
        // text kept from more than this line (a tag over several lines)
        Ok(_) => "the text is not UTF-8: expected UTF-8 text (convert the file first, e.g. `iconv -f latin1 -t utf-8`)".to_string(),
    }
}

/// A token shown in an error message: lossy UTF-8, cut to 40 characters.
///
/// Control characters are escaped (`\0`, `\u{1b}`, ..): a hostile file must
/// not be able to send terminal escape sequences through an error message.
pub fn show(tok: &[u8]) -> String {
    let s = String::from_utf8_lossy(tok);
    let mut out = String::with_capacity(s.len().min(64));
    for (i, c) in s.chars().enumerate() {
        if i == 40 {
            out.push_str("...");
            break;
        }
        if c.is_control() {
            out.extend(c.escape_debug());
        } else {
            out.push(c);
        }
    }
    out
}

/// Inputs that hand their bytes out in reads of chosen sizes, for tests of
/// readers that parse lines where they stand in the buffer: the lines end
/// up cut by the end of the bytes read where the test wants.
#[cfg(test)]
pub(crate) mod test_reads {
    use crate::event::Event;
    use std::io::BufReader;

    /// Hands out `data` in reads of the sizes `size` gives (at least one byte).
    pub struct Trickle<'a> {
        data: &'a [u8],
        size: Box<dyn FnMut() -> usize + 'a>,
    }

    impl std::io::Read for Trickle<'_> {
        fn read(&mut self, out: &mut [u8]) -> std::io::Result<usize> {
            let k = (self.size)().max(1).min(out.len()).min(self.data.len());
            out[..k].copy_from_slice(&self.data[..k]);
            self.data = &self.data[k..];
            Ok(k)
        }
    }

    /// Reads of up to `step` bytes, the size changing from read to read.
    pub fn trickle(data: &[u8], step: usize) -> BufReader<Trickle<'_>> {
        let mut n = 0usize;
        let size = Box::new(move || {
            n += 1;
            1 + (n * 7919) % step
        });
        BufReader::with_capacity(4, Trickle { data, size })
    }

    /// Reads of `step` bytes each (the last one shorter), as a pipe may deliver them.
    pub fn steady(data: &[u8], step: usize) -> BufReader<Trickle<'_>> {
        BufReader::with_capacity(
            4,
            Trickle {
                data,
                size: Box::new(move || step),
            },
        )
    }

    /// A first read of `first` bytes, then the rest.
    pub fn two_reads(data: &[u8], first: usize) -> BufReader<Trickle<'_>> {
        let mut n = 0usize;
        let size = Box::new(move || {
            n += 1;
            if n == 1 {
                first
            } else {
                usize::MAX
            }
        });
        BufReader::with_capacity(4, Trickle { data, size })
    }

    /// Check that `text` gives the same events (as `events_of` shows them)
    /// read whole, in reads of random sizes and with CRLF line ends; the events.
    pub fn same_events_however_cut(
        text: &[u8],
        events_of: &dyn Fn(&mut dyn std::io::BufRead) -> Vec<String>,
    ) -> Vec<String> {
        let whole = events_of(&mut &text[..]);
        let particles: usize = whole.iter().map(|e| e.matches("Particle {").count()).sum();
        assert!(particles > 1000, "{particles} particles");
        for step in [1, 2, 13, 100, 4096] {
            let cut = events_of(&mut trickle(text, step));
            assert!(cut == whole, "reads of up to {step} bytes");
        }
        let mut crlf = Vec::with_capacity(text.len() * 2);
        for line in text.split_inclusive(|&b| b == b'\n') {
            crlf.extend_from_slice(line.strip_suffix(b"\n").unwrap_or(line));
            crlf.extend_from_slice(b"\r\n");
        }
        assert!(events_of(&mut &crlf[..]) == whole, "CRLF");
        whole
    }

    /// Every event `next` reads, shown (unset lifetimes are NaN: `==` on
    /// events would fail).
    pub fn shown(mut next: impl FnMut(&mut Event) -> crate::Result<bool>) -> Vec<String> {
        let mut out = Vec::new();
        let mut e = Event::new();
        while next(&mut e).unwrap() {
            out.push(format!("{e:?}"));
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lines_and_crlf() {
        let data = b"a b\r\nc\n\nlast";
        let mut r = LineReader::new(&data[..], "t");
        assert_eq!(r.next_line().unwrap().unwrap(), b"a b");
        assert_eq!(r.next_line().unwrap().unwrap(), b"c");
        r.push_back();
        assert_eq!(r.next_line().unwrap().unwrap(), b"c");
        assert_eq!(r.next_line().unwrap().unwrap(), b"");
        assert!(r.line_terminated());
        assert_eq!(r.next_line().unwrap().unwrap(), b"last");
        assert!(!r.line_terminated());
        assert_eq!(r.line_number(), 4);
        assert!(r.next_line().unwrap().is_none());
    }

    /// Lines of every length around the buffer's size (moved to its front,
    /// grown past it), from reads of every size: each one comes back whole,
    /// numbered, pushed back on request, and `into_inner` gives the rest.
    #[test]
    fn lines_across_reads_and_buffer_ends() {
        let mut text = Vec::new();
        let mut want = Vec::new();
        for (i, len) in [
            0,
            1,
            7,
            LINE_BUFFER - 3,
            5,
            LINE_BUFFER + 11,
            2,
            3 * LINE_BUFFER,
            9,
        ]
        .into_iter()
        .enumerate()
        {
            let line: Vec<u8> = (0..len).map(|k| b'a' + ((i + k) % 26) as u8).collect();
            text.extend_from_slice(&line);
            text.extend_from_slice(if i % 2 == 0 { b"\n" } else { b"\r\n" });
            want.push(line);
        }
        text.extend_from_slice(b"tail");
        want.push(b"tail".to_vec());
        for step in [1, 3, 4096, 1 << 30] {
            let mut r = LineReader::new(test_reads::steady(&text, step), "t");
            for (n, w) in want.iter().enumerate() {
                let got = r.next_line().unwrap().unwrap().to_vec();
                assert!(got == *w, "step {step}: line {} ({} bytes)", n + 1, w.len());
                assert_eq!(r.line_number(), n as u64 + 1);
                r.push_back();
                assert!(r.next_line().unwrap().unwrap() == &w[..]);
                assert!(r.current() == &w[..]);
            }
            assert!(!r.line_terminated());
            assert!(r.next_line().unwrap().is_none());
            assert!(r.current().is_empty());
        }
        let mut r = LineReader::new(&b"one\ntwo\nthree"[..], "t");
        r.next_line().unwrap();
        let mut rest = String::new();
        std::io::Read::read_to_string(&mut r.into_inner(), &mut rest).unwrap();
        assert_eq!(rest, "two\nthree");
    }

    #[test]
    fn every_cr_before_the_line_end_is_stripped() {
        let data = b"a\r\r\r\nb \r\n\r\r\nc\r";
        let mut r = LineReader::new(&data[..], "t");
        assert_eq!(r.next_line().unwrap().unwrap(), b"a");
        assert_eq!(r.next_line().unwrap().unwrap(), b"b ");
        assert_eq!(r.next_line().unwrap().unwrap(), b"");
        assert_eq!(r.next_line().unwrap().unwrap(), b"c");
        assert!(r.next_line().unwrap().is_none());
    }

    #[test]
    fn numbers() {
        assert_eq!(parse_i64(b"-12"), Some(-12));
        assert_eq!(parse_i64(b"1.0"), None);
        assert_eq!(parse_i64(b"99999999999999999999"), None);
        assert_eq!(parse_f64(b"+1.0e+00"), Some(1.0));
        assert_eq!(parse_f64(b".5E+02"), Some(50.0));
        assert_eq!(parse_fortran_f64(b"1.0D+00"), Some(1.0));
        assert_eq!(parse_fortran_f64(b"-.93E+03"), Some(-930.0));
        assert_eq!(parse_fortran_f64(b"0.1-100"), Some(0.1e-100));
        assert_eq!(parse_fortran_f64(b"abc"), None);
    }

    #[test]
    fn shown_tokens_are_cut_and_carry_no_control_characters() {
        assert_eq!(show(b"5\xff0"), "5\u{fffd}0");
        assert_eq!(show(b"a\x1b[2Jb\0\t"), "a\\u{1b}[2Jb\\0\\t");
        let long = "x".repeat(45);
        assert_eq!(show(long.as_bytes()), format!("{}...", &long[..40]));
        assert_eq!(show(&long.as_bytes()[..40]), long[..40]);
    }

    #[test]
    fn tokens() {
        let f: Vec<&[u8]> = Fields::new(b"  P 1\t2  3 ").collect();
        assert_eq!(f, vec![&b"P"[..], b"1", b"2", b"3"]);
    }
}

#[cfg(test)]
mod blank_tests {
    use super::skip_blanks;

    #[test]
    fn skip_blanks_agrees_with_the_byte_loop() {
        let bytes: Vec<u8> = (0u8..=255).collect();
        for lead in 0..20 {
            for &b in &bytes {
                for tail in [&b""[..], b"x", b"12345678901"] {
                    let mut s = vec![b' '; lead];
                    if lead > 2 {
                        s[1] = b'\t';
                        s[2] = 0;
                    }
                    s.push(b);
                    s.extend_from_slice(tail);
                    let want = s.iter().take_while(|&&c| c <= b' ').count();
                    assert_eq!(skip_blanks(&s).len(), s.len() - want, "{lead} {b}");
                }
            }
        }
    }
}
