# The study's plug-in parallel-through-the-road hybrid (docs/vehicles.md, Parallel): an 84 kW improved SI
# engine (E85) and the GM 6T30 six-speed on the front axle, a 100 kW / 320 N·m machine through 7.05:1
# on the rear axle, a 7.1 kWh power battery charged from the grid: charge depleting from 95 % SOC to
# the CS floor of 10 %, then charge sustaining; HVSC modes 1-5 (docs/models.md §11).
name: pttr-phev
description: 1692 kg plug-in parallel through-the-road hybrid, 84 kW E85 engine + 6-speed front, 100 kW motor rear, 7.1 kWh battery
architecture: parallel
plug_in: true
glider:
  mass_kg: 1692.0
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
motor:                   # rear axle: 100 kW, 320 N·m (base speed 312 rad/s), UQM 125 loss map scaled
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
reducer:                 # rear axle single speed
  ratio: 7.05
  loss_torque_fraction: 0.012
battery:
  battery_class: power   # 95 kg of cells / 109 kg ESS: 7.1 kWh, 114 kW (docs/vehicles.md, as series-phev)
  cell_mass_kg: 95.0
  ess_mass_kg: 109.0
  energy_kwh: 7.1
  power_kw: 114.0
  # CD from the top of the window (95 %) to the CS floor (10 %, parallel.soc_low below); the BMS's
  # hard floor is 5 points lower, so at the CS floor the battery can still help the engine (as series-phev).
  soc_max: 0.95
  soc_min: 0.05
  initial_soc: 0.95      # `hil run`: a charged car (`hil table` sets the start of each procedure)
  voc_v: 350.0
  r_int_ohm_kwh: 1.2
hvsc:                    # regenerative braking (rear machine first, friction the rest)
  regen_fraction: 0.85
  regen_cutoff_kph: 3.0
  regen_full_kph: 8.0
parallel:
  coupling: rear_axle
  strategy: five_modes         # docs/models.md §11 rev. (demand_assist and ecms: validation variants)
  # No high-demand state: "a high demand state is not required because the larger motor size and
  # capability. This allows the engine to either operate completely along the BSFC line, or be turned
  # off." (9.3.1); also in CD: "the engine is only used in charge sustaining mode" (9.3). So no
  # threshold: modes 3/4 only where the machine (SOC high) or the line + machine (SOC low) cannot meet
  # the demand, which no drive cycle asks (our choice: the 0-60 mph launch, "5.2 s", needs both).
  high_demand: false
  # Unused with high_demand: false (demand_assist, a validation variant, uses the machine's 100 kW).
  demand_high_kw:
    udds: 100.0
    hwfet: 100.0
    us06: 100.0
  # SOC window of CS with hysteresis: "Once the SOC reaches the upper limit of the SOC window, the
  # engine is shut off until the lower limit of the SOC window is reached." (9.3.1). The lower limit
  # is the CS floor (10 %, "When the SOC reaches the bottom limit of the target SOC, charge sustaining
  # takes over"); the 5-point width is our choice (as series-phev).
  soc_low: 0.10
  soc_high: 0.15
  engine_min_power_kw: 10.0    # docs/models.md §11: never below 10 kW when on
  braking_engine_off_s: 5.0    # "Mode 5 is only engaged if the brake pedal is engaged for a period of longer than 5 seconds"
  # a running engine's demand stays high until 1 kW below the threshold: our choice (the study gives
  # none; without it a demand at the threshold switched the engine every 10 ms on the bus)
  demand_high_hysteresis_kw: 1.0
  # 30 s engine-on timer: the study's 3.8 leaves it out of pttr-hev only "because the motor is not
  # large enough to meet driver demand itself"; this motor is (our reading: the plug-in has one)
  engine_min_on_s: 30.0
