"""Solving: direct solves of the tangents (:mod:`.linear`), the one damped Newton loop with its
hooks (:mod:`.newton`), the solvers of one problem that persist between steps (:mod:`.solver`),
path constraints (:mod:`.arclength`), pseudo-time relaxation (:mod:`.relaxation`) and the
compress-retract protocol as phases (:mod:`.protocol`). The physics (:mod:`ngrve.physics`)
imports nothing from here."""
