//! HepMC3 Asciiv3: a [`Reader`] and a [`Writer`] of the text format HepMC3
//! writes with `WriterAscii`, and [`check_delphes_rules`], which says whether
//! a text is what Delphes' `DelphesHepMC3` can read without losing events.
//!
//! # The format
//!
//! ```text
//! HepMC::Version 3.02.06
//! HepMC::Asciiv3-START_EVENT_LISTING
//! W name1\|name2                  run: weight names
//! T name\|version\|description    run: one tool
//! A name value                    run: one attribute
//! E evnum n_vertices n_particles [@ x y z t]
//! U GEV MM
//! W w1 w2 ..
//! A id name value                 id 0: event, > 0: particle, < 0: vertex
//! V id status [p1,p2,..] [@ x y z t]
//! P id parent pdg px py pz e m status
//! HepMC::Asciiv3-END_EVENT_LISTING
//! ```
//!
//! Text values (attribute values, weight names, tool lines) are escaped:
//! `\|` stands for a newline (it separates weight names and the three
//! fields of a tool), `\\` for a backslash, and `\x` for `x`.
//!
//! # Reading
//!
//! - Counts are strict, as in HepMC3: the particles and vertices of an event
//!   (explicit `V` lines plus implicit vertices) must be what its `E` line
//!   declares; otherwise the event is an error, never passed on short. An
//!   input that ends inside an event is [`crate::Error::Truncated`].
//! - Particles must be numbered 1..n in file order. A `P` line's parent is 0
//!   (no production vertex), an earlier particle (the mother's *implicit* end
//!   vertex: one incoming particle, status 0, created once per mother), or a
//!   vertex whose `V` line came earlier. A parent that is the particle itself,
//!   a later particle or an undefined vertex is an error naming the line.
//! - Vertex ids on `V` lines may come in any order (HepMC3 3.03 writes `V -4`
//!   before `V -3` when `-4` is the production vertex of an earlier particle),
//!   and a `V` line may list incoming particles that come later in the file;
//!   these are resolved at the end of the event, and a reference to a particle
//!   that never comes is an error naming the `V` line.
//! - A cycle (a particle its own ancestor) is an error naming a `V` line on
//!   it, unless the event declares cycles with HepMC3's event attribute
//!   `cycles` (nonzero), as Sherpa's events do (`inputReaderFactory5.hepmc`:
//!   the hard vertex feeds the vertex that produced its incoming partons).
//! - Vertex arena order is HepMC3's vertex numbering: the vertex with id `-k`
//!   is `Event::vertices[k - 1]`; implicit vertices take the ids that no `V`
//!   line uses, in the order they are first referenced (as HepMC3's reader
//!   numbers them). For files whose `V` ids grow in file order (all but
//!   hand-made ones) this is file order. Particle arena order is file order.
//! - Attributes may come before or after the objects they belong to; they
//!   are resolved at the end of the event. Understood ones fill the model:
//!   event `alphaQCD`, `alphaQED`, `event_scale`, `mpi`, `signal_process_id`,
//!   `signal_process_vertex` (or `signal_vertex_id`), `GenCrossSection`,
//!   `GenPdfInfo`, `random_states`; particle `flowN`, `theta`, `phi`,
//!   `lhe_spin`, `lhe_lifetime`; vertex `weights`. Every other attribute, and
//!   an understood one whose value does not parse, is kept verbatim
//!   (unescaped) in [`crate::event::Event::attributes`]; a name or value that
//!   is not UTF-8 is refused at its `A` line (see [`unescape`]). An attribute given
//!   several times for one object counts with its last copy, the earlier ones
//!   are dropped: HepMC3's reader keeps one value per name and object, the
//!   last read (for flows, one per index). `GenHeavyIon`
//!   (`v0` or unversioned form) gives its HepMC2 fields to `heavy_ion`, for
//!   HepMC2's `H` line; it is also kept verbatim unless it is exactly what the
//!   writer makes of those fields (its HepMC3-only fields have no other home).
//!   A `v1` one (no spectator counts) is only kept verbatim.
//! - Beams: the first two parentless particles with status 4, completed by
//!   the first other parentless particles when fewer than two have status 4.
//! - Weight names are split at `\|`. A names line without `\|` whose single
//!   name contains spaces is split at the spaces instead when the first event
//!   has that many weights (what HepMC3's reader does). An event whose number
//!   of weights differs from the number of names is an error, as in HepMC3.
//! - Run information (`W`, `T`, `A name value`) may also appear between
//!   events: it then replaces [`Reader::run_info`] from the next event on.
//!   Such a line before the event's declared vertices and particles are all
//!   there is an error naming it (for `A`: its target must be an integer).
//!   `HepMC::GenEvent-START_EVENT_LISTING` (HepMC3 3.0) is accepted as the
//!   start marker, `V` lines without a status (same era) as status 0, and
//!   several listings may follow each other in one stream.
//!
//! # Writing
//!
//! - The order is topological, as Delphes needs: first the parentless
//!   particles (the beams first, so they are `P 1 0` and `P 2 0`), then
//!   repeatedly the ready vertex (all its incoming particles written) of
//!   lowest arena index, followed by its outgoing particles in their model
//!   order. Particles and vertices are renumbered in that order (see
//!   [`writer::write_order`]); incoming and outgoing lists keep their order,
//!   so reading the output and writing it again gives the same bytes.
//! - Every vertex is an explicit `V` line with its incoming list (never an
//!   implicit parent > 0); a vertex without incoming particles cannot be
//!   written that way and is an error naming it, as is a cycle in an event
//!   that does not declare cycles. In one that does, when no vertex is ready
//!   the first vertex (by arena index) with some incoming particle written is
//!   written next, its `V` line listing particles that follow (as HepMC3
//!   writes such events; Delphes links them all the same).
//! - All attribute lines come after `W` and before the first `V`/`P` line (as
//!   HepMC3 writes them): the event's understood fields (alphabetically, as
//!   HepMC3 orders them), its verbatim attributes in model order, then those
//!   of particles and vertices in output order. `theta`/`phi` are written
//!   when not +0, `lhe_spin` when not NaN and not 9, `lhe_lifetime` when not
//!   NaN and not 0 (LHE's "unknown" values; reading gives NaN back).
//!   `GenPdfInfo` always has 9 fields (pdf ids `0 0` when unknown), and an
//!   empty [`crate::event::CrossSection`] is written as `0 0` like HepMC3 does.
//!   `Event::heavy_ion` (a HepMC2 `H` line) is written as the `GenHeavyIon`
//!   HepMC3 writes for it (`v0`, the 13 fields, `0 -1 -1 -1 -1 -1 0 0`); a
//!   verbatim `GenHeavyIon` is written instead, in the same place.
//! - Floats use [`crate::io::WriteOptions::float_style`], integers are
//!   integers. `max_weights` keeps the first weights, weight names and
//!   per-weight cross sections. Lines must stay below
//!   [`crate::io::DELPHES_MAX_LINE`] bytes unless `no_line_limit` is set.
//! - Whitespace inside a weight name becomes `_`: HepMC3's reader splits
//!   names at whitespace and then rejects every event. Newlines in weight
//!   names and tool fields cannot be represented (they are the separators).
//!   Two names written alike (equal, or equal once whitespace is `_`) are an
//!   event error: HepMC3 refuses two weights of one name
//!   (`GenRunInfo::set_weight_names`).
//! - The header declares the weight names of the first event's run. When a
//!   later event's run has more (names met in the middle of an input), a
//!   `W` line of all its names comes right before that event, as HepMC3
//!   writes run information that changed between events.
//! - `RunInfo` beams, processes and LHE content have no Asciiv3 form and are
//!   not written; the header's version is always `3.02.06`.
//!
//! ```
//! use quirk_merge::io::{hepmc3, WriteOptions};
//! use quirk_merge::Event;
//! let text = b"HepMC::Version 3.02.06\nHepMC::Asciiv3-START_EVENT_LISTING\n\
//! E 1 1 3\nU GEV MM\nP 1 0 2212 0 0 7000 7000 0.938 4\nP 2 0 2212 0 0 -7000 7000 0.938 4\n\
//! V -1 0 [1,2]\nP 3 -1 25 0 0 0 125 125 1\nHepMC::Asciiv3-END_EVENT_LISTING\n";
//! let mut reader = hepmc3::Reader::new(&text[..], "example")?;
//! let mut event = Event::new();
//! assert!(reader.read_event(&mut event)?);
//! assert_eq!(event.vertices[0].incoming.len(), 2);
//! let mut writer = hepmc3::Writer::new(Vec::new(), WriteOptions::default());
//! writer.write_event(&event, reader.run_info())?;
//! let out = writer.finish(reader.run_info())?;
//! assert!(hepmc3::check_delphes_rules(&out).is_ok());
//! # Ok::<(), quirk_merge::Error>(())
//! ```

