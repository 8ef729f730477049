"""Issue 21's payload range on the shipped scenarios (10 s at 1 kHz, perfect sensor), the table of
docs/sensors.md: python scripts/payload_range.py"""
import math

import rac

print("| scenario | payload [kg] | max e [mm] | max e [deg] | weighed at 9 s [kg] | prior exceeded at [s] |")
print("|---|---:|---:|---:|---:|---:|")
for name, rated in (("panda_payload", 3.0), ("ur5_pose", 5.0)):
    for m in (0.3, 0.5, 1.0, 2.0, rated, 1.2 * rated):
        sc = rac.scenario(name)
        sc.payload.mass = m
        mt = rac.simulate(sc).metrics()
        pe = mt["prior_exceeded_s"]
        weighed = f"{mt['payload_mass_9s']:.3f}" if sc.identify else "(no identifier)"
        flag = "-" if math.isnan(pe) else f"{pe:.3f}"
        print(f"| {name} | {m:.1f} | {mt['max_e_mm']:.3f} | {mt['max_e_deg']:.3f} | {weighed} | {flag} |")
