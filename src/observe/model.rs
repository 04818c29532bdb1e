//! The model numbers around the signal: the branching ratio of the quirk
//! ground state into two jets and the expected pion multiplicity.
//!
//! - alpha_s(mu): one-loop running, 1/alpha_s(mu) = 1/alpha_s(mu0) +
//!   (b0/(2 pi)) ln(mu/mu0) with b0 = 11 - 2 n_f/3, from alpha_s(m_Z) = 0.118
//!   (m_Z = 91.1876 GeV); n_f = 5 between m_b = 4.18 GeV and m_t = 172.69 GeV,
//!   6 above m_t, 4 between m_c = 1.27 GeV and m_b, 3 below; alpha_s continuous at
//!   each threshold.
//! - alpha_D(mu): pure SU(3) Yang-Mills at one loop with 1/alpha_D(Lambda') = 0:
//!   1/alpha_D(mu) = (11/(2 pi)) ln(mu/Lambda'), defined for mu > Lambda'.
//! - Br(q'q'bar -> jj) = alpha_s(m)^2 / (alpha_s(m)^2 + alpha_D(m)^2), both at the
//!   quirk mass m. Where 6 Lambda' > m annihilation into two glueballs is closed
//!   and the branching ratio is taken as 1 (flagged).
//! - Pion multiplicity of the fill-until-spent thermal emission at T = 150 MeV, as
//!   quirk-merge's generator gives it: mean N = 2.00673 E_pi/GeV + 0.62578,
//!   sigma_N = 0.71050 sqrt(E_pi/GeV), with E_pi = E_frac E_kin; charged pions are 2/3
//!   of them. These are the renewal-theory values for the 1/3-each mixture of pi+, pi-
//!   and pi0 (`<E>` = 0.498323 GeV); physics.md's 2.003 E_pi + 0.625 and 0.708 take
//!   `<E>` of the charged pion alone (0.2% fewer pions). `tests/radiation.rs` checks
//!   these numbers against the generator's samplers.
//!
//! Where the formulas stop holding, [`model_warnings`] says so: below two pion masses of
//! budget (`E_pi < 2 m(pi0)` = 0.27 GeV) no pions can be radiated (none is what the generator
//! gives, and [`pion_multiplicity`] then gives 0, not the formula's 0.63); below
//! [`MULTIPLICITY_FORMULA_FROM`] the formula is rough (the generator radiates at least two
//! pions); alpha_s below `m_c` is the one-loop running near its Landau pole
//! ([`landau_pole`], 0.1425 GeV), at and below which it has no value at all (the binary
//! refuses such masses); alpha_D has none for `m <= Lambda'`.

use crate::pdg::PI0_MASS;
use std::f64::consts::PI;

/// alpha_s at the Z mass.
pub const ALPHA_S_MZ: f64 = 0.118;
/// Z mass, GeV.
pub const M_Z: f64 = 91.1876;
/// Charm threshold, GeV.
pub const M_C: f64 = 1.27;
/// Bottom threshold, GeV.
pub const M_B: f64 = 4.18;
/// Top threshold, GeV.
pub const M_T: f64 = 172.69;

fn b0(nf: f64) -> f64 {
    11.0 - 2.0 * nf / 3.0
}

/// 1/alpha run at one loop from mu0 to mu with n_f flavours.
fn run_inverse(inv0: f64, mu0: f64, mu: f64, nf: f64) -> f64 {
    inv0 + b0(nf) / (2.0 * PI) * (mu / mu0).ln()
}

/// alpha_s(mu) at one loop with flavour thresholds (see the module
/// documentation); NaN below the Landau pole or for mu <= 0.
///
/// ```
/// use quirk_merge::observe::model::alpha_s;
/// assert!((alpha_s(91.1876) - 0.118).abs() < 1e-15);
/// assert!(alpha_s(1000.0) < alpha_s(100.0));
/// ```
pub fn alpha_s(mu: f64) -> f64 {
    if mu.is_nan() || mu <= 0.0 {
        return f64::NAN;
    }
    let inv_mz = 1.0 / ALPHA_S_MZ;
    let inv = if mu >= M_T {
        let at_t = run_inverse(inv_mz, M_Z, M_T, 5.0);
        run_inverse(at_t, M_T, mu, 6.0)
    } else if mu >= M_B {
        run_inverse(inv_mz, M_Z, mu, 5.0)
    } else {
        let at_b = run_inverse(inv_mz, M_Z, M_B, 5.0);
        if mu >= M_C {
            run_inverse(at_b, M_B, mu, 4.0)
        } else {
            let at_c = run_inverse(at_b, M_B, M_C, 4.0);
            run_inverse(at_c, M_C, mu, 3.0)
        }
    };
    if inv > 0.0 {
        1.0 / inv
    } else {
        f64::NAN
    }
}

