#!/usr/bin/env python3
"""Fit the polynomial for e^r in neural/src/fastmath.rs (exp_with).

After the range reduction x = n ln2 + r, |r| <= ln2/2, e^r comes from a degree-5 polynomial.
This finds the one with the smallest worst relative error on that interval by the Remez
exchange: solve for the polynomial that equioscillates on the current reference points, move
the points to the extrema of its error, repeat.

Prints the coefficients (constant first) as f32, the exact-arithmetic error and the error of
the f32 Horner evaluation. Needs numpy: `pip install numpy`.
"""
import numpy as np

DEGREE = 5
LO, HI = -np.log(2.0) / 2.0, np.log(2.0) / 2.0


def relative_error(c, r):
    return (np.polyval(c[::-1], r) - np.exp(r)) / np.exp(r)


def remez(rounds=30):
    # start from the Chebyshev extrema
    k = np.arange(DEGREE + 2)
    ref = (LO + HI) / 2 - (HI - LO) / 2 * np.cos(np.pi * k / (DEGREE + 1))
    grid = np.linspace(LO, HI, 200_001)
    for _ in range(rounds):
        # p(r_i) - e^{r_i} = (-1)^i E e^{r_i}: DEGREE + 2 equations, coefficients and E
        a = np.zeros((DEGREE + 2, DEGREE + 2))
        a[:, : DEGREE + 1] = ref[:, None] ** np.arange(DEGREE + 1)
        a[:, DEGREE + 1] = (-1.0) ** k * np.exp(ref)
        solution = np.linalg.solve(a, np.exp(ref))
        c = solution[: DEGREE + 1]
        err = relative_error(c, grid)
        # one extremum per stretch of constant sign
        changes = np.flatnonzero(np.diff(np.sign(err))) + 1
        bounds = np.concatenate(([0], changes, [len(grid)]))
        ext = [lo + np.argmax(np.abs(err[lo:hi])) for lo, hi in zip(bounds[:-1], bounds[1:])]
        if len(ext) != DEGREE + 2:
            raise RuntimeError(f"{len(ext)} extrema, expected {DEGREE + 2}")
        ref = grid[ext]
    return c, np.abs(err).max()


def main():
    c, worst = remez()
    c32 = c.astype(np.float32)
    r = np.linspace(LO, HI, 1_000_001).astype(np.float32)
    p = np.full_like(r, c32[-1])
    for coefficient in c32[-2::-1]:
        p = (p * r + coefficient).astype(np.float32)
    exact = np.exp(r.astype(np.float64))
    f32_worst = np.abs((p.astype(np.float64) - exact) / exact).max()
    for coefficient in c32:
        print(np.format_float_positional(coefficient, unique=True))
    print(f"worst relative error: {worst:.3g} exact, {f32_worst:.3g} in f32 (unfused)")


if __name__ == "__main__":
    main()
