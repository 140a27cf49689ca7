"""The paper's parameters in SI units (DESIGN.md §4): the defaults of the instance builders."""

#: UAV speed, 1000 m/min, in m/s.
PAPER_SPEED = 1000.0 / 60.0
#: Flight budget T_h, 30 min, in s.
PAPER_BUDGET = 1800.0
#: Decay constant c as printed (T_h / 2 = 15 min), in s.
PAPER_DECAY = 900.0
