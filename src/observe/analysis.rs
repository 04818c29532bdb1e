//! The analyses of `quirk-observe` as library calls: the yield table of
//! several signals against the summed backgrounds, the 68% window of a
//! signal, and the histograms of every observable. Samples are read
//! streaming; signals keep only their preselected events, backgrounds only
//! N_tracks histograms per signal region.

use super::inputs::ObserveOptions;
use super::observables::{Observable, Observables};
use super::plot::{binning, Histogram, Series};
use super::selection::{
    window_68, yield_column, ColumnInputs, Preselection, SampleTotals, SignalSample, TrackCounts,
    Window, YieldTable,
};
use super::source::SampleReader;
use crate::error::{Error, Result};

/// One input sample: its files (read one after the other as one sample, e.g.
/// the per-chunk outputs of a `--chunk` run), its label, and optionally its
/// cross section.
#[derive(Debug, Clone, PartialEq)]
pub struct SampleSpec {
    /// File names (event files or observables CSVs), in order; at least one.
    pub paths: Vec<String>,
    /// Label in tables and legends.
    pub label: String,
    /// Cross section in pb; `None`: read it from the files.
    pub cross_section_pb: Option<f64>,
}

impl SampleSpec {
    /// A one-file sample labelled by its file stem.
    pub fn new(path: &str) -> SampleSpec {
        SampleSpec::of_files(&[path.to_string()])
    }

    /// A sample made of several files, labelled by what their stems share
    /// (`sig_chunk_1.csv`, `sig_chunk_2.csv`: `sig_chunk`), else the first stem.
    pub fn of_files(paths: &[String]) -> SampleSpec {
        let stems: Vec<String> = paths.iter().map(|p| default_label(p)).collect();
        let mut label = stems.first().cloned().unwrap_or_default();
        if stems.len() > 1 {
            let first = stems[0].as_bytes();
            let common = stems[1..].iter().fold(first.len(), |n, s| {
                first[..n]
                    .iter()
                    .zip(s.as_bytes())
                    .take_while(|(a, b)| a == b)
                    .count()
            });
            let shared = stems[0][..common].trim_end_matches(['_', '-', '.', ' ']);
            if !shared.is_empty() && shared.is_char_boundary(shared.len()) {
                label = shared.to_string();
            }
        }
        SampleSpec {
            paths: paths.to_vec(),
            label,
            cross_section_pb: None,
        }
    }

    /// The files for messages: `a.csv`, or `a.csv + b.csv + ...`.
    pub fn name(&self) -> String {
        self.paths.join(" + ")
    }
}

/// The file name without directories and extensions (`-` stays `-`).
pub fn default_label(path: &str) -> String {
    let base = path.rsplit('/').next().unwrap_or(path);
    let base = base.strip_suffix(".gz").unwrap_or(base);
    match base.rsplit_once('.') {
        Some((stem, _)) if !stem.is_empty() => stem.to_string(),
        _ => base.to_string(),
    }
}

/// A signal sample of the yield table.
#[derive(Debug, Clone, PartialEq)]
pub struct SignalSpec {
    /// The sample.
    pub sample: SampleSpec,
    /// Quirk mass m in GeV (needed by the 68% rule).
    pub mass: Option<f64>,
    /// The signal region; `None`: by the 68% rule, on the reference signal of this mass
    /// (see [`yield_table`]).
    pub window: Option<Window>,
    /// The signal's E_frac when known: the 68% window of a mass is taken from its E_frac = 1
    /// signal.
    pub efrac: Option<f64>,
}

/// Settings of [`yield_table`].
#[derive(Debug, Clone, PartialEq)]
pub struct SelectConfig {
    /// How events become observables.
    pub observe: ObserveOptions,
    /// The preselection.
    pub preselection: Preselection,
    /// Luminosity in fb^-1 (140).
    pub lumi_fb: f64,
    /// Background efficiencies of the N_tracks cuts (0.02, 0.0005).
    pub efficiencies: Vec<f64>,
    /// The fraction of the 68% rule (0.68).
    pub window_fraction: f64,
    /// The jet and track options given explicitly (their command-line names, `--jet-eta-max`):
    /// a sample file that is an observables CSV is refused when there is any (see
    /// `refuse_options_for_table`).
    pub observe_given: Vec<String>,
}