pub mod reader;
pub mod writer;

pub use reader::Reader;
pub use writer::{write_order, WriteOrder, Writer};

use crate::io::text::{is_space, parse_f64, parse_i64, show, Fields};
use crate::io::DELPHES_MAX_LINE;
use std::collections::HashSet;

/// The first line of the header written.
pub const VERSION_LINE: &str = "HepMC::Version 3.02.06";
/// The start-of-listing marker.
pub const START: &str = "HepMC::Asciiv3-START_EVENT_LISTING";
/// The start marker HepMC3 3.0 wrote.
pub const START_OLD: &str = "HepMC::GenEvent-START_EVENT_LISTING";
/// The end-of-listing marker.
pub const END: &str = "HepMC::Asciiv3-END_EVENT_LISTING";

/// The `GenHeavyIon` value of a HepMC2 `H` line's fields: HepMC3's `v0` form with the
/// values HepMC3's own HepMC2 reader gives the fields an `H` line lacks (centrality 0, the
/// user estimate and spectator counts -1, no plane angles or eccentricities), so that
/// HepMC3 parses it. Fields that are not the 13 of an `H` line stay as they are.
pub(crate) fn heavy_ion_attribute(fields: &str) -> String {
    if fields.split_ascii_whitespace().count() == 13 {
        format!("v0 {fields} 0 -1 -1 -1 -1 -1 0 0")
    } else {
        fields.trim().to_owned()
    }
}

