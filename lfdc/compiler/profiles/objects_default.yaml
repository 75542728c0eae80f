# Colour and shape table of the object detector. Add a colour: a name and its HSV range
# (OpenCV units: H 0..179, S and V 0..255; several hue intervals wrap red around 0).
# Hues of lfdc.dsl.vocab.PALETTE_BGR as painted: red 0, orange 15, yellow 27, green 65,
# cyan 92, blue 108, purple 140, magenta 156. Objects are saturated (S ~190..235); goal
# zones are painted paler (half white: S ~75..115), so `zones.sat` separates them.
colours:
  red:     {hue: [[0, 6], [170, 179]], sat: [135, 255], val: [50, 255]}
  orange:  {hue: [[10, 20]], sat: [135, 255], val: [50, 255]}
  yellow:  {hue: [[22, 35]], sat: [135, 255], val: [50, 255]}
  green:   {hue: [[45, 80]], sat: [135, 255], val: [40, 255]}
  cyan:    {hue: [[85, 99]], sat: [135, 255], val: [50, 255]}
  blue:    {hue: [[101, 118]], sat: [135, 255], val: [50, 255]}
  purple:  {hue: [[131, 147]], sat: [135, 255], val: [40, 255]}
  magenta: {hue: [[149, 165]], sat: [135, 255], val: [50, 255]}
# Shape classes: a name and the template that recognises its footprint from above.
shapes:
  box: {template: rectangle, min_fill: 0.8}
  cylinder: {template: circle, min_fill: 0.8}
  triangle: {template: triangle, min_fill: 0.7}  # small ones lose their corners to blur (0.77)
zones:
  sat: [40, 125]
  val: [60, 255]
  min_side_m: 0.06
  min_fill: 0.45
  border_m: 0.004  # the simulator paints each zone's outline 4 mm wide at full colour
  outline_sat_min: 90  # outline S ~140..180 (115..155 blurred and dimmed), its halo < 85
# Objects that play a role, e.g. {colour: magenta, shape: cylinder, kind: intruder}
special: []
min_side_m: 0.012
max_side_m: 0.25
# Sizes come from each object's edge at half contrast to the table around it; only an
# object too close to the table's colour for that falls back to its colour mask, taken to
# reach this many pixels past the true edge.
edge_dilation_px: 0.0