impl Default for SelectConfig {
    fn default() -> Self {
        SelectConfig {
            observe: ObserveOptions::default(),
            preselection: Preselection::default(),
            lumi_fb: 140.0,
            efficiencies: vec![0.02, 0.0005],
            window_fraction: 0.68,
            observe_given: Vec::new(),
        }
    }
}

/// An observables CSV holds observables computed already, by `quirk-observe observe` with its
/// own jet and track options: `--jet-eta-max 1` on `select` changed nothing for it, silently,
/// and the table claimed |eta| < 1. So a jet or track option given explicitly (`given`, by
/// command-line name) is a usage error for such a file, naming it and the option.
fn refuse_options_for_table(path: &str, given: &[String]) -> Result<()> {
    if given.is_empty() {
        return Ok(());
    }
    let options = given.join(", ");
    Err(Error::Usage(format!(
        "{path}: an observables CSV: its observables were computed already (by quirk-observe observe, with that run's jet and track options), so {options} would change nothing; recompute them with `quirk-observe observe EVENTS {} ...`, or give the event file",
        given[0]
    )))
}

/// Which of a run's sample files were observables CSVs (their jet and track cuts are theirs,
/// not this run's).
#[derive(Debug, Clone, Copy, Default)]
struct TableFiles {
    files: usize,
    tables: usize,
}

impl TableFiles {
    fn add(&mut self, other: TableFiles) {
        self.files += other.files;
        self.tables += other.tables;
    }

    /// The jet acceptance of the preselection line: this run's `|eta| < X` for event files,
    /// the CSVs' own cuts for observables CSVs.
    fn jet_acceptance(self, jet_eta_max: f64) -> String {
        if self.files > 0 && self.tables == self.files {
            "|eta| as in the observables CSVs (their jet and track cuts, not this run's)"
                .to_string()
        } else if self.tables > 0 {
            format!("|eta| < {jet_eta_max} (the observables CSVs: their own jet and track cuts)")
        } else {
            format!("|eta| < {jet_eta_max}")
        }
    }
}

/// Read every event of a sample (its files in order), calling `f` on each;
/// returns the totals with the cross section resolved (the spec's, else the
/// last one the files give), an error when none is known and `need_xsec`.
/// Counts are summed over the files before anything is normalised, so a
/// sample split into chunks gives the totals of the whole.
///
/// A file that is an observables CSV is refused when `given` names a jet or track option
/// ([`refuse_options_for_table`]); the second value counts such files.
fn read_sample(
    spec: &SampleSpec,
    observe: ObserveOptions,
    given: &[String],
    need_xsec: bool,
    mut f: impl FnMut(&Observables),
) -> Result<(SampleTotals, TableFiles)> {
    if spec.paths.is_empty() {
        return Err(Error::Usage(format!("sample {}: no files", spec.label)));
    }
    let mut totals = SampleTotals::new(&spec.label);
    let mut o = Observables::default();
    // As for one file, the last value known wins: for the chunks of one run this is the value
    // of the run's last event (HepMC writers give a running estimate event by event).
    let mut file_xsec = f64::NAN;
    let mut tables = TableFiles::default();
    for path in &spec.paths {
        let mut reader = SampleReader::open(path, observe)?;
        tables.files += 1;
        if reader.is_observables_csv() {
            refuse_options_for_table(path, given)?;
            tables.tables += 1;
        }
        while reader.read(&mut o)? {
            // One NaN (or infinite) weight makes every normalised number of the sample NaN:
            // the 68% window came out wrong and the histograms empty, silently.
            if !o.weight.is_finite() {
                return Err(reader.error(format!(
                    "the event weight is {}: the sample is normalised by its sum of weights, so every weight must be a finite number",
                    o.weight
                )));
            }
            totals.add(&o);
            f(&o);
        }
        if reader.cross_section_pb().is_finite() {
            file_xsec = reader.cross_section_pb();
        }
    }
    totals.cross_section_pb = spec.cross_section_pb.unwrap_or(file_xsec);
    if need_xsec {
        if !(totals.cross_section_pb.is_finite() && totals.cross_section_pb >= 0.0) {
            return Err(Error::Usage(format!(
                "{}: no cross section in the file; give it (in pb) with --signal-xsec / --background-xsec",
                spec.name()
            )));
        }
        if totals.sum_weights.is_nan() || totals.sum_weights <= 0.0 {
            return Err(Error::Usage(format!(
                "{}: the sample has no events (or a non-positive sum of weights: {})",
                spec.name(),
                totals.sum_weights
            )));
        }
    }
    Ok((totals, tables))
}

