//! Field checks of scene and hand files: each takes the field's dotted path and its value,
//! and returns the value only if it is usable, else an error naming the file, the field and
//! the reason. Every numeric check first rejects non-finite values ([`Checks::number`]), so
//! no comparison downstream ever sees a NaN (which every comparison would let through).

use std::ops::RangeInclusive;
use std::path::Path;

use super::limits::{MAX_ANGLE, MAX_COORDINATE, MAX_LENGTH, MIN_LENGTH};
use crate::error::{Error, Num, Result};
use crate::math::Real;

/// Checks that name one file.
pub(crate) struct Checks<'a> {
    pub file: &'a Path,
}

impl Checks<'_> {
    /// An error about `field`.
    pub fn invalid(&self, field: impl Into<String>, reason: impl Into<String>) -> Error {
        Error::invalid(self.file, field, reason)
    }

    /// A finite number.
    pub fn number(&self, field: &str, x: Real) -> Result<Real> {
        if x.is_finite() {
            Ok(x)
        } else {
            Err(self.invalid(field, format!("is {}, not a finite number", Num(x))))
        }
    }

    /// A finite number in `[lo, hi]`; `what` says what it is, e.g. "a length in m".
    pub fn within(&self, field: &str, x: Real, lo: Real, hi: Real, what: &str) -> Result<Real> {
        let x = self.number(field, x)?;
        if (lo..=hi).contains(&x) {
            Ok(x)
        } else {
            Err(self.invalid(field, format!("must be {what} in [{}, {}], got {}", Num(lo), Num(hi), Num(x))))
        }
    }

    /// A finite number > 0 and at most `max`; `what` says what it is, e.g. "a friction coefficient".
    pub fn positive(&self, field: &str, x: Real, max: Real, what: &str) -> Result<Real> {
        let x = self.number(field, x)?;
        if x <= 0.0 {
            Err(self.invalid(field, format!("must be a finite number > 0, got {}", Num(x))))
        } else if x > max {
            Err(self.invalid(field, format!("must be {what} of at most {}, got {}", Num(max), Num(x))))
        } else {
            Ok(x)
        }
    }

    /// A length (m) in [[`MIN_LENGTH`], [`MAX_LENGTH`]].
    pub fn length(&self, field: &str, x: Real) -> Result<Real> {
        self.within(field, x, MIN_LENGTH, MAX_LENGTH, "a length (m)")
    }

    /// A length (m) that may be 0 (a sharp tip, an offset): in [0, [`MAX_LENGTH`]].
    pub fn length_or_zero(&self, field: &str, x: Real) -> Result<Real> {
        self.within(field, x, 0.0, MAX_LENGTH, "a length (m)")
    }

    /// An angle (rad) of magnitude at most [`MAX_ANGLE`].
    pub fn angle(&self, field: &str, x: Real) -> Result<Real> {
        self.within(field, x, -MAX_ANGLE, MAX_ANGLE, "an angle (rad)")
    }

    /// Every component of a vector checked by `one`, the field named with the component.
    pub fn each<const N: usize>(
        &self,
        field: &str,
        v: &[Real; N],
        one: impl Fn(&Self, &str, Real) -> Result<Real>,
    ) -> Result<[Real; N]> {
        for (i, x) in v.iter().enumerate() {
            one(self, &format!("{field}[{i}]"), *x)?;
        }
        Ok(*v)
    }

    /// A position (m): every coordinate of magnitude at most [`MAX_COORDINATE`].
    pub fn position(&self, field: &str, p: &[Real; 3]) -> Result<[Real; 3]> {
        self.each(field, p, |c, f, x| c.within(f, x, -MAX_COORDINATE, MAX_COORDINATE, "a coordinate (m)"))
    }

    /// A point of a part (m, in its own frame): every coordinate of magnitude at most
    /// [`MAX_LENGTH`].
    pub fn local_point(&self, field: &str, p: &[Real; 3]) -> Result<[Real; 3]> {
        self.each(field, p, |c, f, x| c.within(f, x, -MAX_LENGTH, MAX_LENGTH, "a coordinate (m)"))
    }

    /// A count in `range`, checked before anything is built from it.
    pub fn count(&self, field: &str, n: usize, range: RangeInclusive<usize>, what: &str) -> Result<usize> {
        if range.contains(&n) {
            Ok(n)
        } else {
            Err(self.invalid(field, format!("{what}: between {} and {}, got {n}", range.start(), range.end())))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn non_finite_values_fail_every_check_before_any_comparison() {
        let c = Checks { file: Path::new("h.toml") };
        for x in [Real::NAN, Real::INFINITY, Real::NEG_INFINITY] {
            let e = c.length_or_zero("tip_radius", x).unwrap_err().to_string();
            assert!(e.starts_with("h.toml: field `tip_radius`: is ") && e.ends_with("not a finite number"), "{e}");
        }
        let e = c.length("lengths[1]", 1e308).unwrap_err().to_string();
        assert_eq!(e, "h.toml: field `lengths[1]`: must be a length (m) in [1e-6, 10], got 1e308");
        assert_eq!(c.length_or_zero("tip_radius", 0.0).unwrap(), 0.0);
        let e = c.position("base.position", &[0.0, Real::NAN, 0.0]).unwrap_err().to_string();
        assert!(e.contains("field `base.position[1]`: is nan"), "{e}");
    }
}
