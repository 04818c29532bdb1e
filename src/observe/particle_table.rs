//! A plain particle table as input: CSV (or TSV) with a header naming the
//! columns, one particle per row, the rows of one event consecutive.
//!
//! Columns (names case-insensitive, any order, unknown columns ignored):
//! - `event` (required): rows with the same value in a row form one event; event
//!   numbers increase from one event to the next, so a number that goes back (the
//!   rows of an event not contiguous, or two tables concatenated) is an error, as in
//!   the Delphes object table: it used to be read as a second event of that number;
//! - `px`, `py`, `pz`, `e` (required): momentum in GeV;
//! - `pdg_id` (or `pdg`, `id`, optional): with it, visibility and charge follow
//!   the truth-level rules (PDG table, neutrinos invisible); without it every
//!   row is a visible neutral particle unless `charge` says otherwise;
//! - `status` (optional, default 1): rows with another status are skipped;
//! - `charge` (optional, in e): overrides the charge from `pdg_id`;
//! - `weight` (optional, default 1): the event weight (taken from the event's first row).
//!
//! Lines starting with `#` and blank lines are skipped. An event without
//! particles cannot be written in this format.
//!
//! ```text
//! event,px,py,pz,e,pdg_id
//! 1,10.5,-2.0,30.1,31.94,211
//! 1,-9.0,1.0,-5.0,10.34,22
//! 2,...
//! ```

use super::inputs::{EventInputs, ObserveOptions};
use crate::error::Result;
use crate::io::text::{parse_f64, parse_i64, show, LineReader};
use crate::kinematics::FourVector;
use crate::pdg;
use std::io::BufRead;

/// Column positions of a particle table.
#[derive(Debug, Clone, Copy)]
struct Columns {
    event: usize,
    px: usize,
    py: usize,
    pz: usize,
    e: usize,
    pdg_id: Option<usize>,
    status: Option<usize>,
    charge: Option<usize>,
    weight: Option<usize>,
    count: usize,
}

/// The separator of a header line: a comma when there is one, else a tab.
pub(crate) fn separator_of(header: &[u8]) -> u8 {
    if header.contains(&b',') {
        b','
    } else {
        b'\t'
    }
}

/// The column names of a header line, trimmed and lower-cased.
pub(crate) fn header_names(header: &[u8]) -> Vec<String> {
    let sep = separator_of(header);
    header
        .split(|&b| b == sep)
        .map(|s| String::from_utf8_lossy(s.trim_ascii()).to_ascii_lowercase())
        .collect()
}

/// True when a header line names the columns of a particle table.
pub fn is_particle_table_header(header: &[u8]) -> bool {
    let names = header_names(header);
    ["event", "px", "py", "pz", "e"]
        .iter()
        .all(|c| names.iter().any(|n| n == c))
}

impl Columns {
    fn from_header(names: &[String]) -> std::result::Result<Columns, String> {
        let find = |aliases: &[&str]| names.iter().position(|n| aliases.contains(&n.as_str()));
        let need = |aliases: &[&str]| {
            find(aliases).ok_or_else(|| {
                format!(
                    "the header has no column '{}' (a particle table needs event, px, py, pz, e; found: {})",
                    aliases[0],
                    names.join(", ")
                )
            })
        };
        Ok(Columns {
            event: need(&["event"])?,
            px: need(&["px"])?,
            py: need(&["py"])?,
            pz: need(&["pz"])?,
            e: need(&["e", "energy"])?,
            pdg_id: find(&["pdg_id", "pdg", "id", "pid"]),
            status: find(&["status"]),
            charge: find(&["charge", "q"]),
            weight: find(&["weight"]),
            count: names.len(),
        })
    }
}

/// Event number and weight of an event read from a particle table.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TableEvent {
    /// The value of the `event` column.
    pub number: i64,
    /// The event weight (1 without a `weight` column).
    pub weight: f64,
}

/// Streaming reader of a particle table.
pub struct ParticleTableReader<R> {
    lines: LineReader<R>,
    columns: Columns,
    separator: u8,
    fields: Vec<(usize, usize)>,
    events: u64,
    /// The number of the last event read, for the check that numbers increase.
    last: Option<i64>,
}

