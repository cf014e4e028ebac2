"""Writers of the discovered scene (world frame, z up, metres, radians).

- :func:`houseditto.export.twin.write_twin`: every twin file at once (URDF, static mesh, PLY clouds);
- :mod:`houseditto.export.urdf`: ``scene.urdf`` + ``static.obj`` (parts as jointed boxes);
- :mod:`houseditto.export.collision`: the static scene's collision boxes;
- :mod:`houseditto.export.clouds`: ``static.ply``, ``segmented.ply``, ``parts/part_XX_<label>.ply``;
- :mod:`houseditto.export.labels`: door / drawer / lid / flap / sliding panel per part;
- :mod:`houseditto.export.boxes`: oriented boxes, their inertia and their sweep over a joint range;
- :mod:`houseditto.export.report`: ``summary.json`` and ``report.md``.
"""
