#!/usr/bin/env python3
"""Compares transient cubes (float32 (H, W, T, 3), W/sr/m^2/s, as written by
`slowlight render … --times` and render_reference.py) against a reference.

For each cube, on the luminance Y = 0.2126 R + 0.7152 G + 0.0722 B:
  arrival   per pixel, the centre of the first bin with Y ≥ 5 % of the
            pixel's peak
  peak      per pixel, the centre of the bin of the maximum
  decay τ   of the image-mean curve (non-emitter pixels): least-squares fit
            of log Y over the tail, from 2 × the reference curve's peak time
            (counted from t0 = 0; in the camera clock that starts later, so
            give the cubes a longer window, e.g. 0–20 ns)
            to where the reference falls below 1e-3 of its peak; the same
            window is used for every cube, so the ratio compares like with
            like
  RMS       of the cube minus the reference over the non-emitter pixels,
            all bins and channels, absolute (W/sr/m^2/s) and relative to the
            reference's RMS; also of the time-integrated (steady) image and
            the ratio of the total energies (a bias check)
Emitter pixels (one bin holds more than half of the reference pixel's
energy: a lamp seen directly is an impulse) and pixels that are dark in
either cube are left out. Summary: median and 95th percentile of
|Δ arrival| and |Δ peak| in ns (issue target ≤ 0.1 ns at 0.05 ns bins),
τ ratio (target within 5 %).

A reference larger by a whole factor (256² against 128²) is box-averaged
down first. Times come from each cube's .json sidecar (t0_s, dt_s, clock), which must
agree; without sidecars, from --t0-ns and --bin-ns.

Usage: compare.py OURS.npy REF.npy [--also OTHER.npy ...] [--json out.json]
       compare.py --self-test   (synthetic cubes with known shifts)
"""

import argparse
import json
import sys
from pathlib import Path

import numpy as np

LUMA = np.array([0.2126, 0.7152, 0.0722])
ARRIVAL_FRACTION = 0.05
TAIL_FLOOR = 1e-3


def load(path, t0_ns=None, bin_ns=None):
    """(cube, t0_ns, dt_ns, clock) with the sidecar's times if present."""
    cube = np.load(path)
    if cube.ndim != 4 or cube.shape[3] != 3:
        raise SystemExit(f"{path}: expected an (H, W, T, 3) array, found shape {cube.shape}")
    side = Path(path).with_suffix(".json")
    if side.exists():
        meta = json.loads(side.read_text())
        return cube, meta["t0_s"] * 1e9, meta["dt_s"] * 1e9, meta.get("clock", "?")
    if t0_ns is None or bin_ns is None:
        raise SystemExit(f"{path}: no {side.name} beside it; give --t0-ns and --bin-ns")
    return cube, t0_ns, bin_ns, "?"


def emitter_mask(y_ref):
    """Pixels whose energy is mostly in one bin (a directly seen source)."""
    total = y_ref.sum(axis=2)
    return y_ref.max(axis=2) > 0.5 * np.maximum(total, 1e-300)


def arrival_peak(y, t0, dt):
    """Per-pixel arrival and peak bin-centre times (ns)."""
    peak_bin = y.argmax(axis=2)
    peak = y.max(axis=2)
    arrival_bin = (y >= ARRIVAL_FRACTION * peak[..., None]).argmax(axis=2)
    centre = lambda b: t0 + (b + 0.5) * dt
    return centre(arrival_bin), centre(peak_bin), peak


def tail_window(curve):
    """Bins [a, b) of the reference curve's late tail."""
    p = int(curve.argmax())
    a = min(2 * p + 1, len(curve) - 1)  # bin centre at ≥ 2 × peak time (t0 = 0)
    below = np.nonzero(curve[a:] < TAIL_FLOOR * curve[p])[0]
    b = a + (int(below[0]) if below.size else len(curve) - a)
    return a, b


def decay_tau(curve, window, t0, dt):
    """τ (ns) of a log-linear fit over window; NaN if too few positive bins."""
    a, b = window
    t = t0 + (np.arange(a, b) + 0.5) * dt
    v = curve[a:b]
    ok = v > 0
    if ok.sum() < 3:
        return float("nan")
    slope = np.polyfit(t[ok], np.log(v[ok]), 1)[0]
    return float(-1.0 / slope) if slope < 0 else float("inf")


