"""Data shipped with pickseg: the example recording of ``pickseg example`` (a synthetic twist, tilt, pull)."""
