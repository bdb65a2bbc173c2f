# The base glider of the study (docs/models.md §1): no powertrain. Its table is the
# backward wheel energy of each cycle; a forward run moves it over CAN with an
# ideal wheel actuator (MCU node, lossless, force as requested) and friction
# brakes, under the PID driver.
name: glider
description: 1500 kg base glider, ideal lossless actuator
architecture: glider
glider:
  mass_kg: 1500.0        # test mass
  gvwr_kg: 2000.0
  cda_m2: 0.75
  crr: 0.009
  f_rot: 1.04            # rotating-inertia factor
  wheel_radius_m: 0.32   # fixed by 94 rpm/mph at 7.05:1 (docs/models.md §4)
driver:                  # docs/models.md §7 reference gains, per m/s of speed error
  kp: 250.0
  ki: 10.0
  kd: 0.05
  # The feed-forward every car's driver has (bev.yaml; allowed by docs/models.md §7): without it
  # diesel-78kw misses the US06 trace (2.01 mph at 578 s) and conv-84kw 34 samples (2.23 mph).
  feedforward_pct_per_m_per_s2: 25.0
  preview_s: 1.0
brakes:
  max_decel_g: 0.9       # full brake pedal = 0.9 g at test mass
ideal_drive:
  max_force_n: 8000.0    # ideal actuator limit at the wheels (US06 peak is 6.0 kN)
