"""The atlas's defaults, in a module of their own so that ``dynsimp --help`` loads no NumPy."""

#: ``--goals``: a ``+`` joins goals into one (``invariant+balanced``).
DEFAULT_GOALS = ("invariant", "decoupled", "balanced", "invariant+balanced", "decoupled+balanced")
DEFAULT_FREEDOMS = ("redistribute", "counterweights")
#: Default mass model: an aluminium tube (100 mm outer diameter, 3 mm wall: 2.47 kg/m) and a
#: 2 kg motor at each joint.
DEFAULT_TUBE = 2.47
DEFAULT_MOTOR = 2.0
#: ``--keep``: the synthesis's own default (:data:`dynsimp.synthesis.limits.KEEP`, checked by a
#: test), written here so that ``dynsimp --help`` imports no synthesis.
DEFAULT_KEEP = 0.5
