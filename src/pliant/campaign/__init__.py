"""Comparison campaigns: named controllers (:mod:`.controllers`) on the same randomized trials (:mod:`.trials`),
run locally or on a Dask cluster (:mod:`.engine`), one Parquet row per trial and controller (:mod:`.metrics`), and a
report (:mod:`.report`). docs/campaigns.md describes the controllers and the trial distribution."""
