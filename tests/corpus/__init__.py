"""Builders of intake workbooks for the reader tests: valid ones, broken ones, hostile ones.

Everything is built at test time in ``tmp_path``; nothing binary is committed for the corpus.
"""
