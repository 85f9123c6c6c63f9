//! Units and dimensions. Every value is stored in SI (metres, radians, kilograms, seconds); a
//! unit is a scale to SI and a dimension. Angles are kept as their own dimension so that
//! `mm + rad` is an error. A unit may be a product of units with integer powers, written after
//! a number as `kg m^2`, `m/s^2` or `N m s/rad` (each `/` divides by the one unit after it).

use std::fmt;

/// A dimension: exponents of length, angle, mass and time.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct Dim {
    /// Exponent of length (metre).
    pub length: i8,
    /// Exponent of plane angle (radian).
    pub angle: i8,
    /// Exponent of mass (kilogram).
    pub mass: i8,
    /// Exponent of time (second).
    pub time: i8,
}

impl Dim {
    /// A pure number.
    pub const NONE: Dim = Dim::of(0, 0, 0, 0);
    /// Metres.
    pub const LENGTH: Dim = Dim::of(1, 0, 0, 0);
    /// Radians.
    pub const ANGLE: Dim = Dim::of(0, 1, 0, 0);
    /// Kilograms.
    pub const MASS: Dim = Dim::of(0, 0, 1, 0);
    /// Seconds.
    pub const TIME: Dim = Dim::of(0, 0, 0, 1);
    /// Metres per second squared (gravity).
    pub const ACCELERATION: Dim = Dim::of(1, 0, 0, -2);
    /// Kilogram square metres (a moment of inertia).
    pub const INERTIA: Dim = Dim::of(2, 0, 1, 0);
    /// Newtons (kg m / s^2).
    pub const FORCE: Dim = Dim::of(1, 0, 1, -2);
    /// Newton metres (a torque).
    pub const TORQUE: Dim = Dim::of(2, 0, 1, -2);

    /// The dimension with these exponents of length, angle, mass and time.
    pub const fn of(length: i8, angle: i8, mass: i8, time: i8) -> Dim {
        Dim {
            length,
            angle,
            mass,
            time,
        }
    }

    /// The exponents in the order of [`Dim::of`].
    fn exponents(self) -> [i8; 4] {
        [self.length, self.angle, self.mass, self.time]
    }

    fn zip(self, o: Dim, f: impl Fn(i8, i8) -> i8) -> Dim {
        let (a, b) = (self.exponents(), o.exponents());
        Dim::of(f(a[0], b[0]), f(a[1], b[1]), f(a[2], b[2]), f(a[3], b[3]))
    }

    /// Dimension of a product.
    pub fn times(self, o: Dim) -> Dim {
        self.zip(o, i8::saturating_add)
    }

    /// Dimension of a quotient.
    pub fn per(self, o: Dim) -> Dim {
        self.zip(o, i8::saturating_sub)
    }

    /// Dimension of an integer power.
    pub fn pow(self, n: i8) -> Dim {
        self.zip(Dim::NONE, |a, _| a.saturating_mul(n))
    }

    /// Dimension of a square root, if the exponents are even.
    pub fn sqrt(self) -> Option<Dim> {
        self.exponents()
            .iter()
            .all(|e| e % 2 == 0)
            .then(|| self.zip(Dim::NONE, |a, _| a / 2))
    }

    /// The SI unit symbol of this dimension ("m", "rad", "kg m^2 / s^2", "" for none).
    pub fn si_unit(self) -> String {
        let symbols = ["m", "rad", "kg", "s"];
        let part = |sym: &str, e: i8| match e {
            1 => sym.to_string(),
            e => format!("{sym}^{e}"),
        };
        let (mut num, mut den) = (Vec::new(), Vec::new());
        for (sym, e) in symbols.into_iter().zip(self.exponents()) {
            match e {
                0 => {}
                e if e > 0 => num.push(part(sym, e)),
                e => den.push(part(sym, e.saturating_neg())),
            }
        }
        // Positive powers first, so torques read "m^2 kg / s^2" rather than "m^2 kg s^-2".
        match (num.is_empty(), den.is_empty()) {
            (_, true) => num.join(" "),
            (true, false) => format!("1 / {}", den.join(" ")),
            (false, false) => format!("{} / {}", num.join(" "), den.join(" ")),
        }
    }
}

