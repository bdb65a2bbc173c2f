# The study's plug-in series hybrid (docs/vehicles.md): an 84 kW improved SI genset (E85) on a 75 / 41 kW
# generator, a 100 kW / 320 N·m motor through 7.05:1, a 7.1 kWh power battery charged from the grid:
# charge depleting from 90 % SOC down to the CS floor of 10 % (5.7 kWh usable), then charge
# sustaining above it.
name: series-phev
description: 1692 kg plug-in series hybrid, 84 kW E85 genset, 75/41 kW generator, 100 kW motor, 7.1 kWh power battery (5.7 kWh usable)
architecture: series
plug_in: true
glider:
  mass_kg: 1692.0
  gvwr_kg: 2000.0
  cda_m2: 0.75
  crr: 0.009
  f_rot: 1.04
  wheel_radius_m: 0.32
driver:
  kp: 250.0
  ki: 10.0
  kd: 0.05
  feedforward_pct_per_m_per_s2: 25.0
  preview_s: 1.0
brakes:
  max_decel_g: 0.9
accessory_w: 600.0
charger_eff: 0.87
engine:                  # improved SI (E85), the 1.8 L base curve scaled 0.84: 84 kW, 143 N·m, 1.512 L
  model: torque_speed
  fuel: E85
  peak_torque_nm: 170.0
  peak_torque_rpm: 3800.0
  peak_power_kw: 100.0
  peak_power_rpm: 6000.0
  redline_rpm: 6500.0
  idle_rpm: 800.0
  displacement_l: 1.8
  idle_torque_fraction: 0.6
  scale: 0.84
  eta_ind: 0.440
  fmep0_kpa: 140.0
  peak_eff: 0.385
  bmep_peak_eff_kpa: 960.0
  idle_fuel_ref_g_per_s: 0.15
  idle_fuel_ref_displacement_l: 1.512
  calibration: none      # the E85 family needs none (docs/calibration.md)
generator:
  torque_max_nm: 240.0
  power_max_kw: 75.0
  speed_max_rad_per_s: 838.0
  loss_k_c: 0.12
  loss_k_i: 0.01
  loss_k_w: 1.2e-5
  loss_c_w: 600.0
  loss_torque_ref_nm: 300.0
  loss_speed_ref_rad_per_s: 838.0
  continuous_power_kw: 41.0
motor:                   # 100 kW @ 3000 rpm (100 kW / 320 N·m = 312 rad/s)
  torque_max_nm: 320.0
  power_max_kw: 100.0
  speed_max_rad_per_s: 838.0
  loss_k_c: 0.12
  loss_k_i: 0.01
  loss_k_w: 1.2e-5
  loss_c_w: 600.0
  loss_torque_ref_nm: 300.0
  loss_speed_ref_rad_per_s: 838.0
  continuous_power_kw: null
reducer:
  ratio: 7.05
  loss_torque_fraction: 0.012
battery:
  battery_class: power   # 95 kg of cells: 7.1 kWh, 114 kW
  cell_mass_kg: 95.0
  ess_mass_kg: 109.0
  energy_kwh: 7.1
  power_kw: 114.0
  # 5.7 kWh usable (thesis Table 7-3; docs/vehicles.md: "CD from 90 %, CS floor 10 %"): 0.80 × 7.1 kWh
  # = 5.68 kWh. CD runs from the top of the window (docs/models.md §9), so soc_max is the CD start, 90 %,
  # down to the CS floor (10 %, the strategy's soc_on below); the BMS's hard floor is 5 points
  # lower, so at the CS floor the battery can still help the genset.
  soc_max: 0.90
  soc_min: 0.05
  initial_soc: 0.90      # `hil run`: a charged car, at the CD start (`hil table` sets each procedure's start)
  voc_v: 350.0
  r_int_ohm_kwh: 1.2
hvsc:
  regen_fraction: 0.85
  regen_cutoff_kph: 3.0
  regen_full_kph: 8.0
  strategy: thermostatic # or load_following (docs/models.md §11)
  genset:
    soc_on: 0.10         # the CS floor: thermostatic on at or below; load-following SOC_min
    soc_off: 0.30        # thermostatic: off above (a CS band of 1.4 kWh)
    soc_target: 0.15
    soc_gain_kw_per_pct: 4.0
    min_power_kw: 10.0
    min_on_s: 30.0
    min_off_s: 30.0
    assist_hold_s: 120.0 # the battery "cannot meet the demand" for 2 min after it last could not
    shortfall_assist: false  # the shortfall rule (beyond docs/models.md §11): not needed, 114 kW battery for a 100 kW motor
