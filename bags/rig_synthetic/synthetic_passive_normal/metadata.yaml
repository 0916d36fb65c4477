rosbag2_bagfile_information:
  compression_format: ''
  compression_mode: ''
  custom_data:
    generator: saq make-rig-bag
    run: passive_normal
    saq_version: 0.1.0
    seed: '0'
    synthetic: 'true'
  duration:
    nanoseconds: 126792000000
  files:
  - duration:
      nanoseconds: 126792000000
    message_count: 35835
    path: synthetic_passive_normal_0.mcap
    starting_time:
      nanoseconds_since_epoch: 0
  message_count: 35835
  relative_file_paths:
  - synthetic_passive_normal_0.mcap
  ros_distro: rosbags
  starting_time:
    nanoseconds_since_epoch: 0
  storage_identifier: mcap
  topics_with_message_count:
  - message_count: 1
    topic_metadata:
      name: /rig/info
      offered_qos_profiles: []
      serialization_format: cdr
      type: std_msgs/msg/String
      type_description_hash: 
        RIHS01_df668c740482bbd48fb39d76a70dfd4bd59db1288021743503259e948f6b1a18
  - message_count: 5972
    topic_metadata:
      name: /rig/shaker/displacement
      offered_qos_profiles: []
      serialization_format: cdr
      type: std_msgs/msg/Float64
      type_description_hash: 
        RIHS01_705ba9c3d1a09df43737eb67095534de36fd426c0587779bda2bc51fe790182a
  - message_count: 5972
    topic_metadata:
      name: /rig/accel/sprung
      offered_qos_profiles: []
      serialization_format: cdr
      type: std_msgs/msg/Float64
      type_description_hash: 
        RIHS01_705ba9c3d1a09df43737eb67095534de36fd426c0587779bda2bc51fe790182a
  - message_count: 5972
    topic_metadata:
      name: /rig/lvdt/suspension
      offered_qos_profiles: []
      serialization_format: cdr
      type: std_msgs/msg/Float64
      type_description_hash: 
        RIHS01_705ba9c3d1a09df43737eb67095534de36fd426c0587779bda2bc51fe790182a
  - message_count: 5972
    topic_metadata:
      name: /rig/lvdt/tire
      offered_qos_profiles: []
      serialization_format: cdr
      type: std_msgs/msg/Float64
      type_description_hash: 
        RIHS01_705ba9c3d1a09df43737eb67095534de36fd426c0587779bda2bc51fe790182a
  - message_count: 5972
    topic_metadata:
      name: /rig/lvt/relative_velocity
      offered_qos_profiles: []
      serialization_format: cdr
      type: std_msgs/msg/Float64
      type_description_hash: 
        RIHS01_705ba9c3d1a09df43737eb67095534de36fd426c0587779bda2bc51fe790182a
  - message_count: 5972
    topic_metadata:
      name: /rig/damper/force
      offered_qos_profiles: []
      serialization_format: cdr
      type: std_msgs/msg/Float64
      type_description_hash: 
        RIHS01_705ba9c3d1a09df43737eb67095534de36fd426c0587779bda2bc51fe790182a
  - message_count: 1
    topic_metadata:
      name: /rig/damper/command
      offered_qos_profiles: []
      serialization_format: cdr
      type: std_msgs/msg/Int32
      type_description_hash: 
        RIHS01_b6578ded3c58c626cfe8d1a6fb6e04f706f97e9f03d2727c9ff4e74b1cef0deb
  - message_count: 1
    topic_metadata:
      name: /rig/damper/mode
      offered_qos_profiles: []
      serialization_format: cdr
      type: std_msgs/msg/Int32
      type_description_hash: 
        RIHS01_b6578ded3c58c626cfe8d1a6fb6e04f706f97e9f03d2727c9ff4e74b1cef0deb
  version: 9
