# A moveit_msgs/PlanningScene as `rostopic echo -n 1 /move_group/monitored_planning_scene`
# writes it (ROS 1; trimmed of the robot's full joint list): a table in front of TIAGo with
# a box and a bottle on it, a shelf board hanging on the wall (an obstacle: it floats),
# a cone-shaped lamp shade and a small wedge given as a mesh.
name: "tiago_table"
robot_state:
  joint_state:
    header:
      seq: 0
      stamp:
        secs: 0
        nsecs:         0
      frame_id: "base_footprint"
    name: [torso_lift_joint, arm_1_joint, arm_2_joint, arm_3_joint, arm_4_joint, arm_5_joint,
      arm_6_joint, arm_7_joint, head_1_joint, head_2_joint]
    position: [0.15, 0.2, -1.34, -0.2, 1.94, -1.57, 1.37, 0.0, 0.0, 0.0]
    velocity: []
    effort: []
  multi_dof_joint_state:
    header:
      seq: 0
      stamp:
        secs: 0
        nsecs:         0
      frame_id: "odom"
    joint_names: [virtual_joint]
    transforms:
      -
        translation:
          x: 0.0
          y: 0.0
          z: 0.0
        rotation:
          x: 0.0
          y: 0.0
          z: 0.0
          w: 1.0
    twist: []
    wrench: []
  attached_collision_objects: []
  is_diff: False
robot_model_name: "tiago"
fixed_frame_transforms:
  -
    header:
      seq: 0
      stamp:
        secs: 0
        nsecs:         0
      frame_id: "odom"
    child_frame_id: "table_frame"
    transform:
      translation:
        x: 0.85
        y: 0.0
        z: 0.0
      rotation:
        x: 0.0
        y: 0.0
        z: 0.0
        w: 1.0
allowed_collision_matrix:
  entry_names: [table, box, bottle]
  entry_values:
    -
      enabled: [False, False, False]
    -
      enabled: [False, False, False]
    -
      enabled: [False, False, False]
  default_entry_names: []
  default_entry_values: []
link_padding:
  -
    link_name: "arm_1_link"
    padding: 0.0
link_scale:
  -
    link_name: "arm_1_link"
    scale: 1.0
object_colors:
  -
    id: "table"
    color:
      r: 0.55
      g: 0.35
      b: 0.2
      a: 1.0
