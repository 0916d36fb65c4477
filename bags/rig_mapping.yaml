# Topic mapping for `saq report` on the SYNTHETIC shaker-rig bags of bags/rig_synthetic/
# (layout of saq_sweep.offline.rigbag: raw std_msgs channels, bag log time, no markers).
# There are no excitation or segment topics: `saq report` segments by the shaker
# displacement (zero crossings, sine fit for omega and A).
#
#   saq report bags/rig_synthetic/synthetic_passive_firm --mapping bags/rig_mapping.yaml --out out/rig_firm
base_displacement:     {topic: /rig/shaker/displacement,   type: std_msgs/msg/Float64, field: data}
sprung_acceleration:   {topic: /rig/accel/sprung,          type: std_msgs/msg/Float64, field: data}
suspension_deflection: {topic: /rig/lvdt/suspension,       type: std_msgs/msg/Float64, field: data}
tire_deflection:       {topic: /rig/lvdt/tire,             type: std_msgs/msg/Float64, field: data}
relative_velocity:     {topic: /rig/lvt/relative_velocity, type: std_msgs/msg/Float64, field: data}
damper_force:          {topic: /rig/damper/force,          type: std_msgs/msg/Float64, field: data}
damper_mode:           {topic: /rig/damper/mode,           type: std_msgs/msg/Int32,   field: data}
# Noisy sensors: successive period peaks agree only to a few per cent, so the steady-state
# test is looser than for simulator bags (default tol 1e-3).
analysis: {tol: 0.05, max_periods: 4, min_periods: 2}