impl<R: BufRead> ParticleTableReader<R> {
    /// Read the header of a table; `name` names the input in errors.
    pub fn new(inner: R, name: &str) -> Result<Self> {
        let mut lines = LineReader::new(inner, name);
        loop {
            let Some(line) = lines.next_line()? else {
                return Err(lines.truncated(
                    "expected a header line naming the columns (event,px,py,pz,e,...)",
                ));
            };
            let trimmed = line.trim_ascii();
            if trimmed.is_empty() || trimmed.starts_with(b"#") {
                continue;
            }
            let separator = separator_of(trimmed);
            let names = header_names(trimmed);
            let columns = Columns::from_header(&names).map_err(|m| lines.error(m))?;
            return Ok(ParticleTableReader {
                lines,
                columns,
                separator,
                fields: Vec::new(),
                events: 0,
                last: None,
            });
        }
    }

    fn split(&mut self) -> Result<()> {
        let line = self.lines.current();
        self.fields.clear();
        let mut start = 0;
        for (i, &b) in line.iter().enumerate() {
            if b == self.separator {
                self.fields.push((start, i));
                start = i + 1;
            }
        }
        self.fields.push((start, line.len()));
        if self.fields.len() < self.columns.count {
            return Err(self.lines.error(format!(
                "expected {} fields as in the header, found {}",
                self.columns.count,
                self.fields.len()
            )));
        }
        Ok(())
    }

    fn field(&self, k: usize) -> &[u8] {
        let (a, b) = self.fields[k];
        self.lines.current()[a..b].trim_ascii()
    }

    fn number(&self, k: usize, what: &str) -> Result<f64> {
        let tok = self.field(k);
        parse_f64(tok).ok_or_else(|| {
            self.lines
                .error(format!("expected {what} (a number), found '{}'", show(tok)))
        })
    }

    fn event_number(&self) -> Result<i64> {
        let tok = self.field(self.columns.event);
        if let Some(v) = parse_i64(tok) {
            return Ok(v);
        }
        match parse_f64(tok) {
            Some(v) if v.fract() == 0.0 && v.abs() < 9e15 => Ok(v as i64),
            _ => Err(self.lines.error(format!(
                "expected the event number (an integer), found '{}'",
                show(tok)
            ))),
        }
    }

    /// Read the next event's particles into `inputs` (cleared first); `None` at the end.
    pub fn read_event(
        &mut self,
        inputs: &mut EventInputs,
        options: &ObserveOptions,
    ) -> Result<Option<TableEvent>> {
        inputs.clear();
        let mut current: Option<TableEvent> = None;
        while let Some(line) = self.lines.next_line()? {
            let trimmed = line.trim_ascii();
            if trimmed.is_empty() || trimmed.starts_with(b"#") {
                continue;
            }
            self.split()?;
            let number = self.event_number()?;
            match current {
                Some(ev) if ev.number != number => {
                    self.lines.push_back();
                    break;
                }
                Some(_) => {}
                None => {
                    if let Some(last) = self.last.filter(|&last| number <= last) {
                        return Err(self.lines.error(format!(
                            "event number {number} after event {last}: the rows of one event must be contiguous and event numbers must increase"
                        )));
                    }
                    self.last = Some(number);
                    self.events += 1;
                    self.lines.event = self.events;
                    let weight = match self.columns.weight {
                        Some(k) => self.number(k, "the event weight")?,
                        None => 1.0,
                    };
                    current = Some(TableEvent { number, weight });
                }
            }
            self.particle(inputs, options)?;
        }
        Ok(current)
    }

    fn particle(&self, inputs: &mut EventInputs, options: &ObserveOptions) -> Result<()> {
        let c = self.columns;
        if let Some(k) = c.status {
            let tok = self.field(k);
            let status = parse_i64(tok).ok_or_else(|| {
                self.lines.error(format!(
                    "expected the status (an integer), found '{}'",
                    show(tok)
                ))
            })?;
            if status != 1 {
                return Ok(());
            }
        }
        let p = FourVector::new(
            self.number(c.px, "px")?,
            self.number(c.py, "py")?,
            self.number(c.pz, "pz")?,
            self.number(c.e, "e")?,
        );
        if !p.is_finite() {
            return Err(self.lines.error("the momentum is not finite"));
        }
        let (visible, mut charge3) = match c.pdg_id {
            Some(k) => {
                let tok = self.field(k);
                let id = parse_i64(tok)
                    .and_then(|v| i32::try_from(v).ok())
                    .ok_or_else(|| {
                        self.lines.error(format!(
                            "expected the PDG id (an integer), found '{}'",
                            show(tok)
                        ))
                    })?;
                match pdg::charge3(id) {
                    Some(q) => (!pdg::is_neutrino(id), q),
                    None => (false, 0),
                }
            }
            None => (true, 0),
        };
        if let Some(k) = c.charge {
            let q = self.number(k, "the charge")?;
            charge3 = (3.0 * q).round() as i32;
        }
        inputs.push_particle(p, visible, charge3, options);
        Ok(())
    }
}
