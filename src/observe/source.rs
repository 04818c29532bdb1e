//! Opening an input of `quirk-observe` by name and reading it event by event,
//! whatever it is: a truth-level event file (LHE, HepMC2, HepMC3, through
//! [`crate::io::open_reader`]'s readers), a particle table (CSV), a
//! Delphes-like text file (LHCO, object table, `TTree::Scan` dump, through
//! the readers of [`crate::io::delphes`]), or an observables CSV written by
//! `quirk-observe observe`.
//!
//! The kind is recognised from the content: HepMC and LHE markers as for
//! every reader; a first line framed by `*` is a Scan dump; a CSV/TSV header
//! naming `event, px, py, pz, e` is a particle table, one naming `weight,
//! m_jj, n_tracks` is an observables CSV, any other header an object table.

use super::csv::{is_observables_header, ObservablesReader};
use super::inputs::{EventInputs, ObserveOptions};
use super::observables::{Observables, Observer};
use super::particle_table::{is_particle_table_header, ParticleTableReader};
use crate::error::{Error, Result};
use crate::event::Event;
use crate::io::delphes;
use crate::io::delphes::RecoEvent;
use crate::io::input::{self, Format, Input};
use crate::io::AnyReader;
use std::io::BufRead;

/// A reader of reconstructed (Delphes-like) events: what the readers of
/// [`crate::io::delphes`] provide.
pub trait RecoRead {
    /// Read the next event into `event`; `Ok(false)` at the end of input.
    fn read_event(&mut self, event: &mut RecoEvent) -> Result<bool>;
}

/// Which Delphes-like text an input is (the readers' own enum).
pub use crate::io::delphes::RecoFormat;

/// Open the Delphes-text reader of `format` on an already opened input.
fn open_reco(input: Input, format: RecoFormat) -> Result<Box<dyn RecoRead + Send>> {
    Ok(Box::new(delphes::RecoReader::new(input, format)?))
}

impl RecoRead for delphes::RecoReader {
    fn read_event(&mut self, event: &mut RecoEvent) -> Result<bool> {
        delphes::RecoReader::read_event(self, event)
    }
}

/// What kind of input a source reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SourceKind {
    /// LHE, HepMC2 or HepMC3: particles are clustered, tracks chosen at truth level.
    Truth(Format),
    /// A particle table (CSV).
    ParticleTable,
    /// Delphes-like text: jets and tracks as reconstructed.
    Reco(RecoFormat),
    /// An observables CSV (only [`SampleReader`] takes it).
    Observables,
}

/// Number, weight and cross section of an event read from a source.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EventMeta {
    /// Event number as read.
    pub number: i64,
    /// Nominal weight.
    pub weight: f64,
    /// Cross section of the sample known at this event, pb (NaN unknown).
    pub cross_section_pb: f64,
}

enum Inner {
    Truth(Box<AnyReader>, Box<Event>),
    Particles(Box<ParticleTableReader<Box<dyn BufRead + Send>>>),
    Reco(Box<dyn RecoRead + Send>, RecoFormat, RecoEvent),
    Observables(Box<ObservablesReader<Box<dyn BufRead + Send>>>),
}

/// The first line that says what the input is: not blank, not a `#`
/// comment, not ROOT's prompt before a pasted Scan dump.
fn first_line(head: &[u8]) -> &[u8] {
    head.split(|&b| b == b'\n')
        .map(|l| l.trim_ascii())
        .find(|l| !l.is_empty() && !l.starts_with(b"#") && !delphes::is_root_prompt(l))
        .unwrap_or(b"")
}

