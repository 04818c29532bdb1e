//! Object tables: one reconstructed object per row, CSV or TSV, as
//! `tools/delphes_to_table.py` writes them from a Delphes ROOT file.
//!
//! ```text
//! event,kind,pt,eta,phi,mass,charge,btag,weight
//! 0,electron,61.53,-0.532,2.817,0,-1,0,0.00125
//! 0,jet,88.2,1.024,-0.321,9.73,0,1,0.00125
//! 0,met,12.4,0,1.17,0,0,0,0.00125
//! 0,track,0.734,-1.402,3.05,0.13957,1,0,0.00125
//! 2,jet,140.05,0.51,2.2,12.5,0,0,0.0025
//! ```
//!
//! The layout:
//! - The first line that is neither blank nor a `#` comment is the header, naming the
//!   columns. The delimiter is a tab when the header holds one, else a comma.
//! - Columns are found by name, ignoring case, in any order:
//!
//!   | column   | content                                                     | when absent |
//!   |----------|-------------------------------------------------------------|-------------|
//!   | `event`  | event number, an integer (`entry` is accepted as its name)  | required    |
//!   | `kind`   | `photon`, `electron`, `muon`, `tau`, `jet`, `met`, `track`  | required    |
//!   | `pt`     | transverse momentum in GeV (MET: its magnitude)             | required    |
//!   | `eta`    | pseudorapidity                                              | required    |
//!   | `phi`    | azimuth, (-pi, pi] or [0, 2pi); read into (-pi, pi]         | required    |
//!   | `mass`   | mass in GeV                                                 | 0           |
//!   | `charge` | charge in units of e                                        | 0           |
//!   | `btag`   | b-tag (Delphes `Jet.BTag`)                                  | 0           |
//!   | `weight` | event weight, repeated on every row of the event            | 1           |
//!
//!   `kind` is read ignoring case and also takes the Delphes branch names `Photon`,
//!   `Electron`, `Muon`, `Jet`, `MissingET` and `Track`. Other columns are ignored (a
//!   pandas index column, `D0`, ...); a known column named twice is an error.
//! - Every row has as many fields as the header. A field may be quoted with `"` (a
//!   doubled `""` inside it); spaces around fields are ignored; an empty `mass`,
//!   `charge`, `btag` or `weight` field takes the default. Blank lines and `#` lines
//!   are skipped.
//! - The rows of one event are contiguous and event numbers increase from one event
//!   to the next (events without objects simply have no rows); an event number that goes
//!   back is an error, and so is a weight that differs between rows of one event.
//! - A row cut short by the end of the input is an [`Error::Truncated`](crate::Error::Truncated),
//!   and so is a last row without its line end (a cut inside its last field would
//!   otherwise pass as a shorter number or an empty field). A table has no object
//!   counts, so an input cut exactly between two rows cannot be told from a complete one.
//!
//! [`RecoObject::ntrk`] is NaN: tables do not carry it.

use super::{check_kinematics, next_row, row_error, ObjectKind, RecoEvent, RecoObject, RowError};
use crate::error::Result;
use crate::io::text::{parse_f64, parse_i64, show, LineReader};
use std::io::BufRead;

/// Headers may have this many columns at most.
const MAX_COLUMNS: usize = 1024;

/// Where the known columns are.
#[derive(Debug, Clone)]
struct Columns {
    event: usize,
    kind: usize,
    pt: usize,
    eta: usize,
    phi: usize,
    mass: Option<usize>,
    charge: Option<usize>,
    btag: Option<usize>,
    weight: Option<usize>,
    /// Number of columns of the header.
    count: usize,
}

/// Streaming reader of object tables.
///
/// ```
/// use quirk_merge::io::delphes::{table, ObjectKind, RecoEvent};
/// let text = "event\tkind\tpt\teta\tphi\tweight\n3\tjet\t50\t0.1\t4.0\t0.5\n3\tMissingET\t20\t0\t1\t0.5\n";
/// let mut reader = table::Reader::new(text.as_bytes(), "objects.tsv")?;
/// let mut event = RecoEvent::default();
/// assert!(reader.read_event(&mut event)?);
/// assert_eq!((event.number, event.weight, event.objects.len()), (3, 0.5, 2));
/// assert_eq!(event.objects[1].kind, Some(ObjectKind::Met));
/// assert!(!reader.read_event(&mut event)?);
/// # Ok::<(), quirk_merge::Error>(())
/// ```
pub struct Reader<R> {
    lines: LineReader<R>,
    delimiter: u8,
    columns: Columns,
    cells: Vec<(usize, usize)>,
    /// Number of the last event returned.
    last: Option<i64>,
    events: u64,
}

