"""Closed-loop evaluation: NAVSIM-style metrics on the executed trajectory and on the proposals."""
