#!/usr/bin/python3
"""Reference data for the savitzky_golay smoother's test (plugins/smoother/savitzky_golay/tests;
run: /usr/bin/python3 make_savgol_data.py in this folder).

Writes, with scipy.signal:
  coeffs_W_P.txt        savgol_coeffs(W, P)            (one value per line, %.17g)
  input_N.txt           a deterministic test signal of N samples
  mirror_W_P_N.txt      savgol_filter(input, W, P, mode='mirror')
  history_W_P_N.txt     history mode: the left edge padded with the H = W//2 samples of
                        history_N.txt (oldest first), the right edge mirrored, then the
                        same coefficients applied (numpy correlate, 'valid')
"""
import numpy as np
from scipy.signal import savgol_coeffs, savgol_filter

CASES = [(51, 3), (9, 2), (5, 2), (21, 4)]
LENGTHS = [150, 60]


def signal(n):
    t = np.arange(n) * 0.02
    rng = np.random.default_rng(12345 + n)
    return np.sin(2.0 * t) + 0.3 * np.cos(7.0 * t) + 0.2 * rng.standard_normal(n) + 0.5


def save(name, values):
    np.savetxt(name, np.asarray(values, dtype=np.float64), fmt="%.17g")


for n in LENGTHS:
    x = signal(n).astype(np.float32).astype(np.float64)  # the C++ side holds floats
    save(f"input_{n}.txt", x)
    hist = (0.4 + 0.1 * np.sin(np.arange(30) * 0.3)).astype(np.float32).astype(np.float64)
    save(f"history_{n}.txt", hist)
    for w, p in CASES:
        if w > n:
            continue
        c = savgol_coeffs(w, p)
        save(f"coeffs_{w}_{p}.txt", c)
        save(f"mirror_{w}_{p}_{n}.txt", savgol_filter(x, w, p, mode="mirror"))
        h = w // 2
        right = x[-2:-h - 2:-1]  # mirror about the last sample: x[n-2], x[n-3], ...
        ext = np.concatenate([hist[-h:], x, right])
        save(f"history_{w}_{p}_{n}.txt", np.correlate(ext, c[::-1], mode="valid"))
