"""Layer 7, reports: the plots of one test, the cross-engine/lab comparison (compare.py) and the series
report (series_report.py), as PNG and HTML."""
