"""Metrics, benchmarks and reports — and the protocol every reported number follows.

Protocol (splits: :mod:`houseditto.assets.splits`):

* **Tune on val** (``houseditto eval --split val``, ``benchmarks/*_eval.py``) and on the independent
  validation source (scenes built by code that shares nothing with the training generator; never
  trained on). Every setting, threshold and checkpoint choice is made there.
* **dev-test** holds the old test seeds, which were the development loop: for debugging only, never
  reported as held-out.
* **The sealed test split** is run once per release, with the committed code and weights, by exactly
  ``houseditto eval --split test --out results/test``; its numbers are reported as they come, and no
  change is made in response to them before the next release.
* Every reported number names its definition and its N (:mod:`houseditto.eval.tables`); headline
  numbers carry a bootstrap 95% interval over scenes (:mod:`houseditto.eval.bootstrap`); methods are
  compared at equal N and through the same loop (:mod:`houseditto.eval.benchmark`).
* Results reproduce: per-scene files carry a digest of the settings and the weights' bytes
  (:mod:`houseditto.eval.provenance`), and the aggregate is rebuilt from them alone
  (``houseditto eval --report-only OUT``, :mod:`houseditto.eval.report`).
"""