/// Undo Asciiv3 escaping: `\|` is a newline, `\x` is `x` (so `\\` is `\`); `None` when
/// the text is not UTF-8. The readers refuse such text at its line: HepMC3 keeps the bytes,
/// but the event model holds text as UTF-8, and replacing them (U+FFFD) would change the
/// text without a word.
pub fn unescape(raw: &[u8]) -> Option<String> {
    if memchr::memchr(b'\\', raw).is_none() {
        return std::str::from_utf8(raw).ok().map(str::to_owned);
    }
    let mut out = Vec::with_capacity(raw.len());
    let mut bytes = raw.iter();
    while let Some(&b) = bytes.next() {
        if b != b'\\' {
            out.push(b);
            continue;
        }
        match bytes.next() {
            Some(b'|') => out.push(b'\n'),
            Some(&next) => out.push(next),
            // A lone backslash at the end stays what it is.
            None => out.push(b'\\'),
        }
    }
    String::from_utf8(out).ok()
}

/// Append `text` escaped for Asciiv3: `\` becomes `\\`, a newline `\|`.
pub fn escape_into(out: &mut Vec<u8>, text: &str) {
    for &b in text.as_bytes() {
        match b {
            b'\\' => out.extend_from_slice(b"\\\\"),
            b'\n' => out.extend_from_slice(b"\\|"),
            _ => out.push(b),
        }
    }
}

/// Check that `text` is HepMC3 Asciiv3 that Delphes 3.5's `DelphesHepMC3`
/// reads completely:
///
/// - the first two lines are `HepMC::Version ..` and
///   `HepMC::Asciiv3-START_EVENT_LISTING`, the last record line the end marker;
/// - every line is shorter than [`DELPHES_MAX_LINE`] bytes and starts with its
///   record letter;
/// - integers are written as integers, units are upper case;
/// - each event has one `V` line per vertex with the ids -1..-n_vertices,
///   each with a non-empty incoming list of existing particles;
/// - particles are numbered 1..n_particles, every parent is 0 or the id of a
///   `V` line of the event (no implicit vertices), and the number of distinct
///   vertex codes Delphes counts (`V` ids and parents) is n_vertices + 1, so
///   that the event completes;
/// - the first two particles are the beams `P 1 0 ..` and `P 2 0 ..`;
/// - an `A` line that Delphes recognises by a substring (`mpi`,
///   `signal_process_id`, `event_scale`, `alphaQCD`, `alphaQED`,
///   `GenCrossSection`, `GenPdfInfo`) has the numbers Delphes then reads
///   (otherwise Delphes stops reading).
///
/// Returns the first violation, with its line number.
pub fn check_delphes_rules(text: &[u8]) -> Result<(), String> {
    let mut checker = DelphesChecker::default();
    let mut lines = text.split(|&b| b == b'\n').peekable();
    let mut number = 0usize;
    while let Some(line) = lines.next() {
        if lines.peek().is_none() && line.is_empty() {
            break; // the text ends with a newline
        }
        number += 1;
        checker
            .line(number, line)
            .map_err(|m| format!("line {number}: {m}: '{}'", show(line)))?;
    }
    checker
        .end()
        .map_err(|m| format!("at the end (line {number}): {m}"))
}

