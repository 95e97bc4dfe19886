<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>aiauv_control</name>
  <version>0.1.0</version>
  <description>GSTA trajectory-tracking laws (Sec. III), reference trajectories and scenarios, the one-process closed loop.</description>
  <maintainer email="aiauv@example.org">AIAUV maintainers</maintainer>
  <license>Apache-2.0</license>
  <exec_depend>aiauv_description</exec_depend>
  <exec_depend>aiauv_sim</exec_depend>
  <exec_depend>aiauv_observers</exec_depend>
  <exec_depend>aiauv_allocation</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <test_depend>python3-pytest</test_depend>
  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
