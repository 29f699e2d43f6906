"""Write the 'bigger' data set: Friedman-1 (5 inputs), 10,000 training rows and
2,000 test rows, noise-free, fixed seed.  y = 10 sin(pi x1 x2) + 20 (x3 - 0.5)^2 + 10 x4 + 5 x5,
x_i ~ U[0, 1]."""
import sys
from pathlib import Path

import numpy as np


def friedman1(rng, n):
    x = rng.uniform(0.0, 1.0, size=(n, 5))
    y = 10 * np.sin(np.pi * x[:, 0] * x[:, 1]) + 20 * (x[:, 2] - 0.5) ** 2 + 10 * x[:, 3] + 5 * x[:, 4]
    return x, y


def write(path, x, y):
    header = "x1,x2,x3,x4,x5,target"
    np.savetxt(path, np.column_stack([x, y]), delimiter=",", header=header, comments="", fmt="%.17g")


def main(out_dir):
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(20240601)
    write(out / "train.csv", *friedman1(rng, 10_000))
    write(out / "test.csv", *friedman1(rng, 2_000))


if __name__ == "__main__":
    main(sys.argv[1])
