"""What erodem's YADE scripts share (METHODS Appendix A): the material (FrictMat young =
k_n/D, poisson = k_t/k_n), frictionless walls from aabbWalls (ids 0-5: x-, x+, y-, y+, z-,
z+; K_n = k_n/2 of the particle), spheres from an "x y z r" file, and the engine list.
Used by pipeline/peer/yade_shear.py, yade_compact.py and pipeline/bench/yade_scene.py, run as
`yade -n -x script.py DIR` (each puts this folder on sys.path first)."""
import math

from yade import *  # noqa: F401,F403 (O and the engine classes)
from yade.minieigenHP import Vector3
from yade.utils import aabbWalls, sphere


def build_scene(p, friction_deg, spheres_file):
    """Materials, walls and spheres; returns (sphere material id, wall ids, sphere ids,
    wall thickness). p: scene.json with young, poisson, density, lo, hi."""
    mat = O.materials.append(FrictMat(young=p["young"], poisson=p["poisson"],
                                      frictionAngle=math.radians(friction_deg),
                                      density=p["density"], label="spheres"))
    O.materials.append(FrictMat(young=p["young"], poisson=p["poisson"], frictionAngle=0.0,
                                density=0.0, label="walls"))
    lo, hi = Vector3(*p["lo"]), Vector3(*p["hi"])
    thick = 0.1 * min(hi - lo)
    walls = O.bodies.append(aabbWalls([lo, hi], thickness=thick, material="walls"))
    ids = []
    for line in open(spheres_file):
        x, y, z, r = map(float, line.split())
        ids.append(O.bodies.append(sphere((x, y, z), r, material="spheres")))
    return mat, walls, ids, thick


def set_engines(damping, controllers, before=()):
    """The DEM loop: `before` (e.g. a radius growth), contact detection and law, the
    `controllers` (time stepper, TriaxialStressController), NewtonIntegrator."""
    O.engines = list(before) + [
        ForceResetter(),
        InsertionSortCollider([Bo1_Sphere_Aabb(), Bo1_Box_Aabb()]),
        InteractionLoop([Ig2_Sphere_Sphere_ScGeom(), Ig2_Box_Sphere_ScGeom()],
                        [Ip2_FrictMat_FrictMat_FrictPhys()],
                        [Law2_ScGeom_FrictPhys_CundallStrack()]),
    ] + list(controllers) + [NewtonIntegrator(damping=damping)]
