//! HepMC2 `IO_GenEvent` text: what HepMC 2.06 writes and Delphes' `DelphesHepMC2` reads.
//!
//! ```text
//! HepMC::Version 2.06.09
//! HepMC::IO_GenEvent-START_EVENT_LISTING
//! E evnum n_mpi scale aQCD aQED sig_proc_id sig_vtx_bc n_vtx beam1_bc beam2_bc n_rnd [rnd..] n_w [w..]
//! N n_names "name 1" "name2" ..
//! U GEV|MEV MM|CM
//! C xsec_pb xsec_err_pb
//! H (13 heavy-ion fields)
//! F id1 id2 x1 x2 Q xf1 xf2 [pdf_id1 pdf_id2]
//! V barcode id x y z t n_orphan_in n_out n_w [w..]
//! P barcode pdg px py pz E m status theta phi end_vtx_bc n_flow [idx val]..
//! HepMC::IO_GenEvent-END_EVENT_LISTING
//! ```
//!
//! Each `V` is followed by its `n_orphan_in` incoming particles that have no
//! production vertex, then by its `n_out` outgoing particles. A particle's
//! `end_vtx_bc` may name a vertex written later in the event.
//!
//! [`Reader`] maps this onto the neutral [`Event`](crate::Event) with arena order
//! equal to file order (vertices and particles), so that [`Writer`] reproduces
//! the file; [`Writer`] follows every rule Delphes 3.5 needs, and
//! [`check_delphes_rules`] verifies them on any text.
//!
//! Choices where the format leaves room (the reader is strict where a mistake
//! would change the physics, lenient where it would not):
//! - An event is complete when its counts are satisfied (E's `n_vtx` vertices,
//!   each with `n_orphan_in + n_out` particles); an event cut short by the end
//!   of input is [`Error::Truncated`](crate::Error::Truncated), by the next `E`
//!   line or a footer an [`Error::Parse`](crate::Error::Parse): a partial event
//!   is never returned. The line after a complete event must be an `E` line, a
//!   `HepMC::` marker or the end, so that counts smaller than the text are
//!   caught before the event is handed out. A missing footer or final newline is accepted (the last
//!   line of such a stream is taken as written: a cut inside its last number
//!   cannot be seen).
//! - Vertex barcodes must be negative, particle barcodes positive, both unique
//!   within an event; an orphan particle must name its vertex as end vertex; an
//!   outgoing particle may not end where it was produced (self-loop); an unknown
//!   end vertex barcode is an error. Integers must be written as integers.
//! - A signal-vertex or beam barcode on the `E` line that names nothing in its
//!   event is an error at the `E` line (0 means none). HepMC2 itself would read
//!   it as none: a reference the file cannot keep is refused, not dropped.
//! - Several header/footer pairs in one stream (concatenated files), leading
//!   blank lines, blank lines between lines, leading whitespace, tabs, repeated
//!   spaces and CRLF are accepted; a stream starting directly with an `E` line
//!   too. An Asciiv3 (HepMC3) listing is rejected with a message that says so.
//! - `N` lines set [`RunInfo::weight_names`](crate::RunInfo::weight_names) (the
//!   latest `N` line wins). An `N` line names as many weights as its `E`
//!   line carries (HepMC 2.06 stops reading otherwise), and an event without
//!   one carries as many as the names in force or none; anything else is an
//!   error naming the line. `C` lines set the event's cross section and the
//!   run's single [`Process`](crate::event::Process) entry (latest wins).
//!   `H` is kept as its fields joined by single spaces. Unit names are read
//!   case-insensitively.
//! - Weight names are written between double quotes as they are, with no
//!   escapes, and a name is read up to the next `"`: what HepMC 2.06 and
//!   HepMC3's `WriterAsciiHepMC2`/`ReaderAsciiHepMC2` (and so pyhepmc) do, so
//!   a `\` is one backslash both ways. A name holding `"` cannot be written
//!   (an event error that suggests HepMC3 output); line ends inside names are
//!   written as spaces. Two weights of one name are refused both ways (an
//!   error naming the `N` line on reading, an event error on writing), as
//!   HepMC3 refuses them (`GenRunInfo::set_weight_names`).
//! - HepMC2 cannot carry the HepMC3 event position, attributes or LHE extras:
//!   the writer leaves them out.

pub mod reader;
pub mod writer;

pub use reader::Reader;
pub use writer::{check_delphes_rules, Writer};

use std::collections::HashMap;