impl<R: BufRead> Reader<R> {
    /// Read the header of `inner`; `source` names the input in errors.
    pub fn new(inner: R, source: &str) -> Result<Self> {
        let mut lines = LineReader::new(inner, source);
        let mut cells = Vec::new();
        let (delimiter, columns) = loop {
            let line = match next_row(&mut lines)? {
                None => {
                    return Err(lines.truncated(
                        "expected a header line naming the columns (event, kind, pt, eta, phi, and optionally mass, charge, btag, weight)",
                    ))
                }
                Some(line) => line,
            };
            let t = line.trim_ascii();
            if t.is_empty() || t.starts_with(b"#") {
                continue;
            }
            match parse_header(line, &mut cells) {
                Ok(found) => break found,
                Err(e) => return Err(row_error(&mut lines, e)),
            }
        };
        Ok(Reader {
            lines,
            delimiter,
            columns,
            cells,
            last: None,
            events: 0,
        })
    }

    /// The delimiter found in the header (`b','` or `b'\t'`).
    pub fn delimiter(&self) -> u8 {
        self.delimiter
    }

    /// Read the next event into `event`; `Ok(false)` at the end of input.
    pub fn read_event(&mut self, event: &mut RecoEvent) -> Result<bool> {
        event.clear();
        let mut started = false;
        loop {
            let line = match next_row(&mut self.lines)? {
                None => return Ok(started),
                Some(line) => line,
            };
            let t = line.trim_ascii();
            if t.is_empty() || t.starts_with(b"#") {
                continue;
            }
            let row = split_cells(line, self.delimiter, self.columns.count, &mut self.cells)
                .and_then(|()| parse_row(line, &self.cells, &self.columns));
            let (number, weight, object) = match row {
                Ok(row) => row,
                Err(e) => return Err(row_error(&mut self.lines, e)),
            };
            if !self.lines.line_terminated() {
                // A cut inside the last field leaves a row of the right shape with
                // a shorter number or an empty (default) field: only the missing line end shows it.
                return Err(self.lines.truncated(
                    "the last row has no line end: the input may be cut inside its last field (tables end with a newline)",
                ));
            }
            if started {
                if number != event.number {
                    if number < event.number {
                        return Err(self.went_back(number, event.number));
                    }
                    self.lines.push_back();
                    self.last = Some(event.number);
                    return Ok(true);
                }
                if weight.to_bits() != event.weight.to_bits() {
                    return Err(self.lines.error(format!(
                        "weight {weight} differs from the weight {} of the event's earlier rows; every row of an event carries the event weight",
                        event.weight
                    )));
                }
            } else {
                if let Some(last) = self.last {
                    if number <= last {
                        return Err(self.went_back(number, last));
                    }
                }
                started = true;
                self.events += 1;
                self.lines.event = self.events;
                event.number = number;
                event.weight = weight;
            }
            event.objects.push(object);
        }
    }

