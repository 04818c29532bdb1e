//! The dijet selection of the paper, the signal-region window, the N_tracks
//! cut at a chosen background efficiency, expected yields and S/sqrt(B), and
//! the table laid out like the paper's Table I.
//!
//! Definitions:
//! - Preselection ([`Preselection`]): at least two jets in the jet acceptance
//!   (|eta| < 2.5 by default, applied when the observables are made) with
//!   pT > 150 GeV (i.e. the second leading jet above 150 GeV), |y*| < 0.6,
//!   m_jj > 1300 GeV.
//! - Signal region: lo <= m_jj <= hi. By the 68% rule ([`window_68`]): hi is the
//!   smallest m_jj of a preselected signal event such that the preselected
//!   signal weight with m_jj <= hi is at least 68% of the total; lo = 2m - (hi - 2m)/2.
//! - N_tracks cut at background efficiency eps: N_tracks >= t with t the
//!   smallest integer such that the expected background in the signal region
//!   passing it, and passing every tighter cut t' >= t, is at most eps times
//!   the expected background in the signal region ([`ntracks_threshold`]; the
//!   same as "passing it" unless negative weights make the tail rise again);
//!   the achieved efficiency is reported.
//! - Expected events of a sample: L (fb^-1) x 1000 x sigma (pb) x (sum of the
//!   weights passing) / (sum of the weights of all events read). Backgrounds
//!   add. S/sqrt(B) is infinite when B = 0 < S (too few background events
//!   simulated: the table says how many passed).

use super::observables::Observables;
use std::fmt::Write as _;

/// The preselection cuts (every one a flag of `quirk-observe select`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Preselection {
    /// Both leading jets need pT above this, GeV (default 150).
    pub jet_pt_min: f64,
    /// |y*| below this (default 0.6).
    pub ystar_max: f64,
    /// m_jj above this, GeV (default 1300).
    pub mjj_min: f64,
}

impl Default for Preselection {
    fn default() -> Self {
        Preselection {
            jet_pt_min: 150.0,
            ystar_max: 0.6,
            mjj_min: 1300.0,
        }
    }
}

impl Preselection {
    /// Check the values (a usage error names the bad one by its quirk-observe flag): finite,
    /// the |y*| cut positive, the pT and m_jj thresholds >= 0.
    pub fn validate(&self) -> crate::Result<()> {
        use crate::cli::{check_number, Bounds};
        check_number(
            "--presel-jet-pt",
            self.jet_pt_min,
            Bounds::NonNegative,
            "GeV",
        )?;
        check_number("--ystar-max", self.ystar_max, Bounds::Positive, "")?;
        check_number("--mjj-min", self.mjj_min, Bounds::NonNegative, "GeV")?;
        Ok(())
    }

    /// True when the event passes every cut (a missing value fails).
    pub fn passes(&self, o: &Observables) -> bool {
        o.n_jets >= 2
            && o.jet2.pt > self.jet_pt_min
            && o.y_star.abs() < self.ystar_max
            && o.m_jj > self.mjj_min
    }

    /// One line describing the cuts, with the jet acceptance in words (`|eta| < 2.5`; for
    /// observables CSVs the cuts they were made with, which this run does not know).
    pub fn describe(&self, jet_acceptance: &str) -> String {
        format!(
            ">= 2 jets with pT > {} GeV and {jet_acceptance}, |y*| < {}, m_jj > {} GeV",
            self.jet_pt_min, self.ystar_max, self.mjj_min
        )
    }
}

/// A signal-region window in m_jj (GeV), edges included.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Window {
    /// Lower edge.
    pub lo: f64,
    /// Upper edge.
    pub hi: f64,
}

impl Window {
    /// True when `m_jj` lies inside.
    pub fn contains(&self, m_jj: f64) -> bool {
        m_jj >= self.lo && m_jj <= self.hi
    }