fn open_inner(path: &str) -> Result<(Inner, SourceKind)> {
    let mut input = input::open(path)?;
    let gzip = input.gzip;
    // (a gzip stream cut or corrupt in its first block is bad input, as for the other tools)
    let head = input
        .peek(4096)
        .map_err(|e| input::first_read_error(path, gzip, e))?;
    if head.is_empty() {
        return Err(Error::UnknownFormat {
            path: path.into(),
            message: "the input is empty".into(),
        });
    }
    let mut detected = input::detect(head);
    if detected.is_none() && delphes::detect_reco(head) == Some(delphes::RecoFormat::Lhco) {
        detected = Some(Format::Lhco); // indented root2lhco rows
    }
    let line = first_line(head).to_vec();
    match detected {
        Some(f @ (Format::Lhe | Format::HepMC2 | Format::HepMC3)) => {
            let reader = AnyReader::new(input, f)?;
            return Ok((
                Inner::Truth(Box::new(reader), Box::new(Event::new())),
                SourceKind::Truth(f),
            ));
        }
        Some(Format::Lhco) => {
            let r = open_reco(input, RecoFormat::Lhco)?;
            return Ok((
                Inner::Reco(r, RecoFormat::Lhco, RecoEvent::default()),
                SourceKind::Reco(RecoFormat::Lhco),
            ));
        }
        _ => {}
    }
    if line.starts_with(b"*") {
        let r = open_reco(input, RecoFormat::Scan)?;
        return Ok((
            Inner::Reco(r, RecoFormat::Scan, RecoEvent::default()),
            SourceKind::Reco(RecoFormat::Scan),
        ));
    }
    if line.contains(&b',') || line.contains(&b'\t') {
        let name = input.name.clone();
        if is_particle_table_header(&line) {
            let r = ParticleTableReader::new(input.reader, &name)?;
            return Ok((Inner::Particles(Box::new(r)), SourceKind::ParticleTable));
        }
        if is_observables_header(&line) {
            let r = ObservablesReader::new(input.reader, &name)?;
            return Ok((Inner::Observables(Box::new(r)), SourceKind::Observables));
        }
        let r = open_reco(input, RecoFormat::Table)?;
        return Ok((
            Inner::Reco(r, RecoFormat::Table, RecoEvent::default()),
            SourceKind::Reco(RecoFormat::Table),
        ));
    }
    Err(Error::UnknownFormat {
        path: path.into(),
        message: format!(
            "expected LHE, HepMC2, HepMC3, LHCO, a TTree::Scan dump or a CSV table with a header; the first line is '{}'",
            crate::io::text::show(&line)
        ),
    })
}

/// An input read event by event into [`EventInputs`].
pub struct EventSource {
    inner: Inner,
    kind: SourceKind,
    name: String,
    count: u64,
    cross_section_pb: f64,
}

impl EventSource {
    /// Open `path` (`-`: standard input), recognising its kind. Observables
    /// CSVs are refused here (they hold no events; see [`SampleReader`]).
    pub fn open(path: &str) -> Result<EventSource> {
        let (inner, kind) = open_inner(path)?;
        if kind == SourceKind::Observables {
            return Err(Error::Usage(format!(
                "{path}: this is an observables CSV; give the event file it was made from"
            )));
        }
        Ok(EventSource {
            inner,
            kind,
            name: path.into(),
            count: 0,
            cross_section_pb: f64::NAN,
        })
    }

    /// The kind of input.
    pub fn kind(&self) -> SourceKind {
        self.kind
    }

    /// The name given by the user.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The cross section known so far (pb, NaN unknown): the last event's
    /// (HepMC), else the run's (LHE init block).
    pub fn cross_section_pb(&self) -> f64 {
        self.cross_section_pb
    }

    /// The truth-level event last read (truth inputs only).
    pub fn truth_event(&self) -> Option<&Event> {
        match &self.inner {
            Inner::Truth(_, e) => Some(e),
            _ => None,
        }
    }

    /// Read the next event's jets-or-particles and tracks; `None` at the end.
    pub fn read(
        &mut self,
        inputs: &mut EventInputs,
        options: &ObserveOptions,
    ) -> Result<Option<EventMeta>> {
        let meta = match &mut self.inner {
            Inner::Truth(reader, event) => {
                if !reader.read_event(event)? {
                    return Ok(None);
                }
                self.count += 1;
                inputs
                    .fill_truth(event, options)
                    .map_err(|message| Error::Event {
                        context: format!("{} (event {})", self.name, self.count),
                        message,
                    })?;
                let xs = event
                    .cross_section
                    .as_ref()
                    .and_then(|c| c.value.first().copied())
                    .or_else(|| reader.run_info().total_cross_section().map(|x| x.0));
                if let Some(xs) = xs {
                    self.cross_section_pb = xs;
                }
                EventMeta {
                    number: event.number,
                    weight: event.weight(),
                    cross_section_pb: self.cross_section_pb,
                }
            }
            Inner::Particles(reader) => {
                let Some(ev) = reader.read_event(inputs, options)? else {
                    return Ok(None);
                };
                self.count += 1;
                EventMeta {
                    number: ev.number,
                    weight: ev.weight,
                    cross_section_pb: f64::NAN,
                }
            }
            Inner::Reco(reader, format, event) => {
                if !reader.read_event(event)? {
                    return Ok(None);
                }
                self.count += 1;
                inputs.fill_reco(event, options, format.has_tracks());
                EventMeta {
                    number: event.number,
                    weight: event.weight,
                    cross_section_pb: f64::NAN,
                }
            }
            Inner::Observables(_) => return Ok(None),
        };
        Ok(Some(meta))
    }
}