    fn went_back(&self, number: i64, previous: i64) -> crate::Error {
        self.lines.error(format!(
            "event number {number} after event {previous}: the rows of one event must be contiguous and event numbers must increase"
        ))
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

/// The delimiter a header line uses: tab when it holds one, else comma when it holds one.
fn header_delimiter(line: &[u8]) -> Option<u8> {
    if line.contains(&b'\t') {
        Some(b'\t')
    } else if line.contains(&b',') {
        Some(b',')
    } else {
        None
    }
}

/// True for a header line of an object table (names `event` and `kind` among
/// comma- or tab-separated columns).
pub(crate) fn is_header(line: &[u8]) -> bool {
    let mut cells = Vec::new();
    parse_header(line, &mut cells).is_ok()
}

/// The delimiter and the known columns of a header line.
fn parse_header(
    line: &[u8],
    cells: &mut Vec<(usize, usize)>,
) -> std::result::Result<(u8, Columns), RowError> {
    let delimiter = header_delimiter(line).ok_or_else(|| {
        RowError::new(format!(
            "expected a header line naming the columns, separated by commas or tabs (event, kind, pt, eta, phi, ...), found '{}'",
            show(line.trim_ascii())
        ))
    })?;
    split_cells(line, delimiter, MAX_COLUMNS, cells)?;
    if cells.len() > MAX_COLUMNS {
        return Err(RowError::new(format!(
            "a header of more than {MAX_COLUMNS} columns"
        )));
    }
    let mut found: [Option<usize>; 9] = [None; 9];
    const NAMES: [&str; 9] = [
        "event", "kind", "pt", "eta", "phi", "mass", "charge", "btag", "weight",
    ];
    for (i, &(a, b)) in cells.iter().enumerate() {
        let name = &line[a..b];
        let slot = if name.eq_ignore_ascii_case(b"entry") {
            Some(0)
        } else {
            NAMES
                .iter()
                .position(|n| name.eq_ignore_ascii_case(n.as_bytes()))
        };
        if let Some(slot) = slot {
            if found[slot].is_some() {
                return Err(RowError::new(format!(
                    "the column {} is named twice in the header",
                    NAMES[slot]
                )));
            }
            found[slot] = Some(i);
        }
    }
    let missing: Vec<&str> = (0..5)
        .filter(|&i| found[i].is_none())
        .map(|i| NAMES[i])
        .collect();
    if !missing.is_empty() {
        return Err(RowError::new(format!(
            "the header lacks the column{} {}; an object table names at least event, kind, pt, eta and phi (found '{}')",
            if missing.len() > 1 { "s" } else { "" },
            missing.join(", "),
            show(line.trim_ascii())
        )));
    }
    let required = |i: usize| found[i].unwrap_or_default();
    Ok((
        delimiter,
        Columns {
            event: required(0),
            kind: required(1),
            pt: required(2),
            eta: required(3),
            phi: required(4),
            mass: found[5],
            charge: found[6],
            btag: found[7],
            weight: found[8],
            count: cells.len(),
        },
    ))
}

/// True for the spaces around a field (a tab too, unless it is the delimiter).
fn is_pad(b: u8, delimiter: u8) -> bool {
    b == b' ' || b == b'\r' || (b == b'\t' && delimiter != b'\t')
}

/// Split `line` into the byte ranges of its fields (quotes and surrounding spaces
/// removed). Stops after `max + 1` fields, so that a row with too many is seen without
/// splitting all of it.
fn split_cells(
    line: &[u8],
    delimiter: u8,
    max: usize,
    cells: &mut Vec<(usize, usize)>,
) -> std::result::Result<(), RowError> {
    cells.clear();
    let n = line.len();
    let mut i = 0;
    loop {
        while i < n && is_pad(line[i], delimiter) {
            i += 1;
        }
        if cells.len() > max {
            return Ok(());
        }
        if line.get(i) == Some(&b'"') {
            let start = i + 1;
            let mut j = start;
            loop {
                match memchr::memchr(b'"', &line[j..]) {
                    None => {
                        return Err(RowError::short(format!(
                            "field {} opens a quote that is not closed",
                            cells.len() + 1
                        )))
                    }
                    Some(k) => {
                        j += k;
                        if line.get(j + 1) == Some(&b'"') {
                            j += 2;
                        } else {
                            break;
                        }
                    }
                }
            }
            cells.push((start, j));
            i = j + 1;
            while i < n && is_pad(line[i], delimiter) {
                i += 1;
            }
            if i == n {
                return Ok(());
            }
            if line[i] != delimiter {
                return Err(RowError::new(format!(
                    "unexpected '{}' after the closing quote of field {}",
                    show(&line[i..(i + 1).min(n)]),
                    cells.len()
                )));
            }
            i += 1;
        } else {
            let end = memchr::memchr(delimiter, &line[i..]).map_or(n, |k| i + k);
            let mut e = end;
            while e > i && is_pad(line[e - 1], delimiter) {
                e -= 1;
            }
            cells.push((i, e));
            if end == n {
                return Ok(());
            }
            i = end + 1;
        }
    }
}

/// The event number, the weight and the object of one row.
fn parse_row(
    line: &[u8],
    cells: &[(usize, usize)],
    columns: &Columns,
) -> std::result::Result<(i64, f64, RecoObject), RowError> {
    if cells.len() != columns.count {
        let message = format!(
            "expected {} fields, as the header names, found {}{}",
            columns.count,
            if cells.len() > columns.count {
                "more"
            } else {
                "only "
            },
            if cells.len() > columns.count {
                String::new()
            } else {
                cells.len().to_string()
            }
        );
        return Err(if cells.len() < columns.count {
            RowError::short(message)
        } else {
            RowError::new(message)
        });
    }
    let cell = |i: usize| {
        let (a, b) = cells[i];
        &line[a..b]
    };
    let number_cell = cell(columns.event);
    let number = parse_i64(number_cell).ok_or_else(|| {
        RowError::new(format!(
            "expected the event number (an integer), found '{}'",
            show(number_cell)
        ))
    })?;
    let kind_cell = cell(columns.kind);
    let kind = ObjectKind::from_name(kind_cell).ok_or_else(|| {
        RowError::new(format!(
            "expected the object kind (photon, electron, muon, tau, jet, met or track), found '{}'",
            show(kind_cell)
        ))
    })?;
    let number_at = |i: usize, name: &str| {
        let t = cell(i);
        parse_f64(t).ok_or_else(|| {
            let message = format!("expected {name} (a number), found '{}'", show(t));
            // The last field of the last line may be a cut one.
            if i + 1 == columns.count {
                RowError::short(message)
            } else {
                RowError::new(message)
            }
        })
    };
    let optional = |i: Option<usize>, name: &str, default: f64| match i {
        Some(i) if !cell(i).is_empty() => number_at(i, name),
        _ => Ok(default),
    };
    let mut object = RecoObject {
        kind: Some(kind),
        pt: number_at(columns.pt, "pt")?,
        eta: number_at(columns.eta, "eta")?,
        phi: number_at(columns.phi, "phi")?,
        mass: optional(columns.mass, "mass", 0.0)?,
        charge: optional(columns.charge, "charge", 0.0)?,
        ntrk: f64::NAN,
        btag: optional(columns.btag, "btag", 0.0)?,
    };
    let weight = optional(columns.weight, "weight", 1.0)?;
    if !weight.is_finite() {
        return Err(RowError::new(format!("weight = {weight} is not finite")));
    }
    check_kinematics(&mut object, kind.name())?;
    Ok((number, weight, object))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn split(line: &str, d: u8) -> Vec<String> {
        let mut cells = Vec::new();
        split_cells(line.as_bytes(), d, 100, &mut cells).unwrap();
        cells.iter().map(|&(a, b)| line[a..b].to_string()).collect()
    }

    #[test]
    fn splits_quoted_and_padded_fields() {
        assert_eq!(split(" 1 , \"jet\" ,2.5,", b','), ["1", "jet", "2.5", ""]);
        assert_eq!(split("a\t b \t\"c\"\"d\"", b'\t'), ["a", "b", "c\"\"d"]);
        let mut cells = Vec::new();
        assert!(
            split_cells(b"1,\"jet,2", b',', 10, &mut cells)
                .unwrap_err()
                .short
        );
        assert!(
            !split_cells(b"1,\"jet\"x,2", b',', 10, &mut cells)
                .unwrap_err()
                .short
        );
        split_cells(b"1,2,3,4,5,6", b',', 2, &mut cells).unwrap();
        assert_eq!(cells.len(), 3);
    }

    #[test]
    fn header_finds_columns_in_any_order() {
        let mut cells = Vec::new();
        let (d, c) = parse_header(b",Kind,PHI,eta,pt,D0,entry,weight", &mut cells).unwrap();
        assert_eq!(d, b',');
        assert_eq!(
            (c.event, c.kind, c.pt, c.eta, c.phi, c.weight, c.mass, c.count),
            (6, 1, 4, 3, 2, Some(7), None, 8)
        );
        let e = parse_header(b"event,kind,pt,eta", &mut cells).unwrap_err();
        assert!(e.message.contains("lacks the column phi"), "{}", e.message);
        let e = parse_header(b"event,kind,pt,eta,phi,Eta", &mut cells).unwrap_err();
        assert!(e.message.contains("eta is named twice"), "{}", e.message);
        assert!(!is_header(b"0 1 0"));
    }
}
