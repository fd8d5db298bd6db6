//! sin/cos, exp and ln as short polynomials (and tanh from exp), for the quadrature nodes of the
//! contact integrals (MODEL §4.5–4.8), which need some forty of them per tire and step; acos and
//! atan the same way, for the entry angle and the angles of maximum stress and of application
//! (MODEL §4.2–4.3, 4.9), a few per tire and step. Each is a near-minimax polynomial (a Chebyshev
//! fit, after a range reduction for exp, ln, acos and atan; the coefficients and the fits' errors
//! are printed by `tools/fastmath_coefficients.py`), good to a unit or two in the last place (the
//! cosine near ±π/2: in absolute terms; the tests bound the error against the standard library).
//! sin/cos, exp and ln are free of branches and table look-ups: the `_each` forms run over a
//! whole block of nodes, with fused multiply–adds, and compile to vector instructions. Arguments
//! outside the range a polynomial is written for go to the standard library, so every input
//! gives the standard library's answer to round-off.

use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, LN_2, LOG2_E, SQRT_2};

/// The polynomial sin and cos cover |x| ≤ this (the contact angles lie within ±90°).
const SIN_COS_RANGE: f64 = 1.6;
/// The polynomial exp covers |x| < this (2ᵏ of the reduction is then a normal number).
const EXP_RANGE: f64 = 700.0;

/// ln 2 in two parts: `LN2_HI` has 41 significant bits (k·LN2_HI is exact for |k| < 2¹²),
/// `LN2_LO` the rest of ln 2 (2.319…e-17 being the error of the f64 `LN_2`).
const LN2_HI: f64 = f64::from_bits(LN_2.to_bits() & !((1u64 << 12) - 1));
const LN2_LO: f64 = (LN_2 - LN2_HI) + 2.319_046_813_846_299_6e-17;

/// π/2 − FRAC_PI_2 and π/4 − FRAC_PI_4: what the f64 constants leave out.
const FRAC_PI_2_LO: f64 = 6.123_233_995_736_766e-17;
const FRAC_PI_4_LO: f64 = 3.061_616_997_868_383e-17;
/// tan(π/8) and tan(3π/8): the polynomial atan covers |t| ≤ the first.
const TAN_PI_8: f64 = 0.414_213_562_373_095_03;
const TAN_3PI_8: f64 = 2.414_213_562_373_095;

/// 1.5·2⁵²: adding it to an f64 of magnitude below 2⁵¹ rounds it to an integer, which then
/// sits in the low bits of the sum.
const ROUND: f64 = 6_755_399_441_055_744.0;
/// 2⁵²: the f64 whose low mantissa bits are an integer below 2⁵².
const TWO_52: f64 = 4_503_599_627_370_496.0;

/// c₀ + c₁·y + … + c_{N−1}·y^{N−1} by Estrin's scheme: pairs of terms first, then pairs of pairs
/// (in y², y⁴, y⁸), so that the chain of dependent operations is about log₂ N long instead of N
/// (up to 16 coefficients). Every step is a fused multiply–add (`mul_add`, one rounding), which
/// is one instruction where the processor has FMA and the same correctly rounded value where it
/// has not.
/// a·b + c, fused (one rounding) or not (two).
#[inline(always)]
fn fma<const FUSED: bool>(a: f64, b: f64, c: f64) -> f64 {
    if FUSED { a.mul_add(b, c) } else { a * b + c }
}

