//! LHC Olympics text, as Delphes' `root2lhco` and PGS write it.
//!
//! ```text
//!    #  typ      eta      phi      pt    jmas   ntrk   btag  had/em   dum1   dum2
//!    0             1        0
//!    1    1   -0.532    2.817   61.53    0.00   -1.0    0.0    0.02    0.0    0.0
//!    2    4    1.024   -0.321   88.20    9.73    7.0    1.0    2.31    0.0    0.0
//!    3    6    0.000    1.170   12.40    0.00    0.0    0.0    0.00    0.0    0.0
//! ```
//!
//! - The header row (a `#` line whose first word is `typ`) is optional and may repeat;
//!   other `#` lines and blank lines are skipped anywhere (PGS and MadGraph banners).
//! - An event starts with `0 <event number> <trigger>`; an optional fourth field is read
//!   as the event weight (some converters write it), otherwise the weight is 1.
//! - Object rows are `<index> typ eta phi pt jmas ntrk btag had/em dum1 dum2`, numbered
//!   1, 2, ... within the event; a gap in the numbering is an error (a lost row). When the
//!   header names more columns after `dum2`, rows carry that many extra numbers (ignored).
//! - `typ`: 0 photon, 1 electron, 2 muon, 3 tau, 4 jet, 6 MET. For leptons `ntrk` is the
//!   charge times the number of tracks: [`RecoObject::charge`] is its sign. `jmas` is
//!   the mass (root2lhco writes 0.11 for muons), `btag` is kept for jets only (for muons
//!   it is the index of the nearest jet), `ntrk` is kept as written for every object.
//! - `phi` in (-pi, pi] (Delphes) or [0, 2pi) (PGS) is wrapped into (-pi, pi].
//! - Every event ends with its MET row, as the format prescribes and root2lhco and PGS
//!   write it: an event without one, or an object after it, is an error — this is how an
//!   input cut between two rows is caught, since LHCO gives no object count
//!   ([`Reader::require_met`] turns the rule off for files from other writers). A row cut
//!   short by the end of the input is an [`Error::Truncated`](crate::Error::Truncated).
//! - Tracks never appear in LHCO.

use super::{check_kinematics, next_row, row_error, ObjectKind, RecoEvent, RecoObject, RowError};
use crate::error::Result;
use crate::io::text::{parse_f64, parse_i64, show, Fields, LineReader};
use std::io::BufRead;

/// The columns of an object row after the index, as the header names them.
const COLUMNS: [&str; 10] = [
    "typ", "eta", "phi", "pt", "jmas", "ntrk", "btag", "had/em", "dum1", "dum2",
];

/// Headers may name this many columns at most (a guard against a garbage header).
const MAX_COLUMNS: usize = 256;

/// Streaming LHCO reader.
///
/// ```
/// use quirk_merge::io::delphes::{lhco, ObjectKind, RecoEvent};
/// let text = "   #  typ      eta      phi      pt    jmas   ntrk   btag  had/em   dum1   dum2
///    0             7        0
///    1    2    0.500    6.000   25.00    0.11    1.0    0.0    0.00    0.0    0.0
///    2    6    0.000    1.000   10.00    0.00    0.0    0.0    0.00    0.0    0.0
/// ";
/// let mut reader = lhco::Reader::new(text.as_bytes(), "example.lhco")?;
/// let mut event = RecoEvent::default();
/// assert!(reader.read_event(&mut event)?);
/// assert_eq!(event.number, 7);
/// let muon = event.of_kind(ObjectKind::Muon).next().unwrap();
/// assert_eq!(muon.charge, 1.0);
/// assert!((muon.phi - (6.0 - 2.0 * std::f64::consts::PI)).abs() < 1e-12);
/// assert!(!reader.read_event(&mut event)?);
/// # Ok::<(), quirk_merge::Error>(())
/// ```
pub struct Reader<R> {
    lines: LineReader<R>,
    /// Extra numbers per object row beyond `dum2`, from the last header row.
    extra_columns: usize,
    require_met: bool,
    events: u64,
}

