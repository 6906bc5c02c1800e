#!/usr/bin/env python3
"""Fit the all-pole recursive Gaussian of neural/src/field/recursive.rs.

A causal filter with three pairs of complex poles, run forward and then backward, has the
kernel K = h * reversed(h), h its impulse response. For a Gaussian of width sigma we choose the
poles exp((-b_j +- i w_j) / sigma) so that K / K[0] follows exp(-n^2 / (2 sigma^2)) at the
integers n, in the minimax sense. The continuous-limit poles do badly at small sigma (the
sampled autocorrelation is not the autocorrelation of the samples), so we fit per sigma on a
geometric grid, walking down from wide to narrow with each fit starting from the previous one,
and the Rust side interpolates (b_j, w_j) in log sigma.

Prints the Rust table and, as a check, the worst error at the grid points and half-way between.
Needs numpy and scipy: `pip install numpy scipy`.
"""
import numpy as np
from scipy.optimize import least_squares, minimize
from scipy.signal import sosfilt

PAIRS = 3
SIGMA_MIN, STEPS_PER_OCTAVE, OCTAVES = 3.0, 8, 5


def sections(params, sigma):
    """The filter as second-order sections (a sixth-order polynomial loses wide kernels)."""
    rows = []
    for j in range(PAIRS):
        b, w = params[2 * j], params[2 * j + 1]
        r, th = np.exp(-b / sigma), w / sigma
        rows.append([1.0, 0.0, 0.0, 1.0, -2.0 * r * np.cos(th), r * r])
    return np.array(rows)


def error(params, sigma):
    """K / K[0] minus the Gaussian, over the cells where either matters."""
    length = int(40 * sigma) + 64
    impulse = np.zeros(length)
    impulse[0] = 1.0
    h = sosfilt(sections(params, sigma), impulse)
    spectrum = np.fft.rfft(h, 2 * length)
    n = int(8 * sigma) + 16
    k = np.fft.irfft(np.abs(spectrum) ** 2)[:n]
    x = np.arange(n)
    return k / k[0] - np.exp(-x * x / (2 * sigma * sigma))


def fit(sigma, start):
    best = least_squares(error, start, args=(sigma,)).x
    # least squares first, then p-norms of rising order towards the minimax fit
    for p in (4, 8, 16, 32):
        objective = lambda q: np.sum(np.abs(error(q, sigma)) ** p) ** (1.0 / p)
        best = minimize(objective, best, method="Nelder-Mead",
                        options=dict(maxiter=40000, xatol=1e-12, fatol=1e-18)).x
    return best


def interpolate(table, sigmas, sigma):
    t = np.log(sigma / SIGMA_MIN) * STEPS_PER_OCTAVE / np.log(2.0)
    i = int(min(max(np.floor(t), 0), len(sigmas) - 2))
    f = min(max(t - i, 0.0), 1.0)
    return (1 - f) * table[i] + f * table[i + 1]


def main():
    sigmas = [SIGMA_MIN * 2.0 ** (k / STEPS_PER_OCTAVE)
              for k in range(OCTAVES * STEPS_PER_OCTAVE + 1)]
    # a multi-start fit at the widest sigma (the continuous limit), then walk down
    rng = np.random.default_rng(1)
    widest, start, worst = sigmas[-1], None, np.inf
    for _ in range(16):
        guess = rng.uniform(0.3, 2.8, 2 * PAIRS)
        try:
            p = fit(widest, guess)
        except (ValueError, np.linalg.LinAlgError):
            continue
        e = np.max(np.abs(error(p, widest)))
        if e < worst:
            start, worst = p, e
    table = [None] * len(sigmas)
    for i in reversed(range(len(sigmas))):
        start = fit(sigmas[i], start)
        table[i] = start
    table = np.array(table)
    print(f"// sigma_k = {SIGMA_MIN} * 2^(k / {STEPS_PER_OCTAVE}), k = 0..={len(sigmas) - 1}")
    print("// per pair j: (b_j, w_j)")
    for s, row in zip(sigmas, table):
        print("    [" + ", ".join(f"{v:.12}" for v in row) + f"], // sigma {s:.4}")
    checks = sorted(set(sigmas) | {np.sqrt(a * b) for a, b in zip(sigmas, sigmas[1:])}
                    | {100.0, 300.0, 1000.0, 4096.0})
    for s in checks:
        e = np.max(np.abs(error(interpolate(table, sigmas, s), s)))
        print(f"// sigma {s:9.4f}: worst {e:.3e} of the peak")


if __name__ == "__main__":
    main()
