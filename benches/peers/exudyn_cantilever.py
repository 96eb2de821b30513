#!/usr/bin/env python3
"""Peer timing: Exudyn on the flapsweep cantilever-step benchmark.

Measures the wall time of mbs.SolveDynamic (time.perf_counter around the solve
only, after mbs.Assemble()) for the problem of configs/decks/cantilever-step.toml
with the settings of benches/structure.rs (which overrides rho_inf to 0.8):
a straight cantilever of length 1 along x, clamped at x = 0, N geometrically
exact beam elements (ObjectBeamGeometricallyExact on NodeRigidBodyRotVecLG
nodes), dead tip force [0, 1, 0] from t = 0, Lie-group generalized-alpha with
rho_inf = 0.8, fixed step 1e-3 to t_end = 2 (2000 steps). No graphics, no
files, no sensors, no Python callbacks.

Run:   python3 benches/peers/exudyn_cantilever.py [N] [nodes] [newton] [linsolver]
         N          number of elements (default 8; e.g. 32)
         nodes      'lg' (default, NodeRigidBodyRotVecLG + Lie-group integrator) or
                    'rxyz' (NodeRigidBodyRxyz, Tait-Bryan angles, classical
                    generalized-alpha; a cross-check, see the Newton note below)
         newton     'full' (default, Jacobian every iteration, like flapsweep)
                    or 'modified' (Exudyn's default modified Newton)
         linsolver  'sparse' (default, EigenSparse LU, like flapsweep) or 'dense'
                    (Exudyn's default EXUdense)
"""
import sys
import time

import numpy as np
import exudyn as exu
from exudyn.itemInterface import (ObjectGround, MarkerBodyRigid, MarkerNodeRigid,
                                  MarkerNodePosition, NodeRigidBodyRotVecLG, NodeRigidBodyRxyz,
                                  ObjectBeamGeometricallyExact, ObjectJointGeneric,
                                  LoadForceVector)

N = int(sys.argv[1]) if len(sys.argv) > 1 else 8
NODES = sys.argv[2] if len(sys.argv) > 2 else 'lg'
NEWTON = sys.argv[3] if len(sys.argv) > 3 else 'full'
LINSOLVER = sys.argv[4] if len(sys.argv) > 4 else 'sparse'
L, DT, T_END, RHO_INF = 1.0, 1e-3, 2.0, 0.8


def section():
    """Section properties of the deck. Exudyn's 6x6 stiffness relates
    [n; m] = C [eps; kappa] in the cross-section frame (x = beam axis), i.e. the
    order is (axial, shear y, shear z, twist, bend y, bend z) - the same order as
    flapsweep's (axial, shear2, shear3, twist, bend2, bend3), with local y = deck
    section_axis2 = global y (zero reference rotation of the nodes)."""
    s = exu.BeamSection()
    s.stiffnessMatrix = np.diag([1e4, 4e3, 4e3, 0.8, 1.0, 1.0])  # EA, GA2, GA3, GJ, EI2, EI3
    s.dampingMatrix = np.zeros((6, 6))                           # undamped material
    s.massPerLength = 1.0
    s.inertia = np.diag([2e-4, 1e-4, 1e-4])                      # polar, about y, about z (per length)
    return s


def build(n):
    """Cantilever with n elements; returns (SystemContainer, mbs, tip node)."""
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    sec = section()
    Node = NodeRigidBodyRotVecLG if NODES == 'lg' else NodeRigidBodyRxyz
    nodes = [mbs.AddNode(Node(referenceCoordinates=[i * L / n, 0, 0, 0, 0, 0]))
             for i in range(n + 1)]
    for i in range(n):
        mbs.AddObject(ObjectBeamGeometricallyExact(nodeNumbers=[nodes[i], nodes[i + 1]],
                                                   length=L / n, sectionData=sec))
    # clamp: all 6 relative coordinates between a ground frame and node 0 constrained
    # (Lagrange multipliers, index-3 position level)
    ground = mbs.AddObject(ObjectGround())
    mGround = mbs.AddMarker(MarkerBodyRigid(bodyNumber=ground, localPosition=[0, 0, 0]))
    mRoot = mbs.AddMarker(MarkerNodeRigid(nodeNumber=nodes[0]))
    mbs.AddObject(ObjectJointGeneric(markerNumbers=[mGround, mRoot], constrainedAxes=[1] * 6))
    # dead (global-frame, constant) tip force, active from t = 0
    mTip = mbs.AddMarker(MarkerNodePosition(nodeNumber=nodes[-1]))
    mbs.AddLoad(LoadForceVector(markerNumber=mTip, loadVector=[0, 1, 0], bodyFixed=False))
    mbs.Assemble()
    return SC, mbs, nodes[-1]


