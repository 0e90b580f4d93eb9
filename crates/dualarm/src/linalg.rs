//! Allocation-free dense Cholesky for the joint-space inertia matrix.

use nalgebra::DMatrix;

/// In-place Cholesky `A = L L^T` of a symmetric matrix (only the lower triangle is read);
/// `L` overwrites the lower triangle. Returns `false` if `A` is not positive definite.
pub fn cholesky_in_place(a: &mut DMatrix<f64>) -> bool {
    let n = a.nrows();
    for j in 0..n {
        let mut d = a[(j, j)];
        for k in 0..j {
            d -= a[(j, k)] * a[(j, k)];
        }
        if d <= 0.0 || !d.is_finite() {
            return false;
        }
        let d = d.sqrt();
        a[(j, j)] = d;
        for i in j + 1..n {
            let mut s = a[(i, j)];
            for k in 0..j {
                s -= a[(i, k)] * a[(j, k)];
            }
            a[(i, j)] = s / d;
        }
    }
    true
}

/// Solves `L x = b` in place (forward substitution with the factor's lower triangle).
pub fn forward_substitution(l: &DMatrix<f64>, b: &mut [f64]) {
    let n = l.nrows();
    for i in 0..n {
        let mut s = b[i];
        for k in 0..i {
            s -= l[(i, k)] * b[k];
        }
        b[i] = s / l[(i, i)];
    }
}

/// `(sin x, cos x)` in one pass (fdlibm's kernels with a two-part pi/2 reduction, accurate to
/// about 1 ulp for |x| < 1e5; std fallback outside). Joint angles are the hot input of FK,
/// where two separate libm calls dominated the cost.
#[inline]
#[allow(clippy::excessive_precision)] // fdlibm's constants, verbatim
pub fn sin_cos(x: f64) -> (f64, f64) {
    if x.is_nan() || x.abs() >= 1e5 {
        return x.sin_cos();
    }
    const TWO_OVER_PI: f64 = std::f64::consts::FRAC_2_PI;
    const PIO2_1: f64 = 1.570_796_326_734_125_614_17e0;
    const PIO2_2: f64 = 6.077_100_506_303_965_976_60e-11;
    const PIO2_2T: f64 = 2.022_266_248_795_950_732_34e-21;
    // round to nearest by the 1.5 * 2^52 trick (no libm call on baseline x86-64)
    const SHIFT: f64 = 6_755_399_441_055_744.0;
    let n = (x * TWO_OVER_PI + SHIFT) - SHIFT;
    // three-part reduction (fdlibm's medium case): r = x - n pi/2 with an error term
    let r1 = x - n * PIO2_1;
    let w = n * PIO2_2;
    let t = r1;
    let r2 = t - w;
    let w2 = n * PIO2_2T - ((t - r2) - w);
    let r = r2 - w2;
    let y = (r2 - r) - w2; // tail of the reduced argument
    let (s, c) = (kernel_sin(r, y), kernel_cos(r, y));
    match (n as i64).rem_euclid(4) {
        0 => (s, c),
        1 => (c, -s),
        2 => (-s, -c),
        _ => (-c, s),
    }
}

#[inline]
#[allow(clippy::excessive_precision)]
fn kernel_sin(x: f64, y: f64) -> f64 {
    const S1: f64 = -1.666_666_666_666_663_243_48e-01;
    const S2: f64 = 8.333_333_333_322_489_461_24e-03;
    const S3: f64 = -1.984_126_982_985_794_931_34e-04;
    const S4: f64 = 2.755_731_370_707_006_767_89e-06;
    const S5: f64 = -2.505_076_025_340_686_341_95e-08;
    const S6: f64 = 1.589_690_995_211_550_102_21e-10;
    let z = x * x;
    let v = z * x;
    let r = S2 + z * (S3 + z * (S4 + z * (S5 + z * S6)));
    x - ((z * (0.5 * y - v * r) - y) - v * S1)
}

#[inline]
#[allow(clippy::excessive_precision)]
fn kernel_cos(x: f64, y: f64) -> f64 {
    const C1: f64 = 4.166_666_666_666_660_190_37e-02;
    const C2: f64 = -1.388_888_888_887_410_957_49e-03;
    const C3: f64 = 2.480_158_728_947_672_941_78e-05;
    const C4: f64 = -2.755_731_435_139_066_330_35e-07;
    const C5: f64 = 2.087_572_321_298_174_827_90e-09;
    const C6: f64 = -1.135_964_755_778_819_482_65e-11;
    let z = x * x;
    let r = z * (C1 + z * (C2 + z * (C3 + z * (C4 + z * (C5 + z * C6)))));
    let hz = 0.5 * z;
    let w = 1.0 - hz;
    w + (((1.0 - w) - hz) + (z * r - x * y))
}

#[cfg(test)]
mod tests {
    #[test]
    fn sin_cos_matches_std_to_an_ulp_or_two() {
        let mut worst: f64 = 0.0;
        let mut x = -40.0;
        while x < 40.0 {
            let (s, c) = super::sin_cos(x);
            let (s0, c0) = (x.sin(), x.cos());
            worst = worst.max((s - s0).abs()).max((c - c0).abs());
            x += 0.000_731_1;
        }
        assert!(worst <= 4.0 * f64::EPSILON, "{worst:e}");
        for x in [0.0, -0.0, 1e-300, std::f64::consts::PI, 1e6, f64::INFINITY] {
            let (s, c) = super::sin_cos(x);
            let (s0, c0) = x.sin_cos();
            assert!((s - s0).abs() <= 4.0 * f64::EPSILON || (s.is_nan() && s0.is_nan()));
            assert!((c - c0).abs() <= 4.0 * f64::EPSILON || (c.is_nan() && c0.is_nan()));
        }
    }
}
