"""The lab: the project's own tooling, beside the library and reached only through the CLI.

Nothing in the library imports it; :mod:`viability.cli` is its only way in (a test parses every
module's imports). Its parts:

* :mod:`viability.lab.bench` — the benchmarks (``viability bench``), each figure beside its
  baseline in one run that names its machine.
* :mod:`viability.lab.paper` — the paper's experiments (reference, low-level loop, the two UR10
  experiments, Tables 1–2) and :mod:`viability.lab.paper.report`, the reproduction report
  (``viability reproduce``).
* :mod:`viability.lab.campaign` — the closed-loop fuzz campaign (``viability campaign``).
* :mod:`viability.lab.demos` — the IK demo (``viability demo ik``) and the jerk-limited demo.
* :mod:`viability.lab.survey` — one ``viability robot`` command line over every robot of
  ``example-robot-data`` (``python -m viability.cli.robot``).

Importing this package imports none of them.
"""
