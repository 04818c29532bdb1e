//! Les Houches Event files (LHE v1 to v3): a lenient, lossless line-based
//! [`Reader`] and a [`Writer`].
//!
//! An LHE file is XML-shaped but seldom valid XML (plain `&` and `<` in the
//! header, junk after the end tag, Fortran numbers glued together), so both
//! sides work line by line and only ever look at one tag at a time; the
//! helpers here find tags and read their attributes leniently.
//!
//! ```
//! use quirk_merge::io::lhe::{Reader, Writer};
//! use quirk_merge::io::WriteOptions;
//! use quirk_merge::Event;
//!
//! let text = "<LesHouchesEvents version=\"3.0\">\n<init>\n 2212 2212 6500 6500 0 0 0 0 3 1\n 1.5 0.1 1 1\n</init>\n\
//! <event>\n 4 1 1.5 91 0.0078 0.118\n 21 -1 0 0 501 502 0 0 100 100 0 0 9\n 21 -1 0 0 502 503 0 0 -100 100 0 0 9\n\
//!  21 1 1 2 501 504 50 0 0 50 0 0 9\n 21 1 1 2 504 503 -50 0 0 50 0 0 9\n</event>\n</LesHouchesEvents>\n";
//! let mut reader = Reader::new(text.as_bytes(), "example.lhe")?;
//! let mut writer = Writer::new(Vec::new(), WriteOptions::default());
//! let mut event = Event::new();
//! while reader.read_event(&mut event)? {
//!     writer.write_event(&event, reader.run_info())?;
//! }
//! let bytes = writer.finish(reader.run_info())?;
//! assert!(bytes.ends_with(b"</LesHouchesEvents>\n"));
//! # Ok::<(), quirk_merge::Error>(())
//! ```

pub mod reader;
pub mod writer;

pub use reader::Reader;
pub use writer::Writer;

use crate::event::RunInfo;
use std::borrow::Cow;

/// The name the [`Reader`] gives XWGTUP, the event weight (`RunInfo::weight_names[0]`),
/// unless an id declared in `<initrwgt>` is that name: XWGTUP is then named `XWGTUP` (or
/// `XWGTUP_2`, `XWGTUP_3`, .. when ids take those too; see [`xwgtup_renamed`]).
pub const XWGTUP_NAME: &str = "Weight";

/// The name XWGTUP got in `run` (read from LHE) when it is not [`XWGTUP_NAME`], taken by a
/// weight id of `<initrwgt>`: what the tools warn about, since the name differs from the
/// usual one. `None` for other runs.
pub fn xwgtup_renamed(run: &RunInfo) -> Option<&str> {
    run.lhe.as_ref()?;
    run.weight_names
        .first()
        .map(String::as_str)
        .filter(|&name| name != XWGTUP_NAME)
}

/// The warning for a run whose XWGTUP was renamed ([`xwgtup_renamed`]) written to `format`,
/// `None` for others and for LHE output (which does not name XWGTUP).
pub fn xwgtup_warning(run: &RunInfo, format: crate::io::Format) -> Option<String> {
    if format == crate::io::Format::Lhe {
        return None;
    }
    xwgtup_renamed(run).map(|name| {
        format!(
            "warning: an LHE weight id declared in <initrwgt> is '{XWGTUP_NAME}', the name XWGTUP (the event weight) gets: XWGTUP is named '{name}' instead (a HepMC file cannot have two weights of one name)"
        )
    })
}

/// True when `text` starts with the tag `<name` (or `</name` when `name` starts
/// with `/`) followed by `>`, `/`, whitespace or the end: `<event>` and
/// `<event npLO="1">` match `event`, `<eventgroup>` does not.
pub(crate) fn is_tag(text: &[u8], name: &[u8]) -> bool {
    let Some(rest) = text.strip_prefix(b"<") else {
        return false;
    };
    if rest.len() < name.len() || !rest[..name.len()].eq_ignore_ascii_case(name) {
        return false;
    }
    match rest.get(name.len()) {
        None => true,
        Some(&b) => b == b'>' || b == b'/' || b.is_ascii_whitespace(),
    }
}

