"""Executing a plan: the policy of the paper's §3.4, for any robot.

:mod:`~pushlog.execution.robot` is the small interface the policy drives (observe the object
and the robot, drive a path, play a push's commands, wait for rest);
:mod:`~pushlog.execution.monitor` the tests (χ² on the outcome, relaxed goal tolerances);
:mod:`~pushlog.execution.policy` the loop (approach, push, test, replan, stop). Nothing here
imports the simulator: ``pushlog.sim.executor`` implements the robot in pybullet, and a
real robot's driver implements the same interface (docs/architecture.md).
"""
