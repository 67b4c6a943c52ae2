"""The polynomial P of linkage-core's arc cosine (crates/linkage-core/src/trig.rs, `acos`).

asin r = r + r z P(z) with z = r^2 <= 1/4, so P(z) = (asin(sqrt z) - sqrt z) / z^(3/2). P is the
polynomial of degree 12 that interpolates it at the Chebyshev nodes of [0, 1/4], solved in 50-digit
arithmetic; the script prints its coefficients (shortest round trip) and the errors measured in double
precision on 2001 points. Needs mpmath (`pip install mpmath`):

    python3 scripts/fit_asin_polynomial.py
"""

import mpmath as mp

mp.mp.dps = 50
DEGREE = 12


def target(z):
    z = mp.mpf(z)
    if z == 0:
        return mp.mpf(1) / 6
    s = mp.sqrt(z)
    return (mp.asin(s) - s) / (z * s)


def main():
    a, b = mp.mpf(0), mp.mpf(1) / 4
    n = DEGREE + 1
    nodes = [(a + b) / 2 + (b - a) / 2 * mp.cos(mp.pi * (k + mp.mpf(1) / 2) / n) for k in range(n)]
    vandermonde = mp.matrix([[x**j for j in range(n)] for x in nodes])
    coefficients = [float(c) for c in mp.lu_solve(vandermonde, mp.matrix([target(x) for x in nodes]))]
    worst_p, worst_asin = 0.0, 0.0
    for i in range(2001):
        z = 0.25 * i / 2000
        p = 0.0
        for c in reversed(coefficients):
            p = p * z + c
        worst_p = max(worst_p, float(abs((p - target(z)) / target(z))))
        if z > 0:
            r = float(mp.sqrt(z))
            exact = mp.asin(mp.mpf(r))
            worst_asin = max(worst_asin, float(abs((r + r * (z * p) - exact) / exact)) / 2**-52)
    for c in coefficients:
        print(f"        {c!r},")
    print(f"relative error of P {worst_p:.1e}; of asin r = r + r z P(z) {worst_asin:.2f} x 2^-52")


if __name__ == "__main__":
    main()
