"""Run configuration: one frozen dataclass per concern, read from and written to TOML.

A config file has one table per concern; every key is optional and takes the default shown.
Units: mm, N, MPa (= N/mm^2), kg/mm^3. Integers are accepted where a number is expected; booleans
are not numbers; a float is accepted where an integer is expected only if it is integral.

``[geometry]``
    ``model = "lattice"``
        ``"lattice"`` (reduced cell of a hexagonal pillar array) | ``"probe"`` (curved compliant
        substrate pressed onto a rigid surface).
    ``cell = "wedge"``
        Lattice cell: ``"wedge"`` (30-60-90 triangle, 1/12 pillar) | ``"triangle"`` (the three
        pillar centres, 1/2 pillar) | ``"periodic"`` (rhombic one-pillar cell, periodic sides) |
        ``"axisym"`` (2D axisymmetric circular cell of the same area, an approximation).
        Ignored by the probe model.
    ``pillar_radius = 0.070``
        mm, > 0.
    ``pillar_height = 0.070``
        mm, >= 0; 0 = no pillars, the rigid surface is the flat plane of the pillar tops (the
        lattice's flat control, and the sliding block of the friction checks).
    ``spacing = 0.256``
        mm, > 0; its meaning is set by ``spacing_is``.
    ``spacing_is = "gap"``
        ``"gap"`` (edge to edge: pitch = spacing + 2 pillar_radius) | ``"pitch"`` (centre to
        centre: pitch = spacing). The pitch must exceed 2 pillar_radius (no overlapping pillars)
        and, for the lattice cell ``"periodic"``, 4 pillar_radius / sqrt(3) (the pillar must fit
        inside the rhombic cell centred on it).
    ``substrate_thickness = 0.6``
        mm, > 0; for the lattice model it must exceed ``pillar_height``.
    ``rim_fillet = 0.007``
        mm, >= 0 and below pillar_radius and pillar_height (if > 0): radius of the rounded pillar rim of
        the rigid surface (0 = sharp, as in the paper). The default, r/10 of the nominal pillar,
        converges with the mesh; the sharp rim runs on meshes down to about 1 um at the rim,
        but its pull-off rises with the resolution without converging, and finer meshes
        invert an element where the substrate wraps the corner (studies/REPORT.md).
    ``probe_radius = 5.0``
        mm, > 0; probe: radius of the compliant sphere.
    ``probe_height = 5.0``
        mm, 0 < probe_height <= probe_radius; probe: height of the spherical cap.
    ``probe_symmetry = "axisym"``
        Probe: ``"axisym"`` (2D axisymmetric, exact for a sphere on a flat) | ``"quarter"`` (3D
        quarter model) | ``"half"`` (3D half, y >= 0: the symmetry of a sideways travel along x,
        ``loading.shear_direction`` 0 or 180) | ``"sector"`` (3D sector of the symmetry of ``probe_placement``: 30
        degrees, 1/12 of the probe, over a pillar; 60 degrees, 1/6, over a centroid). With
        surface = "pillars" the sector, or the half (the lattice frame of either placement has a
        mirror line on the x axis): the half for a sideways travel on pillars.
    ``surface = "flat"``
        Probe: the rigid surface, ``"flat"`` | ``"pillars"`` (the hexagonal array of pillars of
        ``pillar_radius``, ``pillar_height``, ``spacing``, ``spacing_is`` and ``rim_fillet``, tops
        in one plane, under the probe's apex at ``probe_placement``: the direct model of a
        pillared surface, :mod:`geometry.probe`). The Hertz contact radius at the preload (or
        indentation) must exceed the pillar radius (a contact inside one pillar top is the
        smooth probe on a flat, surface = "flat") and, over a centroid, reach the nearest rim.
    ``probe_placement = "pillar"``
        Probe on pillars: where the apex lies, ``"pillar"`` (over a pillar centre) |
        ``"centroid"`` (over the centroid of three pillars). Other placements have less
        symmetry (over the midpoint of two pillars a quarter, in general the whole probe) and
        are not offered.

``[material]`` (incompressible neo-Hookean substrate)
    ``shear_modulus = 0.005``
        MPa, > 0. The plane-strain modulus is E* = 4 shear_modulus (E = 3 mu, nu = 0.5).
    ``density = 1.02e-6``
        kg/mm^3, >= 0.
    ``tissue = "none"``
        ``"none"`` | ``"neural"`` | ``"pvc"`` | ``"aorta"`` | ``"bowel"``: a tissue preset
        (:mod:`ngrve.tissues`, each value with its source) that fills ``shear_modulus = E / 3``
        and ``cohesive.work`` (its adhesion energy with PDMS; the strength and stiffness stay
        those of ``cohesive.preset``, which becomes ``"none"``) where the config does not give
        them. Explicit keys win.

``[cohesive]`` (normal traction-separation law between substrate and rigid surface)
    ``preset = "czm3"``
        ``"czm1"`` | ``"czm2"`` | ``"czm3"`` | ``"czm4"`` (the paper's laws, see
        :data:`COHESIVE_PRESETS`) | ``"none"``. A preset sets ``work``, ``strength`` and
        ``stiffness``; a table may repeat them only with the preset's values (so a stored
        resolved config reloads). To give your own values, set ``preset = "none"``.
    ``law = "bilinear"``
        ``"bilinear"`` | ``"exponential"`` | ``"tabulated"`` (piecewise linear through
        ``table_opening`` and ``table_traction``; with ``preset = "none"``, and its work,
        strength and stiffness are the table's: a homogenised law of a pillared surface,
        :mod:`ngrve.upscale`).
    ``work = 3.0e-4``
        N/mm, > 0: work of adhesion w.
    ``strength = 0.026``
        MPa, > 0: peak traction sigma.
    ``stiffness = 5.0``
        N/mm^3, > 0: initial stiffness K; the bilinear law needs delta0 = sigma/K below
        deltaf = 2 w / sigma, that is K > sigma^2 / (2 w).
    ``activation = "contact"``
        ``"contact"`` (a point bonds when its gap first closes) | ``"footprint"`` (the points
        touching at first contact bond then, the flat pillar tops of a lattice cell, and no
        others: where the substrate wraps the rim later it is in frictionless contact only) |
        ``"always"`` (the potential acts wherever the gap is inside the cohesive range) |
        ``"none"`` (frictionless contact without adhesion, e.g. for Hertz).
    ``smoothing = 0.05``
        Dimensionless, 0 <= smoothing < 0.5: fraction of delta0 over which the kinks of the
        bilinear law are rounded.
    ``contact_stiffness = 0.0``
        N/mm^3, >= 0: non-penetration stiffness K_c in compression; 0 = automatic,
        max(10 K, 100 mu / h) with h the element size at the rim.
    ``contact = "penalty"``
        ``"penalty"`` (K_c on the penetration) | ``"augmented"`` (an augmented Lagrangian: the
        penalty shifted by the contact pressure of the last accepted step, one Uzawa update
        per step, so the penetration left is the step's change of pressure over K_c;
        :mod:`ngrve.physics.cohesive`). Not with a tabulated contact pressure.
    ``shear_ratio = 1.0``
        >= 0: tangential stiffness of bonded points K_t = shear_ratio x K, degraded with the
        damage like the normal secant (Abaqus's uncoupled cohesive shear); 0 = frictionless.
        Unbonded contact is frictionless unless ``friction`` > 0.
    ``mixed_mode = "effective"``
        How opening and slip share the damage (:mod:`ngrve.physics.cohesive`): ``"effective"``
        (the law on the effective separation sqrt(delta+^2 + beta s^2): one fracture energy
        ``work`` in every mode, as before) | ``"bk"`` (a mode-II energy ``work_shear`` of its
        own, mixed by the Benzeggagh-Kenane rule w_c = w + (w_II - w) B^eta in the shear share
        B of the elastic energy; the law is scaled self-similarly, so the shear strength is
        sqrt(beta w_II / w) sigma and the stiffness does not change).
    ``work_shear = 0.0``
        N/mm, > 0 with ``mixed_mode = "bk"`` (and 0, unused, otherwise): the mode-II fracture
        energy w_II.
    ``bk_exponent = 2.0``
        Dimensionless, 1 <= eta <= 10: the Benzeggagh-Kenane exponent, the weight of the mode
        mixity (1: w_c linear in B; larger: the normal energy holds to larger shear shares).
    ``friction = 0.0``
        >= 0: Coulomb friction coefficient mu on contact, bonded or not (0 = frictionless, as
        before): penalty-regularised stick/slip with the slip bound mu times the contact
        pressure of the last accepted step (:mod:`ngrve.physics.friction`).
    ``friction_stiffness = 0.0``
        N/mm^3, >= 0: tangential stiffness eps_t of sticking points; 0 = the contact stiffness
        K_c. A sticking point slips elastically by at most mu p / eps_t.
    ``table_opening = []``, ``table_traction = []``
        mm and MPa, law = "tabulated" only: e_0 = 0 < e_1 < ... < e_n and T_0 = 0, T_i >= 0,
        T_n = 0, at least three points; the traction is zero beyond e_n.
    ``table_penetration = []``, ``table_pressure = []``
        mm and MPa, law = "tabulated" only, optional (empty: the contact penalty): a compliant
        contact, pressure p_j at penetration x_j (0 < x_1 < ..., p_j > 0 rising), through
        (0, 0) and continued with its last slope.
    ``viscosity = 0.0``
        N s/mm^3, >= 0: Gao-Bower viscous regularisation of the interface, a normal traction
        eta dg/dt added on bonded points in the cohesive range (g the opening, time from the grip
        speed ``loading.speed``); its dissipation is recorded. Needs solver.method =
        "displacement" or "dynamic" (arc-length steps have no time).

``[mesh]``
    ``elements_per_radius = 10.0``
        > 0: elements along the pillar radius at the rim, h = pillar_radius / n (lattice cells:
        size h on the pillar top and on a collar of the backing face out to r + 2 h; axisym
        r + 4 h).
    ``elements_in_cohesive_zone = 0.0``
        >= 0; 0 = not used. If > 0 it wins over ``elements_per_radius``, which is then
        ignored: h = l / n at the rim, with the cohesive-zone length l = E* w / sigma^2.
        The probe model uses the same rules for the element size in its contact zone.
    ``order = 2``
        Integer >= 2: displacement order k of the Taylor-Hood pair P_k / P_(k-1).
    ``grading = 0.3``
        0 < grading < 1: Netgen's mesh grading.
    ``max_size = 0.0``
        mm, >= 0: element size away from the rim; 0 = automatic.
    ``contact_radius = 0.0``
        mm, >= 0; probe: radius of the refined contact zone around the probe's apex; 0 =
        automatic (1.25 x the largest of the Hertz contact radius at the indentation or preload
        and the JKR zero-load contact radius, capped at 0.8 x the grip radius).
    ``rim_band_elements = 0.0``
        >= 0; 0 = no band. If > 0 (lattice cells only, so far): a band of element
        size min(rim_fillet, l) / n around the rim (l alone for a sharp rim; l = E* w / sigma^2
        the cohesive-zone length), from ``rim_band_inner`` x l inside the rim (the pillar top,
        where the crack front runs before the peak) to ``rim_band_outer`` x l outside it (the
        backing, where the substrate wraps the rim under the preload), graded by Netgen to the
        rim size h of ``elements_per_radius`` elsewhere on the pillar top. Must be finer than h.
    ``rim_band_inner = 3.0``, ``rim_band_outer = 6.0``
        > 0, in cohesive-zone lengths l (nominal czm3 case, band of l/8 at the 7 um rim:
        widening the inner part 3 -> 6 l moved the pull-off by 0.02%, the outer part 3 -> 6 l
        by 0.08%).
    ``rim_band_core = 0.0``
        >= 0, in rim fillet radii; 0 = the whole band has the fillet's size. If > 0 and the
        fillet is smaller than l: the size rim_fillet / n only within rim_band_core x
        rim_fillet of the rim on both sides, l / n in the rest of the band (resolving a small
        fillet without fillet-sized elements across the whole band).
    ``backing_elements = 0.0``
        >= 0; 0 = none. If > 0 (lattice cells): elements of size l / n (l = E* w / sigma^2)
        on the rest of the backing face, beyond the collar or rim band out to the cell's sides,
        where substrate that bulges between the pillars reaches the backing layer and bonds
        there (Table 2 configuration 7): that bond's detachment front is a cohesive crack of
        its own, which the coarse mesh between the pillars does not resolve. Not a preset key:
        it adds to any ``fidelity``. A run whose substrate touched the backing on a coarser
        mesh warns and says so in its history (README "Backing contact").
    ``backing_inner = 0.0``
        mm, >= 0; with ``backing_elements`` > 0: refine the backing face only beyond this
        distance from each pillar centre (0 = from the collar or band outwards), below the
        cell radius (axisym), half the pitch (wedge, triangle) or the rhombus' inscribed radius
        p sqrt(3) / 4 (periodic). The substrate reaches the backing farthest from the pillars
        first; the warning of a run that touched it gives the distance it touched from.
    ``fidelity = "auto"``
        ``"auto"`` (the default mesh of the model and rim: the cheapest measured mesh within 1%
        of the converged pull-off, README "Default meshes") | ``"custom"`` (the mesh keys as
        given) | ``"draft"`` | ``"standard"`` | ``"reference"`` (lattice cells): a preset of
        ``elements_per_radius`` = 10 and a rim band from 0.75 l inside the rim to 1.5 l outside,
        of ``rim_band_elements`` = 0 / 2 / 8 on the axisymmetric cell and 0 / 2 / 4 on the 3D
        cells (draft = no band). Their measured errors against the converged references and
        their times are in README ("Fidelity presets"). Where the band's element would not be
        finer than the rim size r / 10 (min(rim_fillet, l) >= n r / 10, as for a sharp rim with
        czm1 or czm2, l = 0.034 and 0.142 mm), the preset builds no band. A preset's key left at
        its default takes the preset's value; one set to another value is an error. With
        ``"auto"`` a mesh key set to another value makes the mesh the user's (``"custom"``), and
        a TOML mesh table or ``--set`` that gives any of ``elements_per_radius``,
        ``elements_in_cohesive_zone`` or the ``rim_band_*`` keys without ``fidelity`` is
        ``"custom"``. The rules (which preset each model and rim gets) and the measured rows
        are in :mod:`ngrve.sizing`; a run outside every measured row logs a warning and stores
        it in its history (attribute ``mesh_error``).
    ``interface_order = 0``
        Integer >= 0: order k of the interface quadrature whose points carry the damage
        history (k + 1 points per segment, NGSolve's rule of degree 2k on triangles); 0 =
        automatic, 8 x order on 2D (axisymmetric) meshes, 2 x order on 3D meshes
        (:func:`ngrve.physics.interface.interface_rule_order`).
    ``build = "netgen"``
        ``"netgen"`` (each cell meshed by Netgen, curved to the element order) |
        ``"wedge_images"`` (lattice wedge, triangle, periodic: the wedge's Netgen mesh and its
        mirror images, straight-sided, so that every cell is discretised alike; the periodic
        cell is then the hexagonal one-pillar cell, periodic in a1, a2 and a2 - a1).

``[loading]``
    ``initial_gap = 0.071``
        mm, >= 0: gap between substrate and surface at the start.
    ``preload = 1.2e-4``
        N, >= 0: compressive force at which loading reverses; per pillar for lattice cells, for
        the whole probe for the probe model.
    ``indentation = 0.0``
        mm, >= 0; if > 0 the compression is controlled by this grip displacement instead of
        ``preload``. At least one of ``preload`` and ``indentation`` must be > 0.
    ``preload_tolerance = 0.02``
        Relative, 0 < preload_tolerance < 0.5: the compression ends once the force is within
        this fraction of the preload (a step past (1 + tolerance) x preload is repeated shorter,
        aimed at the preload by the secant). Where the bonded area grows fast with the load, as
        where the substrate reaches the backing layer between the pillars (Table 2
        configuration 7: 4% more bond for 0.75% more force), the pull-off follows where in the
        band the preload landed; 0.001 pins it (README "Backing contact").
    ``max_step = 0.002``
        mm, > 0: largest grip-displacement step.
    ``speed = 0.01``
        mm/s, > 0: grip speed (the paper's 0.01 mm/s); turns grip steps into time steps for
        ``solver.method = "dynamic"`` and ``cohesive.viscosity``.
    ``shear_travel = 0.0``
        mm, >= 0: after the preload, move the grip sideways by this travel with the normal grip
        held (the shear phase, :mod:`ngrve.solve.shear`); 0 = no shear phase. Needs a model
        free to move sideways: ``geometry.cell = "periodic"`` (lattice) or
        ``geometry.probe_symmetry = "half"`` (probe, travel along x).
    ``shear_direction = 0.0``
        degrees, in [0, 360): in-plane direction of the travel, from the x axis (the direction
        from the pillar to its first neighbour a1) towards y.
    ``after_shear = "stop"``
        What follows the travel: ``"stop"`` (the run ends, "sheared") | ``"pull"`` (retract and
        pull off from the sheared state, as without shear) | ``"reverse"`` (travel back to the
        start of the shear, then stop) | ``"reverse_pull"`` (back, then pull off).
    ``normal_control = "displacement"``
        The normal grip during the travel: ``"displacement"`` (held where the preload left it) |
        ``"force"`` (the normal force held at the force of the preload's last step, the normal
        grip displacement an unknown of each step: mixed control).
    ``shear_unload = 0.0``
        Dimensionless, in [0, 1]: before the shear phase, unload the grip (displacement steps
        away from the surface, phase ``unload``) until the compressive force has fallen to
        (1 - shear_unload) F_c, F_c the force at the end of the compression, within
        ``preload_tolerance`` x F_c; the shear phase then holds that force (``normal_control =
        "force"``, exactly) or the grip where the unloading stopped. 0 = shear at the preload.
        With adhesion this puts the contact on its receding (equilibrium) branch, where the
        bond's edge is at the fracture criterion, as Savkoor and Briggs's analysis assumes;
        compressed and sheared at once, its edge sits below it (bonded on the way in).

``[solver]``
    ``method = "arclength"``
        ``"displacement"`` (grip-displacement steps; unstable detachments are jumped by
        pseudo-time relaxation and flagged) | ``"arclength"`` (displacement steps until the
        retract branch softens, then path-following with the grip displacement as unknown;
        follows snap-backs) | ``"dynamic"`` (implicit Newmark time steps at ``loading.speed``
        with the substrate's ``material.density``, as the paper's Abaqus runs; inertia carries
        the body through unstable detachments, which are not jumped).
    ``newmark_gamma = 0.6``
        Dimensionless, 0.5 <= gamma <= 1: Newmark parameter of ``"dynamic"``, beta = (gamma +
        1/2)^2 / 4; gamma > 1/2 damps the high frequencies that a snap excites (0.5: none).
    ``arc_constraint = "opening"``
        ``"opening"``: the bonded-area integral of the normal opening grows by each arc step
        (mm^3; Verhoosel et al. 2009) | ``"riks"``: the Riks/Crisfield normal-plane constraint
        on the displacement DOFs about the last step's direction (mm).
    ``inverse = "auto"``
        ``"auto"`` | ``"sparsecholesky"`` | ``"pardiso"`` | ``"umfpack"``: sparse direct solver
        (auto: the first of the three that solves a tangent accurately, per factorisation; one
        that failed is tried again after 4, 8, 16, ... factorisations).
    ``linear = "auto"``
        ``"auto"`` | ``"direct"`` | ``"krylov"``: how a Newton iteration solves a tangent that
        changed too much to reuse a factorisation (chord iterations, ``tangent_reuse``):
        "direct" factorises it; "krylov" assembles it and solves it by GMRES preconditioned
        with the last factorisation, factorising only where GMRES needs more than 15 of its 30
        iterations (:mod:`ngrve.solve.linear`). "auto": "krylov" from 10000 DOFs, where a
        factorisation costs more than a Krylov solve (measured in README, "Linear solves").
    ``compile = "auto"``
        ``"auto"`` | ``"real"`` (compile always) | ``"none"`` (interpreted): energies compiled
        to machine code by NGSolve's ``Compile(realcompile=True)``. "auto" compiles the bulk
        energy of 3D problems of 2500 DOFs or more and 2D of 1500 or more, and the interface
        energy (cohesive potential, contact, drag) of 3D problems of 2500 DOFs or more, taking
        the machine code from ngrve's kernel cache (``$NGRVE_KERNEL_CACHE``, else
        ``~/.cache/ngrve/kernels``; shared by every process on the machine); a kernel not in
        it yet leaves the run interpreted (a first run costs what "none" costs) and is
        compiled into the cache after the run's process has exited (about 25 s at nice 19 for
        the nominal wedge's energies); other problems are interpreted (measured thresholds:
        :mod:`ngrve.physics.compiled`). "real" waits for the compiler (and fills the cache).
        Falls back to interpreted, with a warning, where no C++ compiler (``ngscxx``) is found.
    ``threads = 0``
        Integer >= 0; 0 = the CPUs this process may use: the smallest of its affinity mask,
        ``OMP_NUM_THREADS``, ``SLURM_CPUS_PER_TASK`` and the cgroup CPU quota
        (:func:`ngrve.runtime.cores`); NGSolve's, MKL's and OpenBLAS's threads are held to it.
    ``newton_tol = 1e-8``
        > 0: Newton residual tolerance, relative to the force scale (the largest residual of
        a DOF over the larger of the preload and the interface's strength force). 1e-6 and
        1e-5 give the pull-off of 1e-8 to six digits (axisymmetric nominal cell at the draft
        and standard presets, one thread) for 28% and 41% fewer Newton iterations, but the
        frictionless probe's residual force and the symmetry cells' agreement, which the
        tests hold to 1e-6 and 1e-5, need 1e-8.
    ``max_newton = 30``
        Integer >= 1: Newton iterations with a fresh tangent per step (iterations with a kept
        tangent: at most three times as many).
    ``line_search = "backtracking"``
        ``"backtracking"`` (damped Newton: the step is halved until the residual falls) |
        ``"none"`` (plain Newton: full steps; for stability comparisons).
    ``on_unstable = "jump"``
        ``"jump"`` (displacement control jumps over an unstable detachment by pseudo-time
        relaxation and flags it; path-following does the same where its steps collapse) |
        ``"stop"`` (the run ends there with its reason).
    ``snap_back = "jump"``
        ``"jump"`` | ``"follow"``: what path-following does where the path turns back in grip
        displacement (a snap-back, unstable under grip control) once the force has fallen below
        95% of its peak: jump as the grip would (to the stress-free substrate where the energy
        stored breaks every bond left, else by relaxation to the nearest equilibrium), or
        follow the unstable branch to separation (the whole equilibrium path, which ``ngrve
        upscale`` needs for the work of separation). The pull-off is the same (it comes
        before); "jump" saves the softening tail (nominal run: about half the factorisations).
    ``tangent_reuse = 0.25``
        Dimensionless, 0 <= tangent_reuse < 1: keep a factorised tangent (modified Newton) while
        every iteration with it reduces the residual by at least this factor; 0 = a fresh
        tangent every iteration (full Newton).

``[output]``
    ``file = "ngrve-run.h5"``
        Non-empty path of the HDF5 history; written as ``FILE.part`` while the run goes, renamed
        to ``FILE`` when it returns (schema in :mod:`ngrve.io.history`).
    ``snapshot_every = 10``
        >= 0 (steps); a full state (restartable) every that many steps, besides first contact,
        maximum compression, peak pull-off and the last step; 0 = only those.

Every invalid value raises :class:`~ngrve.errors.ConfigError` whose ``key`` is the dotted key
(e.g. ``geometry.pillar_radius``) and whose one-line message states the allowed values or range.
"""

