"""The Exudyn side of `cargo bench --bench exudyn` (issue 19): the same models as flexcut's,
built the way an Exudyn user builds a flexible body from an FE code's matrices.

The Rust bench writes, for each model, the free FE stiffness and mass matrices of the mesh
(MatrixMarket, 3 DOFs per node in node order, N/m and kg), the node coordinates (m, in the
body frame) and a `case.json` with the model's parameters. This script

- reads them into `exudyn.FEM.FEMinterface`, computes the Hurty–Craig–Bampton modes with RBE2
  (rigid) boundaries on the same node sets and the same number of fixed-interface eigenmodes
  flexcut uses (`ComputeHurtyCraigBamptonModes`, the first boundary's rigid-body motion
  excluded: it is the floating frame, as in flexcut's reduction),
- adds `ObjectFFRFreducedOrder` bodies (C++ implementation, `AddObjectFFRFreducedOrder`), the
  joints (`GenericJoint` on `MarkerSuperElementRigid`) and bearings (`CartesianSpringDamper` on
  `MarkerSuperElementPosition`), gravity, and one position sensor per traced point,
- integrates with Exudyn's generalized-alpha solver at the same step and spectral radius as
  flexcut (its defaults otherwise: relative tolerance 1e-8, dense linear solver; modified
  Newton unless case.json says "modified_newton": false), and
- writes `exudyn.json`: the solve's wall time (setup excluded, as on flexcut's side), Newton
  iterations and Jacobian computations, and the traces sampled at every step.

Run by the bench: `python3 peer.py CASE_DIR`. Needs `pip install exudyn==1.13.6 scipy`.
"""

import json
import sys
import time

import numpy as np
import scipy.io

import exudyn as exu
import exudyn.itemInterface as ii
from exudyn.FEM import FEMinterface, HCBstaticModeSelection, ObjectFFRFreducedOrderInterface


def flexible_body(mbs, case_dir, body):
    """One Craig–Bampton body from the files the bench wrote; returns the object and the
    boundary node lists (0-based) with their equal weights."""
    fem = FEMinterface()
    coords = np.loadtxt(f"{case_dir}/{body['mesh']}_nodes.txt") + np.array(body["offset"])
    fem.nodes = {"Position": coords}
    fem.stiffnessMatrix = scipy.io.mmread(f"{case_dir}/{body['mesh']}_K.mtx").tocsr()
    fem.massMatrix = scipy.io.mmread(f"{case_dir}/{body['mesh']}_M.mtx").tocsr()
    length = coords[:, 0].max() - coords[:, 0].min()
    tol = 1e-9 * length
    boundaries = []
    for x in body["boundaries_x"]:
        nodes = [int(i) for i in np.nonzero(np.abs(coords[:, 0] - x) < tol)[0]]
        boundaries.append(nodes)
    fem.ComputeHurtyCraigBamptonModes(
        boundaryNodesList=boundaries,
        nEigenModes=body["modes"],
        useSparseSolver=True,
        computationMode=HCBstaticModeSelection.RBE2,
    )
    cms = ObjectFFRFreducedOrderInterface(fem)
    obj = cms.AddObjectFFRFreducedOrder(
        mbs,
        positionRef=body["position"],
        initialVelocity=body.get("velocity", [0, 0, 0]),
        initialAngularVelocity=body.get("angular_velocity", [0, 0, 0]),
        gravity=body["gravity"],
        color=[0.1, 0.9, 0.1, 1.0],
    )
    weights = [[1.0 / len(b)] * len(b) for b in boundaries]
    return obj["oFFRFreducedOrder"], boundaries, weights, fem


