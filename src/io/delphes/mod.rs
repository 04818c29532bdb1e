//! Readers of Delphes-like text: LHCO (root2lhco), object tables (CSV/TSV)
//! and ROOT `TTree::Scan` dumps. They all yield [`RecoEvent`]s: the
//! reconstructed objects of one event.
//!
//! One module per format, each of the same shape as the event readers:
//! `Reader::new(inner, name)` reads what precedes the first event (a header
//! row, a table header), `read_event(&mut RecoEvent) -> Result<bool>` fills
//! the caller's event (`false` at the end of input). [`open_reco`] opens a
//! file by name (gzip detected), recognises the format from the content with
//! [`detect_reco`] and returns a [`RecoReader`].
//!
//! - [`lhco`]: LHC Olympics text as Delphes' `root2lhco` and PGS write it;
//! - [`table`]: one object per row, CSV or TSV, as `tools/delphes_to_table.py` writes it;
//! - [`scan`]: the `*`-framed tables ROOT's `TTree::Scan` prints.
//!
//! All three follow the event readers' rules: an error names the file, the
//! line and what was expected; an input cut in the middle of an event is an
//! error, never a short event; no allocation grows from a count in the file.
//! Azimuths are wrapped into (-pi, pi].

pub mod lhco;
pub mod scan;
pub mod table;

use crate::error::{Error, Result};
use crate::io::input::{self, Input};
use crate::io::text::{self, LineReader};
use serde::{Deserialize, Serialize};
use std::io::BufRead;

/// Kind of a reconstructed object.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum ObjectKind {
    /// Photon (LHCO typ 0).
    Photon,
    /// Electron (LHCO typ 1).
    Electron,
    /// Muon (LHCO typ 2).
    Muon,
    /// Hadronic tau (LHCO typ 3).
    Tau,
    /// Jet (LHCO typ 4).
    Jet,
    /// Missing transverse energy (LHCO typ 6).
    Met,
    /// Charged track (Delphes `Track` branch).
    Track,
}

impl ObjectKind {
    /// Every kind, in LHCO `typ` order then tracks.
    pub const ALL: [ObjectKind; 7] = [
        ObjectKind::Photon,
        ObjectKind::Electron,
        ObjectKind::Muon,
        ObjectKind::Tau,
        ObjectKind::Jet,
        ObjectKind::Met,
        ObjectKind::Track,
    ];

    /// The name used in object tables (`photon`, `electron`, `muon`, `tau`, `jet`, `met`, `track`).
    pub fn name(self) -> &'static str {
        match self {
            ObjectKind::Photon => "photon",
            ObjectKind::Electron => "electron",
            ObjectKind::Muon => "muon",
            ObjectKind::Tau => "tau",
            ObjectKind::Jet => "jet",
            ObjectKind::Met => "met",
            ObjectKind::Track => "track",
        }
    }

    /// The kind named by a table's `kind` cell or a Delphes branch name, ignoring case:
    /// the names of [`ObjectKind::name`] and the branches `Photon`, `Electron`, `Muon`,
    /// `Jet`, `MissingET` and `Track`.
    ///
    /// ```
    /// use quirk_merge::io::delphes::ObjectKind;
    /// assert_eq!(ObjectKind::from_name(b"MissingET"), Some(ObjectKind::Met));
    /// assert_eq!(ObjectKind::from_name(b"JET"), Some(ObjectKind::Jet));
    /// assert_eq!(ObjectKind::from_name(b"tower"), None);
    /// ```
    pub fn from_name(name: &[u8]) -> Option<ObjectKind> {
        if name.eq_ignore_ascii_case(b"missinget") {
            return Some(ObjectKind::Met);
        }
        ObjectKind::ALL
            .into_iter()
            .find(|k| name.eq_ignore_ascii_case(k.name().as_bytes()))
    }

    /// The kind of an LHCO `typ` (0 photon, 1 electron, 2 muon, 3 tau, 4 jet, 6 MET).
    pub fn from_lhco_typ(typ: i64) -> Option<ObjectKind> {
        Some(match typ {
            0 => ObjectKind::Photon,
            1 => ObjectKind::Electron,
            2 => ObjectKind::Muon,
            3 => ObjectKind::Tau,
            4 => ObjectKind::Jet,
            6 => ObjectKind::Met,
            _ => return None,
        })
    }
}