/// The number of events of an event input, for `--chunk`: a scan of the
/// event-start lines for LHE and HepMC ([`input::count_events`]), a full read
/// for the other kinds.
pub fn count_events(path: &str) -> Result<u64> {
    let (inner, _) = open_inner(path)?;
    let mut n = 0u64;
    match inner {
        Inner::Truth(..) => {
            drop(inner);
            return input::count_events(path);
        }
        Inner::Particles(mut reader) => {
            let options = ObserveOptions::default();
            let mut inputs = EventInputs::new();
            while reader.read_event(&mut inputs, &options)?.is_some() {
                n += 1;
            }
        }
        Inner::Reco(mut reader, _, mut event) => {
            while reader.read_event(&mut event)? {
                n += 1;
            }
        }
        Inner::Observables(_) => {
            return Err(Error::Usage(format!(
                "{path}: this is an observables CSV; give the event file it was made from"
            )))
        }
    }
    Ok(n)
}

/// The per-event observables of one sample, from an event input (computed)
/// or from an observables CSV (read back).
pub struct SampleReader {
    inner: SampleInner,
    name: String,
    cross_section_pb: f64,
}

enum SampleInner {
    Events(Box<EventSource>, Box<Observer>, EventInputs),
    Table(Box<ObservablesReader<Box<dyn BufRead + Send>>>),
}

impl SampleReader {
    /// Open `path`; event inputs are turned into observables with `options` (an observables
    /// CSV's were computed already: see [`SampleReader::is_observables_csv`]).
    pub fn open(path: &str, options: ObserveOptions) -> Result<SampleReader> {
        let (inner, kind) = open_inner(path)?;
        let inner = match inner {
            Inner::Observables(r) => SampleInner::Table(r),
            other => SampleInner::Events(
                Box::new(EventSource {
                    inner: other,
                    kind,
                    name: path.into(),
                    count: 0,
                    cross_section_pb: f64::NAN,
                }),
                Box::new(Observer::new(options)),
                EventInputs::new(),
            ),
        };
        Ok(SampleReader {
            inner,
            name: path.into(),
            cross_section_pb: f64::NAN,
        })
    }

    /// The name given by the user.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// True when the file is an observables CSV (its rows are read back; the jet and track
    /// options given to [`SampleReader::open`] do not apply to it).
    pub fn is_observables_csv(&self) -> bool {
        matches!(self.inner, SampleInner::Table(_))
    }

    /// The sample's cross section in pb as far as read (NaN unknown).
    pub fn cross_section_pb(&self) -> f64 {
        self.cross_section_pb
    }

    /// A bad-input error (exit 2) about the event last read: the CSV's line and row, or the
    /// event's position in an event file (`file (event N)`).
    pub fn error(&self, message: impl Into<String>) -> Error {
        match &self.inner {
            SampleInner::Table(reader) => reader.error(message),
            SampleInner::Events(source, ..) => Error::Parse {
                pos: crate::error::Position {
                    source: self.name.as_str().into(),
                    line: 0,
                    event: source.count,
                },
                message: message.into(),
            },
        }
    }

    /// Read the next event's observables; `false` at the end.
    pub fn read(&mut self, out: &mut Observables) -> Result<bool> {
        match &mut self.inner {
            SampleInner::Events(source, observer, inputs) => {
                let Some(meta) = source.read(inputs, observer.options())? else {
                    return Ok(false);
                };
                observer.compute(inputs, out);
                out.event = meta.number;
                out.weight = meta.weight;
                out.cross_section_pb = meta.cross_section_pb;
            }
            SampleInner::Table(reader) => {
                if !reader.read(out)? {
                    return Ok(false);
                }
            }
        }
        if out.cross_section_pb.is_finite() {
            self.cross_section_pb = out.cross_section_pb;
        }
        Ok(true)
    }
}
