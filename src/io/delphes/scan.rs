//! ROOT `TTree::Scan` dumps of Delphes branches.
//!
//! ```text
//! ***************************************************************************
//! *    Row   * Instance *  Jet.PT * Jet.Eta * Jet.Phi * Track.PT * Track.Charge *
//! ***************************************************************************
//! *        0 *        0 *   88.2 *   1.024 *  -0.321 *    0.734 *            1 *
//! *        0 *        1 *  61.05 *  -0.87 *    2.95 *     1.21 *           -1 *
//! *        0 *        2 *        *        *         *     0.55 *            1 *
//! *        1 *        0 *  140.5 *    0.51 *     2.2 *          *              *
//! ***************************************************************************
//! ==> 4 selected entries
//! ```
//!
//! - A table is a line of `*`, the header row, a line of `*`, the data rows and a closing
//!   line of `*`. Cells are separated by `*`, so the columns need not be aligned.
//! - The header names `Row` (the tree entry: [`RecoEvent::number`]), then `Instance` (the
//!   index of an object within its branch; absent when only single values were
//!   scanned), then the scanned columns as `Branch.Leaf`. The branches `Track`, `Jet`,
//!   `Electron`, `Muon`, `Photon` and `MissingET` are read from the leaves `PT` (`MET`
//!   for MissingET), `Eta`, `Phi` (these three are required; MissingET's `Eta` may be
//!   left out), `Mass`, `Charge` and `BTag`; `Event.Weight` is the event weight (1 when
//!   absent). Names are matched ignoring case; other columns are ignored.
//! - ROOT cuts a column name to the column width (9 characters by default): a cut name
//!   that begins exactly one known name (`Track.Cha`) stands for it; one that begins
//!   several (`Electron.`, `MissingET`) is an error asking for a wider `colsize`.
//! - A branch with fewer instances than the row has empty cells; all of a branch's
//!   cells in a row are empty or its required ones are all filled. Instances run 0, 1,
//!   2, ... within a row and rows do not go back; a gap (a Scan with a selection prints
//!   only the instances passing it) is an error, as a lost object would be.
//! - Objects are returned branch by branch, in the order the branches first appear in
//!   the header, each branch in instance order.
//! - ROOT's pagination prompts (`Type <CR> to continue or q to quit ==>`, on a line of
//!   their own or glued before a row), `==> N selected entries` trailers and other text
//!   between tables are skipped; a later table must have the same header and continue
//!   the row numbers.
//! - A table without its closing line, or a row cut short by the end of the input, is
//!   an [`Error::Truncated`](crate::Error::Truncated): the last event may be incomplete.
//!
//! ROOT also cuts each *value* to the column width. With the default `%9.9g` format a
//! value below 1e-4 loses its exponent, which no reader can see: dump with explicit
//! formats, e.g. `Scan("Jet.PT:Jet.Eta", "", "colsize=12 col=12.5f")`.

use super::{check_kinematics, next_row, row_error, ObjectKind, RecoEvent, RecoObject, RowError};
use crate::error::Result;
use crate::io::text::{parse_f64, parse_i64, show, LineReader};
use std::io::BufRead;

/// Headers may have this many cells at most.
const MAX_CELLS: usize = 4096;

/// The leaves read from a branch, in the order of [`Branch::cells`].
const LEAVES: [&str; 6] = ["PT", "Eta", "Phi", "Mass", "Charge", "BTag"];
const PT: usize = 0;
const ETA: usize = 1;
const PHI: usize = 2;
const MASS: usize = 3;
const CHARGE: usize = 4;
const BTAG: usize = 5;

/// Delphes branches and the leaves they have among [`LEAVES`] (for resolving cut names).
const BRANCHES: [(&str, ObjectKind, &[&str]); 6] = [
    (
        "Track",
        ObjectKind::Track,
        &["PT", "Eta", "Phi", "Mass", "Charge"],
    ),
    (
        "Jet",
        ObjectKind::Jet,
        &["PT", "Eta", "Phi", "Mass", "Charge", "BTag"],
    ),
    (
        "Electron",
        ObjectKind::Electron,
        &["PT", "Eta", "Phi", "Charge"],
    ),
    ("Muon", ObjectKind::Muon, &["PT", "Eta", "Phi", "Charge"]),
    ("Photon", ObjectKind::Photon, &["PT", "Eta", "Phi"]),
    ("MissingET", ObjectKind::Met, &["MET", "Eta", "Phi"]),
];

