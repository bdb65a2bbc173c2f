# The study's series hybrid (docs/vehicles.md): a 100 kW base SI genset (1.8 L, E10) on a 75 / 41 kW
# generator feeds the bus; an 80 kW / 255 N·m motor drives the wheels through 7.05:1; a 3.1 kWh
# power battery is held charge sustaining between 40 % and 80 % SOC by the thermostatic strategy.
name: series-base
description: 1633 kg series hybrid, 100 kW E10 genset, 75/41 kW generator, 80 kW motor, 3.1 kWh power battery, CS
architecture: series
glider:
  mass_kg: 1633.0
  gvwr_kg: 2000.0
  cda_m2: 0.75
  crr: 0.009
  f_rot: 1.04
  wheel_radius_m: 0.32   # fixed by 94 rpm/mph at 7.05:1 (docs/models.md §4)
driver:                  # docs/models.md §7 gains; the feed-forward the electric car uses (bev.yaml)
  kp: 250.0
  ki: 10.0
  kd: 0.05
  feedforward_pct_per_m_per_s2: 25.0
  preview_s: 1.0
brakes:
  max_decel_g: 0.9
accessory_w: 600.0       # DC/DC load on the battery, constant, at standstill too
engine:                  # 1.8 L base SI, E10, on the genset shaft (no accessory load: that is on the DC bus)
  model: torque_speed
  fuel: E10
  peak_torque_nm: 170.0
  peak_torque_rpm: 3800.0
  peak_power_kw: 100.0
  peak_power_rpm: 6000.0
  redline_rpm: 6500.0
  idle_rpm: 800.0
  displacement_l: 1.8
  idle_torque_fraction: 0.6
  scale: 1.0
  eta_ind: 0.400
  fmep0_kpa: 145.0
  peak_eff: 0.350
  bmep_peak_eff_kpa: 1000.0
  idle_fuel_ref_g_per_s: 0.15        # near-zero output: the study's idle rate, scaled with displacement
  idle_fuel_ref_displacement_l: 1.512
  calibration: e10_si    # the E10 SI family calibration (docs/calibration.md); none = equations as published
generator:               # the §5 machine with T_max 240 N·m: UQM 125 loss map scaled ×0.8
  torque_max_nm: 240.0
  power_max_kw: 75.0
  speed_max_rad_per_s: 838.0
  loss_k_c: 0.12
  loss_k_i: 0.01
  loss_k_w: 1.2e-5
  loss_c_w: 600.0
  loss_torque_ref_nm: 300.0
  loss_speed_ref_rad_per_s: 838.0
  continuous_power_kw: 41.0    # the genset's shaft power for long runs (docs/models.md §10, §11)
motor:                   # 80 kW @ 3000 rpm (80 kW / 255 N·m = 314 rad/s), UQM 125 loss map scaled ×0.85
  torque_max_nm: 255.0
  power_max_kw: 80.0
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
  battery_class: power   # 75 Wh/kg, 1200 W/kg: 42 kg of cells size to 3.15 kWh, 50.4 kW
  cell_mass_kg: 42.0
  ess_mass_kg: 50.0
  energy_kwh: 3.1
  power_kw: 50.0
  # The BMS's hard window is 5 points wider than the CS band of docs/vehicles.md (80 % → 40 %, 1.2 kWh,
  # the strategy's band below): at the band's floor the battery can still help the genset.
  soc_max: 0.85
  soc_min: 0.35
  initial_soc: 0.60      # `hil run`: mid-band (`hil table` iterates it until charge balanced)
  voc_v: 350.0
  r_int_ohm_kwh: 1.2     # R_int = 1.2 Ω·kWh / 3.1 kWh = 0.387 Ω
hvsc:
  regen_fraction: 0.85
  regen_cutoff_kph: 3.0
  regen_full_kph: 8.0
  strategy: thermostatic # or load_following (docs/models.md §11)
  genset:
    soc_on: 0.40         # thermostatic: on at or below; load-following: SOC_min
    soc_off: 0.80        # thermostatic: off above
    soc_target: 0.45     # load-following: below SOC_min, charge toward this ...
    soc_gain_kw_per_pct: 4.0   # ... at 4 kW per SOC point (20 kW at SOC_min)
    min_power_kw: 10.0
    min_on_s: 30.0
    min_off_s: 30.0
    assist_hold_s: 120.0 # the battery "cannot meet the demand" for 2 min after it last could not
    # The study's remedy on the US06 (thesis 7.1): "the US06 case experiences moments of high power
    # demand unable to be supplied solely by the battery ... the issue is resolved by restricting the
    # allowable SOC window to be ±3 % as opposed to the 20 % as for the other cycles" (docs/models.md §11
    # (rev.)): ±3 points around the middle of the 80 % → 40 % band (±20 points around 60 %).
    # The band alone does not follow the US06 on this bench (charge balanced: 4.8 mph behind, 958
    # samples outside 2 mph: above 63 % the genset stops while the motor asks for more than the
    # battery's 50 kW), so on the US06 the shortfall rule stays on; `hil validate` reports the band
    # alone and the rule alone beside it (validation_variants; docs/validation_notes.md).
    bands:
      us06: {soc_on: 0.57, soc_off: 0.63, shortfall_assist: true}
    shortfall_assist: false  # the shortfall rule (beyond §11; ecus/hvsc/genset_strategy.py): off elsewhere
