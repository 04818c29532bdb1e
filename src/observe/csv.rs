//! The per-event observables CSV: written streaming by `quirk-observe
//! observe`, read back by `select` and `plot`.
//!
//! One header line, then one row per event, comma-separated, numbers in their
//! shortest exact form, `nan` for a missing value (pandas and numpy read it
//! as NaN). Columns, in this order ([`COLUMNS`]):
//!
//! | column | meaning |
//! |---|---|
//! | `event` | event number as read |
//! | `weight` | nominal event weight |
//! | `xsec_pb` | sample cross section known at this event, pb (`nan` unknown) |
//! | `n_jets` | jets with pT above the jet threshold in the jet acceptance |
//! | `jet1_pt`, `jet1_eta`, `jet1_y`, `jet1_phi`, `jet1_m` | leading jet (GeV, rad) |
//! | `jet2_pt`, ... `jet2_m` | second jet |
//! | `m_jj` | invariant mass of the two leading jets, GeV |
//! | `y_star` | (y1 - y2)/2 of the two leading jets |
//! | `n_tracks` | number of tracks (`nan` when the input has no tracks) |
//! | `mean_abs_dtheta` | mean abs(theta - pi/2) of the tracks, rad |
//! | `sphericity_t` | transverse sphericity of the tracks (linearised tensor) |
//! | `mean_dr2` | mean (Delta R)^2 over track pairs |

use super::observables::{JetKinematics, Observables};
use crate::error::{Error, Result};
use crate::io::float::{push_f64, push_int, FloatStyle};
use crate::io::text::{parse_f64, parse_i64, show, LineReader};
use std::io::{BufRead, Write};

/// The columns of the per-event CSV, in order.
pub const COLUMNS: [&str; 20] = [
    "event",
    "weight",
    "xsec_pb",
    "n_jets",
    "jet1_pt",
    "jet1_eta",
    "jet1_y",
    "jet1_phi",
    "jet1_m",
    "jet2_pt",
    "jet2_eta",
    "jet2_y",
    "jet2_phi",
    "jet2_m",
    "m_jj",
    "y_star",
    "n_tracks",
    "mean_abs_dtheta",
    "sphericity_t",
    "mean_dr2",
];

/// True when a header line is that of the per-event observables CSV.
pub fn is_observables_header(header: &[u8]) -> bool {
    let names = super::particle_table::header_names(header);
    ["weight", "m_jj", "n_tracks"]
        .iter()
        .all(|c| names.iter().any(|n| n == c))
}

/// Streaming writer of the per-event CSV (the header is written first, once).
pub struct ObservablesWriter<W: Write> {
    inner: W,
    name: String,
    buf: Vec<u8>,
    wrote_header: bool,
}

fn push_value(buf: &mut Vec<u8>, v: f64) {
    push_f64(buf, v, FloatStyle::Shortest);
    buf.push(b',');
}

impl<W: Write> ObservablesWriter<W> {
    /// A writer on `inner`; `name` names the output in errors.
    pub fn new(inner: W, name: &str) -> Self {
        ObservablesWriter {
            inner,
            name: name.to_string(),
            buf: Vec::with_capacity(512),
            wrote_header: false,
        }
    }

    fn header(&mut self) {
        if !self.wrote_header {
            self.wrote_header = true;
            self.buf.extend_from_slice(COLUMNS.join(",").as_bytes());
            self.buf.push(b'\n');
        }
    }

    /// Write one event's row.
    pub fn write(&mut self, o: &Observables) -> Result<()> {
        self.buf.clear();
        self.header();
        push_int(&mut self.buf, o.event);
        self.buf.push(b',');
        push_value(&mut self.buf, o.weight);
        push_value(&mut self.buf, o.cross_section_pb);
        push_int(&mut self.buf, o.n_jets);
        self.buf.push(b',');
        for j in [&o.jet1, &o.jet2] {
            for v in [j.pt, j.eta, j.y, j.phi, j.mass] {
                push_value(&mut self.buf, v);
            }
        }
        push_value(&mut self.buf, o.m_jj);
        push_value(&mut self.buf, o.y_star);
        match o.n_tracks {
            Some(n) => push_int(&mut self.buf, n),
            None => self.buf.extend_from_slice(b"nan"),
        }
        self.buf.push(b',');
        push_value(&mut self.buf, o.mean_abs_dtheta);
        push_value(&mut self.buf, o.sphericity_t);
        push_f64(&mut self.buf, o.mean_dr2, FloatStyle::Shortest);
        self.buf.push(b'\n');
        self.inner
            .write_all(&self.buf)
            .map_err(|e| Error::io(&self.name, e))
    }

    /// Write the header if no row was written, flush, and give back the output.
    pub fn finish(mut self) -> Result<W> {
        self.buf.clear();
        self.header();
        self.inner
            .write_all(&self.buf)
            .map_err(|e| Error::io(&self.name, e))?;
        self.inner.flush().map_err(|e| Error::io(&self.name, e))?;
        Ok(self.inner)
    }
}

/// Streaming reader of the per-event CSV. Columns are found by name (any
/// order; unknown columns ignored; `event` and `xsec_pb` optional).
pub struct ObservablesReader<R> {
    lines: LineReader<R>,
    index: [Option<usize>; COLUMNS.len()],
    count: usize,
    fields: Vec<(usize, usize)>,
    rows: u64,
}