/// ROOT's default column width: a name this long or longer may have been cut.
const DEFAULT_COLSIZE: usize = 9;

/// One scanned branch: where its leaves are and its objects in the event being read.
#[derive(Debug)]
struct Branch {
    name: &'static str,
    kind: ObjectKind,
    /// Cell index of each of [`LEAVES`].
    cells: [Option<usize>; 6],
    objects: Vec<RecoObject>,
}

/// The columns of a table.
#[derive(Debug)]
struct Header {
    /// The header cells as written (trimmed), to compare a later table's header.
    names: Vec<Vec<u8>>,
    instance: bool,
    branches: Vec<Branch>,
    weight: Option<usize>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum State {
    InTable,
    AfterTable,
}

/// Streaming reader of `TTree::Scan` dumps.
///
/// ```
/// use quirk_merge::io::delphes::{scan, ObjectKind, RecoEvent};
/// let text = "\
/// ************************************************
/// *    Row   * Instance * Jet.PT * Jet.Eta * Jet.Phi *
/// ************************************************
/// *        4 *        0 *   50.5 *     0.1 *     1.2 *
/// *        4 *        1 *   30.0 *    -2.0 *     5.0 *
/// ************************************************
/// ";
/// let mut reader = scan::Reader::new(text.as_bytes(), "jets.txt")?;
/// let mut event = RecoEvent::default();
/// assert!(reader.read_event(&mut event)?);
/// assert_eq!((event.number, event.of_kind(ObjectKind::Jet).count()), (4, 2));
/// assert!(event.objects[1].phi < 0.0);
/// assert!(!reader.read_event(&mut event)?);
/// # Ok::<(), quirk_merge::Error>(())
/// ```
pub struct Reader<R> {
    lines: LineReader<R>,
    header: Header,
    state: State,
    cells: Vec<(usize, usize)>,
    /// Row of the last event returned.
    last: Option<i64>,
    events: u64,
}

/// The event being assembled from rows.
struct Assembly {
    started: bool,
    number: i64,
    next_instance: i64,
    weight: Option<f64>,
}

/// What a data row did.
enum Row {
    /// It belongs to the event being read.
    Taken,
    /// It starts the next event.
    Next,
}

impl<R: BufRead> Reader<R> {
    /// Read up to the first table's data rows; `source` names the input in errors.
    pub fn new(inner: R, source: &str) -> Result<Self> {
        let mut lines = LineReader::new(inner, source);
        let mut cells = Vec::new();
        // Text before the table (an echoed command, ROOT messages) is skipped.
        loop {
            let line = match next_row(&mut lines)? {
                None => {
                    return Err(lines.truncated(
                        "expected a TTree::Scan table: a line of '*', a header '*    Row   * Instance * Branch.Leaf * ...', a line of '*'",
                    ))
                }
                Some(line) => line,
            };
            let t = strip_prompt(line).trim_ascii();
            if is_frame(t) {
                break;
            }
            if t.starts_with(b"*") {
                return Err(lines.error("expected the line of '*' that opens a TTree::Scan table"));
            }
        }
        let header = read_header(&mut lines, &mut cells)?;
        Ok(Reader {
            lines,
            header,
            state: State::InTable,
            cells,
            last: None,
            events: 0,
        })
    }

