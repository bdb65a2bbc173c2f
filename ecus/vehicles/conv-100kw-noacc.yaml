# as conv-100kw with no accessory load
name: conv-100kw-noacc
description: as conv-100kw with no accessory load
architecture: conventional
glider:
  mass_kg: 1500.0
  gvwr_kg: 2000.0
  cda_m2: 0.75
  crr: 0.009
  f_rot: 1.04
  wheel_radius_m: 0.32
  # Tyre adhesion, as for the power-loss car (docs/models.md §10 rev.): dry asphalt, front-wheel drive with
  # 60 % of the weight, 0.9 x 0.6 x m x g = 7.9 kN; it limits the launch in first gear.
  tyre_mu: 0.9
  driven_axle_share: 0.6
driver:
  kp: 250.0
  ki: 10.0
  kd: 0.05
  # The feed-forward every car's driver has (bev.yaml; allowed by docs/models.md §7): without it
  # diesel-78kw misses the US06 trace (2.01 mph at 578 s) and conv-84kw 34 samples (2.23 mph).
  feedforward_pct_per_m_per_s2: 25.0
  preview_s: 1.0
brakes:
  max_decel_g: 0.9
accessory_w: 0.0           # mechanical load on the engine
engine:
  model: torque_speed
  fuel: E10
  peak_torque_nm: 170.0
  peak_torque_rpm: 3800.0
  peak_power_kw: 100.0
  peak_power_rpm: 6000.0
  redline_rpm: 6500.0
  idle_rpm: 800.0
  displacement_l: 1.8
  idle_torque_fraction: 0.6   # WOT falls linearly to 60 % of peak torque at idle
  scale: 1.0
  eta_ind: 0.400
  fmep0_kpa: 145.0
  peak_eff: 0.350
  bmep_peak_eff_kpa: 1000.0
  # Idle/decel fuel: the study's 0.15 g/s (E10) of its 1.512 L engine, scaled with displacement,
  # the same fuel energy rate for every fuel (docs/models.md §3); no fuel cut.
  idle_fuel_ref_g_per_s: 0.15
  idle_fuel_ref_displacement_l: 1.512
  calibration: e10_si         # the E10 SI family calibration (docs/calibration.md); none = equations as published
gearbox:                     # GM 6T30
  ratios: [4.58, 2.96, 1.91, 1.44, 1.00, 0.74]
  final_drive: 3.87
  shift_mph:                 # upshift into gears 2..6 (docs/models.md §4)
    udds: [10.0, 20.0, 30.0, 40.0, 50.0]
    hwfet: [5.0, 15.0, 25.0, 35.0, 45.0]
    us06: [15.0, 30.0, 45.0, 55.0, 60.0]
    acceleration: [25.0, 42.0, 65.0, 87.0, 89.0]
  driveline:
    model: torque_speed