#[derive(Default)]
struct DelphesChecker {
    started: bool,
    footer: bool,
    event: Option<DelphesEvent>,
}

struct DelphesEvent {
    line: usize,
    n_vertices: i64,
    n_particles: i64,
    particles: i64,
    vertex_ids: HashSet<i64>,
    parents: HashSet<i64>,
}

impl DelphesChecker {
    fn line(&mut self, number: usize, line: &[u8]) -> Result<(), String> {
        if line.len() >= DELPHES_MAX_LINE {
            return Err(format!(
                "{} bytes long; Delphes reads lines of fewer than {DELPHES_MAX_LINE} bytes",
                line.len()
            ));
        }
        if number == 1 {
            return match line.strip_prefix(b"HepMC::Version ") {
                Some(_) => Ok(()),
                None => Err("the first line must be 'HepMC::Version ...'".into()),
            };
        }
        if number == 2 {
            if line != START.as_bytes() {
                return Err(format!("the second line must be '{START}'"));
            }
            self.started = true;
            return Ok(());
        }
        if line.is_empty() {
            return Ok(());
        }
        if self.footer {
            return Err("content after the end marker".into());
        }
        if line.starts_with(b"HepMC::") {
            if line != END.as_bytes() {
                return Err("unexpected HepMC:: line".into());
            }
            self.end_event()?;
            self.footer = true;
            return Ok(());
        }
        if is_space(line[0]) || (line.len() > 1 && !is_space(line[1])) {
            return Err("a line must start with its record letter and a space".into());
        }
        let mut f = Fields::new(&line[1..]);
        match line[0] {
            b'E' => {
                self.end_event()?;
                let _number = int(&mut f, "event number")?;
                let n_vertices = int(&mut f, "n_vertices")?;
                let n_particles = int(&mut f, "n_particles")?;
                if n_vertices < 0 || n_particles < 1 {
                    return Err("an event needs n_vertices >= 0 and at least one particle".into());
                }
                position(&mut f)?;
                self.event = Some(DelphesEvent {
                    line: number,
                    n_vertices,
                    n_particles,
                    particles: 0,
                    vertex_ids: HashSet::new(),
                    parents: HashSet::new(),
                });
            }
            b'U' => {
                let m = f.next_token().unwrap_or_default();
                let l = f.next_token().unwrap_or_default();
                if !(m == b"GEV" || m == b"MEV") || !(l == b"MM" || l == b"CM") {
                    return Err("units must be GEV|MEV and MM|CM".into());
                }
            }
            b'W' => {
                if self.event.is_some() {
                    for t in f {
                        parse_f64(t)
                            .ok_or_else(|| format!("weight '{}' is not a number", show(t)))?;
                    }
                }
            }
            b'T' => {}
            b'A' => delphes_attribute(&line[1..])?,
            b'V' => {
                let ev = self.event.as_mut().ok_or("V line outside an event")?;
                let id = int(&mut f, "vertex id")?;
                let _status = int(&mut f, "vertex status")?;
                if id >= 0 || -id > ev.n_vertices {
                    return Err(format!("vertex id {id} outside -1..-{}", ev.n_vertices));
                }
                if !ev.vertex_ids.insert(id) {
                    return Err(format!("vertex {id} written twice"));
                }
                let rest = f.rest();
                let close = memchr::memchr(b']', rest).ok_or("no incoming list [..]")?;
                let inner = rest
                    .get(1..close)
                    .filter(|_| rest[0] == b'[')
                    .ok_or("no incoming list [..]")?;
                if inner.trim_ascii().is_empty() {
                    return Err(format!("vertex {id} has an empty incoming list"));
                }
                for piece in inner.split(|&b| b == b',') {
                    let p = parse_i64(piece.trim_ascii()).ok_or_else(|| {
                        format!("incoming particle '{}' is not an integer", show(piece))
                    })?;
                    if p < 1 || p > ev.n_particles {
                        return Err(format!(
                            "incoming particle {p} outside 1..{}",
                            ev.n_particles
                        ));
                    }
                }
                let mut after = Fields::new(&rest[close + 1..]);
                position(&mut after)?;
            }
            b'P' => {
                let ev = self.event.as_mut().ok_or("P line outside an event")?;
                let id = int(&mut f, "particle id")?;
                ev.particles += 1;
                if id != ev.particles {
                    return Err(format!("particle id {id}, expected {}", ev.particles));
                }
                let parent = int(&mut f, "parent")?;
                if parent > 0 {
                    return Err(
                        "parent > 0 (an implicit vertex); Delphes needs explicit V lines".into(),
                    );
                }
                if id <= 2 && parent != 0 {
                    return Err("the first two particles must be the beams, with parent 0".into());
                }
                ev.parents.insert(parent);
                let _pdg = int(&mut f, "PDG id")?;
                for what in ["px", "py", "pz", "e", "m"] {
                    let t = f.next_token().ok_or(format!("missing {what}"))?;
                    parse_f64(t).ok_or(format!("{what} '{}' is not a number", show(t)))?;
                }
                let _status = int(&mut f, "status")?;
                if let Some(t) = f.next_token() {
                    return Err(format!("unexpected field '{}'", show(t)));
                }
            }
            other => return Err(format!("unknown record letter '{}'", other as char)),
        }
        Ok(())
    }

