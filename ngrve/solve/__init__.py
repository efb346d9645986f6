"""Solving: direct solves of the tangents (:mod:`.linear`), the one damped Newton loop with its
hooks (:mod:`.newton`), path constraints (:mod:`.arclength`), pseudo-time relaxation
(:mod:`.relaxation`) and the compress-retract protocol as phases (:mod:`.protocol`)."""
