name: no_rub
description: Healthy rotor - clearances opened to 1 mm, steady 470 rad/s; the diagnosis must stay OK.
duration: 20.0
speed: 470.0
params:
  contact.convex_points.0.clearance: 1.0e-3
  contact.convex_points.1.clearance: 1.0e-3
events: []