impl fmt::Display for Dim {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Dim::NONE => write!(f, "dimensionless"),
            Dim::LENGTH => write!(f, "length"),
            Dim::ANGLE => write!(f, "angle"),
            Dim::MASS => write!(f, "mass"),
            Dim::TIME => write!(f, "time"),
            d => write!(f, "{}", d.si_unit()),
        }
    }
}

/// The units a number may carry, with their scale to SI.
pub const UNITS: [(&str, f64, Dim); 11] = [
    ("m", 1.0, Dim::LENGTH),
    ("cm", 1e-2, Dim::LENGTH),
    ("mm", 1e-3, Dim::LENGTH),
    ("um", 1e-6, Dim::LENGTH),
    ("rad", 1.0, Dim::ANGLE),
    ("deg", std::f64::consts::PI / 180.0, Dim::ANGLE),
    ("kg", 1.0, Dim::MASS),
    ("g", 1e-3, Dim::MASS),
    ("s", 1.0, Dim::TIME),
    ("ms", 1e-3, Dim::TIME),
    ("N", 1.0, Dim::FORCE),
];

/// Scale and dimension of one unit name (no product).
pub fn lookup_simple(name: &str) -> Option<(f64, Dim)> {
    UNITS
        .iter()
        .find(|(n, _, _)| *n == name)
        .map(|&(_, s, d)| (s, d))
}

/// Scale and dimension of a unit: one name, or a product written `kg m^2`, `m/s^2`,
/// `N m s/rad` (factors separated by spaces; `/` divides by the factor right after it;
/// `^` raises a factor to an integer power).
pub fn lookup(name: &str) -> Option<(f64, Dim)> {
    let mut scale = 1.0;
    let mut dim = Dim::NONE;
    for (divide, factor) in factors(name)? {
        let (base, power) = match factor.split_once('^') {
            Some((base, power)) => (base, power.parse::<i8>().ok()?),
            None => (factor, 1),
        };
        let (s, d) = lookup_simple(base)?;
        let power = if divide { power.checked_neg()? } else { power };
        scale *= s.powi(i32::from(power));
        dim = dim.times(d.pow(power));
    }
    Some((scale, dim))
}

/// The factors of a unit product, each with whether it divides.
fn factors(name: &str) -> Option<Vec<(bool, &str)>> {
    let mut out = Vec::new();
    for (k, part) in name.split('/').enumerate() {
        let mut words = part.split_whitespace();
        // Every part after a `/` starts with the divisor.
        if k > 0 {
            out.push((true, words.next()?));
        }
        out.extend(words.map(|w| (false, w)));
    }
    (!out.is_empty()).then_some(out)
}

/// "m, cm, mm, um, rad, deg, kg, g, s, ms, N", for hints.
pub fn names() -> String {
    UNITS.iter().map(|u| u.0).collect::<Vec<_>>().join(", ")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn products_of_units() {
        let close = |name: &str, scale: f64, dim: Dim| {
            let (s, d) = lookup(name).unwrap_or((f64::NAN, Dim::NONE));
            assert!((s - scale).abs() <= 1e-12 * scale.abs(), "{name}: {s}");
            assert_eq!(d, dim, "{name}");
        };
        close("kg m^2", 1.0, Dim::INERTIA);
        close("g mm^2", 1e-9, Dim::INERTIA);
        close("m/s^2", 1.0, Dim::ACCELERATION);
        close("N m", 1.0, Dim::TORQUE);
        close("N m s/rad", 1.0, Dim::of(2, -1, 1, -1));
        close("mm", 1e-3, Dim::LENGTH);
        assert!(lookup("kg /").is_none());
        assert!(lookup("parsec").is_none());
        assert_eq!(Dim::TORQUE.si_unit(), "m^2 kg / s^2");
    }
}
