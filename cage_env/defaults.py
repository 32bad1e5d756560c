"""The env's defaults that agents and experiments need too: one home for each.

>>> DEFAULT_FINGER_RADIUS_M, DEFAULT_HEIGHT_RANGE_M
(0.005, (0.0, 0.1275))
"""

ENV_ID = "ThreeFingerCage-v0"
DEFAULT_FINGER_RADIUS_M = 0.005  # (metres) radius of the disc fingers
DEFAULT_HEIGHT_RANGE_M = (0.0, 0.1275)  # (metres) heights mapped onto uint8 0..255 (0.5 mm/level)
