#!/usr/bin/env python
"""Print the SPH open boundaries' figures: ``python benchmarks/sph_open_validation.py CASE [dx] [duration]``.

The analyses live in ``cases.analyses.sph_open`` (its docstring lists the cases).
"""
from cases.analyses.sph_open import main

if __name__ == "__main__":
    main()
