//! Forward-mode dual numbers: a value with its gradient in up to [`P`] constants, so that
//! one pass of the likelihood's recursion gives both ([`Real`] is what that recursion is
//! generic over: `f64` for values alone, [`Dual`] for values and gradients).

use std::ops::{Add, AddAssign, Div, Mul, Sub};

/// The most constants of a kind (Boltzmann's four).
pub(super) const P: usize = 4;

pub(super) trait Real:
    Copy + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + Div<Output = Self>
{
    fn c(v: f64) -> Self;
    fn exp(self) -> Self;
    fn ln(self) -> Self;
    /// Zero with a zero gradient: contributes nothing, even through a product.
    fn is_zero(self) -> bool;
    fn scale(self, k: f64) -> Self {
        self * Self::c(k)
    }
}

impl Real for f64 {
    #[inline]
    fn c(v: f64) -> f64 {
        v
    }
    #[inline]
    fn exp(self) -> f64 {
        f64::exp(self)
    }
    #[inline]
    fn ln(self) -> f64 {
        f64::ln(self)
    }
    #[inline]
    fn is_zero(self) -> bool {
        self == 0.0
    }
    #[inline]
    fn scale(self, k: f64) -> f64 {
        self * k
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Dual {
    pub(super) v: f64,
    pub(super) d: [f64; P],
}

impl Dual {
    pub(super) fn var(v: f64, i: usize) -> Dual {
        let mut d = [0.0; P];
        d[i] = 1.0;
        Dual { v, d }
    }
}

impl Add for Dual {
    type Output = Dual;
    #[inline]
    fn add(self, o: Dual) -> Dual {
        Dual {
            v: self.v + o.v,
            d: std::array::from_fn(|i| self.d[i] + o.d[i]),
        }
    }
}

impl Sub for Dual {
    type Output = Dual;
    #[inline]
    fn sub(self, o: Dual) -> Dual {
        Dual {
            v: self.v - o.v,
            d: std::array::from_fn(|i| self.d[i] - o.d[i]),
        }
    }
}

// The product and quotient rules add and subtract inside `mul` and `div`.
#[allow(clippy::suspicious_arithmetic_impl)]
impl Mul for Dual {
    type Output = Dual;
    #[inline]
    fn mul(self, o: Dual) -> Dual {
        Dual {
            v: self.v * o.v,
            d: std::array::from_fn(|i| self.d[i] * o.v + self.v * o.d[i]),
        }
    }
}

#[allow(clippy::suspicious_arithmetic_impl)]
impl Div for Dual {
    type Output = Dual;
    #[inline]
    fn div(self, o: Dual) -> Dual {
        let inv = 1.0 / o.v;
        let v = self.v * inv;
        Dual {
            v,
            d: std::array::from_fn(|i| (self.d[i] - v * o.d[i]) * inv),
        }
    }
}

impl AddAssign for Dual {
    #[inline]
    fn add_assign(&mut self, o: Dual) {
        *self = *self + o;
    }
}

impl Real for Dual {
    #[inline]
    fn c(v: f64) -> Dual {
        Dual { v, d: [0.0; P] }
    }
    #[inline]
    fn exp(self) -> Dual {
        let e = self.v.exp();
        Dual {
            v: e,
            d: self.d.map(|x| x * e),
        }
    }
    #[inline]
    fn ln(self) -> Dual {
        let inv = 1.0 / self.v;
        Dual {
            v: self.v.ln(),
            d: self.d.map(|x| x * inv),
        }
    }
    #[inline]
    fn is_zero(self) -> bool {
        self.v == 0.0 && self.d.iter().all(|&x| x == 0.0)
    }
    #[inline]
    fn scale(self, k: f64) -> Dual {
        Dual {
            v: self.v * k,
            d: self.d.map(|x| x * k),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn duals_differentiate_the_operations_used() {
        let x = Dual::var(0.7, 0);
        let y = Dual::var(1.3, 1);
        let f = (x * y + x / y).ln() - (Dual::c(0.0) - x).exp();
        // d/dx = (y + 1/y) / (xy + x/y) + e^-x, d/dy = (x - x/y²) / (xy + x/y).
        let s = 0.7 * 1.3 + 0.7 / 1.3;
        assert!((f.d[0] - ((1.3 + 1.0 / 1.3) / s + (-0.7f64).exp())).abs() < 1e-12);
        assert!((f.d[1] - ((0.7 - 0.7 / (1.3 * 1.3)) / s)).abs() < 1e-12);
    }
}