impl<R: BufRead> Reader<R> {
    /// A reader of `inner`; `source` names it in errors. Nothing is read before the first event.
    pub fn new(inner: R, source: &str) -> Result<Self> {
        Ok(Reader {
            lines: LineReader::new(inner, source),
            extra_columns: 0,
            require_met: true,
            events: 0,
        })
    }

    /// Whether every event must end with its MET row (true by default; see the module doc).
    pub fn require_met(mut self, yes: bool) -> Self {
        self.require_met = yes;
        self
    }

    /// Read the next event into `event`; `Ok(false)` at the end of input.
    pub fn read_event(&mut self, event: &mut RecoEvent) -> Result<bool> {
        event.clear();
        // The event line.
        loop {
            let line = match next_row(&mut self.lines)? {
                None => return Ok(false),
                Some(line) => line,
            };
            match classify(line) {
                Ok(Line::Data) => {}
                Ok(Line::Skip) => continue,
                Ok(Line::Header(extra)) => {
                    self.extra_columns = extra;
                    continue;
                }
                Err(e) => return Err(row_error(&mut self.lines, e)),
            }
            let parsed = parse_event_line(line);
            self.events += 1;
            self.lines.event = self.events;
            match parsed {
                Ok((number, weight)) => {
                    event.number = number;
                    event.weight = weight;
                    break;
                }
                Err(e) => return Err(row_error(&mut self.lines, e)),
            }
        }
        // Object rows up to the next event line or the end of input.
        let mut met_seen = false;
        loop {
            let line = match next_row(&mut self.lines)? {
                None => break,
                Some(line) => line,
            };
            match classify(line) {
                Ok(Line::Data) => {}
                Ok(Line::Skip) => continue,
                Ok(Line::Header(extra)) => {
                    self.extra_columns = extra;
                    continue;
                }
                Err(e) => return Err(row_error(&mut self.lines, e)),
            }
            if Fields::new(line).next() == Some(b"0") {
                self.lines.push_back();
                break;
            }
            if met_seen && self.require_met {
                return Err(self.lines.error(
                    "an object row after the MET row, which ends every LHCO event; expected an event line '0 <event number> <trigger>'",
                ));
            }
            match parse_object(line, event.objects.len() + 1, self.extra_columns) {
                Ok(object) => {
                    met_seen = object.kind == Some(ObjectKind::Met);
                    event.objects.push(object);
                }
                Err(e) => return Err(row_error(&mut self.lines, e)),
            }
        }
        if self.require_met && !met_seen {
            let message = format!(
                "event {} ends after {} object rows without its MET row (typ 6), which ends every LHCO event: the input was cut or rows are missing",
                event.number,
                event.objects.len()
            );
            return Err(if self.lines.next_line()?.is_none() {
                self.lines.truncated(message)
            } else {
                self.lines.push_back();
                self.lines.error(message)
            });
        }
        Ok(true)
    }

    /// The number of the line last read.
    pub fn line_number(&self) -> u64 {
        self.lines.line_number()
    }

    /// The underlying reader.
    pub fn get_ref(&self) -> &R {
        self.lines.get_ref()
    }

    /// Give back the underlying reader, with the bytes read ahead but not
    /// yet parsed in front of it.
    pub fn into_inner(self) -> std::io::Chain<std::io::Cursor<Vec<u8>>, R> {
        self.lines.into_inner()
    }
}

/// What a line of LHCO text is.
enum Line {
    /// An event line or an object row.
    Data,
    /// Blank or a comment.
    Skip,
    /// The header row, naming this many extra columns after `dum2`.
    Header(usize),
}

fn classify(line: &[u8]) -> std::result::Result<Line, RowError> {
    let t = line.trim_ascii();
    if t.is_empty() {
        return Ok(Line::Skip);
    }
    let Some(comment) = t.strip_prefix(b"#") else {
        return Ok(Line::Data);
    };
    let Some(n) = header_columns(comment) else {
        return Ok(Line::Skip);
    };
    if n > MAX_COLUMNS {
        return Err(RowError::new(format!(
            "a header row naming {n} columns (at most {MAX_COLUMNS} expected)"
        )));
    }
    if n < COLUMNS.len() {
        return Err(RowError::short(format!(
            "a header row naming {n} columns; expected at least the {}: {}",
            COLUMNS.len(),
            COLUMNS.join(" ")
        )));
    }
    Ok(Line::Header(n - COLUMNS.len()))
}