def main():
    case_dir = sys.argv[1]
    with open(f"{case_dir}/case.json") as f:
        case = json.load(f)
    mbs_setup = time.perf_counter()
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    ground = mbs.AddObject(ii.ObjectGround())
    bodies = {}
    for b in case["flexible"]:
        bodies[b["name"]] = flexible_body(mbs, case_dir, b)
    for r in case.get("rigid", []):
        # Euler parameters at the identity and their rates 0.5 (0, omega) for the world
        # angular velocity omega
        w = r.get("angular_velocity", [0, 0, 0])
        node = mbs.AddNode(
            ii.NodeRigidBodyEP(
                referenceCoordinates=r["position"] + [1, 0, 0, 0],
                initialVelocities=r.get("velocity", [0, 0, 0]) + [0, 0.5 * w[0], 0.5 * w[1], 0.5 * w[2]],
            )
        )
        inertia = r["inertia"]
        obj = mbs.AddObject(
            ii.ObjectRigidBody(
                physicsMass=r["mass"],
                physicsInertia=[inertia, inertia, inertia, 0, 0, 0],
                nodeNumber=node,
            )
        )
        bodies[r["name"]] = (obj, None, None, None)
        m = mbs.AddMarker(ii.MarkerBodyMass(bodyNumber=obj))
        mbs.AddLoad(ii.Gravity(markerNumber=m, loadVector=r["gravity"]))

    def marker(spec, rigid):
        """A marker on ground, on a rigid body (at a local point) or on a flexible body's
        boundary (RBE2 node set, equal weights)."""
        if spec["body"] == "ground":
            if rigid:
                return mbs.AddMarker(ii.MarkerBodyRigid(bodyNumber=ground, localPosition=spec["at"]))
            return mbs.AddMarker(ii.MarkerBodyPosition(bodyNumber=ground, localPosition=spec["at"]))
        obj, boundaries, weights, _ = bodies[spec["body"]]
        if boundaries is None:
            if rigid:
                return mbs.AddMarker(ii.MarkerBodyRigid(bodyNumber=obj, localPosition=spec["at"]))
            return mbs.AddMarker(ii.MarkerBodyPosition(bodyNumber=obj, localPosition=spec["at"]))
        k = spec["boundary"]
        if rigid:
            return mbs.AddMarker(
                ii.MarkerSuperElementRigid(
                    bodyNumber=obj,
                    offset=[0, 0, 0],
                    meshNodeNumbers=np.array(boundaries[k]),
                    weightingFactors=weights[k],
                )
            )
        return mbs.AddMarker(
            ii.MarkerSuperElementPosition(bodyNumber=obj, meshNodeNumbers=np.array(boundaries[k]), weightingFactors=weights[k])
        )

    for s in case.get("bearings", []):
        mbs.AddObject(
            ii.CartesianSpringDamper(
                markerNumbers=[marker(s["marker1"], False), marker(s["marker2"], False)],
                stiffness=s["k"],
                damping=s["c"],
            )
        )
    for j in case.get("joints", []):
        mbs.AddObject(
            ii.GenericJoint(
                markerNumbers=[marker(j["marker1"], True), marker(j["marker2"], True)],
                constrainedAxes=j["constrained"],
            )
        )
    sensors = []
    for t in case["traces"]:
        m = marker(t, False)
        sensors.append(mbs.AddSensor(ii.SensorMarker(markerNumber=m, outputVariableType=exu.OutputVariableType.Position, storeInternal=True)))
    mbs.Assemble()

    ss = exu.SimulationSettings()
    ti = ss.timeIntegration
    ti.numberOfSteps = case["steps"]
    ti.endTime = case["steps"] * case["step"]
    ti.generalizedAlpha.spectralRadius = case["rho_inf"]
    # the bench runs both Newton variants and reports the faster: Exudyn's default modified
    # Newton, or full Newton (a new Jacobian every iteration), which can win where the
    # modified one rebuilds its Jacobian at almost every step anyway
    ti.newton.useModifiedNewton = bool(case.get("modified_newton", True))
    ti.verboseMode = 0
    ss.solutionSettings.writeSolutionToFile = False
    ss.solutionSettings.sensorsWritePeriod = case["step"]
    ss.displayComputationTime = False
    ss.displayStatistics = False
    solver = exu.MainSolverImplicitSecondOrder()
    setup = time.perf_counter() - mbs_setup
    t0 = time.perf_counter()
    ok = solver.SolveSystem(mbs, ss)
    solve = time.perf_counter() - t0
    traces = {}
    for t, s in zip(case["traces"], sensors):
        d = mbs.GetSensorStoredData(s)
        traces[t["name"]] = {"t": d[:, 0].tolist(), "x": d[:, 1].tolist(), "y": d[:, 2].tolist(), "z": d[:, 3].tolist()}
    fem = next(iter(bodies.values()))[3]  # the first flexible body's
    out = {
        "exudyn": exu.__version__,
        "modified_newton": bool(ti.newton.useModifiedNewton),
        "ok": bool(ok),
        "setup_seconds": setup,
        "solve_seconds": solve,
        "steps": int(solver.it.currentStepIndex),
        "newton_iterations": int(solver.it.newtonStepsCount),
        "jacobians": int(solver.it.newtonJacobiCount),
        "coordinates": int(solver.GetODE2size()),
        "constraints": int(solver.GetAEsize()),
        "eigen_hz": [float(f) for f in fem.GetEigenFrequenciesHz()] if fem is not None else [],
        "traces": traces,
    }
    with open(f"{case_dir}/exudyn.json", "w") as f:
        json.dump(out, f)


if __name__ == "__main__":
    main()