#[inline(always)]
fn estrin<const N: usize, const FUSED: bool>(y: f64, c: [f64; N]) -> f64 {
    debug_assert!((2..=16).contains(&N));
    let y2 = y * y;
    let y4 = y2 * y2;
    let y8 = y4 * y4;
    // Each level combines two halves, and a half that lies wholly past the last coefficient is
    // left out (N is a constant, so these tests vanish at compile time).
    let pair = |i: usize| {
        if i + 1 < N {
            fma::<FUSED>(c[i + 1], y, c[i])
        } else {
            c[i]
        }
    };
    let quad = |i: usize| {
        if i + 2 < N {
            fma::<FUSED>(pair(i + 2), y2, pair(i))
        } else {
            pair(i)
        }
    };
    let oct = |i: usize| {
        if i + 4 < N {
            fma::<FUSED>(quad(i + 4), y4, quad(i))
        } else {
            quad(i)
        }
    };
    if N <= 8 {
        oct(0)
    } else {
        fma::<FUSED>(oct(8), y8, oct(0))
    }
}

/// sin x for |x| ≤ 1.6, to x¹⁷ (the fit's error, times x³, is below 2e-18).
#[inline(always)]
fn sin_poly<const FUSED: bool>(x: f64) -> f64 {
    let x2 = x * x;
    // sin x = x + x³·p(x²), p near −1/6 + x²/120 − …
    let p = estrin::<_, FUSED>(
        x2,
        [
            -1.6666666666666666e-1,
            8.33333333333331e-3,
            -1.9841269841251312e-4,
            2.755731921819272e-6,
            -2.5052107495717588e-8,
            1.605896959588758e-10,
            -7.643728492315687e-13,
            2.72848526429958e-15,
        ],
    );
    fma::<FUSED>(x * x2, p, x)
}

/// cos x for |x| ≤ 1.6e0, to x¹⁶ (the fit's error, times x², is below 3e-17).
#[inline(always)]
fn cos_poly<const FUSED: bool>(x: f64) -> f64 {
    let x2 = x * x;
    // cos x = 1 + x²·p(x²), p near −1/2 + x²/24 − …
    let p = estrin::<_, FUSED>(
        x2,
        [
            -0.5,
            4.166666666666624e-2,
            -1.3888888888853772e-3,
            2.4801587290607644e-5,
            -2.7557317537571714e-7,
            2.087661624946806e-9,
            -1.1464231827944265e-11,
            4.6220697732871495e-14,
        ],
    );
    fma::<FUSED>(x2, p, 1.0)
}

/// eˣ for |x| < 700.
#[inline(always)]
fn exp_poly<const FUSED: bool>(x: f64) -> f64 {
    // x = k·ln 2 + r with |r| ≤ ln 2 / 2, eˣ = 2ᵏ·eʳ.
    let t = x * LOG2_E + ROUND;
    let k = t - ROUND;
    let r = (x - k * LN2_HI) - k * LN2_LO;
    // To r¹¹ (the fit's relative error is below 4e-18).
    let p = estrin::<_, FUSED>(
        r,
        [
            1.0,
            1.0,
            5.000000000000019e-1,
            1.666666666666668e-1,
            4.16666666664881e-2,
            8.333333333319601e-3,
            1.3888888952314775e-3,
            1.9841269890047113e-4,
            2.4801485482328494e-5,
            2.755724091857897e-6,
            2.763263963904103e-7,
            2.5110037605963777e-8,
        ],
    );
    // 2ᵏ: k + 1023 (in [13, 2033]) is the low 12 bits of t's bits plus 1023, shifted into the
    // exponent field.
    p * f64::from_bits(t.to_bits().wrapping_add(1023) << 52)
}

/// ln x for a positive normal x.
#[inline(always)]
fn ln_poly<const FUSED: bool>(x: f64) -> f64 {
    // x = 2ᵉ·m with m ∈ [1, 2), then m halved (and e raised) above √2.
    let bits = x.to_bits();
    let biased = f64::from_bits((bits >> 52) | TWO_52.to_bits()) - TWO_52;
    let m = f64::from_bits((bits & ((1u64 << 52) - 1)) | 1.0f64.to_bits());
    let high = m > SQRT_2;
    let m = if high { 0.5 * m } else { m };
    let e = biased - 1023.0 + if high { 1.0 } else { 0.0 };
    // ln m = 2·atanh s with s = (m − 1)/(m + 1), |s| ≤ 1.716e-1, to s¹⁵ (the fit's error, times
    // 2s³, is below 2e-18).
    let f = m - 1.0;
    let s = f / (2.0 + f);
    let s2 = s * s;
    let p = estrin::<_, FUSED>(
        s2,
        [
            3.333333333333335e-1,
            1.9999999999949752e-1,
            1.4285714312987743e-1,
            1.111110556739754e-1,
            9.091444562630861e-2,
            7.665860800278021e-2,
            7.308224842521703e-2,
        ],
    );
    let ln_m = fma::<FUSED>(2.0 * s * s2, p, 2.0 * s);
    e * LN2_HI + (ln_m + e * LN2_LO)
}

