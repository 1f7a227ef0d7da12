"""Analyses of run folders and models that the validation records and the slow tests share.

``coupled``: the coupled scenes' figures (reflection at the interface, the
flagship's runup and ledger, Hansen & Svendsen's wave height and setup);
``sph_open``: the SPH open boundaries' figures (uniform channel, bumps,
pulses); ``sph_tank``: the still tank and the dam break. Each function runs
or reads what it needs and returns its figures as a dict; the command-line
wrappers in ``benchmarks/`` print them.
"""
