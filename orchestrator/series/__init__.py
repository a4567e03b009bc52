"""Layer 9, series: one spec swept over values (sweep.py), its members run in parallel and cached."""
