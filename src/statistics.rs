//! The one-sided paired t-test that decides when training replaces its baseline policy.

/// P(T <= t) for Student's t distribution with `degrees_of_freedom`.
fn student_t_cdf(t: f64, degrees_of_freedom: f64) -> f64 {
    let x = degrees_of_freedom / (degrees_of_freedom + t * t);
    let tail = 0.5 * regularized_incomplete_beta(0.5 * degrees_of_freedom, 0.5, x);
    if t < 0.0 {
        tail
    } else {
        1.0 - tail
    }
}

/// The p-value of "the mean of `candidate - reference` is below 0" (one-sided paired t-test);
/// 1 when there are fewer than two pairs or no spread to test against.
pub(crate) fn paired_t_test_less(candidate: &[f64], reference: &[f64]) -> f64 {
    assert_eq!(
        candidate.len(),
        reference.len(),
        "a paired test needs pairs"
    );
    let n = candidate.len() as f64;
    if candidate.len() < 2 {
        return 1.0;
    }
    let differences: Vec<f64> = candidate
        .iter()
        .zip(reference)
        .map(|(c, r)| c - r)
        .collect();
    let mean = differences.iter().sum::<f64>() / n;
    let variance = differences.iter().map(|d| (d - mean).powi(2)).sum::<f64>() / (n - 1.0);
    if variance <= 0.0 {
        return if mean < 0.0 { 0.0 } else { 1.0 };
    }
    student_t_cdf(mean / (variance / n).sqrt(), n - 1.0)
}

/// I_x(a, b) by the continued fraction of Numerical Recipes (section 6.4).
fn regularized_incomplete_beta(a: f64, b: f64, x: f64) -> f64 {
    if x <= 0.0 {
        return 0.0;
    }
    if x >= 1.0 {
        return 1.0;
    }
    let log_front = ln_gamma(a + b) - ln_gamma(a) - ln_gamma(b) + a * x.ln() + b * (1.0 - x).ln();
    if x < (a + 1.0) / (a + b + 2.0) {
        log_front.exp() * beta_continued_fraction(a, b, x) / a
    } else {
        1.0 - log_front.exp() * beta_continued_fraction(b, a, 1.0 - x) / b
    }
}

fn beta_continued_fraction(a: f64, b: f64, x: f64) -> f64 {
    const TINY: f64 = 1e-300;
    let mut c = 1.0;
    let mut d = 1.0 - (a + b) * x / (a + 1.0);
    d = 1.0 / if d.abs() < TINY { TINY } else { d };
    let mut h = d;
    for m in 1..300 {
        let m = f64::from(m);
        let even = m * (b - m) * x / ((a + 2.0 * m - 1.0) * (a + 2.0 * m));
        let odd = -(a + m) * (a + b + m) * x / ((a + 2.0 * m) * (a + 2.0 * m + 1.0));
        for coefficient in [even, odd] {
            d = 1.0 + coefficient * d;
            d = 1.0 / if d.abs() < TINY { TINY } else { d };
            c = 1.0 + coefficient / c;
            c = if c.abs() < TINY { TINY } else { c };
            h *= d * c;
        }
        if (d * c - 1.0).abs() < 1e-15 {
            break;
        }
    }
    h
}

/// ln Γ(x) for x > 0 (Lanczos, g = 7, 9 terms).
fn ln_gamma(x: f64) -> f64 {
    const COEFFICIENTS: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if x < 0.5 {
        let pi = std::f64::consts::PI;
        return (pi / (pi * x).sin()).ln() - ln_gamma(1.0 - x);
    }
    let x = x - 1.0;
    let t = x + 7.5;
    let series = COEFFICIENTS[1..]
        .iter()
        .enumerate()
        .fold(COEFFICIENTS[0], |sum, (i, c)| {
            sum + c / (x + i as f64 + 1.0)
        });
    0.5 * (2.0 * std::f64::consts::PI).ln() + (x + 0.5) * t.ln() - t + series.ln()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn t_cdf_matches_tables() {
        // Critical values of one-sided tests at 5 %: t(1) = 6.314, t(10) = 1.812, t(100) = 1.660.
        for (t, df) in [(6.314, 1.0), (1.812, 10.0), (1.660, 100.0)] {
            assert!((student_t_cdf(-t, df) - 0.05).abs() < 2e-4, "df {df}");
            assert!((student_t_cdf(t, df) - 0.95).abs() < 2e-4, "df {df}");
        }
        assert!((student_t_cdf(0.0, 7.0) - 0.5).abs() < 1e-12);
    }

    #[test]
    fn paired_test_sees_a_consistent_improvement_only() {
        let reference: Vec<f64> = (0..50).map(|i| 100.0 + f64::from(i)).collect();
        let better: Vec<f64> = reference
            .iter()
            .enumerate()
            .map(|(i, r)| r - 1.0 + 0.5 * ((i % 3) as f64 - 1.0))
            .collect();
        assert!(paired_t_test_less(&better, &reference) < 1e-6);
        assert!(paired_t_test_less(&reference, &better) > 0.999);
        let noisy: Vec<f64> = reference
            .iter()
            .enumerate()
            .map(|(i, r)| r + if i % 2 == 0 { 1.0 } else { -1.0 })
            .collect();
        assert!(paired_t_test_less(&noisy, &reference) > 0.05);
    }
}
