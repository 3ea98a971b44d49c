"""Names of vector signals for python-control."""

__all__ = ["vec", "signals"]


def vec(base: str, n: int) -> list[str]:
    """Names ``base[0] ... base[n-1]`` of an n-vector signal.

    python-control reads ``inputs='w[6]'`` as one scalar named ``w[6]``;
    this helper spells out every element so blocks connect by base name.
    """
    return [f"{base}[{i}]" for i in range(n)]


def signals(*pairs: tuple[str, int]) -> list[str]:
    """Concatenate several vector signals, e.g. ``signals(("p", 3), ("v", 3))``."""
    out: list[str] = []
    for base, n in pairs:
        out += vec(base, n)
    return out