/// (asin t − t, t) for |t| ≤ 1/2, to t²⁷ (the fit's error, times t², is below 4e-18), the
/// first part small beside the second, so that a caller adds it last.
#[inline(always)]
fn asin_poly(t: f64) -> (f64, f64) {
    let y = t * t;
    // asin t = t + t³·p(t²), p near 1/6 + 3t²/40 + …
    let p = estrin::<_, false>(
        y,
        [
            0.16666666666666669,
            0.07499999999998433,
            0.04464285714635543,
            0.030381944138531247,
            0.02237217294214989,
            0.017352392720869973,
            0.013971212973552933,
            0.011479177415184906,
            0.01032281435018578,
            0.005457506718640358,
            0.01740087944269402,
            -0.014851887071247204,
            0.028757851367421566,
        ],
    );
    (t * y * p, t)
}

/// atan t for |t| ≤ tan(π/8), to t²³ (the fit's error, times t², is below 6e-18).
#[inline(always)]
fn atan_poly(t: f64) -> f64 {
    let y = t * t;
    // atan t = t + t³·p(t²), p near −1/3 + t²/5 − …
    let p = estrin::<_, false>(
        y,
        [
            -0.3333333333333333,
            0.1999999999999552,
            -0.14285714284666542,
            0.11111111015256361,
            -0.09090904578123903,
            0.07692183190826087,
            -0.06664511447381948,
            0.0585814891280221,
            -0.0508544973794026,
            0.03923165829558719,
            -0.01917688711906226,
        ],
    );
    t * y * p + t
}

/// acos x, from asin of |t| ≤ 1/2: acos x = 2·asin √((1 − x)/2) for x ≥ 1/2 (1 − x is exact
/// there), π/2 − asin x for |x| < 1/2, and π − 2·asin √((1 + x)/2) below; π/2 is added in two
/// parts so that its rounding is not the result's. Outside [−1, 1], and for NaN, the standard
/// library's.
#[inline(always)]
pub fn acos(x: f64) -> f64 {
    if x >= 0.5 && x <= 1.0 {
        let (tail, t) = asin_poly((0.5 * (1.0 - x)).sqrt());
        2.0 * (t + tail)
    } else if x.abs() < 0.5 {
        let (tail, t) = asin_poly(x);
        FRAC_PI_2 - (t - (FRAC_PI_2_LO - tail))
    } else if x < -0.5 && x >= -1.0 {
        let (tail, t) = asin_poly((0.5 * (1.0 + x)).sqrt());
        2.0 * (FRAC_PI_2 - ((t + tail) - FRAC_PI_2_LO))
    } else {
        x.acos()
    }
}

/// atan x, from atan of |t| ≤ tan(π/8): atan a = π/4 + atan((a − 1)/(a + 1)) for
/// tan(π/8) < a ≤ tan(3π/8) and π/2 − atan(1/a) above, for a = |x| and the sign of x. Infinite
/// and NaN x go to the standard library.
#[inline(always)]
pub fn atan(x: f64) -> f64 {
    let a = x.abs();
    let value = if a <= TAN_PI_8 {
        atan_poly(a)
    } else if a <= TAN_3PI_8 {
        FRAC_PI_4 + (atan_poly((a - 1.0) / (a + 1.0)) + FRAC_PI_4_LO)
    } else if a < f64::INFINITY {
        FRAC_PI_2 - (atan_poly(1.0 / a) - FRAC_PI_2_LO)
    } else {
        return x.atan();
    };
    value.copysign(x)
}