/// One reconstructed object.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct RecoObject {
    /// What it is.
    pub kind: Option<ObjectKind>,
    /// Transverse momentum in GeV.
    pub pt: f64,
    /// Pseudorapidity.
    pub eta: f64,
    /// Azimuth in (-pi, pi] (readers wrap [0, 2pi) inputs).
    pub phi: f64,
    /// Mass in GeV.
    pub mass: f64,
    /// Charge in units of e (0 when not given).
    pub charge: f64,
    /// LHCO ntrk (tracks of a jet; the charge for leptons); NaN when absent.
    pub ntrk: f64,
    /// b-tag (LHCO btag, Delphes BTag); 0 when absent.
    pub btag: f64,
}

/// The reconstructed objects of one event.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct RecoEvent {
    /// Event number as written.
    pub number: i64,
    /// Event weight (1 when the input has none).
    pub weight: f64,
    /// Objects in input order.
    pub objects: Vec<RecoObject>,
}

impl RecoEvent {
    /// Empty the event for reuse.
    pub fn clear(&mut self) {
        self.number = 0;
        self.weight = 1.0;
        self.objects.clear();
    }

    /// Objects of one kind.
    pub fn of_kind(&self, kind: ObjectKind) -> impl Iterator<Item = &RecoObject> {
        self.objects.iter().filter(move |o| o.kind == Some(kind))
    }
}

/// The Delphes-like text formats.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum RecoFormat {
    /// LHC Olympics text ([`lhco`]).
    Lhco,
    /// Object table, CSV or TSV ([`table`]).
    Table,
    /// ROOT `TTree::Scan` dump ([`scan`]).
    Scan,
}

impl RecoFormat {
    /// A short name for messages (`lhco`, `table`, `scan`).
    pub fn name(self) -> &'static str {
        match self {
            RecoFormat::Lhco => "lhco",
            RecoFormat::Table => "table",
            RecoFormat::Scan => "scan",
        }
    }

    /// True when the format can carry tracks (LHCO cannot).
    pub fn has_tracks(self) -> bool {
        !matches!(self, RecoFormat::Lhco)
    }
}

