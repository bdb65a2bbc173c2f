# The study's battery-electric car (docs/vehicles.md): 2000 kg (GVWR) test mass, one 97 kW / 310 Nm
# machine through a 7.05:1 single speed, a 65.5 kWh energy battery used from 95 % to 10 % SOC.
# Regenerative braking takes 85 % of the brake demand first; friction the rest.
name: bev
description: 2000 kg battery-electric, 97 kW @ 3000 rpm / 310 Nm motor, 7.05:1, 65.5 kWh energy battery
architecture: electric
glider:
  mass_kg: 2000.0        # test mass = GVWR (docs/vehicles.md)
  gvwr_kg: 2000.0
  cda_m2: 0.75
  crr: 0.009
  f_rot: 1.04
  wheel_radius_m: 0.32   # fixed by 94 rpm/mph at 7.05:1 (docs/models.md §4)
driver:                  # docs/models.md §7 reference gains, per m/s of speed error
  kp: 250.0
  ki: 10.0
  kd: 0.05
  # Feed-forward on the cycle's next-second acceleration (allowed by docs/models.md §7): at 2000 kg the
  # US06 asks more than the motor can give for 4 s (at 10, 49, 299 and 577 s; up to 56 N·m short,
  # backward), so the pedal must be full before the error builds; without it the car falls
  # 2.08 mph behind at 50 s (12 trace misses), with it at most 1.28 mph.
  feedforward_pct_per_m_per_s2: 25.0
  preview_s: 1.0
brakes:
  max_decel_g: 0.9       # full brake pedal = 0.9 g at test mass
accessory_w: 600.0       # DC/DC load on the battery, constant, at standstill too (docs/models.md §6)
charger_eff: 0.87        # grid AC → battery DC
motor:                   # torque-speed machine, UQM 125 loss map scaled by T_max (docs/models.md §5)
  torque_max_nm: 310.0
  power_max_kw: 97.0     # base speed 97 kW / 310 Nm = 313 rad/s = 2988 rpm ("97 kW @ 3000 rpm")
  speed_max_rad_per_s: 838.0   # the reference machine's; "other machines change T_max only"
  loss_k_c: 0.12
  loss_k_i: 0.01
  loss_k_w: 1.2e-5
  loss_c_w: 600.0        # standby loss, whenever the inverter is enabled
  loss_torque_ref_nm: 300.0
  loss_speed_ref_rad_per_s: 838.0
  continuous_power_kw: null    # no continuous rating published: gradeability uses the peak curve
reducer:
  ratio: 7.05
  loss_torque_fraction: 0.012  # constant drag, 1.2 % of the motor's maximum torque (3.72 N·m)
battery:
  battery_class: energy  # 120 Wh/kg, 400 W/kg: 540 kg of cells size to 64.8 kWh, 216 kW
  cell_mass_kg: 540.0
  ess_mass_kg: 625.0
  energy_kwh: 65.5       # the rating docs/vehicles.md states (usable 95 %→10 %: 55.7 kWh)
  power_kw: 218.0
  soc_max: 0.95
  soc_min: 0.10
  initial_soc: 0.95      # runs start at the top of the window
  voc_v: 350.0
  r_int_ohm_kwh: 1.2     # R_int = 1.2 Ω·kWh / 65.5 kWh = 18.3 mΩ
hvsc:
  regen_fraction: 0.85   # the motor takes 85 % of the brake demand first (within MCU and BMS limits)
  regen_cutoff_kph: 3.0  # no regeneration at or below 3 km/h (the machine's losses exceed the recovery) ...
  regen_full_kph: 8.0    # ... fading in linearly to the full share at 8 km/h