/// sin x and cos x.
#[inline(always)]
pub fn sin_cos(x: f64) -> (f64, f64) {
    if x.abs() <= SIN_COS_RANGE {
        (sin_poly::<false>(x), cos_poly::<false>(x))
    } else {
        x.sin_cos()
    }
}

/// eˣ.
#[inline(always)]
pub fn exp(x: f64) -> f64 {
    if x.abs() < EXP_RANGE {
        exp_poly::<false>(x)
    } else {
        x.exp()
    }
}

/// ln x.
#[inline(always)]
pub fn ln(x: f64) -> f64 {
    if (f64::MIN_POSITIVE..f64::INFINITY).contains(&x) {
        ln_poly::<false>(x)
    } else {
        x.ln()
    }
}

/// tanh x. For |x| ≥ 0.55 as 1 − 2/(e^(2|x|) + 1) with the sign of x (the result is then above
/// 0.5, so the subtraction loses nothing); below that, and for NaN, the standard library's.
#[inline(always)]
pub fn tanh(x: f64) -> f64 {
    let a = x.abs();
    if a >= 0.55 {
        (1.0 - 2.0 / (exp(2.0 * a) + 1.0)).copysign(x)
    } else {
        x.tanh()
    }
}

/// sin and cos of every element of `x`.
#[inline(always)]
pub fn sin_cos_each<const FUSED: bool, const N: usize>(
    x: &[f64; N],
    sin: &mut [f64; N],
    cos: &mut [f64; N],
) {
    if x.iter().all(|v| v.abs() <= SIN_COS_RANGE) {
        for i in 0..N {
            sin[i] = sin_poly::<FUSED>(x[i]);
            cos[i] = cos_poly::<FUSED>(x[i]);
        }
    } else {
        for i in 0..N {
            (sin[i], cos[i]) = x[i].sin_cos();
        }
    }
}

/// eˣ of every element, in place.
#[inline(always)]
pub fn exp_each<const FUSED: bool, const N: usize>(x: &mut [f64; N]) {
    if x.iter().all(|v| v.abs() < EXP_RANGE) {
        for v in x.iter_mut() {
            *v = exp_poly::<FUSED>(*v);
        }
    } else {
        for v in x.iter_mut() {
            *v = v.exp();
        }
    }
}