    /// Parse `LO:HI` (GeV).
    pub fn parse(s: &str) -> Option<Window> {
        let (a, b) = s.split_once(':')?;
        let lo: f64 = a.trim().parse().ok()?;
        let hi: f64 = b.trim().parse().ok()?;
        (lo.is_finite() && hi.is_finite() && lo < hi).then_some(Window { lo, hi })
    }
}

/// The 68% rule: the window of a signal of quirk mass `mass` (GeV) from the
/// m_jj values and weights of its preselected events: the upper edge holds
/// `fraction` (0.68) of the weight below it, the lower edge is 2m - (hi - 2m)/2.
///
/// ```
/// use quirk_merge::observe::selection::window_68;
/// // 100 equal-weight events at 2901..3000 GeV: 68% lie at or below 2968
/// let events: Vec<(f64, f64)> = (1..=100).map(|k| (2900.0 + k as f64, 1.0)).collect();
/// let w = window_68(&events, 1450.0, 0.68).unwrap();
/// assert_eq!(w.hi, 2968.0);
/// assert_eq!(w.lo, 2900.0 - 34.0);
/// ```
pub fn window_68(events: &[(f64, f64)], mass: f64, fraction: f64) -> Result<Window, String> {
    let mut v: Vec<(f64, f64)> = events.iter().copied().filter(|e| e.0.is_finite()).collect();
    let total: f64 = v.iter().map(|e| e.1).sum();
    if v.is_empty() || total <= 0.0 {
        return Err("no signal event (with positive total weight) passes the preselection".into());
    }
    v.sort_by(|a, b| a.0.total_cmp(&b.0));
    let target = fraction * total;
    let mut sum = 0.0;
    let mut hi = v[v.len() - 1].0;
    for &(m, w) in &v {
        sum += w;
        if sum >= target * (1.0 - 1e-12) {
            hi = m;
            break;
        }
    }
    let two_m = 2.0 * mass;
    if hi <= two_m {
        return Err(format!(
            "the 68% upper edge {hi} GeV is not above 2m = {two_m} GeV: give the window instead"
        ));
    }
    let lo = two_m - (hi - two_m) / 2.0;
    if lo < 0.0 {
        // only when the signal's m_jj reaches above 6m: m is not this sample's quirk mass
        return Err(format!(
            "the 68% rule gives a negative lower edge {lo} GeV (upper edge {hi} GeV, 2m = {two_m} GeV): is m the quirk mass of this sample? give the window instead"
        ));
    }
    Ok(Window { lo, hi })
}

/// Totals of one sample: what normalises its yields.
#[derive(Debug, Clone, PartialEq)]
pub struct SampleTotals {
    /// Label shown in the table.
    pub label: String,
    /// Events read.
    pub events: u64,
    /// Sum of the weights of all events read.
    pub sum_weights: f64,
    /// Cross section in pb (NaN unknown).
    pub cross_section_pb: f64,
}

impl SampleTotals {
    /// Empty totals.
    pub fn new(label: &str) -> SampleTotals {
        SampleTotals {
            label: label.into(),
            events: 0,
            sum_weights: 0.0,
            cross_section_pb: f64::NAN,
        }
    }

    /// Count an event.
    pub fn add(&mut self, o: &Observables) {
        self.events += 1;
        self.sum_weights += o.weight;
    }

    /// Expected events per unit of summed weight at `lumi_fb` (fb^-1).
    pub fn scale(&self, lumi_fb: f64) -> f64 {
        lumi_fb * 1000.0 * self.cross_section_pb / self.sum_weights
    }
}

/// A preselected event kept for the signal side.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SelectedEvent {
    /// Dijet mass, GeV.
    pub m_jj: f64,
    /// Tracks (`None`: input without tracks).
    pub n_tracks: Option<u32>,
    /// Weight.
    pub weight: f64,
}

/// A signal sample: totals and its preselected events.
#[derive(Debug, Clone, PartialEq)]
pub struct SignalSample {
    /// Totals.
    pub totals: SampleTotals,
    /// Preselected events.
    pub selected: Vec<SelectedEvent>,
}