import dataclasses
import logging
import math
import os
import re
import tomllib
from collections.abc import Mapping, Sequence
from dataclasses import Field, asdict, dataclass, field, fields
from pathlib import Path
from typing import Any, ClassVar, Final, Literal, NamedTuple, Self, get_args, get_origin

from geometry.lattice import (apex_to_pillar, cell_room, hexagonal_cell_area, lattice_pitch,
                              min_periodic_pitch)
from ngrve import reference, sizing, tissues
from ngrve.errors import ConfigError
from ngrve.lengths import BilinearOpenings, cohesive_zone_length, table_work

log = logging.getLogger(__name__)

__all__ = [
    "COHESIVE_PRESETS",
    "CohesiveConfig",
    "CohesivePreset",
    "Config",
    "GeometryConfig",
    "LoadingConfig",
    "MaterialConfig",
    "MeshConfig",
    "OutputConfig",
    "SolverConfig",
    "load_config",
]

Scalar = str | bool | int | float

Model = Literal["lattice", "probe"]
Cell = Literal["wedge", "triangle", "periodic", "axisym"]
SpacingIs = Literal["gap", "pitch"]
ProbeSymmetry = Literal["axisym", "quarter", "half", "sector"]
Placement = Literal["pillar", "centroid"]
Surface = Literal["flat", "pillars"]
PresetName = Literal["czm1", "czm2", "czm3", "czm4", "none"]
TissueName = Literal["none", "neural", "pvc", "aorta", "bowel"]  # ngrve.tissues.TISSUES
Law = Literal["bilinear", "exponential", "tabulated"]
Activation = Literal["contact", "footprint", "always", "none"]
MixedMode = Literal["effective", "bk"]
ContactMethod = Literal["penalty", "augmented"]
Method = Literal["displacement", "arclength", "dynamic"]
ArcConstraint = Literal["opening", "riks"]
LineSearch = Literal["backtracking", "none"]
OnUnstable = Literal["jump", "stop"]
SnapBack = Literal["follow", "jump"]
MeshBuild = Literal["netgen", "wedge_images"]
Fidelity = Literal["auto", "custom", "draft", "standard", "reference"]
Inverse = Literal["auto", "sparsecholesky", "pardiso", "umfpack"]
CompileMode = Literal["auto", "real", "none"]
LinearMethod = Literal["auto", "direct", "krylov"]
AfterShear = Literal["stop", "pull", "reverse", "reverse_pull"]
NormalControl = Literal["displacement", "force"]


