"""Monte Carlo robustness sweeps on Dask: the engine, the spec and its sampling, the report."""