world:
  collision_objects:
    -
      header:
        seq: 0
        stamp:
          secs: 0
          nsecs:         0
        frame_id: "table_frame"
      pose:
        position:
          x: 0.0
          y: 0.0
          z: 0.0
        orientation:
          x: 0.0
          y: 0.0
          z: 0.0
          w: 1.0
      id: "table"
      type:
        key: ''
        db: ''
      primitives:
        -
          type: 1
          dimensions: [0.6, 1.0, 0.04]
        -
          type: 3
          dimensions: [0.68, 0.03]
        -
          type: 3
          dimensions: [0.68, 0.03]
      primitive_poses:
        -
          position:
            x: 0.0
            y: 0.0
            z: 0.70
          orientation:
            x: 0.0
            y: 0.0
            z: 0.0
            w: 1.0
        -
          position:
            x: 0.0
            y: 0.45
            z: 0.34
          orientation:
            x: 0.0
            y: 0.0
            z: 0.0
            w: 1.0
        -
          position:
            x: 0.0
            y: -0.45
            z: 0.34
          orientation:
            x: 0.0
            y: 0.0
            z: 0.0
            w: 1.0
      meshes: []
      mesh_poses: []
      planes: []
      plane_poses: []
      subframe_names: [top]
      subframe_poses:
        -
          position:
            x: 0.0
            y: 0.0
            z: 0.72
          orientation:
            x: 0.0
            y: 0.0
            z: 0.0
            w: 1.0
      operation: 0
    -
      header:
        seq: 0
        stamp:
          secs: 0
          nsecs:         0
        frame_id: "base_footprint"
      pose:
        position:
          x: 0.75
          y: 0.25
          z: 0.82
        orientation:
          x: 0.0
          y: 0.0
          z: 0.3826834
          w: 0.9238795
      id: "box"
      type:
        key: ''
        db: ''
      primitives:
        -
          type: 1
          dimensions: [0.12, 0.12, 0.2]
      primitive_poses:
        -
          position:
            x: 0.0
            y: 0.0
            z: 0.0
          orientation:
            x: 0.0
            y: 0.0
            z: 0.0
            w: 1.0
      meshes: []
      mesh_poses: []
      planes: []
      plane_poses: []
      subframe_names: []
      subframe_poses: []
      operation: 0
    -
      header:
        seq: 0
        stamp:
          secs: 0
          nsecs:         0
        frame_id: "odom"
      pose:
        position:
          x: 0.9
          y: -0.3
          z: 0.84
        orientation:
          x: 0.0
          y: 0.0
          z: 0.0
          w: 1.0
      id: "bottle"
      type:
        key: ''
        db: ''
      primitives:
        -
          type: 3
          dimensions: [0.24, 0.035]
        -
          type: 2
          dimensions: [0.03]
      primitive_poses:
        -
          position:
            x: 0.0
            y: 0.0
            z: 0.0
          orientation:
            x: 0.0
            y: 0.0
            z: 0.0
            w: 1.0
        -
          position:
            x: 0.0
            y: 0.0
            z: 0.14
          orientation:
            x: 0.0
            y: 0.0
            z: 0.0
            w: 1.0
      meshes: []
      mesh_poses: []
      planes: []
      plane_poses: []
      subframe_names: []
      subframe_poses: []
      operation: 0
    -
      header:
        seq: 0
        stamp:
          secs: 0
          nsecs:         0
        frame_id: "odom"
      pose:
        position:
          x: 0.0
          y: 0.0
          z: 0.0
        orientation:
          x: 0.0
          y: 0.0
          z: 0.0
          w: 1.0
      id: "shelf_board"
      type:
        key: ''
        db: ''
      primitives:
        -
          type: 1
          dimensions: [0.3, 0.8, 0.02]
      primitive_poses:
        -
          position:
            x: -0.2
            y: -0.9
            z: 1.5
          orientation:
            x: 0.0
            y: 0.0
            z: 0.0
            w: 1.0
      meshes: []
      mesh_poses: []
      planes: []
      plane_poses: []
      subframe_names: []
      subframe_poses: []
      operation: 0
    -
      header:
        seq: 0
        stamp:
          secs: 0
          nsecs:         0
        frame_id: "odom"
      pose:
        position:
          x: 0.3
          y: 0.9
          z: 1.9
        orientation:
          x: 0.0
          y: 0.0
          z: 0.0
          w: 1.0
      id: "lamp_shade"
      type:
        key: ''
        db: ''
      primitives:
        -
          type: 4
          dimensions: [0.25, 0.2]
      primitive_poses:
        -
          position:
            x: 0.0
            y: 0.0
            z: 0.0
          orientation:
            x: 0.0
            y: 0.0
            z: 0.0
            w: 1.0
      meshes: []
      mesh_poses: []
      planes: []
      plane_poses: []
      subframe_names: []
      subframe_poses: []
      operation: 0
    -
      header:
        seq: 0
        stamp:
          secs: 0
          nsecs:         0
        frame_id: "odom"
      pose:
        position:
          x: -0.8
          y: 0.6
          z: 0.0
        orientation:
          x: 0.0
          y: 0.0
          z: 0.0
          w: 1.0
      id: "wedge"
      type:
        key: ''
        db: ''
      primitives: []
      primitive_poses: []
      meshes:
        -
          triangles:
            -
              vertex_indices: [0, 2, 1]
            -
              vertex_indices: [0, 1, 3]
            -
              vertex_indices: [1, 2, 3]
            -
              vertex_indices: [2, 0, 3]
          vertices:
            -
              x: 0.0
              y: 0.0
              z: 0.0
            -
              x: 0.3
              y: 0.0
              z: 0.0
            -
              x: 0.0
              y: 0.3
              z: 0.0
            -
              x: 0.0
              y: 0.0
              z: 0.2
      mesh_poses:
        -
          position:
            x: 0.0
            y: 0.0
            z: 0.0
          orientation:
            x: 0.0
            y: 0.0
            z: 0.0
            w: 1.0
      planes: []
      plane_poses: []
      subframe_names: []
      subframe_poses: []
      operation: 0
  octomap:
    header:
      seq: 0
      stamp:
        secs: 0
        nsecs:         0
      frame_id: "odom"
    origin:
      position:
        x: 0.0
        y: 0.0
        z: 0.0
      orientation:
        x: 0.0
        y: 0.0
        z: 0.0
        w: 1.0
    octomap:
      header:
        seq: 0
        stamp:
          secs: 0
          nsecs:         0
        frame_id: ''
      binary: False
      id: ''
      resolution: 0.0
      data: []
is_diff: False
