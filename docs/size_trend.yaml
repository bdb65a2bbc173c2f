# The study's engine-size sensitivity, for the "Engine size" section of docs/validation.md (hil validate).
# sizes: the family's shipped cars from the smallest engine to the largest.
# study_change_pct: the study's fuel change from the smallest to the largest engine, per cycle, and its source.
e10_si:
  title: E10 base SI gasoline, 84 / 100 / 116 kW
  sizes: [conv-84kw, conv-100kw, conv-116kw]
  study_change_pct: {udds: 37.4}   # UDDS fuel 639 -> 878 Wh/km (docs/models.md section 3; the study's 5.2)
  source: "the study's UDDS fuel, 639 Wh/km at 84 kW and 878 Wh/km at 116 kW (docs/models.md §3)"
b20_cidi:
  title: B20 CIDI diesel, 78 / 95 / 113 kW
  sizes: [diesel-78kw, diesel-95kw, diesel-113kw]
  study_change_pct: {combined: 31.6}  # "a 24% reduction in fuel consumption from the 8 second model to the 11 second model": 1/0.76 - 1
  source: "the study's 5.4: \"a 24% reduction in fuel consumption from the 8 second model to the 11 second model\" (113 kW to 78 kW), i.e. +31.6 % from 78 to 113 kW"
