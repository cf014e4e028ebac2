"""Views rendered side by side: a batch of cameras shared between this process and helper processes.

TinyRenderer renders on one core. A robot's look is three views (an observation) or dozens (a
scan), one after the other, while a process that has the machine to itself (``houseditto run
--threads 2``) leaves its other cores idle. :class:`SideRenderer` keeps a copy of the scene in each
of its helper processes (``spawn``ed, single-threaded, ending with this process:
:func:`~houseditto.workers.start_worker`); for every batch of views it sends each helper the
scene's state (:meth:`~houseditto.sim.world.PyBulletWorld.render_state`: every body's base pose and
every movable joint's value, as PyBullet holds them) and its cameras, renders its own share
meanwhile, and takes the images back in the cameras' order.
Everything else of a capture (the sensor model's random draws, the back-projection) stays in the
calling process, in order, so the clouds are those of one process rendering alone: a copy given
those values renders every pixel the same (``tests/test_side_render.py``). A helper that fails
leaves every later view to this process, with one warning.

The requests go down a pipe from the calling thread itself: PyBullet holds the GIL while it
renders, so a request left to a queue's feeder thread (:mod:`concurrent.futures`) would wait for
this process's render to end, and the two renders would run one after the other.
"""

from __future__ import annotations

import logging

import numpy as np

from houseditto.sim.camera import Camera, render

Image = tuple[np.ndarray, np.ndarray, np.ndarray]
"""One view's :func:`~houseditto.sim.camera.render`: rgb, depth buffer, segmentation."""


def _serve(conn, scene, parent_pid: int) -> None:
    """A helper process: load ``scene``, then answer each ``(state, cameras)`` on ``conn`` with their
    renders in that state, until ``None`` or the pipe closes."""
    from houseditto.sim.world import PyBulletWorld
    from houseditto.workers import start_worker

    start_worker(parent_pid)
    with PyBulletWorld(scene) as world:
        while (request := _receive(conn)) is not None:
            state, cams = request
            world.set_render_state(state)
            conn.send([render(world, cam) for cam in cams])


def _receive(conn):
    try:
        return conn.recv()
    except EOFError:
        return None


class SideRenderer:
    """Renders batches of views of ``scene`` here and in ``helpers`` other processes (module
    docstring); a context manager (or call :meth:`close`)."""

    def __init__(self, scene, helpers: int):
        import os
        from multiprocessing import get_context

        context = get_context("spawn")
        self._links, self._procs = [], []
        for _ in range(max(0, int(helpers))):
            here, there = context.Pipe()
            proc = context.Process(target=_serve, args=(there, scene, os.getpid()), daemon=True,
                                   name="houseditto-render")
            try:
                proc.start()
            except (OSError, RuntimeError) as e:  # no process to be had: this one renders
                logging.getLogger("houseditto").warning("no render helper could start (%s): views rendered here", e)
                here.close()
                break
            finally:
                there.close()
            self._links.append(here)
            self._procs.append(proc)

    def render(self, world, cams: list[Camera]) -> list[Image]:
        """:func:`~houseditto.sim.camera.render` of each of ``cams`` by ``world`` (a load of this
        renderer's scene), in order: view ``i`` by process ``i mod (helpers + 1)``, this one being 0."""
        links = list(self._links)
        slots = len(links) + 1
        if slots == 1 or len(cams) < 2:
            return [render(world, cam) for cam in cams]
        images: list = [None] * len(cams)
        sent = []
        state = world.render_state()
        for k, link in enumerate(links[:len(cams) - 1], start=1):
            try:
                link.send((state, cams[k::slots]))
                sent.append(k)
            except OSError as e:
                self._fail(e)
        images[::slots] = [render(world, cam) for cam in cams[::slots]]
        for k in sent:
            try:
                images[k::slots] = links[k - 1].recv()
            except (OSError, EOFError) as e:
                self._fail(e)
        for k in range(1, slots):  # views a failed helper did not return
            if any(image is None for image in images[k::slots]):
                images[k::slots] = [render(world, cam) for cam in cams[k::slots]]
        return images

    @property
    def side_by_side(self) -> int:
        """How many views a batch renders at once: this process and every live helper."""
        return len(self._links) + 1

    def _fail(self, error: Exception) -> None:
        if self._links:  # the first failure: say it once
            logging.getLogger("houseditto").warning("a render helper failed (%s): every view rendered here from "
                                                    "now on", error or type(error).__name__)
        self.close()

    def close(self) -> None:
        """Stop the helpers (idempotent); later batches are rendered here."""
        links, procs = self._links, self._procs
        self._links, self._procs = [], []
        for link in links:
            try:
                link.send(None)
            except OSError:
                pass
            link.close()
        for proc in procs:
            proc.join(timeout=5)
            if proc.is_alive():
                proc.kill()

    def __enter__(self) -> SideRenderer:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