impl SignalSample {
    /// Empty.
    pub fn new(label: &str) -> SignalSample {
        SignalSample {
            totals: SampleTotals::new(label),
            selected: Vec::new(),
        }
    }

    /// Count an event, keeping it when it passes the preselection.
    pub fn add(&mut self, o: &Observables, preselection: &Preselection) {
        self.totals.add(o);
        if preselection.passes(o) {
            self.selected.push(SelectedEvent {
                m_jj: o.m_jj,
                n_tracks: o.n_tracks,
                weight: o.weight,
            });
        }
    }

    /// (m_jj, weight) of the preselected events, for [`window_68`].
    pub fn mjj_weights(&self) -> Vec<(f64, f64)> {
        self.selected.iter().map(|e| (e.m_jj, e.weight)).collect()
    }
}

/// Weighted N_tracks histogram of the events in one window (integer bins).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TrackCounts {
    /// Weight per N_tracks value.
    pub weight: Vec<f64>,
    /// Events per N_tracks value.
    pub events: Vec<u64>,
    /// Weight of the events without tracks information.
    pub untracked_weight: f64,
    /// Total weight.
    pub total_weight: f64,
    /// Total events.
    pub total_events: u64,
}

impl TrackCounts {
    /// Add an event.
    pub fn add(&mut self, n_tracks: Option<u32>, weight: f64) {
        self.total_weight += weight;
        self.total_events += 1;
        match n_tracks {
            Some(n) => {
                let n = n as usize;
                if self.weight.len() <= n {
                    self.weight.resize(n + 1, 0.0);
                    self.events.resize(n + 1, 0);
                }
                self.weight[n] += weight;
                self.events[n] += 1;
            }
            None => self.untracked_weight += weight,
        }
    }

    /// Add another histogram scaled by `factor` (the event counts unscaled).
    pub fn add_scaled(&mut self, other: &TrackCounts, factor: f64) {
        if self.weight.len() < other.weight.len() {
            self.weight.resize(other.weight.len(), 0.0);
            self.events.resize(other.weight.len(), 0);
        }
        for (k, (&w, &n)) in other.weight.iter().zip(&other.events).enumerate() {
            self.weight[k] += factor * w;
            self.events[k] += n;
        }
        self.untracked_weight += factor * other.untracked_weight;
        self.total_weight += factor * other.total_weight;
        self.total_events += other.total_events;
    }

    /// Weight and events with N_tracks >= t.
    pub fn at_least(&self, t: u32) -> (f64, u64) {
        let t = t as usize;
        if t >= self.weight.len() {
            return (0.0, 0);
        }
        (self.weight[t..].iter().sum(), self.events[t..].iter().sum())
    }

    /// True when some event had no track information.
    pub fn has_untracked(&self) -> bool {
        self.total_events > 0 && self.events.iter().sum::<u64>() < self.total_events
    }
}

/// The N_tracks threshold t (cut N_tracks >= t) at background efficiency
/// `eff`: the smallest t such that W(N >= t') <= eff W_total for every
/// t' >= t (scanning down from the top, the first t that fails ends the scan);
/// returns t and the achieved efficiency. `None` when the histogram has no
/// positive weight. With positive weights the tail falls as t rises and this
/// is the smallest t with W(N >= t) <= eff W_total; with negative weights the
/// tail can rise again above a looser cut, and a cut whose tighter cuts
/// exceed eff is not taken (the sound rule: a tail within eff only by a
/// cancellation is not a background rejection).
///
/// ```
/// use quirk_merge::observe::selection::{ntracks_threshold, TrackCounts};
/// let mut b = TrackCounts::default();
/// for n in 0..100 { b.add(Some(n), 1.0); }
/// assert_eq!(ntracks_threshold(&b, 0.02), Some((98, 0.02)));
/// ```
pub fn ntracks_threshold(background: &TrackCounts, eff: f64) -> Option<(u32, f64)> {
    let total = background.total_weight;
    if total <= 0.0 || !total.is_finite() {
        return None;
    }
    // tail[t] = W(N >= t), from the top down
    let mut tail = 0.0;
    let mut best = background.weight.len() as u32;
    let mut best_eff = 0.0;
    for t in (0..background.weight.len()).rev() {
        tail += background.weight[t];
        if tail <= eff * total * (1.0 + 1e-12) {
            best = t as u32;
            best_eff = tail / total;
        } else {
            break;
        }
    }
    Some((best, best_eff))
}

