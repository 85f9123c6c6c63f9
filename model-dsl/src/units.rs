//! Units and dimensions. Every value is stored in SI (metres, radians); a unit is a scale to SI
//! and a dimension. Angles are kept as their own dimension so that `mm + rad` is an error.

use std::fmt;

/// A dimension: exponents of length and angle.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct Dim {
    /// Exponent of length (metre).
    pub length: i8,
    /// Exponent of plane angle (radian).
    pub angle: i8,
}

impl Dim {
    /// A pure number.
    pub const NONE: Dim = Dim {
        length: 0,
        angle: 0,
    };
    /// Metres.
    pub const LENGTH: Dim = Dim {
        length: 1,
        angle: 0,
    };
    /// Radians.
    pub const ANGLE: Dim = Dim {
        length: 0,
        angle: 1,
    };

    /// Dimension of a product.
    pub fn times(self, o: Dim) -> Dim {
        Dim {
            length: self.length.saturating_add(o.length),
            angle: self.angle.saturating_add(o.angle),
        }
    }

    /// Dimension of a quotient.
    pub fn per(self, o: Dim) -> Dim {
        Dim {
            length: self.length.saturating_sub(o.length),
            angle: self.angle.saturating_sub(o.angle),
        }
    }

    /// Dimension of an integer power.
    pub fn pow(self, n: i8) -> Dim {
        Dim {
            length: self.length.saturating_mul(n),
            angle: self.angle.saturating_mul(n),
        }
    }

    /// Dimension of a square root, if the exponents are even.
    pub fn sqrt(self) -> Option<Dim> {
        (self.length % 2 == 0 && self.angle % 2 == 0).then_some(Dim {
            length: self.length / 2,
            angle: self.angle / 2,
        })
    }

    /// The SI unit symbol of this dimension ("m", "rad", "m^2", "" for none).
    pub fn si_unit(self) -> String {
        let mut parts = Vec::new();
        for (sym, e) in [("m", self.length), ("rad", self.angle)] {
            match e {
                0 => {}
                1 => parts.push(sym.to_string()),
                e => parts.push(format!("{sym}^{e}")),
            }
        }
        parts.join(" ")
    }
}

impl fmt::Display for Dim {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Dim::NONE => write!(f, "dimensionless"),
            Dim::LENGTH => write!(f, "length"),
            Dim::ANGLE => write!(f, "angle"),
            d => write!(f, "{}", d.si_unit()),
        }
    }
}

/// The units a number may carry, with their scale to SI.
pub const UNITS: [(&str, f64, Dim); 6] = [
    ("m", 1.0, Dim::LENGTH),
    ("cm", 1e-2, Dim::LENGTH),
    ("mm", 1e-3, Dim::LENGTH),
    ("um", 1e-6, Dim::LENGTH),
    ("rad", 1.0, Dim::ANGLE),
    ("deg", std::f64::consts::PI / 180.0, Dim::ANGLE),
];

/// Scale and dimension of a unit name.
pub fn lookup(name: &str) -> Option<(f64, Dim)> {
    UNITS
        .iter()
        .find(|(n, _, _)| *n == name)
        .map(|&(_, s, d)| (s, d))
}

/// "m, cm, mm, um, rad, deg", for hints.
pub fn names() -> String {
    UNITS.iter().map(|u| u.0).collect::<Vec<_>>().join(", ")
}
