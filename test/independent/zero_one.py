"""The Gottwald-Melbourne 0-1 test for chaos, written out from the papers with plain
loops (no FFT), as the yardstick of ``signals.classify.zero_one_test``.

Gottwald & Melbourne, Proc. R. Soc. A 460 (2004) 603-611 (the test, regression
method); SIAM J. Appl. Dyn. Syst. 8 (2009) 129-145 (correlation method and the
modified mean square displacement D_c(n)). The package's documented choices: c
uniform in (pi/5, 4 pi/5), ``n_c`` values drawn with ``numpy.random.default_rng(seed)``,
lags n = 1 .. N // 10, the median over c.
"""
import math

import numpy as np


def translation(phi, c):
    """p_c(n) + i q_c(n) = sum_{j=1..n} phi_j e^{i j c}, n = 1..N."""
    out, acc = [], 0j
    for j, value in enumerate(phi, start=1):
        acc += value * complex(math.cos(j * c), math.sin(j * c))
        out.append(acc)
    return out


def mean_square_displacement(p, n):
    """M_c(n) = 1/(N - n) sum_{j=1..N-n} |P(j + n) - P(j)|^2."""
    big_n = len(p)
    return sum(abs(p[j + n] - p[j]) ** 2 for j in range(big_n - n)) / (big_n - n)


def pearson(x, y):
    mx, my = sum(x) / len(x), sum(y) / len(y)
    sxy = sum((a - mx) * (b - my) for a, b in zip(x, y))
    sxx = sum((a - mx) ** 2 for a in x)
    syy = sum((b - my) ** 2 for b in y)
    return 0.0 if sxx == 0 or syy == 0 else sxy / math.sqrt(sxx * syy)


def k_of_c(phi, c):
    """(K_c correlation method, K_c regression method) for one c."""
    phi = [float(v) for v in phi]
    p = translation(phi, c)
    mean = sum(phi) / len(phi)
    lags = list(range(1, len(phi) // 10 + 1))
    m = [mean_square_displacement(p, n) for n in lags]
    d = [mn - mean ** 2 * (1 - math.cos(n * c)) / (1 - math.cos(c)) for mn, n in zip(m, lags)]
    k_corr = pearson([float(n) for n in lags], d)
    lx = [math.log(n) for n in lags]
    ly = [math.log(v) for v in m]
    mx, my = sum(lx) / len(lx), sum(ly) / len(ly)
    slope = (sum((a - mx) * (b - my) for a, b in zip(lx, ly))
             / sum((a - mx) ** 2 for a in lx))
    return k_corr, slope


def zero_one(phi, n_c=100, seed=0):
    """(K correlation, K regression): medians over the documented c draw."""
    cs = np.random.default_rng(seed).uniform(math.pi / 5, 4 * math.pi / 5, n_c)
    ks = [k_of_c(phi, float(c)) for c in cs]
    return (float(np.median([k for k, _ in ks])), float(np.median([k for _, k in ks])))
