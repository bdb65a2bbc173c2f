# Design targets of the study (docs/vehicles.md, "Design targets"):
# what `hil targets`, `hil validate` and `hil report` judge every vehicle against.
# Loaded and checked by hil/study/design_targets.py.
#
# targets: one entry per category, in the order they are printed.
#   label   what the study calls it
#   unit    of the value and of the margin
#   sense   below (met when value < limit) or above (met when value > limit);
#           the limit itself is not met (the study's targets are strict)
#   limit   the number
#   not_modelled: true  the bench has no value for it (shown as "not modelled",
#           never as met); then `sense`/`limit` are left out and `target` says it
# kinds: how to read a `hil table NAME --json` table. The first kind whose
#   `when` path exists in the table decides; a table no kind matches (the glider,
#   no powertrain) is "n/a". `sources` maps every modelled target to a dotted path
#   in the table, or to a list of paths whose values are summed. A path the table
#   lacks is "not computed", never met.
#
# Choices:
# - plug-ins: energy is the UF-weighted total (fuel + grid AC) and GHG the
#   UF-weighted WTW figure; range is what the car drives on a full charge and a
#   full tank: the CD combined range (electric) plus the CS combined range (tank).
# - the BEV: energy is the combined grid AC energy (at the wall, with the 87 %
#   charger), which is what the owner pays for and what the GHG figure uses;
#   its battery DC energy is in the table too (`combined.battery_dc_wh_per_km`).
# - gradeability: the table's value is already the continuous-power grade at
#   60 mph at GVWR (docs/models.md §10), so "for 20 min" holds by construction.

targets:
  energy:       {label: "energy consumption, combined", unit: Wh/km, sense: below, limit: 370}
  ghg:          {label: "WTW GHG, combined", unit: g CO2e/km, sense: below, limit: 120}
  range:        {label: "range, combined", unit: km, sense: above, limit: 320}
  top_speed:    {label: "top speed", unit: km/h, sense: above, limit: 135}
  zero_to_60:   {label: "0-60 mph", unit: s, sense: below, limit: 11}
  gradeability: {label: "gradeability at GVWR, 60 mph", unit: "%", sense: above, limit: 3.5}
  passengers:   {label: "passengers / luggage", not_modelled: true, target: "4 / > 230 L"}

kinds:
  - name: plug-in
    when: uf_weighted
    sources:
      energy: uf_weighted.total_wh_per_km
      ghg: uf_weighted.wtw_ghg_g_per_km
      range: [cd.combined.cd_range_km, cs.combined.range_km]
      top_speed: performance.top_speed_kph
      zero_to_60: performance.zero_to_60_s
      gradeability: performance.gradeability_pct
  - name: fuelled        # conventional, diesel, charge-sustaining hybrids
    when: combined.fuel_wh_per_km
    sources:
      energy: combined.fuel_wh_per_km
      ghg: combined.wtw_ghg_g_per_km
      range: combined.range_km
      top_speed: performance.top_speed_kph
      zero_to_60: performance.zero_to_60_s
      gradeability: performance.gradeability_pct
  - name: electric
    when: combined.grid_ac_wh_per_km
    sources:
      energy: combined.grid_ac_wh_per_km
      ghg: combined.wtw_ghg_g_per_km
      range: combined.range_km
      top_speed: performance.top_speed_kph
      zero_to_60: performance.zero_to_60_s
      gradeability: performance.gradeability_pct
