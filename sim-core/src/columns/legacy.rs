//! The keys outputs had before the column vocabulary, and what they are now: to convert data
//! written by an older grasplab (a job store's rows) and to list the renames in CHANGELOG.md.

/// An old column key's current key and the factor that converts its old values (the sweep CSV
/// gave some angles in degrees; data now carry radians).
#[derive(Clone, Debug, PartialEq)]
pub struct Renamed {
    /// The current key.
    pub key: String,
    /// Multiply an old value by this to get the current one.
    pub factor: f64,
}

fn same(key: &str) -> Renamed {
    Renamed {
        key: key.to_owned(),
        factor: 1.0,
    }
}

/// `q{i}_{k}<rest>` → `q_{i}_{k}<rest>` for a per-joint stem.
fn per_joint(old: &str, stem: &str, unit: &str) -> Option<String> {
    let mid = old.strip_prefix(stem)?.strip_suffix(unit)?;
    let (finger, joint) = mid.split_once('_')?;
    let digits = |s: &str| !s.is_empty() && s.bytes().all(|b| b.is_ascii_digit());
    (digits(finger) && digits(joint)).then(|| format!("{stem}_{finger}_{joint}{unit}"))
}

/// The current key of a column of the samples CSV (and of stored run results) written before
/// the vocabulary; a key that did not change comes back as it is.
pub fn current_sample_key(old: &str) -> Renamed {
    if let Some(key) = per_joint(old, "qdot", "_rad_per_s").or_else(|| per_joint(old, "q", "_rad"))
    {
        return same(&key);
    }
    match old {
        "s_n_nm" => same("s_n_n_m"),
        "friction_needed_1_1" => same("friction_needed_1"),
        "friction_needed_2_1" => same("friction_needed_2"),
        "max_position_residual_m" => same("position_residual_m"),
        "max_velocity_residual_m_per_s" => same("velocity_residual_m_per_s"),
        other => same(other),
    }
}

/// The current key of a value column of the sweep CSV (and of stored sweep rows) written
/// before the vocabulary; angles given in degrees come back in radians.
pub fn current_sweep_key(old: &str) -> Renamed {
    let radians = |key: &str| Renamed {
        key: key.to_owned(),
        factor: crate::math::deg_to_rad(1.0),
    };
    match old {
        "end_time_s" => same("t_s"),
        "f_c1_n" => same("f_c_1_n"),
        "f_c2_n" => same("f_c_2_n"),
        "alpha_deg" => radians("alpha_rad"),
        "phi0_deg" => radians("phi0_rad"),
        "phi_deg" => radians("phi_rad"),
        "phi2_minus_phi1_deg" => radians("phi2_minus_phi1_rad"),
        "theta_o_deg" => radians("theta_o_rad"),
        other => same(other),
    }
}