def match_size(ref, shape):
    """ref box-averaged down by an integer factor to shape's H, W (exact for
    box-filtered pixels: a big pixel is the mean of its sub-pixels)."""
    (h, w, nt, _), (hr, wr, ntr, _) = shape, ref.shape
    k = hr // h
    if ntr != nt or k < 1 or hr != k * h or wr != k * w:
        raise SystemExit(f"shapes differ: {shape} vs reference {ref.shape}")
    return ref if k == 1 else ref.reshape(h, k, w, k, nt, 3).mean(axis=(1, 3), dtype=np.float64).astype(np.float32)


def compare(cube, ref, t0, dt):
    """Metrics of cube against ref (same times; ref's pixels may be a whole
    multiple of cube's, see match_size)."""
    ref = match_size(ref, cube.shape)
    y, yr = cube @ LUMA, ref @ LUMA
    emit = emitter_mask(yr)
    arr, pk, peak = arrival_peak(y, t0, dt)
    arr_r, pk_r, peak_r = arrival_peak(yr, t0, dt)
    use = ~emit & (peak > 0) & (peak_r > 0)
    d_arr = np.abs(arr - arr_r)[use]
    d_pk = np.abs(pk - pk_r)[use]
    curve, curve_r = y[~emit].mean(axis=0), yr[~emit].mean(axis=0)
    window = tail_window(curve_r)
    tau, tau_r = decay_tau(curve, window, t0, dt), decay_tau(curve_r, window, t0, dt)
    diff = (cube - ref)[~emit]
    rms = float(np.sqrt(np.mean(diff.astype(np.float64) ** 2)))
    rms_ref = float(np.sqrt(np.mean(ref[~emit].astype(np.float64) ** 2)))
    steady, steady_r = cube.sum(axis=2)[~emit] * dt, ref.sum(axis=2)[~emit] * dt
    steady_rms = float(np.sqrt(np.mean((steady - steady_r) ** 2)) / np.sqrt(np.mean(steady_r ** 2)))
    q = lambda v, p: float(np.percentile(v, p)) if v.size else float("nan")
    return {
        "pixels_compared": int(use.sum()), "emitter_pixels": int(emit.sum()),
        "arrival_abs_ns_median": q(d_arr, 50), "arrival_abs_ns_p95": q(d_arr, 95),
        "arrival_within_0.1ns": float(np.mean(d_arr <= 0.1 + 1e-9)) if d_arr.size else float("nan"),
        "peak_abs_ns_median": q(d_pk, 50), "peak_abs_ns_p95": q(d_pk, 95),
        "peak_within_0.1ns": float(np.mean(d_pk <= 0.1 + 1e-9)) if d_pk.size else float("nan"),
        "tail_window_ns": [t0 + window[0] * dt, t0 + window[1] * dt],
        "tau_ns": tau, "tau_ref_ns": tau_r, "tau_ratio": tau / tau_r,
        "rms": rms, "rms_relative": rms / rms_ref, "steady_rms_relative": steady_rms,
        "energy_ratio": float(steady.sum() / steady_r.sum()),
    }


def report(name, m):
    ok = lambda b: "ok" if b else "MISSED"
    return "\n".join([
        f"{name}: {m['pixels_compared']} pixels ({m['emitter_pixels']} emitter pixels left out)",
        f"  |Δ arrival| median {m['arrival_abs_ns_median']:.3f} ns, p95 {m['arrival_abs_ns_p95']:.3f} ns, "
        f"{100 * m['arrival_within_0.1ns']:.1f} % within 0.1 ns  [{ok(m['arrival_abs_ns_p95'] <= 0.1 + 1e-9)}]",
        f"  |Δ peak|    median {m['peak_abs_ns_median']:.3f} ns, p95 {m['peak_abs_ns_p95']:.3f} ns, "
        f"{100 * m['peak_within_0.1ns']:.1f} % within 0.1 ns  [{ok(m['peak_abs_ns_p95'] <= 0.1 + 1e-9)}]",
        f"  decay τ {m['tau_ns']:.4f} ns vs reference {m['tau_ref_ns']:.4f} ns over "
        f"{m['tail_window_ns'][0]:.2f}–{m['tail_window_ns'][1]:.2f} ns: ratio {m['tau_ratio']:.4f}  "
        f"[{ok(abs(m['tau_ratio'] - 1) <= 0.05)}]",
        f"  RMS {m['rms']:.4g} W/sr/m²/s = {m['rms_relative']:.4f} of the reference's RMS; "
        f"steady RMS {m['steady_rms_relative']:.4f} relative; energy ratio {m['energy_ratio']:.4f}",
    ])