def settings(t_end):
    ss = exu.SimulationSettings()
    ti = ss.timeIntegration
    ti.solverType = exu.DynamicSolverType.GeneralizedAlpha  # Lie-group variant used automatically for *LG nodes
    ti.startTime, ti.endTime = 0.0, t_end
    ti.numberOfSteps = int(round(t_end / DT))
    ti.automaticStepSize = False       # fixed step
    ti.adaptiveStep = False            # no step reduction: a failing step is an error
    ti.verboseMode = 0
    ti.stepInformation = 0
    ga = ti.generalizedAlpha
    ga.spectralRadius = RHO_INF
    ga.useNewmark = False
    ga.useIndex2Constraints = False    # index-3 constraints (needs rho_inf < 1)
    ga.computeInitialAccelerations = True
    ga.lieGroupSimplifiedKinematicRelations = False  # default (recommended) kinematic relations
    ga.lieGroupAddTangentOperator = True             # default
    # Newton stops on the Newton increment (residualMode = 1, like flapsweep's increment
    # test) at 1e-8. With Lie-group nodes this Exudyn build's beam converges only linearly
    # (factor ~0.9) once the increment is ~1e-8, so neither the default residual test
    # (relative 1e-8) nor an increment test at 1e-10 is reachable at 32 elements.
    nt = ti.newton
    nt.residualMode = 1
    nt.relativeTolerance = nt.absoluteTolerance = 1e-8
    nt.useModifiedNewton = (NEWTON == 'modified')
    ss.linearSolver.solverType = (exu.LinearSolverType.EigenSparse if LINSOLVER == 'sparse'
                                  else exu.LinearSolverType.EXUdense)
    ss.parallel.numberOfThreads = 1    # serial, like flapsweep
    sol = ss.solution                  # no output of any kind
    sol.file.write = False
    sol.sensors.active = False
    sol.restart.write = False
    sol.solverInformationFileName = ''
    ss.timeIntegration.verboseModeFile = 0
    ss.show.computationTime = False
    ss.show.statistics = False
    return ss


def run(t_end):
    SC, mbs, tip = build(N)
    ss = settings(t_end)
    t0 = time.perf_counter()
    try:
        ok = mbs.SolveDynamic(ss)
    except exu.SolverError:
        ok = False
    wall = time.perf_counter() - t0
    if not ok:
        sys.exit(f'SolveDynamic failed (t_end = {t_end})')
    u = mbs.GetNodeOutput(tip, exu.OutputVariableType.Displacement)
    it = mbs.sys['dynamicSolver'].it
    return mbs, wall, u, it


mbs, wall, u, it = run(T_END)
steps = int(round(T_END / DT))
print(f'exudyn {exu.__version__}  (generalized-alpha, rho_inf = {RHO_INF}, {NODES} nodes, '
      f'{NEWTON} Newton, {LINSOLVER} LU)')
print(f'elements {N}   ODE2 DOF {mbs.systemData.ODE2Size()} (incl. clamped node)   '
      f'constraint eqs {mbs.systemData.AEsize()}')
print(f'steps {steps}   wall {wall:.4f} s   '
      f'{1e6 * wall / steps:.2f} us/step')
print(f'Newton iterations {it.newtonStepsCount} ({it.newtonStepsCount / steps:.3f}/step)   '
      f'Jacobians {it.newtonJacobiCount}')
print(f'tip displacement at t = {T_END}: y = {u[1]:.10f}  x = {u[0]:.10f}')
_, _, u05, _ = run(0.5)  # cross-check, outside the timed run above
print(f'tip displacement at t = 0.5: y = {u05[1]:.10f}  x = {u05[0]:.10f}')
