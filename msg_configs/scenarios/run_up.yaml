# Run-up through the rubbing range: the default demo (about 30 s).
name: run_up
description: Run-up from 200 to 800 rad/s at 25 rad/s^2 with both convex points active.
duration: 30.0              # s of simulated time
speed: 200.0                # rad/s at start
events:                     # at: s of simulated time
  - {at: 3.0, speed: 800.0, ramp: 25.0}
