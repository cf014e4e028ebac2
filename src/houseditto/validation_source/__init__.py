"""An independent validation source: articulated scenes built by code that shares nothing with the
training generator (:mod:`houseditto.assets.furniture`, ``apartment``, ``parts``), never trained on.

What it contains (the default set, ``python -m houseditto.validation_source --out DIR``): 10 scenes,
about 100 movable joints, one kitchen-sized object with 22–28 joints. Categories: free-standing
cabinets from 0.3 m boxes to 2.4 m wardrobes, tall cabinets, drawer units (3–6 drawers, small ones side by
side), microwaves (side-hinged door), refrigerators (door over freezer drawer, two doors, or
freezer door over door), dishwashers and ovens (bottom-hinged flaps), chests and small boxes with a
top-hinged lid, desks with a drawer pedestal, sliding-door sideboards, a cabinet or a microwave
standing on another object, and a kitchen (base run under a worktop, wall units on a back panel,
a tall fridge or oven column). Static clutter: boxes and tables. Ground truth is the URDFs: read it
with :class:`houseditto.sim.world.PyBulletWorld` (``.joints``); ``manifest.json`` lists scenes,
objects and joint counts.

How it differs from the training generator:

* geometry is triangle meshes written by :mod:`.mesh` (chamfered panels, recessed shaker fronts,
  rounded worktops, tops and appliance shells, plinths, overhanging worktops, 1–6 mm gaps between
  fronts and carcass), with box collision shapes;
* URDF conventions of other tools (:mod:`.model`): link frames at a part's corner, centre or hinge
  end, rotated link and inertial frames, joint origins away from the parent origin, revolute axes
  non-unit or negative (``0 0 -2``) with the limit range on the matching side, masses from grams
  (handles) to tens of kg, ``<dynamics damping friction>``, handles as fixed links (bar, knob, none,
  recessed grip);
* uniform grey or faintly tinted, carcass and fronts the same colour, no textures;
* free-standing on a floor slab with no walls, each group at a random yaw (:mod:`.scenes`); object
  frames face −y (not +x) with the origin at the front-left-bottom corner.

Every revolute part opens ≥ 30° (92–125° doors, 75–90° flaps, 80–105° lids), every prismatic part
≥ 15 cm, outward whatever the limit sign (:mod:`.kit`). Units: metres, radians; world z up.

Layer: bottom (imports only ``conventions``, ``errors``, ``io_utils``, ``assets.scene_spec``, numpy).
"""

from houseditto.validation_source.scenes import DEFAULT_SCENES, RECIPES, build_validation_set, write_scene

__all__ = ["DEFAULT_SCENES", "RECIPES", "build_validation_set", "write_scene"]
