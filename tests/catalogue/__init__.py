"""The bad-input catalogue (docs/RELIABILITY.md): about 1,450 bad and borderline inputs
over the public surface, one test each. ``pytest tests/catalogue -m "not slow"`` runs
the in-process cases (library calls, and ``auv-gym`` calls through
``baselines.cli.main``); the ``slow`` ones run real processes."""
