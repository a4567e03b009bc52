"""Layer 5, parsing: the solver's tables and dumps into the canonical test table (one column convention
for every engine, defined in table.py), and the membrane's own measures."""