    fn end_event(&mut self) -> Result<(), String> {
        let Some(ev) = self.event.take() else {
            return Ok(());
        };
        let at = ev.line;
        if ev.particles != ev.n_particles {
            return Err(format!(
                "event at line {at}: {} particles, its E line declares {}",
                ev.particles, ev.n_particles
            ));
        }
        if ev.vertex_ids.len() as i64 != ev.n_vertices {
            return Err(format!(
                "event at line {at}: {} V lines, its E line declares {} vertices",
                ev.vertex_ids.len(),
                ev.n_vertices
            ));
        }
        if let Some(p) = ev
            .parents
            .iter()
            .find(|&&p| p != 0 && !ev.vertex_ids.contains(&p))
        {
            return Err(format!("event at line {at}: parent {p} has no V line"));
        }
        let codes = ev.vertex_ids.union(&ev.parents).count() as i64;
        if codes != ev.n_vertices + 1 {
            return Err(format!(
                "event at line {at}: Delphes counts {codes} vertex codes, n_vertices + 1 = {}; the event would never complete",
                ev.n_vertices + 1
            ));
        }
        Ok(())
    }

    fn end(&mut self) -> Result<(), String> {
        if !self.started {
            return Err("no HepMC3 header".into());
        }
        self.end_event()?;
        if !self.footer {
            return Err(format!("no '{END}' line"));
        }
        Ok(())
    }
}

fn int(f: &mut Fields<'_>, what: &str) -> Result<i64, String> {
    let t = f.next_token().ok_or(format!("missing {what}"))?;
    parse_i64(t).ok_or(format!("{what} '{}' is not an integer", show(t)))
}

fn position(f: &mut Fields<'_>) -> Result<(), String> {
    match f.next_token() {
        None => Ok(()),
        Some(b"@") => {
            for c in ["x", "y", "z", "t"] {
                let t = f.next_token().ok_or(format!("missing position {c}"))?;
                parse_f64(t).ok_or(format!("position {c} '{}' is not a number", show(t)))?;
            }
            match f.next_token() {
                None => Ok(()),
                Some(t) => Err(format!("unexpected field '{}'", show(t))),
            }
        }
        Some(t) => Err(format!("unexpected field '{}'", show(t))),
    }
}

