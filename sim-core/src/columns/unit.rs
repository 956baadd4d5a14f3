//! [`Unit`]: the SI unit of a quantity, as its key ends (`_n_m`) and as a person reads it (`N·m`).

use serde::Serialize;

/// The SI unit of a quantity. Data carry these units (radians, not degrees); [`Unit::display`]
/// says how a person is shown them (angles in degrees).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Unit {
    /// Seconds.
    Second,
    /// Metres.
    Metre,
    /// Radians.
    Radian,
    /// Newtons.
    Newton,
    /// Newton-metres.
    NewtonMetre,
    /// Joules.
    Joule,
    /// Watts.
    Watt,
    /// Kilograms.
    Kilogram,
    /// Metres per second.
    MetrePerSecond,
    /// Radians per second.
    RadianPerSecond,
    /// No unit (a ratio).
    Dimensionless,
}

impl Unit {
    /// How a key ends: `s`, `m`, `rad`, `n`, `n_m`, `j`, `w`, `kg`, `m_per_s`, `rad_per_s`; empty
    /// for a dimensionless quantity (whose key has no unit suffix).
    pub const fn suffix(self) -> &'static str {
        match self {
            Self::Second => "s",
            Self::Metre => "m",
            Self::Radian => "rad",
            Self::Newton => "n",
            Self::NewtonMetre => "n_m",
            Self::Joule => "j",
            Self::Watt => "w",
            Self::Kilogram => "kg",
            Self::MetrePerSecond => "m_per_s",
            Self::RadianPerSecond => "rad_per_s",
            Self::Dimensionless => "",
        }
    }

    /// The unit's symbol: `s`, `m`, `rad`, `N`, `N·m`, `J`, `W`, `kg`, `m/s`, `rad/s`, or empty.
    pub const fn symbol(self) -> &'static str {
        match self {
            Self::Second => "s",
            Self::Metre => "m",
            Self::Radian => "rad",
            Self::Newton => "N",
            Self::NewtonMetre => "N·m",
            Self::Joule => "J",
            Self::Watt => "W",
            Self::Kilogram => "kg",
            Self::MetrePerSecond => "m/s",
            Self::RadianPerSecond => "rad/s",
            Self::Dimensionless => "",
        }
    }

    /// How a person reads a value in this unit: the symbol shown and the factor from the SI
    /// value. Angles are shown in degrees (`("deg", 180/π)`); everything else as it is.
    pub fn display(self) -> (&'static str, f64) {
        match self {
            Self::Radian => ("deg", crate::math::rad_to_deg(1.0)),
            other => (other.symbol(), 1.0),
        }
    }
}