impl std::fmt::Display for RecoFormat {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// A line ROOT's prompt leaves around a `TTree::Scan` dump pasted from a
/// session (`root [1] T->Scan(..)`, `Type <CR> to continue ..`), trimmed.
pub fn is_root_prompt(t: &[u8]) -> bool {
    t.starts_with(b"root [") || t.starts_with(b"Type <CR>")
}

/// Recognise a Delphes-like text format from the first bytes of a (decompressed) stream.
///
/// Blank lines, `#` comments and echoed ROOT prompts (`root [0] ...`) are skipped; the
/// first other line decides: a line starting with `*` is a `TTree::Scan` table; the LHCO
/// header row (`#  typ  eta ...`) or an event line `0 <number> <trigger>` is LHCO; a line
/// of comma- or tab-separated names including `event` and `kind` is an object table.
///
/// ```
/// use quirk_merge::io::delphes::{detect_reco, RecoFormat};
/// assert_eq!(detect_reco(b"   #  typ      eta      phi      pt    jmas   ntrk   btag  had/em   dum1   dum2\n"), Some(RecoFormat::Lhco));
/// assert_eq!(detect_reco(b"event,kind,pt,eta,phi\n0,jet,50,0.1,1.2\n"), Some(RecoFormat::Table));
/// assert_eq!(detect_reco(b"*******************\n*    Row   * Jet.PT *\n"), Some(RecoFormat::Scan));
/// assert_eq!(detect_reco(b"<LesHouchesEvents version=\"3.0\">"), None);
/// ```
pub fn detect_reco(head: &[u8]) -> Option<RecoFormat> {
    for line in head.split(|&b| b == b'\n') {
        let t = line.trim_ascii();
        if t.is_empty() || is_root_prompt(t) {
            continue;
        }
        if t.starts_with(b"*") {
            return Some(RecoFormat::Scan);
        }
        if let Some(comment) = t.strip_prefix(b"#") {
            if lhco::header_columns(comment).is_some() {
                return Some(RecoFormat::Lhco);
            }
            continue;
        }
        if lhco::is_event_line(t) {
            return Some(RecoFormat::Lhco);
        }
        if table::is_header(t) {
            return Some(RecoFormat::Table);
        }
        return None;
    }
    None
}

/// A reader of any Delphes-like text format.
pub enum RecoReader {
    /// LHCO.
    Lhco(lhco::Reader<Box<dyn BufRead + Send>>),
    /// Object table.
    Table(table::Reader<Box<dyn BufRead + Send>>),
    /// `TTree::Scan` dump.
    Scan(scan::Reader<Box<dyn BufRead + Send>>),
}

impl RecoReader {
    /// A reader of `format` on an opened input (reads the table header where there is one).
    pub fn new(input: Input, format: RecoFormat) -> Result<RecoReader> {
        let name = input.name;
        Ok(match format {
            RecoFormat::Lhco => RecoReader::Lhco(lhco::Reader::new(input.reader, &name)?),
            RecoFormat::Table => RecoReader::Table(table::Reader::new(input.reader, &name)?),
            RecoFormat::Scan => RecoReader::Scan(scan::Reader::new(input.reader, &name)?),
        })
    }

    /// The format being read.
    pub fn format(&self) -> RecoFormat {
        match self {
            RecoReader::Lhco(_) => RecoFormat::Lhco,
            RecoReader::Table(_) => RecoFormat::Table,
            RecoReader::Scan(_) => RecoFormat::Scan,
        }
    }

