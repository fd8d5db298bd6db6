"""Prints the polynomial coefficients of src/sim/fastmath.rs: Chebyshev fits (near-minimax) of
sin, cos, exp, ln, asin and atan on the ranges the polynomials cover, in 40-digit arithmetic, lowest power
first, with the largest error of each fit. Needs mpmath (pip install mpmath)."""

from mpmath import asin, atan, atanh, chebyfit, cos, exp, log, mp, mpf, pi, sin, sqrt, tan

mp.dps = 40

SIN_COS_RANGE = mpf("1.6")
# ln m = 2·atanh s with s = (m − 1)/(m + 1) and m ∈ [√2/2, √2].
S_MAX = (sqrt(2) - 1) / (sqrt(2) + 1)
# asin t for |t| ≤ 1/2 (acos reduces to it); atan t for |t| ≤ tan(π/8) (atan reduces to it).
ASIN_MAX = mpf(1) / 2
ATAN_MAX = tan(pi / 8)


def sin_tail(y):
    """(sin x − x)/x³ as a function of y = x²."""
    x = sqrt(y)
    return (sin(x) - x) / (x * y) if y > 0 else mpf(-1) / 6


def cos_tail(y):
    """(cos x − 1)/x² as a function of y = x²."""
    x = sqrt(y)
    return (cos(x) - 1) / y if y > 0 else mpf(-1) / 2


def ln_tail(t):
    """(atanh s − s)/s³ as a function of t = s²."""
    s = sqrt(t)
    return (atanh(s) - s) / (s * t) if t > 0 else mpf(1) / 3


def asin_tail(y):
    """(asin t − t)/t³ as a function of y = t²."""
    t = sqrt(y)
    return (asin(t) - t) / (t * y) if y > 0 else mpf(1) / 6


def atan_tail(y):
    """(atan t − t)/t³ as a function of y = t²."""
    t = sqrt(y)
    return (atan(t) - t) / (t * y) if y > 0 else mpf(-1) / 3


FITS = [
    ("SIN", sin_tail, [0, SIN_COS_RANGE**2], 8),
    ("COS", cos_tail, [0, SIN_COS_RANGE**2], 8),
    ("EXP", exp, [-log(2) / 2, log(2) / 2], 12),
    ("LN", ln_tail, [0, S_MAX**2], 7),
    ("ASIN", asin_tail, [0, ASIN_MAX**2], 13),
    ("ATAN", atan_tail, [0, ATAN_MAX**2], 11),
]

for name, f, interval, n in FITS:
    # chebyfit returns the highest power first.
    coefficients, error = chebyfit(f, interval, n, error=True)
    print(f"// {name}: {n} coefficients, largest error of the fit {mp.nstr(error, 3)}")
    for c in reversed(coefficients):
        print(f"    {mp.nstr(c, 20, min_fixed=-1, max_fixed=1)},")