/// ln x of every element, in place.
#[inline(always)]
pub fn ln_each<const FUSED: bool, const N: usize>(x: &mut [f64; N]) {
    if x.iter()
        .all(|v| (f64::MIN_POSITIVE..f64::INFINITY).contains(v))
    {
        for v in x.iter_mut() {
            *v = ln_poly::<FUSED>(*v);
        }
    } else {
        for v in x.iter_mut() {
            *v = v.ln();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// |a − b| in units of the last place of b.
    fn ulps(a: f64, b: f64) -> f64 {
        if a == b {
            return 0.0;
        }
        let ulp = f64::from_bits(b.abs().to_bits() + 1) - b.abs();
        (a - b).abs() / ulp
    }

    /// A deterministic spread of test points over [lo, hi].
    fn points(lo: f64, hi: f64, n: usize) -> impl Iterator<Item = f64> {
        (0..=n).map(move |i| {
            // A little irregular, so the points do not all fall on round numbers.
            let u = (i as f64 + 0.5 * ((i * 7919) % 1000) as f64 / 1000.0) / (n as f64 + 0.5);
            lo + (hi - lo) * u
        })
    }

    #[test]
    fn sin_cos_is_within_a_few_units_of_round_off_of_the_standard_library() {
        // Absolute error in units of f64::EPSILON (the functions are at most 1), and relative
        // error where they are not small (near ±π/2 the cosine is a difference of nearly
        // equal terms, exact in absolute terms only, which is all the integrands need).
        let (mut absolute, mut relative): (f64, f64) = (0.0, 0.0);
        for x in points(-1.6, 1.6, 200_000) {
            // The scalar form and the block forms, with and without fused multiply–adds.
            let (mut s_fused, mut c_fused) = ([0.0], [0.0]);
            sin_cos_each::<true, 1>(&[x], &mut s_fused, &mut c_fused);
            let (mut s_plain, mut c_plain) = ([0.0], [0.0]);
            sin_cos_each::<false, 1>(&[x], &mut s_plain, &mut c_plain);
            let (s0, c0) = x.sin_cos();
            for (s, c) in [
                sin_cos(x),
                (s_fused[0], c_fused[0]),
                (s_plain[0], c_plain[0]),
            ] {
                absolute = absolute.max((s - s0).abs().max((c - c0).abs()) / f64::EPSILON);
                for (a, b) in [(s, s0), (c, c0)] {
                    if b.abs() > 0.5 {
                        relative = relative.max(ulps(a, b));
                    }
                }
            }
        }
        assert!(absolute <= 2.0 && relative <= 4.0, "{absolute} {relative}");
        assert_eq!(sin_cos(0.0), (0.0, 1.0));
        assert_eq!(sin_cos(100.0), 100f64.sin_cos());
        assert!(sin_cos(f64::NAN).0.is_nan());
        let x = [0.3, -0.01, 1.2, 1.55];
        let (mut s, mut c) = ([0.0; 4], [0.0; 4]);
        sin_cos_each::<true, 4>(&x, &mut s, &mut c);
        for i in 0..4 {
            let (s0, c0) = sin_cos(x[i]);
            assert!(
                (s[i] - s0).abs() <= 4.0 * f64::EPSILON && (c[i] - c0).abs() <= 4.0 * f64::EPSILON
            );
        }
        sin_cos_each::<true, 2>(&[0.3, 2.0], &mut [0.0; 2], &mut [0.0; 2]);
    }

    #[test]
    fn tanh_is_within_two_ulps_of_the_standard_library() {
        let mut worst: f64 = 0.0;
        for x in points(-30.0, 30.0, 200_000).chain(points(0.5, 3.0, 100_000)) {
            worst = worst.max(ulps(tanh(x), x.tanh()));
        }
        assert!(worst <= 2.0, "{worst}");
        assert_eq!(tanh(0.0), 0.0);
        assert_eq!(tanh(800.0), 1.0);
        assert_eq!(tanh(-800.0), -1.0);
        assert_eq!(tanh(f64::INFINITY), 1.0);
        assert!(tanh(f64::NAN).is_nan());
    }

    #[test]
    fn acos_is_within_one_ulp_of_the_standard_library() {
        let mut worst: f64 = 0.0;
        for x in points(-1.0, 1.0, 400_000)
            .chain(points(0.45, 0.55, 50_000))
            .chain(points(-0.55, -0.45, 50_000))
            .chain(points(0.999, 1.0, 50_000))
        {
            worst = worst.max(ulps(acos(x), x.acos()));
        }
        assert!(worst <= 1.0, "{worst}");
        for x in [-1.0, -0.5, 0.0, 0.5, 1.0] {
            assert!(ulps(acos(x), x.acos()) <= 1.0, "acos({x})");
        }
        assert_eq!(acos(1.0), 0.0);
        assert!(acos(1.0 + 1e-15).is_nan());
        assert!(acos(-2.0).is_nan());
        assert!(acos(f64::NAN).is_nan());
    }

    #[test]
    fn atan_is_within_one_ulp_of_the_standard_library() {
        let mut worst: f64 = 0.0;
        for x in points(-40.0, 40.0, 400_000)
            .chain(points(-3.0, 3.0, 200_000))
            .chain((-300..300).map(|e| 1.37 * 2f64.powi(e)))
        {
            worst = worst.max(ulps(atan(x), x.atan()));
        }
        assert!(worst <= 1.0, "{worst}");
        for x in [0.0, -0.0, 1.0, -1.0, TAN_PI_8, TAN_3PI_8, 1e300] {
            assert!(ulps(atan(x), x.atan()) <= 1.0, "atan({x})");
        }
        assert!(atan(-0.0).is_sign_negative());
        assert_eq!(atan(f64::INFINITY), FRAC_PI_2);
        assert_eq!(atan(f64::NEG_INFINITY), -FRAC_PI_2);
        assert!(atan(f64::NAN).is_nan());
    }

    /// `each` on the one-element block [x], with and without fused multiply–adds.
    fn block_forms(x: f64, fused: fn(&mut [f64; 1]), plain: fn(&mut [f64; 1])) -> [f64; 2] {
        let (mut a, mut b) = ([x], [x]);
        fused(&mut a);
        plain(&mut b);
        [a[0], b[0]]
    }

    #[test]
    fn exp_is_within_two_ulps_of_the_standard_library() {
        let mut worst: f64 = 0.0;
        for x in points(-699.0, 699.0, 200_000).chain(points(-2.0, 2.0, 100_000)) {
            let [fused, plain] = block_forms(x, exp_each::<true, 1>, exp_each::<false, 1>);
            for a in [exp(x), fused, plain] {
                worst = worst.max(ulps(a, x.exp()));
            }
        }
        assert!(worst <= 2.0, "{worst}");
        assert_eq!(exp(0.0), 1.0);
        assert_eq!(exp(-800.0), 0.0);
        assert_eq!(exp(800.0), f64::INFINITY);
        assert!(exp(f64::NAN).is_nan());
        let mut x = [0.5, -30.0, 12.0];
        exp_each::<true, 3>(&mut x);
        for (a, b) in x.iter().zip([0.5f64, -30.0, 12.0]) {
            assert!(ulps(*a, b.exp()) <= 2.0);
        }
        let mut x = [0.5, -800.0];
        exp_each::<true, 2>(&mut x);
        assert_eq!(x, [0.5f64.exp(), 0.0]);
    }

    #[test]
    fn ln_is_within_two_ulps_of_the_standard_library() {
        let mut worst: f64 = 0.0;
        for x in points(1e-6, 4.0, 200_000).chain(points(0.5, 1.5, 100_000)) {
            let [fused, plain] = block_forms(x, ln_each::<true, 1>, ln_each::<false, 1>);
            let b = x.ln();
            for a in [ln(x), fused, plain] {
                // Near x = 1 the logarithm is small: compare against ln's slope there.
                let err = if b.abs() < 0.25 {
                    (a - b).abs() / f64::EPSILON
                } else {
                    ulps(a, b)
                };
                worst = worst.max(err);
            }
        }
        for e in -1000..1000 {
            let x = 1.37 * 2f64.powi(e);
            let [fused, plain] = block_forms(x, ln_each::<true, 1>, ln_each::<false, 1>);
            for a in [ln(x), fused, plain] {
                worst = worst.max(ulps(a, x.ln()));
            }
        }
        assert!(worst <= 2.0, "{worst}");
        assert_eq!(ln(1.0), 0.0);
        assert_eq!(ln(0.0), f64::NEG_INFINITY);
        assert!(ln(-1.0).is_nan());
        let mut x = [0.5, 3.0, 1e-3];
        ln_each::<true, 3>(&mut x);
        for (a, b) in x.iter().zip([0.5f64, 3.0, 1e-3]) {
            assert!(ulps(*a, b.ln()) <= 2.0);
        }
        let mut x = [0.5, 0.0];
        ln_each::<true, 2>(&mut x);
        assert_eq!(x, [0.5f64.ln(), f64::NEG_INFINITY]);
    }
}