impl<R: BufRead> ObservablesReader<R> {
    /// Read the header; `name` names the input in errors.
    pub fn new(inner: R, name: &str) -> Result<Self> {
        let mut lines = LineReader::new(inner, name);
        let header = loop {
            match lines.next_line()? {
                None => {
                    return Err(lines.truncated("expected the header line of an observables CSV"))
                }
                Some(l) if l.trim_ascii().is_empty() => continue,
                Some(l) => break l.to_vec(),
            }
        };
        let names = super::particle_table::header_names(&header);
        let mut index = [None; COLUMNS.len()];
        for (k, c) in COLUMNS.iter().enumerate() {
            index[k] = names.iter().position(|n| n == c);
            if index[k].is_none() && !matches!(*c, "event" | "xsec_pb") {
                return Err(lines.error(format!(
                    "the header has no column '{c}': expected the observables CSV written by quirk-observe observe"
                )));
            }
        }
        Ok(ObservablesReader {
            lines,
            index,
            count: names.len(),
            fields: Vec::new(),
            rows: 0,
        })
    }

    fn value(&self, column: usize) -> Result<f64> {
        let Some(k) = self.index[column] else {
            return Ok(f64::NAN);
        };
        let (a, b) = self.fields[k];
        let tok = self.lines.current()[a..b].trim_ascii();
        if tok.is_empty() {
            return Ok(f64::NAN);
        }
        parse_f64(tok).ok_or_else(|| {
            self.lines.error(format!(
                "expected {} (a number or nan), found '{}'",
                COLUMNS[column],
                show(tok)
            ))
        })
    }

    /// A count column (`n_jets`, `n_tracks`): an integer from 0 to 2^32 - 1 (`12` or `12.0`).
    /// `nan` or an empty field is `None` when `missing_ok` (`observe` writes `nan` for an input
    /// without tracks). A negative, fractional or infinite count was read as 0, truncated or
    /// as "no tracks", silently: it is an error naming the line, the column and the value.
    fn count_value(&self, column: usize, missing_ok: bool) -> Result<Option<u32>> {
        let x = self.value(column)?;
        if x.is_nan() && missing_ok {
            return Ok(None);
        }
        if x >= 0.0 && x <= u32::MAX as f64 && x.fract() == 0.0 {
            return Ok(Some(x as u32));
        }
        let (a, b) = self.fields[self.index[column].unwrap_or(0)];
        let tok = self.lines.current()[a..b].trim_ascii();
        Err(self.lines.error(format!(
            "expected {} (a count: an integer >= 0{}), found '{}'",
            COLUMNS[column],
            if missing_ok { ", or nan" } else { "" },
            show(tok)
        )))
    }

    /// True when the file has an `event` column (without it rows are numbered 1, 2, ...).
    pub fn has_event_column(&self) -> bool {
        self.index[0].is_some()
    }

    /// A bad-input error (exit 2) about the row last read, naming the file, its line and the
    /// row number (as `event N`).
    pub fn error(&self, message: impl Into<String>) -> Error {
        self.lines.error(message)
    }

    /// Read the next row into `out`; `false` at the end of input.
    pub fn read(&mut self, out: &mut Observables) -> Result<bool> {
        loop {
            match self.lines.next_line()? {
                None => return Ok(false),
                Some(l) if l.trim_ascii().is_empty() => continue,
                Some(_) => break,
            }
        }
        self.rows += 1;
        self.lines.event = self.rows;
        let line = self.lines.current();
        self.fields.clear();
        let mut start = 0;
        for (i, &b) in line.iter().enumerate() {
            if b == b',' {
                self.fields.push((start, i));
                start = i + 1;
            }
        }
        self.fields.push((start, line.len()));
        // A row with more fields than the header was read without its extra ones (and join
        // dropped them): a shifted row, refused as one with too few.
        if self.fields.len() != self.count {
            return Err(self.lines.error(format!(
                "expected {} fields as in the header, found {}",
                self.count,
                self.fields.len()
            )));
        }
        let v = |c: usize| self.value(c);
        out.event = match self.index[0] {
            Some(k) => {
                let (a, b) = self.fields[k];
                let tok = self.lines.current()[a..b].trim_ascii();
                parse_i64(tok).ok_or_else(|| {
                    self.lines.error(format!(
                        "expected the event number (an integer), found '{}'",
                        show(tok)
                    ))
                })?
            }
            None => self.rows as i64,
        };
        out.weight = v(1)?;
        out.cross_section_pb = v(2)?;
        out.n_jets = self.count_value(3, false)?.unwrap_or(0);
        let jet = |base: usize| -> Result<JetKinematics> {
            Ok(JetKinematics {
                pt: v(base)?,
                eta: v(base + 1)?,
                y: v(base + 2)?,
                phi: v(base + 3)?,
                mass: v(base + 4)?,
            })
        };
        out.jet1 = jet(4)?;
        out.jet2 = jet(9)?;
        out.m_jj = v(14)?;
        out.y_star = v(15)?;
        out.n_tracks = self.count_value(16, true)?;
        out.mean_abs_dtheta = v(17)?;
        out.sphericity_t = v(18)?;
        out.mean_dr2 = v(19)?;
        Ok(true)
    }
}
