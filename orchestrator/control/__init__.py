"""The control rules of a triaxial test, each written once for every engine.

Pure functions on plain floats and lists (the membrane's surface rules on numpy arrays), the
standard library and numpy only (Debian's yade depends on python3-numpy), Python 3.9 syntax, no
import of ctt and none between these modules: YADE's own system Python runs them too. The YADE renderer
copies each module into the run directory as ``ctt_control_<module>.py`` (flat files, which the
driver imports with the run directory on sys.path); ctt imports them as ``orchestrator.control.*``.

- :mod:`.servo`: the platen servo step (velocity from the stress error, gain, speed limit);
- :mod:`.lame`: the Lamé wall step (proportional and integral terms, explicit limits);
- :mod:`.stop`: the isotropic and membrane stage stop tests;
- :mod:`.unbalance`: the seed 002 Eq. 7 stopping estimate and the mean stress it uses;
- :mod:`.schedule`: the phases of a run in steps (growth, settle, approach, isotropic and shear
  chunks, the platen velocity of each shear phase);
- :mod:`.membrane`: the membrane's cell-pressure load (the approximation LIGGGHTS applies and the
  parser measures) and its "settled" criterion;
- :mod:`.cell`: the periodic cell's stress servo (PI with anti-windup, strain rates of its
  sides), its isotropic stop test and the axial rate of shear.
"""

#: the modules the YADE driver needs, copied into its run directory
MODULES = ("pi", "servo", "lame", "stop", "unbalance", "schedule", "membrane", "cell")
#: their file names in a YADE run directory
RUN_DIR_PREFIX = "ctt_control_"
