"""Blocks of the model: each a factory returning a ``ct.NonlinearIOSystem``.

The math of every block is a compiled kernel (``blocks._jit.kernel``) shared by
the python-control wrapper and the fast engine.
"""