class CohesivePreset(NamedTuple):
    """Parameters of a preset cohesive law."""

    work: float  # N/mm
    strength: float  # MPa
    stiffness: float  # N/mm^3


COHESIVE_PRESETS: Final[Mapping[str, CohesivePreset]] = {
    "czm1": CohesivePreset(work=3.0e-4, strength=1.33e-2, stiffness=1.0),
    "czm2": CohesivePreset(work=3.0e-4, strength=6.50e-3, stiffness=0.5),
    "czm3": CohesivePreset(work=3.0e-4, strength=2.60e-2, stiffness=5.0),
    "czm4": CohesivePreset(work=3.0e-4, strength=2.00e-2, stiffness=2.0),
}
"""The paper's cohesive laws (Kern, Long, Rentschler 2018, Fig. 3), stiffness in N/mm^3."""

_PRESET_RTOL: Final = 1e-12


@dataclass(frozen=True)
class _Bounds:
    """Allowed range of a numeric field: low < x (or low <= x), optionally x < high."""

    low: float
    low_inclusive: bool
    high: float | None
    unit: str

    def admits(self, value: float) -> bool:
        above = value >= self.low if self.low_inclusive else value > self.low
        return above and (self.high is None or value < self.high)

    def __str__(self) -> str:
        unit = f" {self.unit}" if self.unit else ""
        if self.high is None:
            return f"{'>=' if self.low_inclusive else '>'} {self.low:g}{unit}"
        return f"in {'[' if self.low_inclusive else '('}{self.low:g}, {self.high:g}){unit}"


