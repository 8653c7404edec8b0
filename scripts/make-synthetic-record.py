#!/usr/bin/env python3
"""Writes scenarios/climates/synthetic-farm-2025.csv, the bundled measured
record: a synthetic but realistic year of hourly mean wind at 10 m over
farmland (local standard time, UTC+1), for skysail's measured-climate tests
and its climate-robustness study. It is not a real station.

What makes it realistic, each with its parameter below:
- speed: a Weibull marginal (shape 1.9) through a Gaussian copula on an
  AR(1) latent process with hour-to-hour correlation 0.96 (wind persists
  for a day or so), a seasonal mean (3.9 m/s in winter, 2.6 m/s in summer)
  and a diurnal cycle peaking at 14:00 (stronger in summer, when the
  afternoon boundary layer mixes momentum down);
- calms: hourly means below 0.4 m/s are written as 0 with direction 0, as
  station records do;
- direction: two regimes, a prevailing west-south-westerly (from 255 deg)
  and a north-easterly (from 60 deg), switching as a Markov chain (the
  westerly lasts about two days, the north-easterly about one), each
  wandering as an AR(1) process with 25 deg standard deviation;
- defects a reader must handle: 24 single hours with an empty speed, one
  two-hour hole (bridged by default) and a three-day outage (10-12 March,
  excluded from sampling by default).

Run it from the repository root: python3 scripts/make-synthetic-record.py
The seed is fixed, so the file is the same every time (Python's random is
the Mersenne Twister, stable across versions).
"""

import datetime
import math
import random

SEED = 20251
OUT = "scenarios/climates/synthetic-farm-2025.csv"
SHAPE = 1.9
RHO = 0.96
CALM_MPS = 0.4


def phi(z):
    return 0.5 * (1.0 + math.erf(z / math.sqrt(2.0)))


def main():
    rng = random.Random(SEED)
    tz = datetime.timezone(datetime.timedelta(hours=1))
    start = datetime.datetime(2025, 1, 1, 0, 0, tzinfo=tz)
    hours = 8760
    missing = set(rng.sample(range(200, hours - 200), 24))
    hole = set(range(5000, 5002))
    outage_start = (datetime.datetime(2025, 3, 10, tzinfo=tz) - start).days * 24
    outage = set(range(outage_start, outage_start + 72))
    gamma = math.gamma(1.0 + 1.0 / SHAPE)
    z = 0.0
    regime = 0
    wander = 0.0
    lines = [
        "# Synthetic hourly wind at 10 m over farmland, 2025, local standard time (UTC+1).",
        "# Not a real station: written by scripts/make-synthetic-record.py (seed 20251),",
        "# which documents the model. Calms are speed 0; empty speeds are missing values.",
        "time,speed_mps,from_deg,note",
    ]
    for h in range(hours):
        t = start + datetime.timedelta(hours=h)
        doy = t.timetuple().tm_yday
        season = math.cos(2.0 * math.pi * (doy - 15) / 365.0)
        z = RHO * z + math.sqrt(1.0 - RHO * RHO) * rng.gauss(0.0, 1.0)
        mean = 3.25 + 0.65 * season
        amplitude = 0.22 - 0.08 * season
        diurnal = 1.0 + amplitude * math.cos(2.0 * math.pi * (t.hour - 14) / 24.0)
        u = min(max(phi(z), 1e-12), 1.0 - 1e-12)
        speed = mean / gamma * (-math.log(1.0 - u)) ** (1.0 / SHAPE) * diurnal
        # Regimes: 0 west-south-westerly, 1 north-easterly.
        if rng.random() < (0.02 if regime == 0 else 0.04):
            regime = 1 - regime
        wander = 0.97 * wander + math.sqrt(1.0 - 0.97**2) * rng.gauss(0.0, 25.0)
        direction = ((255.0 if regime == 0 else 60.0) + wander) % 360.0
        if h in hole or h in outage:
            continue
        stamp = t.strftime("%Y-%m-%dT%H:%M") + "+01:00"
        if h in missing:
            lines.append(f"{stamp},,{round(direction) % 360},logger reset")
            continue
        if speed < CALM_MPS:
            lines.append(f"{stamp},0.0,0,")
        else:
            lines.append(f"{stamp},{speed:.1f},{round(direction) % 360},")
    with open(OUT, "w") as f:
        f.write("\n".join(lines) + "\n")
    print(f"wrote {OUT}: {len(lines) - 4} rows")


if __name__ == "__main__":
    main()
