"""Reports of a run: metrics, the wrench demand, the recording's figures and report.md."""