def _above(low: float, unit: str = "", *, below: float | None = None) -> dict[str, _Bounds]:
    """Field metadata for a number > low (and < below)."""
    return {"bounds": _Bounds(low, False, below, unit)}


def _at_least(low: float, unit: str = "", *, below: float | None = None) -> dict[str, _Bounds]:
    """Field metadata for a number >= low (and < below)."""
    return {"bounds": _Bounds(low, True, below, unit)}


def _choice(key: str, value: object, allowed: tuple[str, ...]) -> str:
    if value not in allowed:
        name = key.rpartition(".")[2]
        raise ConfigError(key, f"unknown {name} {value!r} (allowed: {', '.join(allowed)})")
    return str(value)


def _coerce(key: str, spec: Field[Any], value: object) -> Any:
    """Checks value against the type and range of a field; returns it converted (int -> float)."""
    kind = spec.type
    if get_origin(kind) is Literal:
        return _choice(key, value, get_args(kind))
    if kind is str:
        if not isinstance(value, str):
            raise ConfigError(key, f"must be a string, got {value!r}")
        return value
    bounds: _Bounds = spec.metadata["bounds"]
    if get_origin(kind) is tuple:  # tuple[float, ...]: a list of numbers, each in the bounds
        if isinstance(value, str) or not isinstance(value, Sequence):
            raise ConfigError(key, f"must be a list of numbers {bounds}, got {value!r}")
        items = []
        for item in value:
            if (isinstance(item, bool) or not isinstance(item, int | float)
                    or not math.isfinite(item) or not bounds.admits(float(item))):
                raise ConfigError(key, f"must be a list of numbers {bounds}, got {list(value)!r}")
            items.append(float(item))
        return tuple(items)
    number: float | int
    if kind is float:
        if (
            isinstance(value, bool)
            or not isinstance(value, int | float)
            or not math.isfinite(value)
        ):
            raise ConfigError(key, f"must be a finite number {bounds}, got {value!r}")
        number = float(value)
    elif kind is int:
        if (
            isinstance(value, bool)
            or not isinstance(value, int | float)
            or not float(value).is_integer()
        ):
            raise ConfigError(key, f"must be an integer {bounds}, got {value!r}")
        number = int(value)
    else:
        raise TypeError(f"{key}: unsupported field type {kind!r}")
    if not bounds.admits(number):
        raise ConfigError(key, f"must be {bounds}, got {value!r}")
    return number


@dataclass(frozen=True)
class _Section:
    """One table of the config; construction checks types and ranges of every field."""

    TABLE: ClassVar[str]

    def __post_init__(self) -> None:
        for spec in fields(self):
            value = _coerce(self._key(spec.name), spec, getattr(self, spec.name))
            object.__setattr__(self, spec.name, value)
        self._check()

    def _check(self) -> None:
        """Checks that relate several fields (none by default)."""

    @classmethod
    def _key(cls, name: str) -> str:
        return f"{cls.TABLE}.{name}"

    @classmethod
    def from_table(cls, table: Mapping[str, Any]) -> Self:
        """The section from a raw TOML table; rejects unknown keys."""
        _check_keys(cls, table)
        return cls(**table)


def _check_keys(section: type[_Section], table: Mapping[str, Any]) -> None:
    allowed = [spec.name for spec in fields(section)]
    for key in table:
        if key not in allowed:
            raise ConfigError(section._key(key), f"unknown key (allowed: {', '.join(allowed)})")


