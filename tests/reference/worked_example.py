#!/usr/bin/env python3
"""Independent cross-check of the spec's worked example, sharing no code with the Rust crate.

Computes R* by bisection, the 25 candidate centroids by numeric integration over vertical
chords, and the optimal hover points for both visiting orders by a layered DP, with the
defaults of shared/spec/model.md. Prints both totals and fails if they drift from the values
the Rust tests pin (6021.5404 s and 7181.968 s; the spec rounds them to 6021.53 / 7181.93).
The same for the spec's mission in progress (UAV at (1500, 500) with B = 15 packets aged
A = 3000 s in all: 11994.20 s, the other order 12616.84 s).
"""
import math

H, A, B, FC, C = 100.0, 12.08, 0.11, 2e9, 3e8
SPEED, TAU, L_DATA, BANDWIDTH = 15.0, 0.1, 5e6, 1e6


def snr_db(r):
    d = math.hypot(H, r)
    theta = math.degrees(math.atan2(H, r))
    p_los = 1 / (1 + A * math.exp(-B * (theta - A)))
    loss = 20 * math.log10(4 * math.pi * FC * d / C) + p_los * 1 + (1 - p_los) * 20
    return 20 - (-110) - loss


def rate(r):
    return BANDWIDTH * math.log2(1 + 10 ** (snr_db(r) / 10))


lo, hi = 0.0, 1000.0
for _ in range(200):
    mid = (lo + hi) / 2
    lo, hi = (mid, hi) if snr_db(mid) >= 20 else (lo, mid)
R = lo

SIDE = 2 * R / 5
STEPS = 4000
centroids = []
for row in range(5):
    for col in range(5):
        x0, y0 = -R + col * SIDE, -R + row * SIDE
        area = mx = my = 0.0
        for i in range(STEPS):
            x = x0 + (i + 0.5) / STEPS * SIDE
            s = math.sqrt(max(R * R - x * x, 0.0))
            bottom, top = max(y0, -s), min(y0 + SIDE, s)
            if top > bottom:
                area += top - bottom
                mx += x * (top - bottom)
                my += (top * top - bottom * bottom) / 2
        centroids.append((mx / area, my / area))

HEADS = [(1000.0, 0.0, 10), (1000.0, 1000.0, 20), (0.0, 1000.0, 30)]


def best_total_aoi(order, uav=(0.0, 0.0), on_board=0, age_on_board=0.0):
    packets = on_board
    hx, hy, _ = HEADS[order[0]]
    arrive = [on_board * math.dist(uav, (hx + cx, hy + cy)) / SPEED for cx, cy in centroids]
    for step, cluster in enumerate(order):
        hx, hy, n = HEADS[cluster]
        packets += n
        points = [(hx + cx, hy + cy) for cx, cy in centroids]
        hover = [n * TAU + n * L_DATA / rate(math.hypot(cx, cy)) for cx, cy in centroids]
        if step + 1 < len(order):
            nx, ny, _ = HEADS[order[step + 1]]
            targets = [(nx + cx, ny + cy) for cx, cy in centroids]
        else:
            targets = [(0.0, 0.0)]
        arrive = [
            min(arrive[p] + packets * (hover[p] + math.dist(points[p], t) / SPEED) for p in range(25))
            for t in targets
        ]
    return age_on_board + arrive[0] - TAU * sum(n * (n - 1) / 2 for _, _, n in HEADS)


forward, reverse = best_total_aoi([0, 1, 2]), best_total_aoi([2, 1, 0])
print(f"R* = {R:.4f} m, optimum {forward:.4f} s, reverse {reverse:.4f} s")
assert abs(R - 440.5606) < 1e-3
assert abs(forward - 6021.5404) < 2e-3, forward
assert abs(reverse - 7181.968) < 2e-3, reverse

in_flight = dict(uav=(1500.0, 500.0), on_board=15, age_on_board=3000.0)
mid, mid_other = best_total_aoi([0, 1, 2], **in_flight), best_total_aoi([1, 0, 2], **in_flight)
print(f"in flight: optimum {mid:.4f} s, order (1000,1000) first {mid_other:.4f} s")
assert abs(mid - 11994.20) < 0.05, mid
assert abs(mid_other - 12616.84) < 0.05, mid_other
