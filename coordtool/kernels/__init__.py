"""Compiled inner loops of the closed loop (Cython): SO(3), solves, projection, plant."""