@dataclass(frozen=True)
class GeometryConfig(_Section):
    """Shape of the model; see the module docstring for every key."""

    TABLE: ClassVar[str] = "geometry"

    model: Model = "lattice"
    cell: Cell = "wedge"
    pillar_radius: float = field(default=0.070, metadata=_above(0, "mm"))
    pillar_height: float = field(default=0.070, metadata=_at_least(0, "mm"))
    spacing: float = field(default=0.256, metadata=_above(0, "mm"))
    spacing_is: SpacingIs = "gap"
    substrate_thickness: float = field(default=0.6, metadata=_above(0, "mm"))
    rim_fillet: float = field(default=0.007, metadata=_at_least(0, "mm"))
    probe_radius: float = field(default=5.0, metadata=_above(0, "mm"))
    probe_height: float = field(default=5.0, metadata=_above(0, "mm"))
    probe_symmetry: ProbeSymmetry = "axisym"
    surface: Surface = "flat"
    probe_placement: Placement = "pillar"

    @property
    def pitch(self) -> float:
        """Centre-to-centre distance of neighbouring pillars (mm): spacing + 2 pillar_radius
        (spacing_is = "gap") or spacing ("pitch"); :func:`geometry.lattice.lattice_pitch`."""
        return lattice_pitch(self.spacing, self.pillar_radius, self.spacing_is)

    @property
    def cell_area(self) -> float:
        """Hexagonal cell area per pillar, sqrt(3)/2 pitch^2 (mm^2)."""
        return hexagonal_cell_area(self.pitch)

    @property
    def dim(self) -> int:
        """Spatial dimension of the mesh: 2 for axisymmetric models, else 3."""
        axisym = (self.model == "lattice" and self.cell == "axisym") or (
            self.model == "probe" and self.probe_symmetry == "axisym"
        )
        return 2 if axisym else 3

    def _check(self) -> None:
        radius, pitch = self.pillar_radius, self.pitch
        lattice = self.model == "lattice"
        if pitch <= 2 * radius:
            raise ConfigError(
                self._key("spacing"),
                f"pitch {pitch:g} mm must exceed 2 x pillar_radius = {2 * radius:g} mm "
                f"(overlapping pillars; spacing_is = {self.spacing_is!r})",
            )
        if lattice and self.cell == "periodic" and pitch <= min_periodic_pitch(radius):
            raise ConfigError(
                self._key("spacing"),
                f"pitch {pitch:g} mm must exceed 4 x pillar_radius / sqrt(3) = "
                f"{min_periodic_pitch(radius):g} mm for cell = 'periodic' (the pillar must fit "
                f"inside the rhombic cell; spacing_is = {self.spacing_is!r})",
            )
        below = min(radius, self.pillar_height) if self.pillar_height > 0 else radius
        if self.rim_fillet >= below:
            raise ConfigError(
                self._key("rim_fillet"),
                f"must be below pillar_radius and pillar_height ({below:g} mm), got {self.rim_fillet!r}",
            )
        if self.model == "probe" and self.surface == "pillars" and self.pillar_height == 0:
            raise ConfigError(self._key("pillar_height"), 'must be > 0 mm with surface = "pillars" '
                              '(0 is the flat: surface = "flat")')
        if lattice and self.substrate_thickness <= self.pillar_height:
            raise ConfigError(
                self._key("substrate_thickness"),
                f"must exceed pillar_height = {self.pillar_height:g} mm, "
                f"got {self.substrate_thickness!r}",
            )
        if self.probe_height > self.probe_radius:
            raise ConfigError(
                self._key("probe_height"),
                f"must not exceed probe_radius = {self.probe_radius:g} mm "
                f"(0 < probe_height <= probe_radius), got {self.probe_height!r}",
            )
        if (self.model == "probe" and self.surface == "pillars"
                and self.probe_symmetry not in ("sector", "half")):
            raise ConfigError(
                self._key("probe_symmetry"),
                f"must be \"sector\" or \"half\" with surface = \"pillars\" (the pillar lattice "
                f"is not axisymmetric; the sector is its symmetry under the apex, the half its "
                f"symmetry under a sideways load along x), got {self.probe_symmetry!r}",
            )


@dataclass(frozen=True)
class MaterialConfig(_Section):
    """Incompressible neo-Hookean substrate. ``tissue`` (:mod:`ngrve.tissues`) fills
    ``shear_modulus`` and ``cohesive.work`` where the config does not give them."""

    TABLE: ClassVar[str] = "material"

    shear_modulus: float = field(default=0.005, metadata=_above(0, "MPa"))
    density: float = field(default=1.02e-6, metadata=_at_least(0, "kg/mm^3"))
    tissue: TissueName = "none"

    @property
    def E_star(self) -> float:
        """Plane-strain modulus E/(1 - nu^2) = 4 mu for nu = 0.5 (MPa)."""
        return 4 * self.shear_modulus