    /// Read the next event into `event`; `Ok(false)` at the end of input.
    pub fn read_event(&mut self, event: &mut RecoEvent) -> Result<bool> {
        event.clear();
        for b in &mut self.header.branches {
            b.objects.clear();
        }
        let mut assembly = Assembly {
            started: false,
            number: 0,
            next_instance: 0,
            weight: None,
        };
        loop {
            let line = match next_row(&mut self.lines)? {
                None if self.state == State::InTable => {
                    return Err(self.lines.truncated(
                        "the TTree::Scan table ends without its closing line of '*': the input was cut and its last event may be incomplete",
                    ))
                }
                None => return Ok(false),
                Some(line) => line,
            };
            let t = strip_prompt(line).trim_ascii();
            if t.is_empty() {
                continue;
            }
            match self.state {
                State::AfterTable => {
                    if is_frame(t) {
                        let header = read_header(&mut self.lines, &mut self.cells)?;
                        if header.names != self.header.names {
                            return Err(self.lines.error(
                                "a second Scan table with other columns than the first; expected the same header",
                            ));
                        }
                        self.state = State::InTable;
                    } else if t.starts_with(b"*") {
                        return Err(self.lines.error(
                            "a table row after the closing line of '*' of its table; expected a line of '*' opening another table",
                        ));
                    }
                    // Anything else between tables is ROOT's chatter ("==> 12 selected entries").
                }
                State::InTable => {
                    if is_frame(t) {
                        self.state = State::AfterTable;
                        if assembly.started {
                            self.finish(event, &assembly);
                            return Ok(true);
                        }
                        continue;
                    }
                    if t.starts_with(b"==>") {
                        continue;
                    }
                    let first = !assembly.started;
                    let taken = take_row(
                        &mut self.header,
                        &mut self.cells,
                        t,
                        &mut assembly,
                        self.last,
                    );
                    if first {
                        self.lines.event = self.events + 1;
                    }
                    match taken {
                        Ok(Row::Taken) => {}
                        Ok(Row::Next) => {
                            self.lines.push_back();
                            self.finish(event, &assembly);
                            return Ok(true);
                        }
                        Err(e) => return Err(row_error(&mut self.lines, e)),
                    }
                }
            }
        }
    }

