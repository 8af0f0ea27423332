"""Executing a plan: the policy of the paper's §3.4, for any robot.

:mod:`~pushlog.execution.robot` is the small interface the policy drives (observe the object
and the robot, drive a path, play a push's commands, wait for rest);
:mod:`~pushlog.execution.monitor` the tests (χ² on the outcome, relaxed goal tolerances);
:mod:`~pushlog.execution.policy` the loop (approach, push, test, replan, stop). Nothing here
imports the simulator: ``pushlog.sim.executor`` implements the robot in pybullet, and a
real robot's driver implements the same interface (docs/architecture.md).
"""

# How `pushlog execute` (and :func:`pushlog.api.execute_plan`) plans and replans: the
# anytime mode with a push-risk cost. On the generalization suite the same share placed
# with 14 % fewer pushes and fewer replans (docs/commands.md, "pushlog bench"); `pushlog
# plan` keeps the paper's planner by default. Here, not in the CLI, so that the command
# and the API share them.
EXECUTE_IMPROVE = 3000
EXECUTE_RISK_WEIGHT = 1.0
