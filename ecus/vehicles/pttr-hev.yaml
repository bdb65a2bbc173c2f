# The study's parallel-through-the-road hybrid (docs/vehicles.md, Parallel): an 84 kW improved SI engine
# (E85) and the GM 6T30 six-speed on the front axle, a 27 kW / 130 N·m machine through 7.05:1 on the
# rear axle, a 2.8 kWh power battery; charge sustaining, HVSC modes 1-5 (docs/models.md §11).
name: pttr-hev
description: 1550 kg parallel through-the-road hybrid, 84 kW E85 engine + 6-speed front, 27 kW motor rear, 2.8 kWh battery, CS
architecture: parallel
glider:
  mass_kg: 1550.0
  gvwr_kg: 2000.0
  cda_m2: 0.75
  crr: 0.009
  f_rot: 1.04
  wheel_radius_m: 0.32   # fixed by 94 rpm/mph at 7.05:1 (docs/models.md §4)
driver:                  # docs/models.md §7 gains; the feed-forward of the electrified cars (bev.yaml)
  kp: 250.0
  ki: 10.0
  kd: 0.05
  feedforward_pct_per_m_per_s2: 25.0
  preview_s: 1.0
brakes:
  max_decel_g: 0.9
accessory_w: 600.0       # DC/DC load on the battery, constant, at standstill too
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
  idle_fuel_ref_g_per_s: 0.15        # near-zero output: the study's idle rate, scaled with displacement
  idle_fuel_ref_displacement_l: 1.512
  calibration: none      # the E85 family needs none (docs/calibration.md): the equations as published
gearbox:                 # GM 6T30, front axle
  ratios: [4.58, 2.96, 1.91, 1.44, 1.00, 0.74]
  final_drive: 3.87
  shift_mph:             # upshift into gears 2..6 (docs/models.md §4)
    udds: [10.0, 20.0, 30.0, 40.0, 50.0]
    hwfet: [5.0, 15.0, 25.0, 35.0, 45.0]
    us06: [15.0, 30.0, 45.0, 55.0, 60.0]
    acceleration: [25.0, 42.0, 65.0, 87.0, 89.0]
  driveline:
    model: torque_speed
motor:                   # rear axle: 27 kW, 130 N·m (base speed 208 rad/s), UQM 125 loss map scaled
  torque_max_nm: 130.0
  power_max_kw: 27.0
  speed_max_rad_per_s: 838.0
  loss_k_c: 0.12
  loss_k_i: 0.01
  loss_k_w: 1.2e-5
  loss_c_w: 600.0
  loss_torque_ref_nm: 300.0
  loss_speed_ref_rad_per_s: 838.0
  continuous_power_kw: null
reducer:                 # rear axle single speed
  ratio: 7.05
  loss_torque_fraction: 0.012
battery:
  battery_class: power   # 27 kg of cells / 32 kg ESS: 2.8 kWh, 32 kW (docs/vehicles.md)
  cell_mass_kg: 27.0
  ess_mass_kg: 32.0
  energy_kwh: 2.8
  power_kw: 32.0
  soc_max: 0.95          # the window of docs/vehicles.md's parallel rows (95 % → 10 %)
  soc_min: 0.10
  initial_soc: 0.55      # `hil run`: mid-band (`hil table` iterates it until charge balanced)
  voc_v: 350.0
  r_int_ohm_kwh: 1.2
hvsc:                    # regenerative braking (rear machine first, friction the rest)
  regen_fraction: 0.85
  regen_cutoff_kph: 3.0
  regen_full_kph: 8.0
parallel:
  coupling: rear_axle
  strategy: five_modes         # docs/models.md §11 rev. (demand_assist and ecms: validation variants)
  # High-demand wheel power threshold, per cycle: "The power threshold is a value that was iterated to
  # first meet the drive schedule, then most efficiently navigate each drive cycle" (3.8). Chosen by
  # that iteration (tools/pttr_threshold_sweep.py: 0 trace misses first, then the least charge-balanced
  # fuel; every value below had 0 misses). Fuel, Wh/km, by threshold (kW), with the 1 kW hysteresis
  # below (2026-12-18; before it the engine switched every 10 ms at the threshold on the bus):
  #   udds : 5 445.4, 7.5 440.3, 10 426.3, 12.5 409.2, 15 409.7, 20 437.7
  #   hwfet: 10 395.5, 20 390.5, 27 394.1, 40 394.1
  #   us06 : 2.5 574.6, 5 554.7, 10 547.0, 15 566.7, 20 564.0 (lower than the UDDS's, as in 3.8)
  # The demand is also high where "driver demand
  # cannot be met with the engine operating along the minimum BSFC line" (3.8; with SOC high, where the
  # machine alone cannot meet it).
  demand_high_kw:
    udds: 12.5
    hwfet: 20.0
    us06: 10.0
  # SOC low/high with hysteresis, mid-window (the CS band), ±5 points: our choice (the study gives
  # "a certain threshold where the battery can freely discharge", no value)
  soc_low: 0.50
  soc_high: 0.60
  engine_min_power_kw: 10.0    # "when the engine is on, it is acting along the minimum power limit (10 kW)" (3.8)
  braking_engine_off_s: 5.0    # "Mode 5 is only engaged if the brake pedal is engaged for a period of longer than 5 seconds"
  # a running engine's demand stays high until 1 kW below the threshold: our choice (the study gives
  # none; without it a demand at the threshold switched the engine every 10 ms on the bus)
  demand_high_hysteresis_kw: 1.0
  # "the engine does not have a 30 seconds on timer because the motor is not large enough to meet
  # driver demand itself" (3.8, Figure 3-35: this car)
  engine_min_on_s: 0.0
