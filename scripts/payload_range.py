"""Issue 21's payload range on the shipped scenarios (10 s at 1 kHz, perfect sensor), the table of
docs/sensors.md: python scripts/payload_range.py"""
import numpy as np, rac
print("| scenario | payload [kg] | max e [mm] | max e [deg] | weighed at 9 s [kg] | tip-block prior hit (PROJECTED) |")
print("|---|---:|---:|---:|---:|---|")
for name, rated in (("panda_payload", 3.0), ("ur5_pose", 5.0)):
    for m in (0.3, 0.5, 1.0, 2.0, rated, 1.2 * rated):
        sc = rac.scenario(name)
        sc.payload.mass = m
        r = rac.simulate(sc)
        mt = r.metrics()
        proj = bool(np.bitwise_or.reduce(np.asarray(r.status)) & rac._core.status.PROJECTED)
        print(f"| {name} | {m:.1f} | {mt['max_e_mm']:.3f} | {mt['max_e_deg']:.3f} | {mt['payload_mass_9s']:.3f} | {'yes' if proj else 'no'} |")
