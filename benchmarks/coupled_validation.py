#!/usr/bin/env python
"""Print the coupled model's figures: ``python benchmarks/coupled_validation.py CASE [options]``.

The analyses live in ``cases.analyses.coupled`` (its docstring lists the cases).
"""
from cases.analyses.coupled import main

if __name__ == "__main__":
    main()
