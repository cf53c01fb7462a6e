"""Physical constants, defined once for the shock model and the whole package."""

#: Standard gravitational acceleration, m s-2: the default of every function that takes ``g``,
#: and the gravity of every LIGGGHTS deck.
GRAVITY = 9.81
