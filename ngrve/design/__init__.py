"""Design across tissues: the problem's dimensionless groups (:mod:`.groups`), maps of the
pull-off and the tissue's strain over pillar radius, height, gap and tissue
(:mod:`.maps`, through :mod:`ngrve.sweep`), the inverse design on them (:mod:`.solve`) and an
offline page of the maps (:mod:`.page`)."""
