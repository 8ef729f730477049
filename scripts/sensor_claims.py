"""Issue 21's sensor cases on panda_payload and ur5_pose (10 s at 1 kHz), the table of docs/sensors.md:
python scripts/sensor_claims.py"""
import math

import rac

ENC = 2 * math.pi / 2**20
JOINT = dict(q_noise_std=1e-5, qd_noise_std=1e-3, encoder_resolution=ENC, delay_samples=1)
CASES = [
    ("perfect sensor", {}),
    ("joint noise 1e-5 rad, 1e-3 rad/s, encoder 2pi/2^20, 1 sample delay (observer, the default)", JOINT),
    ("the same, the two filters (estimator='filter')", dict(JOINT, estimator="filter")),
    ("tip noise 0.05 mm", dict(x_noise_std=5e-5)),
    ("2 samples delay", dict(delay_samples=2)),
]
print("| scenario | sensor | max e [mm] | max e [deg] | chattering [N m/sample] | payload at 9 s [kg] |")
print("|---|---|---:|---:|---:|---:|")
for name in ("panda_payload", "ur5_pose"):
    for label, kw in CASES:
        sc = rac.scenario(name)
        sc.sensor = rac.Sensor(**kw)
        m = rac.simulate(sc).metrics()
        weighed = f"{m['payload_mass_9s']:.3f} of {m['payload_mass_true']:.2f}" if sc.identify else "(no identifier)"
        print(f"| {name} | {label} | {m['max_e_mm']:.3f} | {m['max_e_deg']:.3f} | {m['chattering']:.4f} | "
              f"{weighed} |")