/// Read a signal sample, keeping its preselected events.
pub fn read_signal(
    spec: &SampleSpec,
    config: &SelectConfig,
    need_xsec: bool,
) -> Result<SignalSample> {
    Ok(read_signal_counted(spec, config, need_xsec)?.0)
}

/// [`read_signal`], and which of its files were observables CSVs.
fn read_signal_counted(
    spec: &SampleSpec,
    config: &SelectConfig,
    need_xsec: bool,
) -> Result<(SignalSample, TableFiles)> {
    let mut sample = SignalSample::new(&spec.label);
    let presel = config.preselection;
    let mut selected = Vec::new();
    let (totals, tables) = read_sample(
        spec,
        config.observe,
        &config.observe_given,
        need_xsec,
        |o| {
            if presel.passes(o) {
                selected.push(super::selection::SelectedEvent {
                    m_jj: o.m_jj,
                    n_tracks: o.n_tracks,
                    weight: o.weight,
                });
            }
        },
    )?;
    sample.totals = totals;
    sample.selected = selected;
    Ok((sample, tables))
}

/// The window of a signal by the 68% rule.
pub fn signal_window(sample: &SignalSample, mass: f64, fraction: f64) -> Result<Window> {
    window_68(&sample.mjj_weights(), mass, fraction)
        .map_err(|m| Error::Usage(format!("{}: {m}", sample.totals.label)))
}

/// The signal region of every signal: its given window, else the 68% window of the
/// reference signal of its mass, the same for every signal of that mass. physics.md defines
/// the region of a quirk mass on the E_frac = 1 signal and counts every E_frac in it; a window
/// per signal gave an E_frac = 0.2 column a region 8 GeV wide and a tenth of its signal. The
/// reference is the first signal of the mass with E_frac = 1 when E_frac is known, else the
/// first signal of the mass. Returns (window, how it was found) per signal.
fn signal_windows(
    config: &SelectConfig,
    signals: &[SignalSpec],
    samples: &[SignalSample],
) -> Result<Vec<(Window, String)>> {
    // (mass, reference signal, its window), computed once per mass
    let mut per_mass: Vec<(f64, usize, Window)> = Vec::new();
    let mut out = Vec::with_capacity(signals.len());
    for (k, spec) in signals.iter().enumerate() {
        let m = match (spec.window, spec.mass) {
            (Some(w), _) => {
                out.push((w, "given".to_string()));
                continue;
            }
            (None, Some(m)) => m,
            (None, None) => {
                return Err(Error::Usage(format!(
                "{}: give the quirk mass (--mass) for the 68% rule, or the window (--window LO:HI)",
                spec.sample.name()
            )))
            }
        };
        let (r, w) = match per_mass.iter().find(|c| c.0 == m) {
            Some(&(_, r, w)) => (r, w),
            None => {
                let r = reference_signal(signals, k, m)?;
                let w = signal_window(&samples[r], m, config.window_fraction)?;
                per_mass.push((m, r, w));
                (r, w)
            }
        };
        let rule = if r == k {
            "68% rule".to_string()
        } else {
            format!("68% rule of {}", samples[r].totals.label)
        };
        out.push((w, rule));
    }
    Ok(out)
}

