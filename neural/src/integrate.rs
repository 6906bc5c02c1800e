//! Fixed-step integrators shared by the ODE models.

/// One classical Runge-Kutta (RK4) step of y' = f(y) over `h`.
#[inline]
pub fn rk4<const N: usize>(y: [f64; N], h: f64, f: impl Fn(&[f64; N]) -> [f64; N]) -> [f64; N] {
    let add = |k: &[f64; N], s: f64| -> [f64; N] { std::array::from_fn(|i| y[i] + s * k[i]) };
    let k1 = f(&y);
    let k2 = f(&add(&k1, h / 2.0));
    let k3 = f(&add(&k2, h / 2.0));
    let k4 = f(&add(&k3, h));
    std::array::from_fn(|i| y[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rk4_integrates_exponential_decay_to_fourth_order() {
        let mut y = [1.0];
        for _ in 0..10 {
            y = rk4(y, 0.1, |y| [-y[0]]);
        }
        assert!((y[0] - (-1.0f64).exp()).abs() < 1e-6, "{}", y[0]);
    }
}
