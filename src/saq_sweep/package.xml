<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>saq_sweep</name>
  <version>0.1.0</version>
  <description>SAQ sweep: shaker-rig base-excitation sweep, MCAP bag recording/replay and transmissibility curves; the saq CLI.</description>
  <maintainer email="saq@example.com">SAQ maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>saq_plant</exec_depend>
  <exec_depend>saq_controller</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-tqdm</exec_depend>
  <!-- mcap, mcap-ros2-support, rosbags, Dask distributed (saq design) and casadi (saq bound) have no common
       rosdep key: pip install them (requirements.txt) in the environment that runs ros2. -->
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
