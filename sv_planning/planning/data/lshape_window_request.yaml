# A MoveIt MotionPlanRequest for the scene next to it (joint-space start and goal).
group_name: lshape
start_state:
  joint_state:
    name:
    - x
    - y
    - z
    - yaw
    - pitch
    - roll
    position:
    - -0.5903
    - -0.6527
    - -0.0848
    - 0.3853
    - 0.5376
    - 0.7292
    header:
      frame_id: world
goal_constraints:
- joint_constraints:
  - joint_name: x
    position: 1.381
    tolerance_above: 0.001
    tolerance_below: 0.001
    weight: 1.0
  - joint_name: y
    position: -1.2338
    tolerance_above: 0.001
    tolerance_below: 0.001
    weight: 1.0
  - joint_name: z
    position: 0.8552
    tolerance_above: 0.001
    tolerance_below: 0.001
    weight: 1.0
  - joint_name: yaw
    position: -0.24
    tolerance_above: 0.001
    tolerance_below: 0.001
    weight: 1.0
  - joint_name: pitch
    position: 2.189
    tolerance_above: 0.001
    tolerance_below: 0.001
    weight: 1.0
  - joint_name: roll
    position: 1.2572
    tolerance_above: 0.001
    tolerance_below: 0.001
    weight: 1.0
allowed_planning_time: 5.0
planner_id: RRTConnect
