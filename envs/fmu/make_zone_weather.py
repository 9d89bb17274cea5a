#!/usr/bin/python3
"""Writes envs/fmu/zone_weather.csv, the boundary file of the heat-pump zone FMU
(envs/fmu/ZONE.md): 120 days of a heating season from 1 November, hourly, in the FMU's time
(seconds from the file's start). Synthetic and reproducible (a fixed seed):
- T_out: a seasonal mean that dips to its coldest in mid-January, a daily swing of 4 K
  (coldest at 05:00, warmest at 15:00), and weather fronts (a first-order autoregression
  with a standard deviation of 3.5 K and a correlation time of about 30 hours);
- solar: on the glazing, a bell from 08:00 to 16:00 whose peak (up to 450 W/m2 in midwinter,
  rising into March) each day's cloud cover scales;
- price: a time-of-use tariff, 0.18 EUR/kWh from 22:00 to 06:00, 0.30 by day and 0.42 from
  17:00 to 20:00;
- occupied: 1 from 06:00 to 22:00 (a home's waking hours), else 0.

Usage: make_zone_weather.py [OUT.csv]
"""
import math
import random
import sys

DAYS = 120


def main():
    out = sys.argv[1] if len(sys.argv) > 1 else "envs/fmu/zone_weather.csv"
    rng = random.Random(20261225)
    front = 0.0
    rho = math.exp(-1.0 / 30.0)
    clouds = [rng.uniform(0.15, 1.0) for _ in range(DAYS + 1)]
    with open(out, "w") as f:
        f.write("time,T_out,solar,price,occupied\n")
        for k in range(DAYS * 24 + 1):
            day, hour = divmod(k, 24)
            season = 6.0 - 5.0 * math.sin(math.pi * min(day, 120) / 120.0)  # 6 degC in November, 1 in mid-January
            daily = -2.0 * math.cos(2 * math.pi * (hour - 5) / 20.0) if 5 <= hour <= 15 else (
                2.0 - 4.0 * ((hour - 15) % 24) / 14.0)
            front = rho * front + math.sqrt(1 - rho * rho) * rng.gauss(0.0, 3.5)
            t_out = season + daily + front
            peak = (300.0 + 150.0 * abs(day - 60) / 60.0) * clouds[day]
            solar = peak * math.sin(math.pi * (hour - 8) / 8.0) if 8 <= hour <= 16 else 0.0
            price = 0.18 if hour >= 22 or hour < 6 else (0.42 if 17 <= hour < 20 else 0.30)
            occupied = 1 if 6 <= hour < 22 else 0
            f.write(f"{k * 3600},{t_out:.3f},{max(0.0, solar):.1f},{price:.2f},{occupied}\n")


if __name__ == "__main__":
    main()