@dataclass(frozen=True)
class CohesiveConfig(_Section, BilinearOpenings):
    """Traction-separation law. With a preset, construct it by :meth:`from_preset`.

    ``delta0`` = strength/stiffness and ``deltaf`` = 2 work/strength (mm) come from
    :class:`~ngrve.lengths.BilinearOpenings`.
    """

    TABLE: ClassVar[str] = "cohesive"

    preset: PresetName = "czm3"
    law: Law = "bilinear"
    work: float = field(default=COHESIVE_PRESETS["czm3"].work, metadata=_above(0, "N/mm"))
    strength: float = field(default=COHESIVE_PRESETS["czm3"].strength, metadata=_above(0, "MPa"))
    stiffness: float = field(
        default=COHESIVE_PRESETS["czm3"].stiffness, metadata=_above(0, "N/mm^3")
    )
    activation: Activation = "contact"
    smoothing: float = field(default=0.05, metadata=_at_least(0, below=0.5))
    contact_stiffness: float = field(default=0.0, metadata=_at_least(0, "N/mm^3"))
    contact: ContactMethod = "penalty"
    shear_ratio: float = field(default=1.0, metadata=_at_least(0))
    mixed_mode: MixedMode = "effective"
    work_shear: float = field(default=0.0, metadata=_at_least(0, "N/mm"))
    bk_exponent: float = field(default=2.0, metadata=_at_least(1))
    friction: float = field(default=0.0, metadata=_at_least(0))
    friction_stiffness: float = field(default=0.0, metadata=_at_least(0, "N/mm^3"))
    viscosity: float = field(default=0.0, metadata=_at_least(0, "N s/mm^3"))
    table_opening: tuple[float, ...] = field(default=(), metadata=_at_least(0, "mm"))
    table_traction: tuple[float, ...] = field(default=(), metadata=_at_least(0, "MPa"))
    table_penetration: tuple[float, ...] = field(default=(), metadata=_above(0, "mm"))
    table_pressure: tuple[float, ...] = field(default=(), metadata=_above(0, "MPa"))

    @classmethod
    def from_preset(cls, preset: str = "czm3", **values: Any) -> Self:
        """The preset's work, strength and stiffness, and the other fields from ``values``.

        With a preset, ``values`` may repeat work, strength or stiffness only with the preset's
        values; with ``preset="none"`` they are free (and default to czm3's).
        """
        _choice(cls._key("preset"), preset, get_args(PresetName))
        table = COHESIVE_PRESETS[preset]._asdict() if preset != "none" else {}
        return cls(**{"preset": preset, **table, **values})

    @classmethod
    def from_table(cls, table: Mapping[str, Any]) -> Self:
        _check_keys(cls, table)
        return cls.from_preset(**table)

    def _check_tables(self) -> None:
        e, T = self.table_opening, self.table_traction
        x, p = self.table_penetration, self.table_pressure
        if self.law != "tabulated":
            for name in ("table_opening", "table_traction", "table_penetration", "table_pressure"):
                if getattr(self, name):
                    raise ConfigError(self._key(name), f'is for law = "tabulated" only (law is {self.law!r})')
            return
        if self.preset != "none":
            raise ConfigError(self._key("preset"), 'must be "none" with law = "tabulated" (the table '
                              f"gives work, strength and stiffness), got {self.preset!r}")
        if len(e) < 3 or len(T) != len(e):
            raise ConfigError(self._key("table_traction"), f"needs as many values as table_opening, "
                              f"at least 3, got {len(T)} and {len(e)}")
        if e[0] != 0 or any(b <= a for a, b in zip(e, e[1:])):
            raise ConfigError(self._key("table_opening"), f"must start at 0 and increase strictly, got {list(e)}")
        if T[0] != 0 or T[-1] != 0 or max(T) <= 0:
            raise ConfigError(self._key("table_traction"), f"must start and end at 0 and be > 0 "
                              f"somewhere, got {list(T)}")
        if len(x) != len(p):
            raise ConfigError(self._key("table_pressure"), f"needs as many values as "
                              f"table_penetration, got {len(p)} and {len(x)}")
        if any(b <= a for a, b in zip(x, x[1:])) or any(b <= a for a, b in zip(p, p[1:])):
            raise ConfigError(self._key("table_pressure"), "and table_penetration must increase "
                              f"strictly, got {list(x)} and {list(p)}")

    def cohesive_zone_length(self, E_star: float) -> float:
        """Cohesive-zone length E* w / sigma^2 (mm) for a plane-strain modulus E_star (MPa)."""
        return cohesive_zone_length(E_star, self.work, self.strength)

    def _check_mixed_mode(self) -> None:
        if self.mixed_mode == "bk" and self.work_shear <= 0:
            raise ConfigError(self._key("work_shear"), f'must be > 0 N/mm with mixed_mode = "bk" '
                              f"(the mode-II fracture energy), got {self.work_shear!r}")
        if self.mixed_mode != "bk" and self.work_shear != 0:
            raise ConfigError(self._key("work_shear"), f'is for mixed_mode = "bk" only (mixed_mode '
                              f"is {self.mixed_mode!r}), got {self.work_shear!r}")
        if self.bk_exponent > 10:
            raise ConfigError(self._key("bk_exponent"), f"must be in [1, 10], got {self.bk_exponent!r}")

    def _check(self) -> None:
        self._check_tables()
        self._check_mixed_mode()
        if self.contact == "augmented" and self.table_pressure:
            raise ConfigError(self._key("contact"), '"augmented" needs the contact penalty: a tabulated '
                              'contact pressure is a compliant contact, no constraint (allowed: "penalty")')
        if self.preset != "none":
            preset = COHESIVE_PRESETS[self.preset]
            for spec in fields(self):
                if spec.name not in CohesivePreset._fields:
                    continue
                expected = getattr(preset, spec.name)
                if not math.isclose(getattr(self, spec.name), expected, rel_tol=_PRESET_RTOL):
                    raise ConfigError(
                        self._key(spec.name),
                        f"conflicts with preset {self.preset!r} "
                        f"({expected:g} {spec.metadata['bounds'].unit}); "
                        'set cohesive.preset = "none" to give your own values',
                    )
                object.__setattr__(self, spec.name, expected)  # the table's exact value
        if self.law == "tabulated":  # the table's own work, strength and initial stiffness
            e, T = self.table_opening, self.table_traction
            object.__setattr__(self, "work", table_work(e, T))
            object.__setattr__(self, "strength", max(T))
            object.__setattr__(self, "stiffness", T[1] / e[1])
        if self.law == "bilinear" and self.delta0 >= self.deltaf:
            raise ConfigError(
                self._key("stiffness"),
                f"must exceed strength**2/(2*work) = {self.strength**2 / (2 * self.work):.6g} "
                f"N/mm^3 for the bilinear law (got {self.stiffness!r}: delta0 = "
                f"{self.delta0:.6g} mm >= deltaf = {self.deltaf:.6g} mm)",
            )


@dataclass(frozen=True)
class MeshConfig(_Section):
    """Mesh resolution and element order."""

    TABLE: ClassVar[str] = "mesh"

    elements_per_radius: float = field(default=10.0, metadata=_above(0))
    elements_in_cohesive_zone: float = field(default=0.0, metadata=_at_least(0))
    order: int = field(default=2, metadata=_at_least(2))
    grading: float = field(default=0.3, metadata=_above(0, below=1))
    max_size: float = field(default=0.0, metadata=_at_least(0, "mm"))
    contact_radius: float = field(default=0.0, metadata=_at_least(0, "mm"))
    build: MeshBuild = "netgen"
    interface_order: int = field(default=0, metadata=_at_least(0))
    rim_band_elements: float = field(default=0.0, metadata=_at_least(0))
    rim_band_inner: float = field(default=3.0, metadata=_above(0))
    rim_band_outer: float = field(default=6.0, metadata=_above(0))
    rim_band_core: float = field(default=0.0, metadata=_at_least(0))
    backing_elements: float = field(default=0.0, metadata=_at_least(0))
    backing_inner: float = field(default=0.0, metadata=_at_least(0, "mm"))
    fidelity: Fidelity = "auto"

    @classmethod
    def from_table(cls, table: Mapping[str, Any]) -> Self:
        """The section from a raw TOML table; a table that gives any of the keys a preset sets
        (:data:`ngrve.sizing.PRESET_KEYS`) without a ``fidelity`` is ``"custom"``: the mesh as
        given."""
        if "fidelity" not in table and any(k in table for k in sizing.PRESET_KEYS):
            table = {**table, "fidelity": "custom"}
        return super().from_table(table)


@dataclass(frozen=True)
class LoadingConfig(_Section):
    """Loading protocol: approach, compression to preload or indentation, retraction."""

    TABLE: ClassVar[str] = "loading"

    initial_gap: float = field(default=0.071, metadata=_at_least(0, "mm"))
    preload: float = field(default=1.2e-4, metadata=_at_least(0, "N"))
    indentation: float = field(default=0.0, metadata=_at_least(0, "mm"))
    preload_tolerance: float = field(default=0.02, metadata=_above(0, below=0.5))
    max_step: float = field(default=0.002, metadata=_above(0, "mm"))
    speed: float = field(default=0.01, metadata=_above(0, "mm/s"))
    shear_travel: float = field(default=0.0, metadata=_at_least(0, "mm"))
    shear_direction: float = field(default=0.0, metadata=_at_least(0, "deg", below=360))
    after_shear: AfterShear = "stop"
    normal_control: NormalControl = "displacement"
    shear_unload: float = field(default=0.0, metadata=_at_least(0))

    def _check(self) -> None:
        if self.shear_unload > 1:
            raise ConfigError(self._key("shear_unload"),
                              f"must be in [0, 1] (the share of the compressive force taken off "
                              f"before the shear phase), got {self.shear_unload!r}")
        if self.shear_unload > 0 and self.shear_travel == 0:
            raise ConfigError(self._key("shear_unload"),
                              "> 0 unloads before a shear phase: needs loading.shear_travel > 0")
        if self.preload == 0 and self.indentation == 0:
            raise ConfigError(
                self._key("preload"),
                "must be > 0 N unless indentation > 0 mm (both are 0: nothing controls the "
                "compression)",
            )


@dataclass(frozen=True)
class SolverConfig(_Section):
    """Path following and linear algebra."""

    TABLE: ClassVar[str] = "solver"

    method: Method = "arclength"
    arc_constraint: ArcConstraint = "opening"
    inverse: Inverse = "auto"
    linear: LinearMethod = "auto"
    compile: CompileMode = "auto"
    threads: int = field(default=0, metadata=_at_least(0))
    newton_tol: float = field(default=1e-8, metadata=_above(0))
    max_newton: int = field(default=30, metadata=_at_least(1))
    tangent_reuse: float = field(default=0.25, metadata=_at_least(0, below=1))
    newmark_gamma: float = field(default=0.6, metadata=_at_least(0.5))
    line_search: LineSearch = "backtracking"
    on_unstable: OnUnstable = "jump"
    snap_back: SnapBack = "jump"

    def _check(self) -> None:
        if self.newmark_gamma > 1:
            raise ConfigError(self._key("newmark_gamma"),
                              f"must be in [0.5, 1], got {self.newmark_gamma!r}")


