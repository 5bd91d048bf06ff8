"""The names the ``twa-pin`` parser offers as choices for the planning layer (``--start``,
``map --field``), in a module that imports nothing, so building the parser (``twa-pin
--help``) loads neither numpy nor Pinocchio. The modules that implement them re-export them:
:data:`twa_pin.planning.start_posture.STARTS`, :data:`twa_pin.planning.redundancy_map.FIELDS`.
"""

#: Values of ``start`` (``twa-pin solve --start``): :mod:`twa_pin.planning.start_posture`.
STARTS = ("seed", "turn", "global", "best")
#: Fields of a :class:`twa_pin.planning.redundancy_map.RedundancyMap` (``twa-pin map --field``).
MAP_FIELDS = ("feasible", "limit_distance", "ps", "mom")