/// S/sqrt(B): infinite when B = 0 < S, NaN when both vanish.
pub fn significance(s: f64, b: f64) -> f64 {
    if b > 0.0 {
        s / b.sqrt()
    } else if s > 0.0 {
        f64::INFINITY
    } else {
        f64::NAN
    }
}

/// One row group of the table: yields after a stage of the selection.
#[derive(Debug, Clone, PartialEq)]
pub struct Stage {
    /// "preselection" or the N_tracks cut.
    pub name: String,
    /// Target background efficiency of the N_tracks cut (None for the preselection).
    pub target_eff: Option<f64>,
    /// The cut N_tracks >= this (None for the preselection or when not possible).
    pub ntracks_min: Option<u32>,
    /// Achieved background efficiency relative to the preselection in the signal region.
    pub eff_b: f64,
    /// Expected background events.
    pub b: f64,
    /// Expected signal events.
    pub s: f64,
    /// S/sqrt(B).
    pub z: f64,
    /// Background MC events passing.
    pub b_events: u64,
    /// Signal MC events passing.
    pub s_events: u64,
}

/// One column of the table: a signal sample against the summed background.
#[derive(Debug, Clone, PartialEq)]
pub struct SignalColumn {
    /// Signal label.
    pub label: String,
    /// Quirk mass, GeV (NaN when not given).
    pub mass: f64,
    /// The signal region.
    pub window: Window,
    /// "given", "68% rule" (of this signal) or "68% rule of LABEL" (of the signal of the
    /// same mass that defines the region).
    pub window_rule: String,
    /// Preselection then one stage per N_tracks cut.
    pub stages: Vec<Stage>,
}

/// Per-signal inputs of [`yield_column`].
#[derive(Debug, Clone, PartialEq)]
pub struct ColumnInputs<'a> {
    /// The signal sample.
    pub signal: &'a SignalSample,
    /// Quirk mass in GeV (NaN when unknown).
    pub mass: f64,
    /// The window.
    pub window: Window,
    /// How the window was found, as [`SignalColumn::window_rule`].
    pub window_rule: &'a str,
    /// Expected background per N_tracks in this window after preselection
    /// (summed over background samples, already scaled to expected events).
    pub background: &'a TrackCounts,
}

/// Compute one column: yields after preselection in the window and after
/// each N_tracks cut at the background efficiencies `effs`.
pub fn yield_column(inputs: &ColumnInputs<'_>, lumi_fb: f64, effs: &[f64]) -> SignalColumn {
    let sig = inputs.signal;
    let s_scale = sig.totals.scale(lumi_fb);
    let mut s_counts = TrackCounts::default();
    for e in sig
        .selected
        .iter()
        .filter(|e| inputs.window.contains(e.m_jj))
    {
        s_counts.add(e.n_tracks, e.weight);
    }
    let bkg = inputs.background;
    let b0 = bkg.total_weight;
    let s0 = s_scale * s_counts.total_weight;
    let mut stages = vec![Stage {
        name: "preselection".into(),
        target_eff: None,
        ntracks_min: None,
        eff_b: 1.0,
        b: b0,
        s: s0,
        z: significance(s0, b0),
        b_events: bkg.total_events,
        s_events: s_counts.total_events,
    }];
    for &eff in effs {
        let name = format!("N_tracks cut at eps_B = {}", percent(eff));
        let usable = !bkg.has_untracked() && !s_counts.has_untracked();
        match ntracks_threshold(bkg, eff).filter(|_| usable) {
            Some((t, achieved)) => {
                let (bw, bn) = bkg.at_least(t);
                let (sw, sn) = s_counts.at_least(t);
                let s = s_scale * sw;
                stages.push(Stage {
                    name,
                    target_eff: Some(eff),
                    ntracks_min: Some(t),
                    eff_b: achieved,
                    b: bw,
                    s,
                    z: significance(s, bw),
                    b_events: bn,
                    s_events: sn,
                });
            }
            None => stages.push(Stage {
                name,
                target_eff: Some(eff),
                ntracks_min: None,
                eff_b: f64::NAN,
                b: f64::NAN,
                s: f64::NAN,
                z: f64::NAN,
                b_events: 0,
                s_events: 0,
            }),
        }
    }
    SignalColumn {
        label: sig.totals.label.clone(),
        mass: inputs.mass,
        window: inputs.window,
        window_rule: inputs.window_rule.to_string(),
        stages,
    }
}

