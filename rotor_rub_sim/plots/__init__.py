"""matplotlib figures (PNG) of simulations, sweeps and recorded bags. Imports the
layers below (signals, bag analysis); nothing below imports this."""
