# Run-up through the rubbing range in steps, holding long enough at each speed for the
# live diagnosis window (120 revolutions) to fill: the default demo (30 s).
name: run_up
description: Run-up 200 -> 800 rad/s, holding at 250 (compressor rubs), 470 (2T), 650 (both rub) and 800 rad/s.
duration: 30.0              # s of simulated time
speed: 200.0                # rad/s at start
events:                     # at: s of simulated time
  - {at: 1.0, speed: 250.0, ramp: 50.0}
  - {at: 7.0, speed: 470.0, ramp: 100.0}
  - {at: 15.0, speed: 650.0, ramp: 100.0}
  - {at: 23.0, speed: 800.0, ramp: 100.0}