def self_test():
    """Synthetic cubes: arrivals shifted by 2 bins, τ larger by 3 %."""
    h, w, nt, dt = 24, 20, 300, 0.05
    t = (np.arange(nt) + 0.5) * dt
    ta = 1.0 + 0.02 * np.arange(h * w).reshape(h, w) % 2.0

    def cube(shift, tau, noise, seed):
        s = np.clip(t[None, None, :] - (ta[..., None] + shift), 0, None)
        y = np.exp(-s / tau) * (1 - np.exp(-s / 0.1))
        y *= 1 + noise * np.random.default_rng(seed).standard_normal(y.shape)
        c = np.repeat(y[..., None], 3, axis=3).astype(np.float32)
        c[0, 0] = 0
        c[0, 0, 0] = 1e3  # an emitter pixel, left out
        return c

    ref = cube(0.0, 2.0, 0.0, 0)
    same = compare(ref, ref, 0.0, dt)
    shifted = compare(cube(0.1, 2.06, 0.0, 1), ref, 0.0, dt)
    noisy = compare(cube(0.0, 2.0, 0.05, 2), ref, 0.0, dt)
    big = compare(ref, np.repeat(np.repeat(ref, 2, axis=0), 2, axis=1), 0.0, dt)
    checks = [
        ("identical: zero error", same["rms"] == 0 and same["arrival_abs_ns_p95"] == 0 and same["tau_ratio"] == 1),
        ("identical: emitter pixel left out", same["emitter_pixels"] == 1),
        ("shift 0.1 ns: median |Δ arrival| = 2 bins", abs(shifted["arrival_abs_ns_median"] - 0.1) < 1e-6),
        ("shift 0.1 ns: median |Δ peak| = 2 bins", abs(shifted["peak_abs_ns_median"] - 0.1) < 1e-6),
        ("τ × 1.03 recovered within 0.5 %", abs(shifted["tau_ratio"] - 1.03) < 0.005),
        ("5 % noise: τ within 1 %", abs(noisy["tau_ratio"] - 1) < 0.01),
        ("5 % noise: relative RMS ≈ 0.05", 0.03 < noisy["rms_relative"] < 0.06),
        ("2× larger reference box-averaged down", big["rms"] == 0 and big["pixels_compared"] == same["pixels_compared"]),
    ]
    for name, good in checks:
        print(f"{'ok    ' if good else 'FAILED'} {name}")
    failed = sum(not g for _, g in checks)
    print(f"{len(checks) - failed} passed, {failed} failed")
    return failed == 0


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("ours", nargs="?")
    ap.add_argument("ref", nargs="?")
    ap.add_argument("--also", action="append", default=[], help="another cube to compare (repeatable)")
    ap.add_argument("--t0-ns", type=float)
    ap.add_argument("--bin-ns", type=float)
    ap.add_argument("--json", help="write the metrics here")
    ap.add_argument("--self-test", action="store_true")
    a = ap.parse_args(argv)
    if a.self_test:
        sys.exit(0 if self_test() else 1)
    if not a.ours or not a.ref:
        ap.error("give OURS.npy and REF.npy (or --self-test)")
    ref, t0, dt, clock = load(a.ref, a.t0_ns, a.bin_ns)
    results = {}
    for path in [a.ours] + a.also:
        cube, t0c, dtc, clockc = load(path, a.t0_ns, a.bin_ns)
        if abs(t0c - t0) > 1e-9 or abs(dtc - dt) > 1e-9 * dt or "?" not in (clock, clockc) and clock != clockc:
            raise SystemExit(f"{path}: times (t0 {t0c} ns, dt {dtc} ns, {clockc} clock) differ from "
                             f"the reference's (t0 {t0} ns, dt {dt} ns, {clock} clock)")
        results[path] = compare(cube, ref, t0, dt)
        print(report(path, results[path]))
    if a.json:
        Path(a.json).write_text(json.dumps({"reference": a.ref, "clock": clock, "results": results}, indent=2) + "\n")


if __name__ == "__main__":
    main()