/// Offset of the first `<event` tag (see [`is_tag`]) in `line` outside the `<!-- -->`
/// comments opened on it; a comment not closed on the line hides the rest of it. The reader
/// starts an event only at such a tag that begins its line and refuses every other one it
/// meets, so the lines holding one ([`reader::count_events`]) are never fewer than its events.
pub(crate) fn event_tag(line: &[u8]) -> Option<usize> {
    let mut i = 0;
    while let Some(j) = memchr::memchr(b'<', &line[i..]) {
        let at = i + j;
        let r = &line[at..];
        if r.starts_with(b"<!--") {
            i = at + 4 + memchr::memmem::find(&r[4..], b"-->")? + 3;
            continue;
        }
        if is_tag(r, b"event") {
            return Some(at);
        }
        i = at + 1;
    }
    None
}

/// Offset of the `>` that closes the tag starting at `text[0]`, skipping quoted attribute values.
pub(crate) fn tag_end(text: &[u8]) -> Option<usize> {
    let mut quote = 0u8;
    for (i, &b) in text.iter().enumerate() {
        if quote != 0 {
            if b == quote {
                quote = 0;
            }
        } else if b == b'"' || b == b'\'' {
            quote = b;
        } else if b == b'>' {
            return Some(i);
        }
    }
    None
}

/// The raw attribute text of a start tag `<name ...>` at the start of `text`
/// (leading whitespace and a final `/` removed) and the offset just after its `>`.
/// `None` when the tag is not closed in `text`.
pub(crate) fn tag_attributes(text: &[u8], name_len: usize) -> Option<(&[u8], usize)> {
    let end = tag_end(text)?;
    let mut attrs = text.get(1 + name_len..end)?.trim_ascii();
    if let Some(a) = attrs.strip_suffix(b"/") {
        attrs = a.trim_ascii_end();
    }
    Some((attrs, end + 1))
}

/// Lenient iterator over the `name=value` pairs of a tag's attribute text:
/// values in double quotes, single quotes or unquoted; spaces around `=`
/// allowed; a name without a value gives an empty value. Values are raw (see [`unescape`]).
pub(crate) struct Attributes<'a> {
    rest: &'a [u8],
}

impl<'a> Attributes<'a> {
    /// The attributes of `text` (the part of a tag after its name).
    pub(crate) fn new(text: &'a [u8]) -> Self {
        Attributes { rest: text }
    }
}

impl<'a> Iterator for Attributes<'a> {
    type Item = (&'a [u8], &'a [u8]);

    fn next(&mut self) -> Option<Self::Item> {
        let r = self.rest.trim_ascii_start();
        let r = r.strip_prefix(b"/").unwrap_or(r).trim_ascii_start();
        if r.is_empty() {
            self.rest = r;
            return None;
        }
        let name_len = r
            .iter()
            .position(|&b| b == b'=' || b.is_ascii_whitespace())
            .unwrap_or(r.len());
        let name = &r[..name_len];
        let after = r[name_len..].trim_ascii_start();
        let Some(after_eq) = after.strip_prefix(b"=") else {
            self.rest = after;
            return Some((name, &[]));
        };
        let v = after_eq.trim_ascii_start();
        match v.first() {
            Some(&q) if q == b'"' || q == b'\'' => {
                let body = &v[1..];
                let close = body.iter().position(|&b| b == q).unwrap_or(body.len());
                self.rest = body.get(close + 1..).unwrap_or(&[]);
                Some((name, &body[..close]))
            }
            _ => {
                let len = v
                    .iter()
                    .position(|b| b.is_ascii_whitespace())
                    .unwrap_or(v.len());
                self.rest = &v[len..];
                Some((name, &v[..len]))
            }
        }
    }
}

/// The value of attribute `name` (ASCII case-insensitive) in a tag's attribute text.
pub(crate) fn attribute<'a>(attrs: &'a [u8], name: &[u8]) -> Option<&'a [u8]> {
    Attributes::new(attrs)
        .find(|(n, _)| n.eq_ignore_ascii_case(name))
        .map(|(_, v)| v)
}