/// The signal whose 68% window is the region of mass `m` (signal `k` is one of that mass):
/// the first with E_frac = 1, else the first of the mass when no E_frac is known; an error
/// when E_frac is known and none is 1 (the region would silently come from another E_frac).
fn reference_signal(signals: &[SignalSpec], k: usize, m: f64) -> Result<usize> {
    let of_mass = || {
        signals
            .iter()
            .enumerate()
            .filter(move |(_, s)| s.window.is_none() && s.mass == Some(m))
    };
    if let Some((r, _)) = of_mass().find(|(_, s)| s.efrac == Some(1.0)) {
        return Ok(r);
    }
    if of_mass().any(|(_, s)| s.efrac.is_some()) {
        return Err(Error::Usage(format!(
            "no signal of mass {m} GeV has E_frac = 1 (--efrac): the signal region of a mass is the 68% window of its E_frac = 1 signal; add that sample, or give the window (--window LO:HI)"
        )));
    }
    Ok(of_mass().next().map_or(k, |(r, _)| r))
}

/// The yield table of `signals` against the sum of `backgrounds`.
///
/// Signals without a window share one per quirk mass (`signal_windows`: from the signal with
/// E_frac = 1, else the first of that mass).
pub fn yield_table(
    config: &SelectConfig,
    signals: &[SignalSpec],
    backgrounds: &[SampleSpec],
) -> Result<YieldTable> {
    if signals.is_empty() || backgrounds.is_empty() {
        return Err(Error::Usage(
            "give at least one --signal and one --background".into(),
        ));
    }
    // A missing E_frac = 1 signal is a usage error, found before any file is read.
    for (k, s) in signals.iter().enumerate() {
        if let (None, Some(m)) = (s.window, s.mass) {
            reference_signal(signals, k, m)?;
        }
    }
    let mut samples = Vec::with_capacity(signals.len());
    let mut tables = TableFiles::default();
    for spec in signals {
        let (sample, t) = read_signal_counted(&spec.sample, config, true)?;
        samples.push(sample);
        tables.add(t);
    }
    let windows = signal_windows(config, signals, &samples)?;
    let mut combined = vec![TrackCounts::default(); windows.len()];
    let mut background_totals = Vec::new();
    for spec in backgrounds {
        let mut counts = vec![TrackCounts::default(); windows.len()];
        let presel = config.preselection;
        let (totals, t) = read_sample(spec, config.observe, &config.observe_given, true, |o| {
            if presel.passes(o) {
                for (k, (w, _)) in windows.iter().enumerate() {
                    if w.contains(o.m_jj) {
                        counts[k].add(o.n_tracks, o.weight);
                    }
                }
            }
        })?;
        tables.add(t);
        let scale = totals.scale(config.lumi_fb);
        for (c, part) in combined.iter_mut().zip(&counts) {
            c.add_scaled(part, scale);
        }
        background_totals.push(totals);
    }
    let columns = signals
        .iter()
        .zip(&samples)
        .zip(&windows)
        .zip(&combined)
        .map(|(((spec, sample), (window, rule)), bkg)| {
            yield_column(
                &ColumnInputs {
                    signal: sample,
                    mass: spec.mass.unwrap_or(f64::NAN),
                    window: *window,
                    window_rule: rule,
                    background: bkg,
                },
                config.lumi_fb,
                &config.efficiencies,
            )
        })
        .collect();
    Ok(YieldTable {
        lumi_fb: config.lumi_fb,
        preselection: config
            .preselection
            .describe(&tables.jet_acceptance(config.observe.jet_eta_max)),
        backgrounds: background_totals,
        signals: samples.into_iter().map(|s| s.totals).collect(),
        columns,
    })
}

/// Which events the plots show.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PlotCuts {
    /// Every event.
    None,
    /// Events passing the preselection.
    Preselection,
    /// Preselected events in a signal region.
    SignalRegion(Window),
}

