<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>brake_monitor</name>
  <version>0.1.0</version>
  <description>Drum brake temperature monitor and gear advisor for heavy trucks on long downgrades (J1939 ingest, calibrated drum temperature model in a Kalman filter, engine-brake advice, critical slope length).</description>
  <maintainer email="brake-monitor@example.com">brake_monitor developers</maintainer>
  <license>Apache-2.0</license>

  <!-- ROS packages imported by brake_monitor/ and launch/ -->
  <exec_depend>rclpy</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <!-- nav_msgs: road/profile is a nav_msgs/Path (advisor look-ahead) -->
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <!-- Python libraries with rosdep keys (ros/rosdistro rosdep/python.yaml). Those without a
       key (mcap, mcap-ros2-support, zstandard, lz4, asammdf) are in requirements.txt and the
       README's install line. python3-msgpack: python-can's udp_multicast interface needs it. -->
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-can</exec_depend>
  <exec_depend>python3-msgpack</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-tqdm</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-rosbags-pip</exec_depend>

  <test_depend>ament_copyright</test_depend>
  <test_depend>ament_flake8</test_depend>
  <test_depend>ament_pep257</test_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-hypothesis</test_depend>
  <test_depend>python3-cantools-pip</test_depend>
  <!-- the reference estimation/kalman.py is checked against (test_kalman.py) -->
  <test_depend>python3-filterpy-pip</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
