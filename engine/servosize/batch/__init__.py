"""Batch sizing of many intake workbooks: ledger, isolated workers, Dask, watch mode.

Kept import-light on purpose (``python -m servosize.batch.child`` must not find its own
module already imported). Entry points: ``servosize.batch.runner.run_batch`` and
``servosize.batch.watch.watch``; see ``docs/batch.md``.
"""
