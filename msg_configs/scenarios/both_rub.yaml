name: both_rub
description: Steady 550 rad/s, both discs rub; at 12 s the turbine's convex point is removed (fault cleared).
duration: 20.0
speed: 550.0
events:
  - {at: 12.0, set: {contact.convex_points.1.enabled: false}}