/// The scale in GeV where the one-loop alpha_s of [`alpha_s`] (n_f = 3 below `m_c`) has its
/// Landau pole, 1/alpha_s = 0: 0.1425 GeV. At and below it alpha_s has no value (NaN).
///
/// ```
/// use quirk_merge::observe::model::{alpha_s, landau_pole};
/// assert!((landau_pole() - 0.142505).abs() < 1e-6);
/// assert!(alpha_s(landau_pole() * 0.999).is_nan() && alpha_s(landau_pole() * 1.001) > 10.0);
/// ```
pub fn landau_pole() -> f64 {
    let at_b = run_inverse(1.0 / ALPHA_S_MZ, M_Z, M_B, 5.0);
    let at_c = run_inverse(at_b, M_B, M_C, 4.0);
    M_C * (-at_c * 2.0 * PI / b0(3.0)).exp()
}

/// alpha_D(mu) of pure SU(3) with confinement scale `lambda`; NaN for mu <= lambda.
pub fn alpha_dark(mu: f64, lambda: f64) -> f64 {
    if !(mu > lambda && lambda > 0.0) {
        return f64::NAN;
    }
    1.0 / (11.0 / (2.0 * PI) * (mu / lambda).ln())
}

/// True when annihilation into two glueballs is open: 6 Lambda' <= m.
pub fn glueballs_open(mass: f64, lambda: f64) -> bool {
    6.0 * lambda <= mass
}

/// Br(q'q'bar -> jj) at quirk mass `mass` and dark scale `lambda` (GeV): 1 where
/// the glueball channel is closed.
///
/// ```
/// use quirk_merge::observe::model::br_jj;
/// assert_eq!(br_jj(1000.0, 200.0), 1.0); // 6 x 200 > 1000: glueballs closed
/// // a larger Lambda' makes the dark coupling at m stronger: fewer jet pairs
/// assert!(br_jj(1000.0, 10.0) > br_jj(1000.0, 100.0));
/// ```
pub fn br_jj(mass: f64, lambda: f64) -> f64 {
    if !glueballs_open(mass, lambda) {
        return 1.0;
    }
    let a = alpha_s(mass);
    let d = alpha_dark(mass, lambda);
    a * a / (a * a + d * d)
}

/// The pion budget in GeV from which the multiplicity formula of [`pion_multiplicity`] is
/// within 0.1% of the generator's mean (measured: 0.02% at 1.5 GeV, 2% at 1 GeV, 20% at
/// 0.5 GeV, where the generator's at least two pions give 2.04 against the formula's 1.63).
pub const MULTIPLICITY_FORMULA_FROM: f64 = 1.5;

/// Expected number of pions and its spread for a pion energy budget `e_pi` (GeV): the
/// large-budget formula (see the module documentation), and 0 below two pi0 masses, where
/// no pair of pions fits the budget and the generator radiates none (the formula would say
/// 0.63 pions for a budget of 1 MeV).
pub fn pion_multiplicity(e_pi: f64) -> (f64, f64) {
    if e_pi < 2.0 * PI0_MASS {
        return (0.0, 0.0);
    }
    (2.00673 * e_pi + 0.62578, 0.71050 * e_pi.sqrt())
}

/// What a model table's numbers do not say by themselves, one line each, without repeats (in
/// the order of the points): a mass below `m_c` (alpha_s from one-loop running near its Landau
/// pole), `m <= Lambda'` (alpha_D has no value: the `nan` of the table), a pion budget too
/// small for two pions (no pions) or below [`MULTIPLICITY_FORMULA_FROM`] (the multiplicity
/// only rough). Masses at or below [`landau_pole`] have no alpha_s at all and are refused
/// by the binary before this.
pub fn model_warnings(points: &[ModelPoint]) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    let mut push = |w: String| {
        if !out.contains(&w) {
            out.push(w);
        }
    };
    for p in points {
        let m = short(p.mass);
        if p.mass < M_C {
            push(format!(
                "m = {m} GeV is below m_c = {M_C} GeV: alpha_s(m) = {} is the one-loop running near its Landau pole ({} GeV), not a perturbative coupling",
                short(p.alpha_s),
                short(landau_pole())
            ));
        }
        if p.alpha_d.is_nan() {
            push(format!(
                "m = {m} GeV is not above Lambda' = {} GeV: alpha_D(m) has no value (nan in the table), the dark force confines at m; the glueball channel is closed and Br(jj) = 1",
                short(p.lambda)
            ));
        }
        let at = format!(
            "E_pi = {} GeV (m = {m} GeV, E_frac = {})",
            short(p.e_pi),
            short(p.efrac)
        );
        if p.e_pi > 0.0 && p.e_pi < 2.0 * PI0_MASS {
            push(format!(
                "{at} is less than two pion masses ({} GeV): no pions are radiated, n_pions is 0",
                short(2.0 * PI0_MASS)
            ));
        } else if p.e_pi > 0.0 && p.e_pi < MULTIPLICITY_FORMULA_FROM {
            push(format!(
                "{at}: n_pions = 2.00673 E_pi + 0.62578 holds for E_pi >= {MULTIPLICITY_FORMULA_FROM} GeV; below, it is rough (quirk-merge radiates at least two pions: 2.04 on average at 0.5 GeV, against 1.63)"
            ));
        }
    }
    out
}

