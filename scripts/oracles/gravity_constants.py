"""Independent 40-digit evaluation of the WGS84 normal-gravity constants (mpmath), from the four
defining constants of NIMA TR8350.2 Table 3.1 and the closed forms of Heiskanen & Moritz
(1967) Eqs. 2-58 (q0), 2-67 (q0'), 2-73 (gamma_e, gamma_p), 2-61 (U0), 2-90 (J2), 2-92 (J2n).

Run: python scripts/oracles/gravity_constants.py > tests/data/gravity_constants_mpmath.csv
The tests compare the Rust/Python constants with these values (and with TR8350.2's printed ones).
"""

from mpmath import atan, mp, mpf, sqrt

mp.dps = 40
a = mpf(6378137)
f = 1 / mpf("298.257223563")
gm = mpf("3.986004418e14")
omega = mpf("7.292115e-5")

b = a * (1 - f)
e2 = f * (2 - f)
lin_ecc = sqrt(a * a - b * b)
ep = lin_ecc / b
q0 = ((1 + 3 / ep**2) * atan(ep) - 3 / ep) / 2
q0p = 3 * (1 + 1 / ep**2) * (1 - atan(ep) / ep) - 1
m = omega**2 * a**2 * b / gm
gamma_e = gm / (a * b) * (1 - m - m / 6 * ep * q0p / q0)
gamma_p = gm / a**2 * (1 + m / 3 * ep * q0p / q0)
k = (b * gamma_p - a * gamma_e) / (a * gamma_e)
j2 = e2 / 3 * (1 - 2 * m * ep / (15 * q0))
u0 = gm / lin_ecc * atan(ep) + omega**2 * a**2 / 3


def j2n(n: int) -> mpf:
    return (-1) ** (n + 1) * 3 * e2**n / ((2 * n + 1) * (2 * n + 3)) * (1 - n + 5 * n * j2 / e2)


import mpmath

print(f"# WGS84 normal-gravity constants, mpmath {mpmath.__version__} at {mp.dps} digits (scripts/oracles/gravity_constants.py)")
print("name,value")
for name, value in [
    ("gamma_e", gamma_e),
    ("gamma_p", gamma_p),
    ("k", k),
    ("m", m),
    ("j2", j2),
    ("c20", -j2 / sqrt(5)),
    ("j4", j2n(2)),
    ("c40", -j2n(2) / 3),
    ("j6", j2n(3)),
    ("u0", u0),
]:
    print(f"{name},{mp.nstr(value, 25)}")
