"""The physics of a run: bulk (:mod:`.hyperelastic`), cohesive laws (:mod:`.cohesive`), rigid
surfaces (:mod:`.surfaces`), the interface with its history (:mod:`.interface`), rate terms
(:mod:`.rates`), and the adhesion problem that composes them (:mod:`.adhesion`)."""
