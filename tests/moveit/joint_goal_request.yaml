# A moveit_msgs/MotionPlanRequest (ROS 1, as `rostopic echo` writes the request of
# /move_group/goal): TIAGo's arm and torso to a joint goal above the table.
workspace_parameters:
  header:
    seq: 0
    stamp:
      secs: 0
      nsecs:         0
    frame_id: "base_footprint"
  min_corner:
    x: -1.0
    y: -1.0
    z: -1.0
  max_corner:
    x: 1.0
    y: 1.0
    z: 1.0
start_state:
  joint_state:
    header:
      seq: 0
      stamp:
        secs: 0
        nsecs:         0
      frame_id: ''
    name: []
    position: []
    velocity: []
    effort: []
  multi_dof_joint_state:
    header:
      seq: 0
      stamp:
        secs: 0
        nsecs:         0
      frame_id: ''
    joint_names: []
    transforms: []
    twist: []
    wrench: []
  attached_collision_objects: []
  is_diff: True
goal_constraints:
  -
    name: ''
    joint_constraints:
      -
        joint_name: "torso_lift_joint"
        position: 0.3
        tolerance_above: 0.0001
        tolerance_below: 0.0001
        weight: 1.0
      -
        joint_name: "arm_1_joint"
        position: 1.2
        tolerance_above: 0.0001
        tolerance_below: 0.0001
        weight: 1.0
      -
        joint_name: "arm_2_joint"
        position: 0.4
        tolerance_above: 0.0001
        tolerance_below: 0.0001
        weight: 1.0
      -
        joint_name: "arm_3_joint"
        position: -1.6
        tolerance_above: 0.0001
        tolerance_below: 0.0001
        weight: 1.0
      -
        joint_name: "arm_4_joint"
        position: 1.6
        tolerance_above: 0.0001
        tolerance_below: 0.0001
        weight: 1.0
      -
        joint_name: "arm_5_joint"
        position: 1.57
        tolerance_above: 0.0001
        tolerance_below: 0.0001
        weight: 1.0
      -
        joint_name: "arm_6_joint"
        position: 0.0
        tolerance_above: 0.0001
        tolerance_below: 0.0001
        weight: 1.0
      -
        joint_name: "arm_7_joint"
        position: 0.0
        tolerance_above: 0.0001
        tolerance_below: 0.0001
        weight: 1.0
    position_constraints: []
    orientation_constraints: []
    visibility_constraints: []
path_constraints:
  name: ''
  joint_constraints: []
  position_constraints: []
  orientation_constraints: []
  visibility_constraints: []
trajectory_constraints:
  constraints: []
reference_trajectories: []
planner_id: "RRTConnectkConfigDefault"
group_name: "arm_torso"
num_planning_attempts: 1
allowed_planning_time: 5.0
max_velocity_scaling_factor: 0.1
max_acceleration_scaling_factor: 0.1
cartesian_speed_limited_link: ''
max_cartesian_speed: 0.0
