"""Find the missing effect: ``ctt diagnose`` and ``ctt synth``.

Modules, one job each:

- :mod:`.features`: curve features (moduli, peak, large-strain q, contraction, dilatancy);
- :mod:`.observation`: the observation vector (features + curve points per measured test);
- :mod:`.noise`: stated uncertainty + DEM seed scatter, correlated points, n_eff;
- :mod:`.parameters`: fitted parameters, prior ranges, internal coordinates;
- :mod:`.effects` and :mod:`.transforms`: the candidate-effect library;
- :mod:`.runs`: θ → specs → parallel cached runs (the series machinery) → curves;
- :mod:`.fit`: finite differences, Broyden-updated Gauss-Newton with scipy's bounded least squares;
- :mod:`.ranking`: signatures with the base-parameter directions projected out;
- :mod:`.selection`: ΔBIC with n_eff, the left-out test, the decision;
- :mod:`.points`: model points θ, the one evaluation path of every step, and the measured side;
- the steps, in order: :mod:`.inputs`, :mod:`.baseline` (first batch, noise), :mod:`.calibration`,
  :mod:`.probes` (probes and ranking), :mod:`.refit`, :mod:`.decision` (confirmation, acceptance),
  :mod:`.verdict` (final model, pair, verdict), :mod:`.gaps`;
- :mod:`.workflow`: the whole diagnosis, the steps in sequence; :mod:`.report`: its HTML report and files;
- :mod:`.synth`: hidden-effect "measured" data.
"""