/// Barcode -> arena index, reused across events.
///
/// The barcodes of one event are usually a dense run (vertices -1, -2, ..;
/// particles 10001, 10002, ..): those live in a `Vec` indexed by their
/// distance from the first barcode inserted, in the direction `step`; any
/// other barcode goes to a `HashMap`. The `Vec` never grows beyond the number
/// of entries plus a fixed slack, so a wild barcode cannot make it huge.
#[derive(Debug)]
pub(crate) struct BarcodeMap {
    step: i64,
    origin: i64,
    dense: Vec<u32>,
    touched: usize,
    sparse: HashMap<i32, u32>,
    len: usize,
}

const EMPTY: u32 = u32::MAX;
const DENSE_SLACK: usize = 1024;
const DENSE_BEFORE: usize = 16;

impl BarcodeMap {
    /// A map for barcodes that usually increase (`step` 1) or decrease (`step` -1).
    pub(crate) fn new(step: i64) -> Self {
        BarcodeMap {
            step,
            origin: 0,
            dense: Vec::new(),
            touched: 0,
            sparse: HashMap::new(),
            len: 0,
        }
    }

    /// Forget every entry, keeping the memory.
    pub(crate) fn clear(&mut self) {
        // (a map left empty is cleared for every event: no memset calls then;
        // the hash map's clear writes all its control bytes even when empty)
        if self.touched > 0 {
            self.dense[..self.touched].fill(EMPTY);
            self.touched = 0;
        }
        if !self.sparse.is_empty() {
            self.sparse.clear();
        }
        self.len = 0;
    }

    #[inline]
    fn key(&self, barcode: i32) -> i64 {
        (barcode as i64 - self.origin) * self.step
    }

    /// Insert; `false` (and no change) when the barcode is already present.
    #[inline]
    pub(crate) fn insert(&mut self, barcode: i32, index: u32) -> bool {
        if self.len == 0 {
            // a few barcodes before the first stay dense (Pythia's beams 10001
            // and 10002 come after 10003): else every event had a sparse entry,
            // and every insert a hash lookup
            self.origin = barcode as i64 - DENSE_BEFORE as i64 * self.step;
        }
        let key = self.key(barcode);
        if key >= 0 && (key as usize) < self.len + DENSE_SLACK {
            let k = key as usize;
            if k >= self.dense.len() {
                self.dense.resize(k + 1, EMPTY);
            }
            if self.dense[k] != EMPTY
                || (!self.sparse.is_empty() && self.sparse.contains_key(&barcode))
            {
                return false;
            }
            self.dense[k] = index;
            self.touched = self.touched.max(k + 1);
        } else {
            match self.sparse.entry(barcode) {
                std::collections::hash_map::Entry::Occupied(_) => return false,
                std::collections::hash_map::Entry::Vacant(v) => {
                    v.insert(index);
                }
            }
        }
        self.len += 1;
        true
    }

    /// The index of `barcode`, if present.
    #[inline]
    pub(crate) fn get(&self, barcode: i32) -> Option<u32> {
        if self.len == 0 {
            return None;
        }
        let key = self.key(barcode);
        if key >= 0 && (key as usize) < self.touched {
            let v = self.dense[key as usize];
            if v != EMPTY {
                return Some(v);
            }
        }
        if self.sparse.is_empty() {
            None
        } else {
            self.sparse.get(&barcode).copied()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::BarcodeMap;

    #[test]
    fn dense_and_sparse_barcodes() {
        let mut m = BarcodeMap::new(-1);
        assert!(m.insert(-1, 0));
        assert!(m.insert(-2, 1));
        assert!(m.insert(5, 2)); // wrong direction: sparse
        assert!(m.insert(-100_000, 3)); // far away: sparse
        assert!(!m.insert(-2, 9));
        assert!(!m.insert(5, 9));
        assert!(!m.insert(-100_000, 9));
        assert_eq!(m.get(-1), Some(0));
        assert_eq!(m.get(-2), Some(1));
        assert_eq!(m.get(5), Some(2));
        assert_eq!(m.get(-100_000), Some(3));
        assert_eq!(m.get(-3), None);
        m.clear();
        assert_eq!(m.get(-1), None);
        assert!(m.insert(-7, 4));
        assert_eq!(m.get(-7), Some(4));
        assert_eq!(m.get(-1), None);
    }

    #[test]
    fn sparse_then_dense_duplicate_is_seen() {
        let mut m = BarcodeMap::new(1);
        assert!(m.insert(10001, 0));
        // 2000 is far from the origin at first, so sparse ...
        assert!(m.insert(10001 + 2000, 1));
        for i in 1..1500 {
            assert!(m.insert(10001 + i, i as u32 + 1));
        }
        // ... and now within the dense range: still a duplicate.
        assert!(!m.insert(10001 + 2000, 7));
        assert_eq!(m.get(10001 + 2000), Some(1));
    }
}
