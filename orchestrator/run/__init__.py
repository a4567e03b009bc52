"""Layer 4, running: the run directory (rundir.py), its lock (lock.py), the supervised solver process
(process.py) and the live progress bar (progress.py)."""