/// Settings of [`histograms`].
#[derive(Debug, Clone, PartialEq)]
pub struct PlotConfig {
    /// How events become observables.
    pub observe: ObserveOptions,
    /// The preselection (for [`PlotCuts::Preselection`] and [`PlotCuts::SignalRegion`]).
    pub preselection: Preselection,
    /// Which events.
    pub cuts: PlotCuts,
    /// Bins per histogram (counts use integer-aligned bins, at most this many).
    pub bins: usize,
    /// The jet and track options given explicitly, as [`SelectConfig::observe_given`].
    pub observe_given: Vec<String>,
}

/// The kept values of one sample: one row of [`Observable::ALL`] values per event, and weights.
struct Kept {
    values: Vec<[f64; 11]>,
    weights: Vec<f64>,
    scale: f64,
}

fn keep(spec: &SampleSpec, config: &PlotConfig, need_xsec: bool) -> Result<Kept> {
    let mut values = Vec::new();
    let mut weights = Vec::new();
    let (totals, _) = read_sample(
        spec,
        config.observe,
        &config.observe_given,
        need_xsec,
        |o| {
            let pass = match config.cuts {
                PlotCuts::None => true,
                PlotCuts::Preselection => config.preselection.passes(o),
                PlotCuts::SignalRegion(w) => config.preselection.passes(o) && w.contains(o.m_jj),
            };
            if pass {
                values.push(Observable::ALL.map(|obs| obs.value(o)));
                weights.push(o.weight);
            }
        },
    )?;
    let scale = if need_xsec { totals.scale(1.0) } else { 1.0 };
    Ok(Kept {
        values,
        weights,
        scale,
    })
}

/// Normalised histograms of every observable: one series per signal and one
/// for the backgrounds summed with their cross sections (needed only when
/// there are several backgrounds).
pub fn histograms(
    config: &PlotConfig,
    signals: &[SampleSpec],
    backgrounds: &[SampleSpec],
) -> Result<Vec<(Observable, Vec<Series>)>> {
    if signals.is_empty() && backgrounds.is_empty() {
        return Err(Error::Usage(
            "give at least one --signal or --background".into(),
        ));
    }
    let need_xsec = backgrounds.len() > 1;
    let mut kept_bkg = Vec::new();
    for spec in backgrounds {
        kept_bkg.push(keep(spec, config, need_xsec)?);
    }
    let mut kept_sig = Vec::new();
    for spec in signals {
        kept_sig.push(keep(spec, config, false)?);
    }
    let background_label = match backgrounds {
        [one] => one.label.clone(),
        _ => "background (sum)".to_string(),
    };
    let mut out = Vec::new();
    for (k, obs) in Observable::ALL.iter().enumerate() {
        let (mut min, mut max) = (f64::INFINITY, f64::NEG_INFINITY);
        for kept in kept_bkg.iter().chain(&kept_sig) {
            for row in &kept.values {
                let v = row[k];
                if v.is_finite() {
                    min = min.min(v);
                    max = max.max(v);
                }
            }
        }
        let (lo, hi, n) = binning(*obs, min, max, config.bins);
        let mut series = Vec::new();
        if !kept_bkg.is_empty() {
            let mut h = Histogram::new(lo, hi, n);
            for kept in &kept_bkg {
                for (row, w) in kept.values.iter().zip(&kept.weights) {
                    h.fill(row[k], w * kept.scale);
                }
            }
            series.push(Series {
                label: background_label.clone(),
                background: true,
                histogram: h,
            });
        }
        for (kept, spec) in kept_sig.iter().zip(signals) {
            let mut h = Histogram::new(lo, hi, n);
            for (row, w) in kept.values.iter().zip(&kept.weights) {
                h.fill(row[k], *w);
            }
            series.push(Series {
                label: spec.label.clone(),
                background: false,
                histogram: h,
            });
        }
        out.push((*obs, series));
    }
    Ok(out)
}
