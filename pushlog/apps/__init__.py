"""The applications built on the stages: ingest, bench, learning from use, evaluation, review.

Each module is one whole job behind a command (``pushlog ingest``, ``bench``, ``evaluate``,
``review``, ``run``, …); :mod:`pushlog.api` calls them, and they call the stages, the
planner, the execution and the stores below them.
"""
