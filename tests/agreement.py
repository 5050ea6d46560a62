"""Agreement of two noisy renders within their own noise (the variances of their means).

Per-pixel z-scores |a − b| / sqrt(var_a + var_b), with variances pooled over 3×3 pixels, and a
fraction-of-pixels criterion; the image-mean difference within Z_MEAN combined sigma.
"""

import numpy as np

Z_PIXEL = 4.0  # a pixel "disagrees" beyond this many combined sigma
FRAC_BAD = 0.01  # at most this fraction may (normal: 6e-5; t with 15 dof, pooled: ≲ 1e-3)
Z_MEAN = 4.0  # masked image mean, per channel


def pooled(var: np.ndarray) -> np.ndarray:
    """3×3 box average of a variance image: 9× more degrees of freedom in the estimate."""
    p = np.pad(var, ((1, 1), (1, 1), (0, 0)), mode="edge")
    h, w = var.shape[:2]
    return sum(p[dy : dy + h, dx : dx + w] for dy in range(3) for dx in range(3)) / 9.0


def agreement(a, var_a, b, var_b, mask=None) -> dict:
    """z-score statistics of a vs b (both (H,W,3) means with their variances of the mean)."""
    if mask is None:
        mask = np.ones(a.shape[:2], bool)
    var = pooled(var_a) + pooled(var_b)
    # A variance at float32 rounding is no noise to score (a pixel of constant radiance, such as
    # a Lambertian plane in the sun, whose batch means differ in the last bit): such pixels are
    # compared as zero-variance ones, to 1e-6 of the brightest value.
    tiny = 1e-6 * max(float(np.abs(b).max()), 1e-30)
    live = mask[..., None] & (var > tiny * tiny)
    z = np.where(live, (a - b) / np.sqrt(np.where(live, var, 1.0)), 0.0)
    n = max(int(mask.sum()), 1)
    diff = ((a - b) * mask[..., None]).sum((0, 1)) / n
    sig = np.sqrt(((var_a + var_b) * mask[..., None]).sum((0, 1))) / n
    both_zero_mismatch = np.sum(mask[..., None] & ~live & (np.abs(a - b) > tiny))
    mb = (b * mask[..., None]).sum((0, 1)) / n
    return {
        "frac_bad": float(np.mean(np.abs(z[live]) > Z_PIXEL)) if live.any() else 0.0,
        "z_std": float(z[live].std()) if live.any() else 0.0,
        "mean_z": diff / np.maximum(sig, 1e-30),
        "ratio": ((a * mask[..., None]).sum((0, 1)) / n) / np.maximum(mb, 1e-30),
        "zero_var_mismatch": int(both_zero_mismatch),
        "live": int(live[..., 0].sum()),
    }


def assert_agree(name, st):
    msg = f"{name}: {st}"
    assert st["live"] > 20, msg
    assert st["frac_bad"] <= FRAC_BAD, msg
    assert np.all(np.abs(st["mean_z"]) <= Z_MEAN), msg
    assert st["zero_var_mismatch"] <= 0.01 * st["live"], msg