@dataclass(frozen=True)
class OutputConfig(_Section):
    """Where the run writes its history (written as FILE.part, renamed to FILE when complete)
    and which states it keeps as snapshots (first contact, maximum compression, peak pull-off,
    the last, and every ``snapshot_every``-th step; 0 = only those four)."""

    TABLE: ClassVar[str] = "output"

    file: str = "ngrve-run.h5"
    snapshot_every: int = field(default=10, metadata=_at_least(0))

    def _check(self) -> None:
        if not self.file.strip():
            raise ConfigError(self._key("file"), "must be a non-empty file name")


_SECTIONS: Final[dict[str, type[_Section]]] = {
    section.TABLE: section
    for section in (
        GeometryConfig,
        MaterialConfig,
        CohesiveConfig,
        MeshConfig,
        LoadingConfig,
        SolverConfig,
        OutputConfig,
    )
}


@dataclass(frozen=True)
class Config:
    """A complete, validated run configuration; field names are the TOML table names."""

    geometry: GeometryConfig = field(default_factory=GeometryConfig)
    material: MaterialConfig = field(default_factory=MaterialConfig)
    cohesive: CohesiveConfig = field(default_factory=CohesiveConfig)
    mesh: MeshConfig = field(default_factory=MeshConfig)
    loading: LoadingConfig = field(default_factory=LoadingConfig)
    solver: SolverConfig = field(default_factory=SolverConfig)
    output: OutputConfig = field(default_factory=OutputConfig)

    def __post_init__(self) -> None:
        object.__setattr__(self, "mesh", sizing.resolve_mesh(self))
        g = self.geometry
        pillared = g.model == "lattice" or g.surface == "pillars"
        if self.mesh.rim_band_elements > 0 and not pillared:
            raise ConfigError("mesh.rim_band_elements", "> 0 needs pillar rims: geometry.model = "
                              "\"lattice\", or the probe with surface = \"pillars\"")
        if self.mesh.backing_elements > 0 and g.model != "lattice":
            raise ConfigError("mesh.backing_elements", "> 0 needs a backing face between pillars: "
                              "geometry.model = \"lattice\" (0 for the probe)")
        if self.mesh.backing_inner > 0:
            room = cell_room(g.cell, g.pitch)
            if self.mesh.backing_elements <= 0:
                raise ConfigError("mesh.backing_inner", "> 0 needs mesh.backing_elements > 0 "
                                  "(the refinement it bounds)")
            if self.mesh.backing_inner >= room:
                raise ConfigError("mesh.backing_inner", f"must be below {room:.6g} mm (the cell "
                                  f"radius, half the pitch, or the periodic rhombus' inscribed "
                                  f"radius), got {self.mesh.backing_inner:g}")
        if g.model == "probe" and g.surface == "pillars":
            self._check_pillared_probe()
        band, h = sizing.rim_band(self), sizing.rim_size(self)
        if band is not None and band.coarse > h:
            raise ConfigError("mesh.rim_band_elements", f"gives a band element of {band.coarse:.4g} mm, "
                              f"coarser than the rim size {h:.4g} mm; raise it above "
                              f"{self.mesh.rim_band_elements * band.coarse / h:.3g}")
        if self.cohesive.activation == "footprint" and self.geometry.model != "lattice":
            raise ConfigError("cohesive.activation", "\"footprint\" (the pillar tops touching at "
                              "first contact) needs geometry.model = \"lattice\" (allowed for the "
                              "probe: contact, always, none)")
        if self.cohesive.viscosity > 0 and self.solver.method == "arclength":
            raise ConfigError("cohesive.viscosity", "> 0 needs solver.method = \"displacement\" or "
                              "\"dynamic\" (arc-length steps have no time), got method \"arclength\"")
        if self.loading.shear_travel > 0:
            self._check_shear()
        if self.solver.method == "dynamic" and self.material.density <= 0:
            raise ConfigError("material.density", "must be > 0 kg/mm^3 for solver.method = "
                              f"\"dynamic\", got {self.material.density!r}")

    def _check_shear(self) -> None:
        """A shear phase needs a cell free to move sideways: no mirror planes, no axis."""
        g = self.geometry
        half = g.model == "probe" and g.probe_symmetry == "half"
        if not (g.model == "lattice" and g.cell == "periodic") and not half:
            model = f"cell {g.cell!r}" if g.model == "lattice" else f"probe {g.probe_symmetry!r}"
            raise ConfigError("loading.shear_travel", f"> 0 needs geometry.cell = \"periodic\" "
                              f"or geometry.probe_symmetry = \"half\" (the {model} has mirror "
                              f"planes or an axis that hold it sideways)")
        if half and self.loading.shear_direction not in (0.0, 180.0):
            raise ConfigError("loading.shear_direction", f"must be 0 or 180 degrees on the half "
                              f"probe (its mirror plane y = 0 holds the travel), got "
                              f"{self.loading.shear_direction!r}")
        if self.solver.method == "dynamic" or self.cohesive.viscosity > 0:
            raise ConfigError("loading.shear_travel", "> 0 needs quasi-static steps "
                              "(solver.method = \"displacement\" or \"arclength\", no viscosity)")

    def probe_contact_radius(self) -> float:
        """Hertz contact radius (mm) of the probe at the indentation, or at the preload
        (:mod:`ngrve.reference`)."""
        g, load = self.geometry, self.loading
        depth = load.indentation or reference.hertz_indentation(self.E_star, g.probe_radius,
                                                                load.preload)
        return reference.hertz_radius(g.probe_radius, depth)

    def _check_pillared_probe(self) -> None:
        """A probe on pillars must press more than one pillar top, and over a centroid reach a
        pillar at all (the Hertz contact radius at the preload or indentation)."""
        g = self.geometry
        a = self.probe_contact_radius()
        load = "loading.indentation" if self.loading.indentation > 0 else "loading.preload"
        reach = apex_to_pillar(g.pitch, g.pillar_radius, g.probe_placement)
        for limit, why in ((g.pillar_radius, f"inside one pillar top (pillar_radius {g.pillar_radius:g} "
                            "mm): that is the smooth probe on a flat (surface = \"flat\")"),
                           (reach, f"short of the nearest pillar rim {reach:.4g} mm from the apex "
                            f"(probe_placement = {g.probe_placement!r})")):
            if a <= limit:
                raise ConfigError("geometry.probe_radius", f"with {load} gives a contact radius of "
                                  f"{a:.4g} mm, {why}; raise probe_radius or {load.split('.')[1]}")

    @property
    def E_star(self) -> float:
        """Plane-strain modulus of the substrate (MPa)."""
        return self.material.E_star

    @classmethod
    def from_dict(cls, raw: Mapping[str, Any]) -> Self:
        """The config from raw tables (as read from TOML); missing tables and keys take defaults."""
        for name, table in raw.items():
            if name not in _SECTIONS:
                raise ConfigError(name, f"unknown table (allowed: {', '.join(_SECTIONS)})")
            if not isinstance(table, Mapping):
                raise _not_a_table(name, table)
        raw = _with_tissue(raw)
        return cls(**{name: kind.from_table(raw.get(name, {})) for name, kind in _SECTIONS.items()})

    @classmethod
    def from_toml(cls, text: str) -> Self:
        """The config from TOML text; a syntax error raises ConfigError with key ``<toml>``."""
        return cls.from_dict(_parse_toml(text, "<toml>"))

    @classmethod
    def from_flat(cls, flat: Mapping[str, Any]) -> Self:
        """The inverse of :meth:`as_flat`."""
        return cls.from_dict(_merged({}, flat))

    def to_dict(self) -> dict[str, dict[str, Scalar]]:
        return asdict(self)

    def to_toml(self, ranges: bool = False) -> str:
        """The resolved config, every key, one table per concern, units as comments; with
        ``ranges`` each key's allowed range with its unit (``> 0 mm``) or its choices instead
        (``ngrve config``: a file to start from)."""
        comments = {}
        for section in _SECTIONS.values():
            for spec in fields(section):
                key = section._key(spec.name)
                if "bounds" in spec.metadata:
                    bounds = spec.metadata["bounds"]
                    comments[key] = str(bounds) if ranges else bounds.unit
                elif ranges and get_origin(spec.type) is Literal:
                    comments[key] = "one of " + ", ".join(f'"{c}"' for c in get_args(spec.type))
        set_by_fidelity = set()
        if ranges and self.mesh.fidelity != "custom":
            # a file to edit: the keys the preset sets stay comments, so that a changed cell or
            # rim gets its own preset (an uncommented key makes the mesh "custom")
            set_by_fidelity = {f"mesh.{k}" for k in sizing.PRESET_KEYS}
            for key in set_by_fidelity:
                comments[key] += f"; set by mesh.fidelity = \"{self.mesh.fidelity}\""
        return _dump_toml(self.to_dict(), comments, set_by_fidelity)

    def as_flat(self) -> dict[str, Scalar]:
        """Values by dotted key, e.g. ``{"geometry.cell": "wedge", ...}`` (a table's values, e.g.
        ``cohesive.table_opening``, as a tuple of floats)."""
        return {
            f"{name}.{key}": value
            for name, table in self.to_dict().items()
            for key, value in table.items()
        }

    def replace(self, **changes: Any) -> Self:
        """A validated copy with values changed by dotted key.

        ``config.replace(**{"geometry.cell": "triangle"})``. Changing ``cohesive.preset`` to a
        preset also takes that preset's work, strength and stiffness unless they are changed too.
        A mesh of ``fidelity`` "auto" or a preset is resolved again for the changed config
        (another cell or rim gets its own preset keys) unless the changes give mesh keys.
        """
        raw = self.to_dict()
        if "material.tissue" in changes:  # the new tissue's values, unless changed too
            raw["material"].pop("shear_modulus")
            if "cohesive.work" not in changes and "cohesive.preset" not in changes:
                raw["cohesive"].pop("work")
        if not any(key.startswith("mesh.") and key.split(".", 1)[1] in sizing.PRESET_KEYS
                   for key in changes):
            raw["mesh"] = sizing.unresolved(raw["mesh"])  # the preset resolves afresh
        return self.from_dict(_merged(raw, changes))