/// For the text after a `#`: the number of columns it names when it is the LHCO header
/// row (its first word is `typ`), else `None`.
pub(crate) fn header_columns(comment: &[u8]) -> Option<usize> {
    let mut words = Fields::new(comment);
    let first = words.next()?;
    first
        .eq_ignore_ascii_case(b"typ")
        .then(|| 1 + words.count())
}

/// True for an LHCO event line: `0 <event number> [<trigger> [<weight>]]`.
pub(crate) fn is_event_line(line: &[u8]) -> bool {
    parse_event_line(line).is_ok()
}

/// The event number and weight of an event line.
fn parse_event_line(line: &[u8]) -> std::result::Result<(i64, f64), RowError> {
    let mut fields = Fields::new(line);
    let index = fields.next().unwrap_or_default();
    if index != b"0" {
        return Err(RowError::new(match parse_i64(index) {
            Some(i) if i > 0 => format!(
                "an object row (index {i}) before any event line; expected an event line '0 <event number> <trigger>'"
            ),
            _ => format!("expected an event line '0 <event number> <trigger>', found '{}'", show(line.trim_ascii())),
        }));
    }
    let number = match fields.next() {
        None => {
            return Err(RowError::short(
                "the event line '0 <event number> <trigger>' has no event number",
            ))
        }
        Some(t) => parse_i64(t).ok_or_else(|| {
            RowError::new(format!(
                "expected the event number (an integer), found '{}'",
                show(t)
            ))
        })?,
    };
    if let Some(t) = fields.next() {
        if parse_i64(t).is_none() {
            return Err(RowError::new(format!(
                "expected the trigger word (an integer), found '{}'",
                show(t)
            )));
        }
    }
    let weight = match fields.next() {
        None => 1.0,
        Some(t) => match parse_f64(t) {
            Some(w) if w.is_finite() => w,
            _ => {
                return Err(RowError::new(format!(
                    "expected the event weight (a finite number), found '{}'",
                    show(t)
                )))
            }
        },
    };
    if let Some(t) = fields.next() {
        return Err(RowError::new(format!(
            "unexpected '{}' after '0 <event number> <trigger> <weight>'",
            show(t)
        )));
    }
    Ok((number, weight))
}

