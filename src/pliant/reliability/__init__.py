"""The reliability catalogue (docs/safety.md §3) as measurements: what each item injects, what it measures, and
whether it held. The tests of tests/reliability/test_catalogue_*.py assert these measurements against the
catalogue's thresholds, and ``scripts/reliability_report.py`` writes them into RELIABILITY.md."""
