"""Tools around the control laws: one-process run, launcher, suite, benchmarks, metrics, reports.
Never imported by a core or a node."""
