//! The noise schedule and the timestep annealing of Stage 1.

/// ᾱ(t) of the cosine schedule (Nichol & Dhariwal), t in [0, 1].
pub fn alpha_bar(t: f64) -> f64 {
    let s = 0.008;
    let f = |t: f64| ((t + s) / (1.0 + s) * std::f64::consts::FRAC_PI_2).cos().powi(2);
    (f(t.clamp(0.0, 1.0)) / f(0.0)).clamp(1e-5, 0.9999)
}

/// The diffusion time at `iteration` of `steps`: t_max down to t_min, faster at
/// first (square root), so coarse structure forms under high noise and detail later.
pub fn annealed_t(iteration: usize, steps: usize, t_max: f64, t_min: f64) -> f64 {
    let f = if steps <= 1 {
        1.0
    } else {
        (iteration as f64 / (steps - 1) as f64).clamp(0.0, 1.0)
    };
    t_max - (t_max - t_min) * f.sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn schedule_is_monotone() {
        assert!(alpha_bar(0.0) > 0.99);
        assert!(alpha_bar(0.98) < 0.01);
        let mut prev = 1.0;
        for i in 0..=100 {
            let a = alpha_bar(i as f64 / 100.0);
            assert!(a <= prev);
            prev = a;
        }
        assert_eq!(annealed_t(0, 100, 0.98, 0.4), 0.98);
        assert!((annealed_t(99, 100, 0.98, 0.4) - 0.4).abs() < 1e-12);
    }
}