/// A number as a warning shows it: 4 significant digits at most, without trailing zeros.
fn short(x: f64) -> String {
    if x != 0.0 && x.abs() < 1e-3 {
        return format!("{x:.3e}");
    }
    let digits = (3 - x.abs().log10().floor() as i32).clamp(0, 6) as usize;
    let s = format!("{x:.digits$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// One row of the model table.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ModelPoint {
    /// Quirk mass m, GeV.
    pub mass: f64,
    /// Dark confinement scale Lambda', GeV.
    pub lambda: f64,
    /// alpha_s(m).
    pub alpha_s: f64,
    /// alpha_D(m) (NaN when m <= Lambda').
    pub alpha_d: f64,
    /// 6 Lambda' <= m.
    pub glueballs_open: bool,
    /// Br(q'q'bar -> jj).
    pub br_jj: f64,
    /// Kinetic energy of the pair, GeV.
    pub e_kin: f64,
    /// Share of it given to pions.
    pub efrac: f64,
    /// Pion energy E_pi = E_frac E_kin, GeV.
    pub e_pi: f64,
    /// Expected number of pions.
    pub n_pions: f64,
    /// Its spread.
    pub sigma_n: f64,
    /// Expected number of charged pions (2/3).
    pub n_charged: f64,
}

impl ModelPoint {
    /// The numbers for (m, Lambda', E_kin, E_frac).
    pub fn new(mass: f64, lambda: f64, e_kin: f64, efrac: f64) -> ModelPoint {
        let e_pi = efrac * e_kin;
        let (n, sigma) = pion_multiplicity(e_pi);
        ModelPoint {
            mass,
            lambda,
            alpha_s: alpha_s(mass),
            alpha_d: alpha_dark(mass, lambda),
            glueballs_open: glueballs_open(mass, lambda),
            br_jj: br_jj(mass, lambda),
            e_kin,
            efrac,
            e_pi,
            n_pions: n,
            sigma_n: sigma,
            n_charged: n * 2.0 / 3.0,
        }
    }
}

/// Column names of the model table.
pub const MODEL_COLUMNS: [&str; 12] = [
    "m_gev",
    "lambda_gev",
    "alpha_s",
    "alpha_d",
    "glueballs",
    "br_jj",
    "e_kin_gev",
    "efrac",
    "e_pi_gev",
    "n_pions",
    "sigma_n",
    "n_charged",
];

impl ModelPoint {
    /// The row's values as text, in [`MODEL_COLUMNS`] order.
    pub fn fields(&self) -> [String; 12] {
        let f = |x: f64, d: usize| {
            if x.is_nan() {
                "nan".to_string()
            } else {
                format!("{x:.d$}")
            }
        };
        [
            f(self.mass, 1),
            f(self.lambda, 2),
            f(self.alpha_s, 5),
            f(self.alpha_d, 5),
            if self.glueballs_open {
                "open".into()
            } else {
                "closed".into()
            },
            f(self.br_jj, 5),
            f(self.e_kin, 1),
            f(self.efrac, 3),
            f(self.e_pi, 1),
            f(self.n_pions, 1),
            f(self.sigma_n, 1),
            f(self.n_charged, 1),
        ]
    }
}

/// The table as aligned text.
pub fn table_text(points: &[ModelPoint]) -> String {
    let rows: Vec<[String; 12]> = points.iter().map(|p| p.fields()).collect();
    let widths: Vec<usize> = (0..12)
        .map(|k| {
            rows.iter()
                .map(|r| r[k].len())
                .chain([MODEL_COLUMNS[k].len()])
                .max()
                .unwrap_or(0)
        })
        .collect();
    let mut out = String::new();
    let line = |cells: Vec<&str>, out: &mut String| {
        let parts: Vec<String> = cells
            .iter()
            .zip(&widths)
            .map(|(c, w)| format!("{c:>w$}"))
            .collect();
        out.push_str(parts.join("  ").trim_end());
        out.push('\n');
    };
    line(MODEL_COLUMNS.to_vec(), &mut out);
    for r in &rows {
        line(r.iter().map(|s| s.as_str()).collect(), &mut out);
    }
    out
}

/// The table as CSV.
pub fn table_csv(points: &[ModelPoint]) -> String {
    let mut out = MODEL_COLUMNS.join(",");
    out.push('\n');
    for p in points {
        let f = |x: f64| {
            if x.is_nan() {
                "nan".to_string()
            } else {
                ryu::Buffer::new().format_finite(x).to_string()
            }
        };
        let cells = [
            f(p.mass),
            f(p.lambda),
            f(p.alpha_s),
            f(p.alpha_d),
            if p.glueballs_open {
                "open".into()
            } else {
                "closed".into()
            },
            f(p.br_jj),
            f(p.e_kin),
            f(p.efrac),
            f(p.e_pi),
            f(p.n_pions),
            f(p.sigma_n),
            f(p.n_charged),
        ];
        out.push_str(&cells.join(","));
        out.push('\n');
    }
    out
}
