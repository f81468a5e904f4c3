name: compressor_rub
description: Steady 250 rad/s, only the compressor disc rubs (convex point 2 disabled after 10 s as a fault-injection check).
duration: 20.0
speed: 250.0
events:
  - {at: 10.0, set: {contact.convex_points.1.enabled: false}}
