"""The kinds: one folder each (``kinds/<name>/``), with one module per part of its family.

The registry (one row per kind, the families and their parts) is :mod:`underact.base.kinds`; a stage reaches a
kind's part through :func:`underact.base.kinds.part`. docs/adding-a-kind.md walks through a new kind.
"""