    /// Read the next event into `event`; `Ok(false)` at the end of input.
    pub fn read_event(&mut self, event: &mut RecoEvent) -> Result<bool> {
        match self {
            RecoReader::Lhco(r) => r.read_event(event),
            RecoReader::Table(r) => r.read_event(event),
            RecoReader::Scan(r) => r.read_event(event),
        }
    }
}

/// Open `path` (`-`: standard input), detecting gzip and the format from the content.
///
/// ```no_run
/// use quirk_merge::io::delphes::{open_reco, ObjectKind, RecoEvent};
/// let mut reader = open_reco("delphes.lhco.gz")?;
/// let mut event = RecoEvent::default();
/// while reader.read_event(&mut event)? {
///     println!("event {}: {} jets", event.number, event.of_kind(ObjectKind::Jet).count());
/// }
/// # Ok::<(), quirk_merge::Error>(())
/// ```
pub fn open_reco(path: &str) -> Result<RecoReader> {
    let mut input = input::open(path)?;
    let gzip = input.gzip;
    let head = input
        .peek(4096)
        .map_err(|e| input::first_read_error(path, gzip, e))?;
    match detect_reco(head) {
        Some(format) => RecoReader::new(input, format),
        None => Err(unknown_format(path, head)),
    }
}

fn unknown_format(path: &str, head: &[u8]) -> Error {
    if head.is_empty() {
        return Error::UnknownFormat {
            path: path.to_string(),
            message: "the input is empty".into(),
        };
    }
    let first = head
        .split(|&b| b == b'\n')
        .find(|l| !l.trim_ascii().is_empty())
        .unwrap_or(head);
    let mut message = format!(
        "expected Delphes-like text: LHCO (the '#  typ  eta  phi ...' header or an event line \
         '0 <event number> <trigger>'), an object table (a CSV or TSV header naming at least \
         the columns event and kind) or a TTree::Scan dump (a '*****' line); the first line is '{}'",
        text::show(first.trim_ascii())
    );
    if let Some(f) = input::detect(head).filter(|f| *f != input::Format::Lhco) {
        message.push_str(&format!(
            " (this looks like a {f} event file, which is read at truth level)"
        ));
    }
    Error::UnknownFormat {
        path: path.to_string(),
        message,
    }
}

/// Rows of Delphes-like text are short; a longer line is an error rather than a huge row.
pub const MAX_ROW_LEN: usize = 1 << 20;

/// The next line, or `None` at the end of input; a line longer than [`MAX_ROW_LEN`] is an error.
fn next_row<R: BufRead>(lines: &mut LineReader<R>) -> Result<Option<&[u8]>> {
    let len = match lines.next_line()? {
        None => return Ok(None),
        Some(line) => line.len(),
    };
    if len > MAX_ROW_LEN {
        return Err(lines.error(format!(
            "a line of {len} bytes; rows of Delphes-like text are far shorter (at most {} KiB here)",
            MAX_ROW_LEN >> 10
        )));
    }
    Ok(Some(lines.current()))
}

/// True when no line follows the current one (used to tell a row cut by the end of the
/// input from a row that is merely short).
fn at_end<R: BufRead>(lines: &mut LineReader<R>) -> Result<bool> {
    Ok(lines.next_line()?.is_none())
}

/// A problem with one row, before it gets a position.
#[derive(Debug)]
struct RowError {
    message: String,
    /// The row has fewer fields than it needs: a truncation when it is the last line.
    short: bool,
}

impl RowError {
    fn new(message: impl Into<String>) -> Self {
        RowError {
            message: message.into(),
            short: false,
        }
    }

    fn short(message: impl Into<String>) -> Self {
        RowError {
            message: message.into(),
            short: true,
        }
    }
}

/// Turn a row problem into a positioned error at the current line: a short last line is
/// [`Error::Truncated`], anything else [`Error::Parse`].
fn row_error<R: BufRead>(lines: &mut LineReader<R>, e: RowError) -> Error {
    let pos = lines.position();
    let truncated = e.short && matches!(at_end(lines), Ok(true));
    if truncated {
        Error::Truncated {
            pos,
            message: format!("{} (the input ends in the middle of this row)", e.message),
        }
    } else {
        Error::Parse {
            pos,
            message: e.message,
        }
    }
}

/// Largest |phi| accepted before wrapping: [0, 2pi) and (-pi, pi] inputs, with room for
/// printed rounding (6.284 for 2pi). Anything beyond is not an azimuth (a shifted column).
const PHI_LIMIT: f64 = 2.0 * std::f64::consts::PI + 0.01;

/// Check the kinematics of an object and wrap its azimuth into (-pi, pi].
fn check_kinematics(object: &mut RecoObject, what: &str) -> std::result::Result<(), RowError> {
    if !(object.pt.is_finite() && object.pt >= 0.0) {
        return Err(RowError::new(format!(
            "{what}: pt = {} is not a transverse momentum (expected a finite number >= 0)",
            object.pt
        )));
    }
    if !object.eta.is_finite() {
        return Err(RowError::new(format!(
            "{what}: eta = {} is not finite",
            object.eta
        )));
    }
    if !(object.phi.is_finite() && object.phi.abs() <= PHI_LIMIT) {
        return Err(RowError::new(format!(
            "{what}: phi = {} is not an azimuth (expected a value in (-pi, pi] or [0, 2pi))",
            object.phi
        )));
    }
    if !object.mass.is_finite() {
        return Err(RowError::new(format!(
            "{what}: mass = {} is not finite",
            object.mass
        )));
    }
    object.phi = crate::kinematics::wrap_phi(object.phi);
    Ok(())
}