def _with_tissue(raw: Mapping[str, Any]) -> dict:
    """Raw tables with ``material.tissue``'s modulus and adhesion energy filled in where not
    given (:mod:`ngrve.tissues`): shear_modulus = E / 3; cohesive.work = w with the adhesive's
    strength and stiffness (of ``cohesive.preset``, czm3 by default) as its own values
    (preset "none"), unless the cohesive table gives ``work`` itself."""
    name = raw.get("material", {}).get("tissue", "none")
    if name == "none":
        return dict(raw)
    _choice("material.tissue", name, get_args(TissueName))
    t = tissues.tissue(name)
    material = {"shear_modulus": t.shear_modulus, **raw["material"]}
    cohesive = dict(raw.get("cohesive", {}))
    if "work" not in cohesive:
        preset = _choice("cohesive.preset", cohesive.pop("preset", "czm3"), get_args(PresetName))
        law = COHESIVE_PRESETS[preset]._asdict() if preset != "none" else {}
        cohesive = {**law, **cohesive, "preset": "none", "work": t.work}
    return {**raw, "material": material, "cohesive": cohesive}


def load_config(
    path: str | os.PathLike[str] | None = None, overrides: Sequence[str] = ()
) -> Config:
    """The config from a TOML file (``None``: defaults), changed by ``"table.key=value"`` overrides.

    An override's value is read as a TOML value if it is one (``6``, ``1e-3``, ``true``,
    ``"text"``) and as a bare string otherwise (``geometry.cell=triangle``); later overrides win.
    Overrides apply to the file's raw tables with the rules of :meth:`Config.replace`.
    """
    raw = {} if path is None else _read_toml(path)
    changes = dict(_parse_override(item) for item in overrides)
    return Config.from_dict(_merged(raw, changes))


def _not_a_table(name: str, value: object) -> ConfigError:
    return ConfigError(name, f"must be a table, got {value!r}")


def _merged(raw: Mapping[str, Any], changes: Mapping[str, Any]) -> dict[str, Any]:
    """A copy of raw tables with dotted-key changes applied.

    A change of ``cohesive.preset`` to a preset drops the raw work, strength and stiffness (the
    new preset sets them) unless the changes give them too.
    """
    merged = {
        name: dict(table) if isinstance(table, Mapping) else table for name, table in raw.items()
    }
    cohesive = merged.get("cohesive")
    if isinstance(cohesive, dict) and changes.get("cohesive.preset", "none") != "none":
        for name in CohesivePreset._fields:
            if f"cohesive.{name}" not in changes:
                cohesive.pop(name, None)
    for key, value in changes.items():
        table_name, dot, name = key.partition(".")
        if not (table_name and dot and name):
            raise ConfigError(key, "expected a dotted key 'table.key'")
        table = merged.setdefault(table_name, {})
        if not isinstance(table, dict):
            raise _not_a_table(table_name, table)
        table[name] = value
    return merged


def _parse_override(item: str) -> tuple[str, Any]:
    key, equals, text = item.partition("=")
    key = key.strip()
    table, dot, name = key.partition(".")
    if not (equals and table and dot and name):
        raise ConfigError("--set", f"expected table.key=value, got {item!r}")
    text = text.strip()
    try:
        return key, tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return key, text


def _read_toml(path: str | os.PathLike[str]) -> dict[str, Any]:
    source = os.fspath(path)
    try:
        text = Path(path).read_text(encoding="utf-8")
    except OSError as error:
        raise ConfigError(source, error.strerror or str(error)) from error
    except UnicodeDecodeError as error:
        reason = f"not UTF-8 text ({error.reason} at byte {error.start})"
        raise ConfigError(source, reason) from error
    return _parse_toml(text, source)


def _parse_toml(text: str, source: str) -> dict[str, Any]:
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise ConfigError(source, str(error)) from error


_BARE_KEY: Final = re.compile(r"[A-Za-z0-9_-]+")
_ESCAPES: Final = {
    '"': '\\"', "\\": "\\\\", "\b": "\\b", "\t": "\\t", "\n": "\\n", "\f": "\\f", "\r": "\\r"
}


def _toml_string(text: str) -> str:
    def escape(char: str) -> str:
        if char in _ESCAPES:
            return _ESCAPES[char]
        return f"\\u{ord(char):04x}" if char < " " or char == "\x7f" else char

    return '"' + "".join(escape(char) for char in text) + '"'


def _toml_key(key: str) -> str:
    return key if _BARE_KEY.fullmatch(key) else _toml_string(key)


def _toml_value(value: Scalar | Sequence[Scalar]) -> str:
    # bool before int: bool is a subclass of int.
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return repr(value)  # shortest exact round trip; "inf" and "nan" are TOML too
    if isinstance(value, str):
        return _toml_string(value)
    return "[" + ", ".join(_toml_value(item) for item in value) + "]"


def _dump_toml(
    tables: Mapping[str, Mapping[str, Scalar | Sequence[Scalar]]], comments: Mapping[str, str],
    commented: set[str] = frozenset(),
) -> str:
    """TOML text of tables of scalars (and lists of scalars); ``comments`` by dotted key; the
    ``commented`` keys as comment lines."""
    blocks = []
    for name, table in tables.items():
        lines = [f"[{_toml_key(name)}]"]
        for key, value in table.items():
            comment = comments.get(f"{name}.{key}")
            line = ("# " if f"{name}.{key}" in commented else "") + f"{_toml_key(key)} = {_toml_value(value)}"
            lines.append(f"{line}  # {comment}" if comment else line)
        blocks.append("\n".join(lines) + "\n")
    return "\n".join(blocks)