/// A percentage written the short way: 0.02 -> "2%", 0.0005 -> "0.05%".
pub fn percent(x: f64) -> String {
    let p = x * 100.0;
    let s = format!("{p:.6}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    format!("{s}%")
}

/// A number for the table: 3 significant digits, scientific when large or small.
pub fn short(x: f64) -> String {
    if x.is_nan() {
        return "n/a".into();
    }
    if x.is_infinite() {
        return if x > 0.0 { "inf".into() } else { "-inf".into() };
    }
    let a = x.abs();
    if a != 0.0 && !(1e-2..1e5).contains(&a) {
        format!("{x:.2e}")
    } else if a >= 100.0 {
        format!("{x:.0}")
    } else if a >= 10.0 {
        format!("{x:.1}")
    } else {
        format!("{x:.3}")
    }
}

/// The table of expected yields, laid out like the paper's Table I: one
/// column per signal, row groups per selection stage.
#[derive(Debug, Clone, PartialEq)]
pub struct YieldTable {
    /// Integrated luminosity, fb^-1.
    pub lumi_fb: f64,
    /// The preselection, described.
    pub preselection: String,
    /// Background sample totals.
    pub backgrounds: Vec<SampleTotals>,
    /// Signal sample totals (same order as the columns).
    pub signals: Vec<SampleTotals>,
    /// Columns.
    pub columns: Vec<SignalColumn>,
}

impl YieldTable {
    /// The table as aligned text.
    pub fn to_text(&self) -> String {
        let mut rows: Vec<(String, Vec<String>)> = Vec::new();
        let cols = &self.columns;
        rows.push(("".into(), cols.iter().map(|c| c.label.clone()).collect()));
        rows.push((
            "quirk mass m [GeV]".into(),
            cols.iter()
                .map(|c| {
                    if c.mass.is_nan() {
                        "-".into()
                    } else {
                        short(c.mass)
                    }
                })
                .collect(),
        ));
        rows.push((
            "signal region m_jj [GeV]".into(),
            cols.iter()
                .map(|c| format!("{:.0}-{:.0}", c.window.lo, c.window.hi))
                .collect(),
        ));
        rows.push((
            "  (window from)".into(),
            cols.iter().map(|c| c.window_rule.clone()).collect(),
        ));
        let n_stages = cols.iter().map(|c| c.stages.len()).max().unwrap_or(0);
        for k in 0..n_stages {
            let stage = |c: &SignalColumn| c.stages.get(k).cloned();
            let title = cols
                .iter()
                .find_map(|c| c.stages.get(k).map(|s| s.name.clone()))
                .unwrap_or_default();
            rows.push((format!("{title}:"), vec![String::new(); cols.len()]));
            if k > 0 {
                rows.push((
                    "  cut".into(),
                    cols.iter()
                        .map(|c| match stage(c).and_then(|s| s.ntracks_min) {
                            Some(t) => format!("N_tracks >= {t}"),
                            None => "n/a".into(),
                        })
                        .collect(),
                ));
                rows.push((
                    "  achieved eps_B".into(),
                    cols.iter()
                        .map(|c| {
                            stage(c).map_or("n/a".into(), |s| {
                                if s.eff_b.is_nan() {
                                    "n/a".into()
                                } else {
                                    percent(s.eff_b)
                                }
                            })
                        })
                        .collect(),
                ));
            }
            let num = |f: &dyn Fn(&Stage) -> String| -> Vec<String> {
                cols.iter()
                    .map(|c| stage(c).map_or("n/a".into(), |s| f(&s)))
                    .collect()
            };
            rows.push(("  expected background B".into(), num(&|s| short(s.b))));
            rows.push(("  expected signal S".into(), num(&|s| short(s.s))));
            rows.push(("  S/sqrt(B)".into(), num(&|s| short(s.z))));
            rows.push((
                "  MC events passing (B, S)".into(),
                num(&|s| format!("{}, {}", s.b_events, s.s_events)),
            ));
        }
        let width0 = rows.iter().map(|r| r.0.len()).max().unwrap_or(0);
        let widths: Vec<usize> = (0..cols.len())
            .map(|j| rows.iter().map(|r| r.1[j].len()).max().unwrap_or(0).max(8))
            .collect();
        let mut out = String::new();
        let starved = cols
            .iter()
            .flat_map(|c| &c.stages)
            .any(|s| s.b_events == 0 && s.s > 0.0);
        let _ = writeln!(out, "Expected events for {} fb^-1", self.lumi_fb);
        let _ = writeln!(out, "Preselection: {}", self.preselection);
        for b in &self.backgrounds {
            let _ = writeln!(
                out,
                "Background: {} ({} events, sigma = {} pb)",
                b.label,
                b.events,
                short(b.cross_section_pb)
            );
        }
        for s in &self.signals {
            let _ = writeln!(
                out,
                "Signal: {} ({} events, sigma = {} pb)",
                s.label,
                s.events,
                short(s.cross_section_pb)
            );
        }
        out.push('\n');
        for (name, vals) in &rows {
            let _ = write!(out, "{name:<width0$}");
            for (v, w) in vals.iter().zip(&widths) {
                let _ = write!(out, "  {v:>w$}");
            }
            out.truncate(out.trim_end().len());
            out.push('\n');
        }
        if starved {
            out.push_str(
                "\nNote: where no background MC event passes, B = 0 and S/sqrt(B) = inf only say that the\n\
                 background sample is too small for that cut; simulate more background (or a filtered sample).\n",
            );
        }
        out
    }

    /// The table as CSV, one row per (signal, stage).
    pub fn to_csv(&self) -> String {
        let mut out = String::from(
            "signal,mass_gev,window_lo_gev,window_hi_gev,window_rule,stage,target_eff_b,ntracks_min,eff_b,expected_b,expected_s,s_over_sqrt_b,b_mc_events,s_mc_events,lumi_fb\n",
        );
        let num = |x: f64| {
            if x.is_nan() {
                "nan".to_string()
            } else if x.is_infinite() {
                if x > 0.0 {
                    "inf".into()
                } else {
                    "-inf".into()
                }
            } else {
                let mut b = ryu::Buffer::new();
                b.format_finite(x).to_string()
            }
        };
        for c in &self.columns {
            for s in &c.stages {
                let _ = writeln!(
                    out,
                    "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
                    csv_field(&c.label),
                    num(c.mass),
                    num(c.window.lo),
                    num(c.window.hi),
                    csv_field(&c.window_rule),
                    csv_field(&s.name),
                    s.target_eff.map_or("".into(), num),
                    s.ntracks_min.map_or(String::new(), |t| t.to_string()),
                    num(s.eff_b),
                    num(s.b),
                    num(s.s),
                    num(s.z),
                    s.b_events,
                    s.s_events,
                    num(self.lumi_fb)
                );
            }
        }
        out
    }
}

/// Quote a CSV field when it holds a separator or a quote.
pub fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}
