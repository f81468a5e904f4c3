"""Offline studies on the core: speed / parameter sweeps (serial, process pool or Dask,
checkpointed and resumable) and the reproduction of the paper's figures."""
