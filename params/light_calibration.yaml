description: >-
  RCTIME readings (2 us units) of the ServoBot's light sensors facing the lamp
  at known distances, one table per light kind; brighter light (a nearer lamp)
  discharges the RC circuit faster, so readings grow with distance. The bridge
  turns a design's evolved range into a cutoff with this table, and the BS2
  emulator turns distances into readings with it. These values are a plausible
  placeholder: measure your own sensors (lamp on, sensor facing it, at each
  distance) and replace them.
infrared:
  distance_cm: [5, 15, 30, 60, 100, 150, 200, 300, 434]
  reading:     [40, 110, 260, 620, 1150, 1900, 2750, 4600, 7400]
ultraviolet:
  distance_cm: [5, 15, 30, 60, 100, 150, 200, 300, 434]
  reading:     [60, 160, 380, 900, 1650, 2700, 3900, 6500, 10400]
# reading of a sensor that sees no lamp at all (out of its cone)
dark_reading: 30000