/// Delphes looks for these substrings in `A` lines, in this order, and then
/// reads numbers right after the first one found: (key, number of ints, number of floats).
const DELPHES_KEYS: [(&str, usize, usize); 7] = [
    ("mpi", 1, 0),
    ("signal_process_id", 1, 0),
    ("event_scale", 0, 1),
    ("alphaQCD", 0, 1),
    ("alphaQED", 0, 1),
    ("GenCrossSection", 0, 2),
    ("GenPdfInfo", 2, 5),
];

fn delphes_attribute(rest: &[u8]) -> Result<(), String> {
    for (key, ints, floats) in DELPHES_KEYS {
        let Some(at) = memchr::memmem::find(rest, key.as_bytes()) else {
            continue;
        };
        let mut f = Fields::new(&rest[at + key.len()..]);
        for i in 0..ints + floats {
            let t = f.next_token().unwrap_or_default();
            let ok = if i < ints {
                parse_i64(t).is_some()
            } else {
                parse_f64(t).is_some()
            };
            if !ok {
                return Err(format!("Delphes reads this as '{key}' and expects {ints} integers and {floats} numbers after it"));
            }
        }
        return Ok(());
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn escaping_round_trips() {
        for s in [
            "plain",
            "a\\b",
            "two\nlines",
            "pipe | alone",
            "\\|",
            "end\\",
        ] {
            let mut out = Vec::new();
            escape_into(&mut out, s);
            assert_eq!(
                unescape(&out).as_deref(),
                Some(s),
                "escaped as {}",
                String::from_utf8_lossy(&out)
            );
        }
        assert_eq!(unescape(b"a\\|b\\|c").as_deref(), Some("a\nb\nc"));
        assert_eq!(unescape(b"x\\y").as_deref(), Some("xy"));
        assert_eq!(unescape(b"lone\\").as_deref(), Some("lone\\"));
        // not UTF-8 (Latin-1), also once unescaped; a backslash between the bytes of a
        // character leaves the character
        assert_eq!(unescape(b"caf\xe9"), None);
        assert_eq!(unescape(b"caf\\\xe9"), None);
        assert_eq!(unescape(b"caf\xc3\\\xa9").as_deref(), Some("caf\u{e9}"));
    }

    const GOOD: &str = "HepMC::Version 3.02.06\nHepMC::Asciiv3-START_EVENT_LISTING\n\
        E 1 1 3\nU GEV MM\nA 0 mpi 2\nP 1 0 2212 0 0 1 1 0.9 4\nP 2 0 2212 0 0 -1 1 0.9 4\n\
        V -1 0 [1,2]\nP 3 -1 25 0 0 0 125 125 1\nHepMC::Asciiv3-END_EVENT_LISTING\n";

    #[test]
    fn checker_accepts_a_good_event() {
        assert_eq!(check_delphes_rules(GOOD.as_bytes()), Ok(()));
    }

    #[test]
    fn checker_names_each_violation() {
        let cases = [
            (
                "V -1 0 [1,2]",
                "V -1 0 []",
                "line 8: vertex -1 has an empty incoming list",
            ),
            ("P 3 -1 25", "P 3 2 25", "line 9: parent > 0"),
            (
                "P 2 0 2212",
                "P 2 -1 2212",
                "line 7: the first two particles",
            ),
            ("E 1 1 3", "E 1 2 3", "V lines, its E line declares 2"),
            (
                "E 1 1 3",
                "E 1.0 1 3",
                "line 3: event number '1.0' is not an integer",
            ),
            (
                "A 0 mpi 2",
                "A 0 mpi two",
                "line 5: Delphes reads this as 'mpi'",
            ),
            ("U GEV MM", "U GeV mm", "line 4: units"),
            (
                "HepMC::Asciiv3-END_EVENT_LISTING\n",
                "",
                "no 'HepMC::Asciiv3-END_EVENT_LISTING' line",
            ),
        ];
        for (from, to, expected) in cases {
            let text = GOOD.replacen(from, to, 1);
            let err = check_delphes_rules(text.as_bytes()).unwrap_err();
            assert!(err.contains(expected), "{from} -> {to}: {err}");
        }
        let long = GOOD.replacen(
            "A 0 mpi 2",
            &format!("A 0 note {}", "x".repeat(DELPHES_MAX_LINE)),
            1,
        );
        let err = check_delphes_rules(long.as_bytes()).unwrap_err();
        assert!(err.starts_with("line 5: 16392 bytes long"), "{err}");
    }
}