    /// Move the assembled objects into `event`.
    fn finish(&mut self, event: &mut RecoEvent, assembly: &Assembly) {
        event.number = assembly.number;
        event.weight = assembly.weight.unwrap_or(1.0);
        for b in &mut self.header.branches {
            event.objects.append(&mut b.objects);
        }
        self.last = Some(assembly.number);
        self.events += 1;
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

/// A line of `*` only (the frame above and below the header and below the rows).
fn is_frame(t: &[u8]) -> bool {
    t.len() >= 3 && t.iter().all(|&b| b == b'*')
}

/// The line without ROOT's pagination prompts, which go to stderr without a line end
/// and so may precede a row when both streams were captured.
fn strip_prompt(mut line: &[u8]) -> &[u8] {
    loop {
        let t = line.trim_ascii_start();
        if !t.starts_with(b"Type <CR> to continue") {
            return line;
        }
        match memchr::memmem::find(t, b"==>") {
            Some(i) => line = &t[i + 3..],
            None => return &[],
        }
    }
}

/// Split a row framed by `*` into the byte ranges of its cells (trimmed), stopping
/// after `max + 1` cells.
fn split_cells(
    t: &[u8],
    max: usize,
    cells: &mut Vec<(usize, usize)>,
) -> std::result::Result<(), RowError> {
    cells.clear();
    if !t.starts_with(b"*") {
        return Err(RowError::new(format!(
            "expected a table row '* <row> * <instance> * ... *', found '{}'",
            show(t)
        )));
    }
    if t.len() < 2 || !t.ends_with(b"*") {
        return Err(RowError::short(
            "the row does not end with '*': a broken frame or a cut line",
        ));
    }
    let inner = &t[1..t.len() - 1];
    let mut start = 1;
    for piece in inner.split(|&b| b == b'*') {
        if cells.len() > max {
            break;
        }
        let lead = piece.len() - piece.trim_ascii_start().len();
        let trimmed = piece.trim_ascii();
        cells.push((start + lead, start + lead + trimmed.len()));
        start += piece.len() + 1;
    }
    Ok(())
}

/// The column a header name stands for.
enum Column {
    Leaf(usize, usize),
    Weight,
}

/// Resolve `Branch.Leaf` names; `Ok(None)` for columns not read.
fn resolve(name: &[u8]) -> std::result::Result<Option<Column>, String> {
    if let Some(c) = exact(name) {
        return Ok(Some(c));
    }
    if name.len() < DEFAULT_COLSIZE {
        return Ok(None);
    }
    // A name cut to the column width: the known names it begins.
    let mut candidates: Vec<String> = Vec::new();
    for (branch, _, leaves) in BRANCHES {
        for leaf in leaves {
            candidates.push(format!("{branch}.{leaf}"));
        }
    }
    candidates.push("Event.Weight".into());
    candidates
        .retain(|c| c.len() > name.len() && c.as_bytes()[..name.len()].eq_ignore_ascii_case(name));
    match candidates.as_slice() {
        [] => Ok(None),
        [one] => Ok(exact(one.as_bytes())),
        many => Err(format!(
            "the column '{}' was cut to the column width and may be any of {}: dump with a wider Scan(..., \"\", \"colsize=16\")",
            show(name),
            many.join(", ")
        )),
    }
}

/// An exact `Branch.Leaf` name.
fn exact(name: &[u8]) -> Option<Column> {
    let dot = memchr::memchr(b'.', name)?;
    let (branch, leaf) = (&name[..dot], &name[dot + 1..]);
    if branch.eq_ignore_ascii_case(b"Event") && leaf.eq_ignore_ascii_case(b"Weight") {
        return Some(Column::Weight);
    }
    let b = BRANCHES
        .iter()
        .position(|(n, _, _)| branch.eq_ignore_ascii_case(n.as_bytes()))?;
    let l = if leaf.eq_ignore_ascii_case(b"MET") {
        PT
    } else {
        LEAVES
            .iter()
            .position(|n| leaf.eq_ignore_ascii_case(n.as_bytes()))?
    };
    Some(Column::Leaf(b, l))
}

/// Read the header row and the frame under it (the frame above was read).
fn read_header<R: BufRead>(
    lines: &mut LineReader<R>,
    cells: &mut Vec<(usize, usize)>,
) -> Result<Header> {
    let header = loop {
        let line = match next_row(lines)? {
            None => {
                return Err(lines.truncated(
                    "expected the header row '*    Row   * ...' of a TTree::Scan table",
                ))
            }
            Some(line) => line,
        };
        let t = line.trim_ascii();
        if t.is_empty() {
            continue;
        }
        match parse_header(t, cells) {
            Ok(h) => break h,
            Err(e) => return Err(row_error(lines, e)),
        }
    };
    loop {
        match next_row(lines)? {
            None => {
                return Err(lines.truncated(
                    "expected the line of '*' under the header of the TTree::Scan table",
                ))
            }
            Some(line) if line.trim_ascii().is_empty() => continue,
            Some(line) if is_frame(line.trim_ascii()) => return Ok(header),
            Some(_) => {
                return Err(lines
                    .error("expected the line of '*' under the header of the TTree::Scan table"))
            }
        }
    }
}

fn parse_header(
    t: &[u8],
    cells: &mut Vec<(usize, usize)>,
) -> std::result::Result<Header, RowError> {
    let not_header = || {
        RowError::new(format!(
            "expected the header row of a TTree::Scan table '*    Row   * Instance * Branch.Leaf * ... *', found '{}'",
            show(t)
        ))
    };
    split_cells(t, MAX_CELLS, cells).map_err(|_| not_header())?;
    if cells.len() > MAX_CELLS {
        return Err(RowError::new(format!(
            "a header of more than {MAX_CELLS} columns"
        )));
    }
    let names: Vec<Vec<u8>> = cells.iter().map(|&(a, b)| t[a..b].to_vec()).collect();
    if !names
        .first()
        .is_some_and(|n| n.eq_ignore_ascii_case(b"Row"))
    {
        return Err(not_header());
    }
    let instance = names
        .get(1)
        .is_some_and(|n| n.eq_ignore_ascii_case(b"Instance"));
    let first_value = if instance { 2 } else { 1 };
    let mut branches: Vec<Branch> = Vec::new();
    let mut weight = None;
    for (i, name) in names.iter().enumerate().skip(first_value) {
        let duplicate = || {
            RowError::new(format!(
                "the column '{}' appears twice (a longer name cut to the column width?)",
                show(name)
            ))
        };
        match resolve(name).map_err(RowError::new)? {
            None => {}
            Some(Column::Weight) => {
                if weight.is_some() {
                    return Err(duplicate());
                }
                weight = Some(i);
            }
            Some(Column::Leaf(b, l)) => {
                let (bname, kind, _) = BRANCHES[b];
                let branch = match branches.iter().position(|x| x.kind == kind) {
                    Some(k) => &mut branches[k],
                    None => {
                        branches.push(Branch {
                            name: bname,
                            kind,
                            cells: [None; 6],
                            objects: Vec::new(),
                        });
                        let last = branches.len() - 1;
                        &mut branches[last]
                    }
                };
                if branch.cells[l].replace(i).is_some() {
                    return Err(duplicate());
                }
            }
        }
    }
    for b in &branches {
        let mut required = vec![PT, PHI];
        if b.kind != ObjectKind::Met {
            required.push(ETA);
        }
        let missing: Vec<String> = required
            .into_iter()
            .filter(|&l| b.cells[l].is_none())
            .map(|l| {
                format!(
                    "{}.{}",
                    b.name,
                    if l == PT && b.kind == ObjectKind::Met {
                        "MET"
                    } else {
                        LEAVES[l]
                    }
                )
            })
            .collect();
        if !missing.is_empty() {
            return Err(RowError::new(format!(
                "the table has {} columns but not {}: objects need pt, eta and phi",
                b.name,
                missing.join(", ")
            )));
        }
    }
    if branches.is_empty() && weight.is_none() {
        return Err(RowError::new(format!(
            "no column of the table is a Delphes branch read here ({}.PT/Eta/Phi..., Event.Weight)",
            BRANCHES.map(|b| b.0).join(", ")
        )));
    }
    Ok(Header {
        names,
        instance,
        branches,
        weight,
    })
}

/// Take one data row into the event being assembled.
fn take_row(
    header: &mut Header,
    cells: &mut Vec<(usize, usize)>,
    t: &[u8],
    assembly: &mut Assembly,
    last: Option<i64>,
) -> std::result::Result<Row, RowError> {
    if t.iter().all(|&b| b == b'*' || b == b' ') {
        return Err(RowError::new(
            "a broken line of '*' (expected a row or the closing line of '*')",
        ));
    }
    let ncells = header.names.len();
    split_cells(t, ncells, cells)?;
    if cells.len() > ncells {
        return Err(RowError::new(format!(
            "expected {ncells} cells between '*' as in the header, found more"
        )));
    }
    if cells.len() < ncells {
        // (a truncation when nothing follows: `row_error` tells)
        return Err(RowError::short(format!(
            "expected {ncells} cells between '*' as in the header, found {}",
            cells.len()
        )));
    }
    let cell = |i: usize| {
        let (a, b) = cells[i];
        &t[a..b]
    };
    let row = parse_i64(cell(0)).ok_or_else(|| {
        RowError::new(format!(
            "expected the Row number (an integer), found '{}'",
            show(cell(0))
        ))
    })?;
    let instance = if header.instance {
        match parse_i64(cell(1)) {
            Some(i) if i >= 0 => i,
            _ => {
                return Err(RowError::new(format!(
                    "expected the Instance number (an integer >= 0), found '{}'",
                    show(cell(1))
                )))
            }
        }
    } else {
        0
    };
    if assembly.started {
        if row > assembly.number {
            return Ok(Row::Next);
        }
        if row < assembly.number {
            return Err(RowError::new(format!(
                "row {row} after row {}: rows must not go back",
                assembly.number
            )));
        }
        if !header.instance {
            return Err(RowError::new(format!("row {row} appears twice")));
        }
        if instance != assembly.next_instance {
            return Err(RowError::new(format!(
                "instance {instance} where {} was expected in row {row}: rows are missing (a Scan with a selection prints only the instances passing it; dump without one)",
                assembly.next_instance
            )));
        }
    } else {
        if let Some(last) = last {
            if row <= last {
                return Err(RowError::new(format!(
                    "row {row} after row {last}: rows must not go back"
                )));
            }
        }
        if instance != 0 {
            return Err(RowError::new(format!(
                "row {row} starts at instance {instance}: instance 0 is missing (a Scan with a selection prints only the instances passing it; dump without one)"
            )));
        }
        *assembly = Assembly {
            started: true,
            number: row,
            next_instance: 0,
            weight: None,
        };
    }
    assembly.next_instance = instance + 1;
    for b in &mut header.branches {
        let value = |l: usize| b.cells[l].map(cell).filter(|c| !c.is_empty());
        if (0..LEAVES.len()).all(|l| value(l).is_none()) {
            continue;
        }
        let leaf_name = |l: usize| {
            format!(
                "{}.{}",
                b.name,
                if l == PT && b.kind == ObjectKind::Met {
                    "MET"
                } else {
                    LEAVES[l]
                }
            )
        };
        let number = |l: usize, default: f64| -> std::result::Result<f64, RowError> {
            match value(l) {
                None if b.cells[l].is_some()
                    && (l == PT || l == PHI || (l == ETA && b.kind != ObjectKind::Met)) =>
                {
                    Err(RowError::new(format!(
                        "{} is empty in a row where other {} columns have values",
                        leaf_name(l),
                        b.name
                    )))
                }
                None => Ok(default),
                Some(c) => parse_f64(c).ok_or_else(|| {
                    RowError::new(format!(
                        "expected {} (a number), found '{}'",
                        leaf_name(l),
                        show(c)
                    ))
                }),
            }
        };
        let mut object = RecoObject {
            kind: Some(b.kind),
            pt: number(PT, 0.0)?,
            eta: number(ETA, 0.0)?,
            phi: number(PHI, 0.0)?,
            mass: number(MASS, 0.0)?,
            charge: number(CHARGE, 0.0)?,
            ntrk: f64::NAN,
            btag: number(BTAG, 0.0)?,
        };
        if b.objects.len() as i64 != instance {
            return Err(RowError::new(format!(
                "{} has a value at instance {instance} but not at instance {}",
                b.name,
                b.objects.len()
            )));
        }
        check_kinematics(&mut object, b.name)?;
        b.objects.push(object);
    }
    if let Some(c) = header.weight.map(cell).filter(|c| !c.is_empty()) {
        let w = match parse_f64(c) {
            Some(w) if w.is_finite() => w,
            _ => {
                return Err(RowError::new(format!(
                    "expected Event.Weight (a finite number), found '{}'",
                    show(c)
                )))
            }
        };
        match assembly.weight {
            Some(previous) if previous.to_bits() != w.to_bits() => {
                return Err(RowError::new(format!(
                    "Event.Weight {w} differs from {previous} in an earlier row of the event"
                )))
            }
            _ => assembly.weight = Some(w),
        }
    }
    Ok(Row::Taken)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cut_names_resolve_when_unique() {
        assert!(matches!(
            resolve(b"Track.Cha"),
            Ok(Some(Column::Leaf(0, CHARGE)))
        ));
        assert!(matches!(resolve(b"Event.Wei"), Ok(Some(Column::Weight))));
        assert!(matches!(resolve(b"jet.pt"), Ok(Some(Column::Leaf(1, PT)))));
        assert!(matches!(
            resolve(b"MissingET.MET"),
            Ok(Some(Column::Leaf(5, PT)))
        ));
        assert!(matches!(resolve(b"Track.D0"), Ok(None)));
        assert!(matches!(resolve(b"Jet.NChar"), Ok(None)));
        let e = resolve(b"Electron.").err().unwrap();
        assert!(e.contains("Electron.PT") && e.contains("colsize"), "{e}");
    }

    #[test]
    fn prompts_are_stripped() {
        assert_eq!(
            strip_prompt(b"Type <CR> to continue or q to quit ==> *  1 *"),
            b" *  1 *"
        );
        assert_eq!(
            strip_prompt(b"Type <CR> to continue or q to quit ==> "),
            b" "
        );
        assert_eq!(strip_prompt(b"*  1 *"), b"*  1 *");
    }

    #[test]
    fn cells_between_stars() {
        let mut cells = Vec::new();
        let t = b"*   0 *  *  1.5 *";
        split_cells(t, 10, &mut cells).unwrap();
        let got: Vec<&[u8]> = cells.iter().map(|&(a, b)| &t[a..b]).collect();
        assert_eq!(got, [&b"0"[..], b"", b"1.5"]);
        assert!(
            split_cells(b"*  0 * 1.5", 10, &mut cells)
                .unwrap_err()
                .short
        );
    }

    #[test]
    fn a_row_cut_by_the_end_of_the_input_is_truncated() {
        let frame = "**************************************************************";
        let table = format!(
            "{frame}\n*    Row   * Instance *       Jet.PT *      Jet.Eta *      Jet.Phi *\n{frame}\n\
             *        0 *        0 *        120.5 *         0.31 *         1.25 *\n\
             *        1 *        0 *         80.2 *         0.12 *"
        );
        let read = |text: &str| {
            let mut r = Reader::new(text.as_bytes(), "t.txt")?;
            let mut ev = RecoEvent::default();
            while r.read_event(&mut ev)? {}
            Ok::<(), crate::Error>(())
        };
        let err = read(&table).unwrap_err();
        assert!(matches!(err, crate::Error::Truncated { .. }), "{err}");
        assert!(err.to_string().contains("found 4"), "{err}");
        // the same short row with more lines after it is a plain parse error
        let err = read(&format!("{table}\n{frame}\n")).unwrap_err();
        assert!(matches!(err, crate::Error::Parse { .. }), "{err}");
    }
}
