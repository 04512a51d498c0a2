"""YADE's pore-scale finite-volume flow (FlowEngine, PFV: Chareyre et al. 2012) on an erodem
packing: the permeability along x with the pressure fixed on the x walls, no flow through the
others. Run as `yade -n -x yade_flow.py DIR`: DIR holds scene.json (lo, hi, viscosity) and
spheres.txt (x y z r); writes DIR/yade_flow.json with k, the flux and the cross-section used.
Called by pipeline/peer/peer_flow.py (and tests/py/test_flow_peer.py)."""
import json
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(sys.argv[0] if sys.argv[0].endswith(".py") else __file__)), ".."))
from yade import *  # noqa: F401,F403,E402
from yade.minieigenHP import Vector3  # noqa: E402
from yade.utils import aabbWalls, sphere  # noqa: E402

d = sys.argv[-1]
p = json.load(open(os.path.join(d, "scene.json")))
O.materials.append(FrictMat(young=1e8, poisson=0.5, frictionAngle=0.5, density=2600, label="m"))
lo, hi = Vector3(*p["lo"]), Vector3(*p["hi"])
# FlowEngine puts each boundary plane at the wall body's *centre* (FlowEngine.wallThickness is 0 in
# 2023.02a, and even when set it only moves the bounding sphere, not Boundary::p). Zero-thickness walls
# put the centre on the box face; thick aabbWalls leave a free-fluid gap of thickness/2 on every face.
walls = O.bodies.append(aabbWalls([lo, hi], thickness=0.0, material="m"))
for line in open(os.path.join(d, "spheres.txt")):
    x, y, z, r = map(float, line.split())
    O.bodies.append(sphere((x, y, z), r, material="m"))
flow = FlowEngine(dead=1, viscosity=p["viscosity"], useSolver=3, permeabilityFactor=1.0,
                  meshUpdateInterval=1000000, defTolerance=-1,
                  bndCondIsPressure=[1, 1, 0, 0, 0, 0], bndCondValue=[p["p_in"], p["p_out"], 0, 0, 0, 0],
                  boundaryUseMaxMin=[0, 0, 0, 0, 0, 0], wallThickness=0.0,
                  slipBoundary=False)  # no-slip lateral walls (the 2023.02a default is True: symmetry planes)
flow.wallIds = list(walls)  # x-, x+, y-, y+, z-, z+ (aabbWalls order = FlowEngine order)
O.engines = [ForceResetter(), InsertionSortCollider([Bo1_Sphere_Aabb(), Bo1_Box_Aabb()]),
             InteractionLoop([Ig2_Sphere_Sphere_ScGeom(), Ig2_Box_Sphere_ScGeom()],
                             [Ip2_FrictMat_FrictMat_FrictPhys()], [Law2_ScGeom_FrictPhys_CundallStrack()]),
             flow, NewtonIntegrator(damping=0.3)]
O.dt = 1e-9
flow.dead = 0
flow.emulateAction()
q_in = flow.getBoundaryFlux(walls[0])
q_out = flow.getBoundaryFlux(walls[1])
size = hi - lo
area = size[1] * size[2]
k = abs(q_in) * p["viscosity"] * size[0] / (area * (p["p_in"] - p["p_out"]))
json.dump({"k": k, "q_in": q_in, "q_out": q_out, "area": area, "length": size[0]},
          open(os.path.join(d, "yade_flow.json"), "w"))
print("YADE_FLOW", k, q_in, q_out, "viscosity", flow.viscosity, "permeabilityFactor", flow.permeabilityFactor)
