"""The paper's Section 5 run redone, corrected and finished (``twolink reproduce``).

One module per section: :mod:`.report` (the table and the reading), :mod:`.figures`
(Figs. 2-4), :mod:`.chaos` (final angles, Lyapunov exponent), :mod:`.errata`,
:mod:`.future_work`, :mod:`.spring_analysis` (equilibria, modes and optimal springs of the
spring arm), :mod:`.optimal_motions` (the optimal swing-up without and with springs;
Crocoddyl); :mod:`.runner` runs them and writes the report.  The package itself imports
nothing, so reading the paper's numbers (:mod:`.paper`) or springs (:mod:`.shipped`) does
not load the sections and their plotting.
"""
