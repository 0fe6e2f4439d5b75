"""Board-independent Amaranth cores. Cores meet only in ``firmware/``."""
