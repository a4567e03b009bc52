"""Layer 6, analysis: what a test table shows (moduli, peak, dilatancy: curves.py), Mohr-Coulomb fits,
unload-reload moduli, grain-scale statistics, and the measured lab curves ctt compares with."""
