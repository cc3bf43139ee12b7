#!/usr/bin/env python3
"""Write the five DCT scenario inputs (models/data/dct_*.csv) for models/dct.spool.

Each file has the columns time (s), p_ref[1], p_ref[2] (clutch pressure references, Pa),
slip[1], slip[2] (slip speeds, driving minus driven, rad/s, >= 0) and v (air speed over the
housing, the vehicle's speed magnitude, m/s), linear between rows. The profiles are defined
here, not measured (the paper gives none): docs/library.md, "DCT scenarios", lists them.
Run: python3 models/data/make_dct_scenarios.py (from the repository root).
"""
import os

BAR = 1e5
KMH = 1 / 3.6
END = 180.0                       # each scenario: 3 minutes


class Profile:
    """Piecewise-linear breakpoints per signal; sampled on the union of breakpoints."""

    def __init__(self, names):
        self.pts = {n: [] for n in names}

    def add(self, name, t, val):
        self.pts[name].append((round(t, 6), val))

    def value(self, name, t):
        p = sorted(self.pts[name])
        if t <= p[0][0]:
            return p[0][1]
        for (t0, v0), (t1, v1) in zip(p, p[1:]):
            if t0 <= t <= t1:
                return v0 if t1 == t0 else v0 + (v1 - v0) * (t - t0) / (t1 - t0)
        return p[-1][1]

    def write(self, path):
        times = sorted({t for pts in self.pts.values() for t, _ in pts} | {0.0, END})
        cols = ["p_ref[1]", "p_ref[2]", "slip[1]", "slip[2]", "v"]
        with open(path, "w") as f:
            f.write("time," + ",".join(cols) + "\n")
            for t in times:
                f.write("%.6g," % t + ",".join("%.9g" % self.value(c, t) for c in cols) + "\n")


def new():
    return Profile(["p_ref[1]", "p_ref[2]", "slip[1]", "slip[2]", "v"])


def handling():
    """Cornering-accelerating laps: speed 50..110 km/h in 12 s cycles, a shift every 3 s
    alternating the clutches: the oncoming clutch fills 0 -> 9 bar in 0.15 s and slips from
    60 rad/s to 0 in 0.4 s; the offgoing one releases 9 -> 0 bar in 0.15 s."""
    p = new()
    p.add("p_ref[1]", 0, 9 * BAR); p.add("p_ref[2]", 0, 0)
    p.add("slip[1]", 0, 0); p.add("slip[2]", 0, 0)
    on = 1
    t = 3.0
    while t < END - 1:
        off, on = on, 3 - on
        p.add("p_ref[%d]" % on, t, 0); p.add("p_ref[%d]" % on, t + 0.15, 9 * BAR)
        p.add("p_ref[%d]" % off, t, 9 * BAR); p.add("p_ref[%d]" % off, t + 0.15, 0)
        p.add("slip[%d]" % on, t, 0); p.add("slip[%d]" % on, t + 0.05, 60)
        p.add("slip[%d]" % on, t + 0.45, 0)
        t += 3.0
    c = 0.0
    while c <= END:
        p.add("v", c, 50 * KMH); p.add("v", c + 8, 110 * KMH)
        c += 12.0
    return p


def thrust_first():
    """Consecutive race starts in 1st every 36 s: clutch 1 fills to 8 bar in 0.3 s and slips
    from 250 rad/s to 0 in 2.5 s, stays locked at 8 bar while the car reaches 100 km/h
    (8.5 s), is released (coast and brake to rest by 25 s), rest until the next start."""
    p = new()
    p.add("p_ref[2]", 0, 0); p.add("slip[2]", 0, 0)
    p.add("p_ref[1]", 0, 0); p.add("slip[1]", 0, 0); p.add("v", 0, 0)
    t = 1.0
    while t < END - 30:
        p.add("p_ref[1]", t, 0); p.add("p_ref[1]", t + 0.3, 8 * BAR)
        p.add("p_ref[1]", t + 8.5, 8 * BAR); p.add("p_ref[1]", t + 8.8, 0)
        p.add("slip[1]", t, 0); p.add("slip[1]", t + 0.1, 250); p.add("slip[1]", t + 2.6, 0)
        p.add("v", t, 0); p.add("v", t + 8.5, 100 * KMH); p.add("v", t + 25, 0)
        t += 36.0
    return p


def reverse_pull_away():
    """Consecutive pull-aways in reverse every 22 s on clutch 2: fill to 6 bar in 0.3 s,
    slip from 150 rad/s to 0 in 1.5 s, 15 km/h reached in 3 s and held 4 s, stop by 10 s,
    clutch released at 9 s."""
    p = new()
    p.add("p_ref[1]", 0, 0); p.add("slip[1]", 0, 0)
    p.add("p_ref[2]", 0, 0); p.add("slip[2]", 0, 0); p.add("v", 0, 0)
    t = 1.0
    while t < END - 12:
        p.add("p_ref[2]", t, 0); p.add("p_ref[2]", t + 0.3, 6 * BAR)
        p.add("p_ref[2]", t + 9, 6 * BAR); p.add("p_ref[2]", t + 9.3, 0)
        p.add("slip[2]", t, 0); p.add("slip[2]", t + 0.1, 150); p.add("slip[2]", t + 1.6, 0)
        p.add("v", t, 0); p.add("v", t + 3, 15 * KMH); p.add("v", t + 7, 15 * KMH); p.add("v", t + 10, 0)
        t += 22.0
    return p


def constant(speed_kmh, clutch, bar):
    """Steady drive: clutch `clutch` at `bar` (its capacity is the transmitted torque) with a
    2 rad/s micro-slip (assumed slip control, about 20 rpm), the other open."""
    p = new()
    other = 3 - clutch
    p.add("p_ref[%d]" % clutch, 0, 0); p.add("p_ref[%d]" % clutch, 0.5, bar * BAR)
    p.add("p_ref[%d]" % other, 0, 0)
    p.add("slip[%d]" % clutch, 0, 0); p.add("slip[%d]" % clutch, 0.5, 2.0)
    p.add("slip[%d]" % other, 0, 0)
    p.add("v", 0, speed_kmh * KMH)
    return p


if __name__ == "__main__":
    here = os.path.dirname(os.path.abspath(__file__))
    for name, prof in [("handling", handling()), ("thrust_first", thrust_first()),
                       ("reverse", reverse_pull_away()),
                       ("const55", constant(55, 1, 2.2)),      # about 60 N*m at 55 km/h
                       ("const240", constant(240, 1, 6.5))]:   # about 270 N*m at 240 km/h
        prof.write(os.path.join(here, "dct_%s.csv" % name))
