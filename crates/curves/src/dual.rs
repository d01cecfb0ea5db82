//! Forward-mode dual numbers, so that one generic formula gives a value and its exact first
//! derivative (used for the easing functions).

use std::ops::{Add, Div, Mul, Neg, Sub};

/// The scalar operations the generic easing formulas need: `f64` for values, [`Dual`] for
/// value and derivative at once.
pub(crate) trait Real:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + Add<f64, Output = Self>
    + Sub<f64, Output = Self>
    + Mul<f64, Output = Self>
    + Div<f64, Output = Self>
{
    /// The real part (the value).
    fn re(self) -> f64;
    /// A constant.
    fn cst(v: f64) -> Self;
    fn sin(self) -> Self;
    fn cos(self) -> Self;
    fn sqrt(self) -> Self;
    fn exp2(self) -> Self;
    fn abs(self) -> Self;
    fn powi(self, n: i32) -> Self;
}

impl Real for f64 {
    fn re(self) -> f64 {
        self
    }
    fn cst(v: f64) -> Self {
        v
    }
    fn sin(self) -> Self {
        f64::sin(self)
    }
    fn cos(self) -> Self {
        f64::cos(self)
    }
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
    fn exp2(self) -> Self {
        f64::exp2(self)
    }
    fn abs(self) -> Self {
        f64::abs(self)
    }
    fn powi(self, n: i32) -> Self {
        f64::powi(self, n)
    }
}

/// `re + du·ε` with `ε² = 0`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Dual {
    pub(crate) re: f64,
    pub(crate) du: f64,
}

impl Dual {
    /// The variable itself: derivative 1.
    pub(crate) fn var(v: f64) -> Dual {
        Dual { re: v, du: 1.0 }
    }
}

impl Add for Dual {
    type Output = Dual;
    fn add(self, o: Dual) -> Dual {
        Dual { re: self.re + o.re, du: self.du + o.du }
    }
}
impl Sub for Dual {
    type Output = Dual;
    fn sub(self, o: Dual) -> Dual {
        Dual { re: self.re - o.re, du: self.du - o.du }
    }
}
impl Mul for Dual {
    type Output = Dual;
    fn mul(self, o: Dual) -> Dual {
        Dual { re: self.re * o.re, du: self.du * o.re + self.re * o.du }
    }
}
impl Div for Dual {
    type Output = Dual;
    fn div(self, o: Dual) -> Dual {
        Dual { re: self.re / o.re, du: (self.du * o.re - self.re * o.du) / (o.re * o.re) }
    }
}
impl Neg for Dual {
    type Output = Dual;
    fn neg(self) -> Dual {
        Dual { re: -self.re, du: -self.du }
    }
}
impl Add<f64> for Dual {
    type Output = Dual;
    fn add(self, o: f64) -> Dual {
        Dual { re: self.re + o, du: self.du }
    }
}
impl Sub<f64> for Dual {
    type Output = Dual;
    fn sub(self, o: f64) -> Dual {
        Dual { re: self.re - o, du: self.du }
    }
}
impl Mul<f64> for Dual {
    type Output = Dual;
    fn mul(self, o: f64) -> Dual {
        Dual { re: self.re * o, du: self.du * o }
    }
}
impl Div<f64> for Dual {
    type Output = Dual;
    fn div(self, o: f64) -> Dual {
        Dual { re: self.re / o, du: self.du / o }
    }
}

impl Real for Dual {
    fn re(self) -> f64 {
        self.re
    }
    fn cst(v: f64) -> Self {
        Dual { re: v, du: 0.0 }
    }
    fn sin(self) -> Self {
        Dual { re: self.re.sin(), du: self.du * self.re.cos() }
    }
    fn cos(self) -> Self {
        Dual { re: self.re.cos(), du: -self.du * self.re.sin() }
    }
    fn sqrt(self) -> Self {
        let r = self.re.sqrt();
        Dual { re: r, du: if r > 0.0 { self.du / (2.0 * r) } else { 0.0 } }
    }
    fn exp2(self) -> Self {
        let e = self.re.exp2();
        Dual { re: e, du: self.du * e * std::f64::consts::LN_2 }
    }
    fn abs(self) -> Self {
        if self.re < 0.0 { -self } else { self }
    }
    fn powi(self, n: i32) -> Self {
        if n == 0 {
            return Dual::cst(1.0);
        }
        Dual { re: self.re.powi(n), du: self.du * f64::from(n) * self.re.powi(n - 1) }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dual_product_rule_and_chain_rule() {
        let x = Dual::var(0.7);
        let y = (x * x).sin() + x.exp2() / (x + 1.0);
        let f = |x: f64| (x * x).sin() + x.exp2() / (x + 1.0);
        let h = 1e-6;
        let fd = (f(0.7 + h) - f(0.7 - h)) / (2.0 * h);
        assert!((y.re - f(0.7)).abs() < 1e-15);
        assert!((y.du - fd).abs() < 1e-8);
    }
}
