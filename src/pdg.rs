//! The particle table: charges (from the PDG numbering scheme) and masses of
//! the ids the toolkit uses. One table for every part of the crate.

/// pi+ mass in GeV (PDG).
pub const PI_PLUS_MASS: f64 = 0.13957039;
/// pi0 mass in GeV (PDG).
pub const PI0_MASS: f64 = 0.1349768;
/// Proton mass in GeV (PDG).
pub const PROTON_MASS: f64 = 0.93827208816;
/// pi+ id.
pub const PI_PLUS: i32 = 211;
/// pi0 id.
pub const PI0: i32 = 111;
/// Photon id.
pub const PHOTON: i32 = 22;
/// Gluon id.
pub const GLUON: i32 = 21;
/// Branching ratio pi0 -> gamma gamma (PDG).
pub const PI0_TO_GAMMA_GAMMA: f64 = 0.98823;
/// Electron id (the positron is -11).
pub const ELECTRON: i32 = 11;
/// Electron mass in GeV (PDG).
pub const ELECTRON_MASS: f64 = 0.51099895e-3;
/// Fine-structure constant at zero momentum transfer (PDG).
pub const ALPHA_EM: f64 = 1.0 / 137.035999084;
/// Slope `a` of the pi0 transition form factor, `F(x) = 1 + a x` with `x = m(e+e-)^2 / m(pi0)^2`
/// (PDG average).
pub const PI0_FORM_FACTOR_SLOPE: f64 = 0.0332;

/// Charge of a quark flavour 1..8 in units of e/3.
fn quark_charge3(q: i32) -> Option<i32> {
    match q {
        1 | 3 | 5 | 7 => Some(-1),
        2 | 4 | 6 | 8 => Some(2),
        _ => None,
    }
}

/// Three times the electric charge of `pdg_id`, or `None` when the id is not
/// in the table (unknown or beyond-the-Standard-Model ids such as 4900021).
///
/// Fundamental particles are listed; hadrons, diquarks and nuclei follow from
/// the PDG numbering scheme's quark content.
///
/// ```
/// use quirk_merge::pdg::charge3;
/// assert_eq!(charge3(211), Some(3));
/// assert_eq!(charge3(-321), Some(-3));
/// assert_eq!(charge3(2212), Some(3));
/// assert_eq!(charge3(22), Some(0));
/// assert_eq!(charge3(4900021), None);
/// ```
pub fn charge3(pdg_id: i32) -> Option<i32> {
    let sign = if pdg_id < 0 { -1 } else { 1 };
    let a = pdg_id.checked_abs()?;
    let c = match a {
        1..=8 => quark_charge3(a)?,
        11 | 13 | 15 | 17 => -3,
        12 | 14 | 16 | 18 => 0,
        21 | 22 | 23 | 25 | 32 | 33 | 35 | 36 | 39 => 0,
        24 | 34 | 37 => 3,
        // nuclei 10LZZZAAAI
        1_000_000_000..=1_099_999_999 => ((a / 10_000) % 1000) * 3,
        _ => hadron_charge3(a)?,
    };
    Some(sign * c)
}

/// Charge of a hadron or diquark code (|id| < 10^7, excitation digit 0, 1, 2 or 9).
fn hadron_charge3(a: i32) -> Option<i32> {
    if a >= 10_000_000 {
        return None;
    }
    let n = a / 1_000_000;
    if !matches!(n, 0 | 1 | 2 | 9) {
        return None;
    }
    let nj = a % 10;
    let q3 = (a / 10) % 10;
    let q2 = (a / 100) % 10;
    let q1 = (a / 1000) % 10;
    if a == 130 || a == 310 {
        return Some(0); // K0L, K0S: special codes with nJ = 0
    }
    if nj == 0 {
        return None;
    }
    if q1 == 0 {
        // meson q2 q3bar
        if q2 == 0 || q3 == 0 || q2 < q3 {
            return None;
        }
        let c = quark_charge3(q2)? - quark_charge3(q3)?;
        // the heavier quark is a down-type antiquark in positive codes (K+ = u sbar)
        Some(if q2 % 2 == 1 { -c } else { c })
    } else if q3 == 0 {
        // diquark q1 q2
        Some(quark_charge3(q1)? + quark_charge3(q2)?)
    } else {
        Some(quark_charge3(q1)? + quark_charge3(q2)? + quark_charge3(q3)?)
    }
}

/// True for ids in the table (see [`charge3`]).
pub fn is_known(pdg_id: i32) -> bool {
    charge3(pdg_id).is_some()
}

/// True for neutrinos (never seen by a detector).
pub fn is_neutrino(pdg_id: i32) -> bool {
    matches!(pdg_id.abs(), 12 | 14 | 16 | 18)
}

/// True for the ids of Standard-Model particles and hadrons (what a quirk is
/// not). Fourth-generation ids (7, 8, 17, 18) are not Standard Model: Pythia's
/// stable t' (8) is the usual stand-in for a quirk.
pub fn is_standard_model(pdg_id: i32) -> bool {
    !matches!(pdg_id.abs(), 7 | 8 | 17 | 18) && is_known(pdg_id)
}

/// Mass in GeV of common particles, when listed.
pub fn mass(pdg_id: i32) -> Option<f64> {
    Some(match pdg_id.abs() {
        1 => 0.00467,
        2 => 0.00216,
        3 => 0.0934,
        4 => 1.27,
        5 => 4.18,
        6 => 172.69,
        11 => 0.000510998950,
        13 => 0.1056583755,
        15 => 1.77686,
        12 | 14 | 16 | 21 | 22 => 0.0,
        23 => 91.1876,
        24 => 80.377,
        25 => 125.25,
        111 => PI0_MASS,
        211 => PI_PLUS_MASS,
        130 | 310 | 311 => 0.497611,
        321 => 0.493677,
        2212 => PROTON_MASS,
        2112 => 0.93956542052,
        _ => return None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn charges_of_common_hadrons() {
        let cases = [
            (111, 0),
            (211, 3),
            (-211, -3),
            (130, 0),
            (310, 0),
            (321, 3),
            (311, 0),
            (411, 3),
            (421, 0),
            (431, 3),
            (521, 3),
            (-521, -3),
            (541, 3),
            (2212, 3),
            (-2212, -3),
            (2112, 0),
            (3122, 0),
            (3222, 3),
            (3112, -3),
            (3312, -3),
            (3334, -3),
            (4122, 3),
            (2203, 4),
            (2101, 1),
            (443, 0),
            (100443, 0),
            (9010221, 0),
            (11, -3),
            (-13, 3),
            (24, 3),
            (1000020040, 6),
        ];
        for (id, c) in cases {
            assert_eq!(charge3(id), Some(c), "id {id}");
        }
    }

    #[test]
    fn unknown_ids() {
        for id in [0, 4900021, 6000007, 1000021, 9, 100, 120, i32::MIN] {
            assert_eq!(charge3(id), None, "id {id}");
        }
    }
}
