# The study's belted alternator-starter (BAS) mild hybrid (docs/vehicles.md, Parallel): a 100 kW improved SI
# engine (E85) and the GM 6T30 six-speed, a 16 kW / 61 N·m machine belted to the crankshaft (it turns
# with the engine), a 1.8 kWh power battery; start/stop, small assist, some regen; charge sustaining.
name: parallel-bas
description: 1520 kg belted alternator-starter hybrid, 100 kW E85 engine + 6-speed, 16 kW belted machine, 1.8 kWh battery, CS
architecture: parallel
glider:
  mass_kg: 1520.0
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
engine:                  # improved SI (E85), the 1.8 L base curve: 100 kW, 170 N·m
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
  scale: 1.0
  eta_ind: 0.440
  fmep0_kpa: 140.0
  peak_eff: 0.385
  bmep_peak_eff_kpa: 960.0
  idle_fuel_ref_g_per_s: 0.15        # near-zero output: the study's idle rate, scaled with displacement
  idle_fuel_ref_displacement_l: 1.512
  calibration: none      # the E85 family needs none (docs/calibration.md): the equations as published
gearbox:                 # GM 6T30
  ratios: [4.58, 2.96, 1.91, 1.44, 1.00, 0.74]
  final_drive: 3.87
  shift_mph:             # upshift into gears 2..6 (docs/models.md §4)
    udds: [10.0, 20.0, 30.0, 40.0, 50.0]
    hwfet: [5.0, 15.0, 25.0, 35.0, 45.0]
    us06: [15.0, 30.0, 45.0, 55.0, 60.0]
    acceleration: [25.0, 42.0, 65.0, 87.0, 89.0]
  driveline:
    model: torque_speed
motor:                   # belted: 16 kW, 61 N·m (base speed 262 rad/s), UQM 125 loss map scaled
  torque_max_nm: 61.0
  power_max_kw: 16.0
  speed_max_rad_per_s: 838.0
  loss_k_c: 0.12
  loss_k_i: 0.01
  loss_k_w: 1.2e-5
  loss_c_w: 600.0
  loss_torque_ref_nm: 300.0
  loss_speed_ref_rad_per_s: 838.0
  continuous_power_kw: null
battery:
  battery_class: power   # 15 kg of cells / 18 kg ESS: 1.8 kWh, 18 kW (docs/vehicles.md)
  cell_mass_kg: 15.0
  ess_mass_kg: 18.0
  energy_kwh: 1.8
  power_kw: 18.0
  soc_max: 0.95          # the window of docs/vehicles.md's parallel rows (95 % → 10 %)
  soc_min: 0.10
  initial_soc: 0.55      # `hil run`: mid-band (`hil table` iterates it until charge balanced)
  voc_v: 350.0
  r_int_ohm_kwh: 1.2
hvsc:                    # regenerative braking (the belted machine first while the engine turns, friction the rest)
  regen_fraction: 0.85
  regen_cutoff_kph: 3.0
  regen_full_kph: 8.0
parallel:
  coupling: engine_belt
  # machine turns per engine turn: the largest ratio that keeps the machine within its top speed
  # (838 rad/s) at the engine's redline (6500 rpm = 681 rad/s): 838 / 681 = 1.23
  belt_ratio: 1.23
  strategy: five_modes         # docs/models.md §11 rev., the same code as the PTTR cars (demand_assist: a variant)
  # High-demand wheel power threshold, per cycle: our choice, the machine's peak shaft power (the
  # study's BAS table is held back, so no iteration against it). The demand is also high where the
  # engine on its minimum-BSFC line + the machine cannot meet it (3.8). A belted machine cannot drive
  # alone: below it the engine runs on its line (SOC low, mode 2) or the machine assists first (SOC
  # high, mode 4).
  demand_high_kw:
    udds: 16.0
    hwfet: 16.0
    us06: 16.0
  # SOC low/high with hysteresis, mid-window (the CS band), ±5 points: room to charge and discharge
  soc_low: 0.50
  soc_high: 0.60
  engine_min_power_kw: 10.0    # docs/models.md §11: never below 10 kW when on
  braking_engine_off_s: 5.0    # mode 5 after 5 s of braking
  # a running engine's demand stays high until 1 kW below the threshold: our choice (the study gives
  # none; without it a demand at the threshold switched the engine every 10 ms on the bus)
  demand_high_hysteresis_kw: 1.0
  engine_min_on_s: 0.0         # no 30 s engine-on timer: the machine is smaller than pttr-hev's (3.8)