/// Attribute value as text with the five predefined XML entities decoded;
/// anything else (including a lone `&`) is left as written. The reader passes
/// only UTF-8 (text that is not is refused at its line), so the lossy
/// conversion here replaces nothing.
pub(crate) fn unescape(raw: &[u8]) -> Cow<'_, str> {
    let text = String::from_utf8_lossy(raw);
    if !text.contains('&') {
        return text;
    }
    let mut out = String::with_capacity(text.len());
    let mut rest: &str = &text;
    while let Some(i) = rest.find('&') {
        out.push_str(&rest[..i]);
        rest = &rest[i..];
        let mut done = false;
        for (entity, c) in [
            ("&amp;", '&'),
            ("&lt;", '<'),
            ("&gt;", '>'),
            ("&quot;", '"'),
            ("&apos;", '\''),
        ] {
            if rest.starts_with(entity) {
                out.push(c);
                rest = &rest[entity.len()..];
                done = true;
                break;
            }
        }
        if !done {
            out.push('&');
            rest = &rest[1..];
        }
    }
    out.push_str(rest);
    Cow::Owned(out)
}

/// Append `text` escaped for a double-quoted attribute value.
pub(crate) fn push_escaped(out: &mut Vec<u8>, text: &str) {
    for b in text.bytes() {
        match b {
            b'&' => out.extend_from_slice(b"&amp;"),
            b'<' => out.extend_from_slice(b"&lt;"),
            b'>' => out.extend_from_slice(b"&gt;"),
            b'"' => out.extend_from_slice(b"&quot;"),
            _ => out.push(b),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tags() {
        assert!(is_tag(b"<event>", b"event"));
        assert!(is_tag(b"<event npLO=\" -1 \">", b"event"));
        assert!(is_tag(b"<EVENT>", b"event"));
        assert!(is_tag(b"</event>", b"/event"));
        assert!(!is_tag(b"<eventgroup>", b"event"));
        assert!(!is_tag(b" <event>", b"event"));
        assert_eq!(tag_end(b"<a x='>' y=\"b>\">rest"), Some(15));
        assert_eq!(
            tag_attributes(b"<weight id='1' />x", 6),
            Some((&b"id='1'"[..], 17))
        );
    }

    #[test]
    fn event_tags_outside_comments() {
        assert_eq!(event_tag(b"<event>"), Some(0));
        assert_eq!(event_tag(b"  <EVENT npLO='1'>"), Some(2));
        assert_eq!(event_tag(b"</event><event>"), Some(8));
        assert_eq!(event_tag(b"<!-- c --><event>"), Some(10));
        assert_eq!(event_tag(b"x --> <event"), Some(6));
        assert_eq!(event_tag(b"<!-- <event> -->"), None);
        assert_eq!(event_tag(b"<!-- <event> --> <event/>"), Some(17));
        assert_eq!(event_tag(b"a <!-- <event>"), None);
        assert_eq!(event_tag(b"<eventgroup> </event> <events>"), None);
    }

    #[test]
    fn lenient_attributes() {
        let a: Vec<(&[u8], &[u8])> = Attributes::new(b" id='1'  MUR = \"0.5\" flag x=3 ").collect();
        assert_eq!(
            a,
            vec![
                (&b"id"[..], &b"1"[..]),
                (b"MUR", b"0.5"),
                (b"flag", b""),
                (b"x", b"3")
            ]
        );
        assert_eq!(
            attribute(b"name=\"MG\" version='3.5'", b"VERSION"),
            Some(&b"3.5"[..])
        );
        assert_eq!(
            attribute(b"name=\"unclosed", b"name"),
            Some(&b"unclosed"[..])
        );
    }

    #[test]
    fn entities() {
        assert_eq!(
            unescape(b"a &amp; b &lt;c&gt; & d &x;"),
            "a & b <c> & d &x;"
        );
        let mut out = Vec::new();
        push_escaped(&mut out, "a&b<\"c\"");
        assert_eq!(out, b"a&amp;b&lt;&quot;c&quot;");
    }
}
