<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>aiauv_sim</name>
  <version>0.1.0</version>
  <description>Hydrodynamic plant of the articulated AUV (Eq. 1), joint servos, thrusters and a Qualisys-like motion-capture model.</description>
  <maintainer email="aiauv@example.org">AIAUV maintainers</maintainer>
  <license>Apache-2.0</license>
  <exec_depend>aiauv_description</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-casadi</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <test_depend>python3-pytest</test_depend>
  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
