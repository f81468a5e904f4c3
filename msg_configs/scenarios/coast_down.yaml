name: coast_down
description: Coast-down from 800 to 200 rad/s at 25 rad/s^2, both convex points active.
duration: 30.0
speed: 800.0
events:
  - {at: 3.0, speed: 200.0, ramp: 25.0}