/// One object row, numbered `expected_index` in its event.
fn parse_object(
    line: &[u8],
    expected_index: usize,
    extra_columns: usize,
) -> std::result::Result<RecoObject, RowError> {
    let mut fields = Fields::new(line);
    let index = fields.next().and_then(parse_i64).filter(|&i| i > 0).ok_or_else(|| {
        RowError::new(format!(
            "expected an object row '<index> typ eta phi pt jmas ntrk btag had/em dum1 dum2', found '{}'",
            show(line.trim_ascii())
        ))
    })?;
    // Count first: a row cut short says so before anything else is judged.
    let needed = COLUMNS.len() + extra_columns;
    let present = fields.clone().count();
    if present < needed {
        let name = match COLUMNS.get(present) {
            Some(name) => name.to_string(),
            None => format!(
                "extra column {} named by the header",
                present - COLUMNS.len() + 1
            ),
        };
        return Err(RowError::short(format!(
            "missing field: expected {name} (an object row has {needed} fields after its index)"
        )));
    }
    if present > needed {
        let extra = fields.clone().nth(needed).unwrap_or_default();
        return Err(RowError::new(format!(
            "unexpected '{}' after {}: an object row has {needed} fields after its index",
            show(extra),
            if extra_columns > 0 {
                "the columns the header names"
            } else {
                "dum2"
            }
        )));
    }
    if index != expected_index as i64 {
        return Err(RowError::new(format!(
            "object index {index} where {expected_index} was expected: a row is missing or out of order"
        )));
    }
    let mut values = [0.0f64; COLUMNS.len()];
    let mut names = COLUMNS
        .iter()
        .map(|n| n.to_string())
        .chain((1..=extra_columns).map(|i| format!("extra column {i}")));
    let mut column = 0;
    while let (Some(t), Some(name)) = (fields.next(), names.next()) {
        let value = parse_f64(t).ok_or_else(|| {
            let message = format!("expected {name} (a number), found '{}'", show(t));
            // The last number of the last line may be a cut one.
            if column + 1 == needed {
                RowError::short(message)
            } else {
                RowError::new(message)
            }
        })?;
        if let Some(v) = values.get_mut(column) {
            *v = value;
        }
        column += 1;
    }
    let [typ, eta, phi, pt, jmas, ntrk, btag, ..] = values;
    let kind = (typ.fract() == 0.0)
        .then(|| ObjectKind::from_lhco_typ(typ as i64))
        .flatten()
        .ok_or_else(|| {
            RowError::new(format!(
                "typ {typ} is not an LHCO object type (0 photon, 1 electron, 2 muon, 3 tau, 4 jet, 6 MET)"
            ))
        })?;
    let charge = match kind {
        ObjectKind::Electron | ObjectKind::Muon | ObjectKind::Tau if ntrk != 0.0 => ntrk.signum(),
        _ => 0.0,
    };
    let mut object = RecoObject {
        kind: Some(kind),
        pt,
        eta,
        phi,
        mass: jmas,
        charge,
        ntrk,
        btag: if kind == ObjectKind::Jet { btag } else { 0.0 },
    };
    check_kinematics(&mut object, kind.name())?;
    Ok(object)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn read_all(text: &str) -> Result<Vec<RecoEvent>> {
        let mut r = Reader::new(text.as_bytes(), "t.lhco")?;
        let mut out = Vec::new();
        let mut ev = RecoEvent::default();
        while r.read_event(&mut ev)? {
            out.push(ev.clone());
        }
        Ok(out)
    }

    #[test]
    fn event_line_forms() {
        assert_eq!(parse_event_line(b"   0   12   6").unwrap(), (12, 1.0));
        assert_eq!(parse_event_line(b"0 3").unwrap(), (3, 1.0));
        assert_eq!(parse_event_line(b"0 3 0 +2.500E-01").unwrap(), (3, 0.25));
        assert!(parse_event_line(b"0").unwrap_err().short);
        assert!(parse_event_line(b"0 x 0").is_err());
        assert!(parse_event_line(b"1 4 0.1 0.2 3.0 0 0 0 0 0 0").is_err());
    }

    #[test]
    fn header_counts_columns() {
        assert_eq!(
            header_columns(b"  typ eta phi pt jmas ntrk btag had/em dum1 dum2"),
            Some(10)
        );
        assert_eq!(
            header_columns(b" typ eta phi pt jmas ntrk btag had/em dum1 dum2 aux1 aux2"),
            Some(12)
        );
        assert_eq!(header_columns(b" a comment"), None);
    }

    #[test]
    fn extra_columns_follow_the_header() {
        let text = "# typ eta phi pt jmas ntrk btag had/em dum1 dum2 w1\n0 1 0\n1 6 0 1.0 5.0 0 0 0 0 0 0 3.5\n";
        let evs = read_all(text).unwrap();
        assert_eq!(evs[0].objects.len(), 1);
        let err = read_all("0 1 0\n1 6 0 1.0 5.0 0 0 0 0 0 0 3.5\n")
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("t.lhco:2") && err.contains("unexpected '3.5'"),
            "{err}"
        );
    }

    #[test]
    fn met_closes_events() {
        let err = read_all("0 1 0\n1 6 0 1.0 5.0 0 0 0 0 0 0\n2 4 0 1.0 5.0 0 0 0 0 0 0\n")
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("t.lhco:3") && err.contains("after the MET row"),
            "{err}"
        );
        let err = read_all("0 1 0\n1 4 0 1.0 5.0 0 0 0 0 0 0\n").unwrap_err();
        assert!(matches!(err, crate::Error::Truncated { .. }), "{err}");
        let mut r = Reader::new(&b"0 1 0\n1 4 0 1.0 5.0 0 0 0 0 0 0\n"[..], "t")
            .unwrap()
            .require_met(false);
        let mut ev = RecoEvent::default();
        assert!(r.read_event(&mut ev).unwrap());
        assert_eq!(ev.objects.len(), 1);
    }
}
