<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>aiauv_control</name>
  <version>0.1.0</version>
  <description>GSTA trajectory-tracking laws (Sec. III), reference trajectories and scenarios, the one-process closed loop.</description>
  <maintainer email="aiauv@example.org">AIAUV maintainers</maintainer>
  <license>Apache-2.0</license>

  <!-- Every dependency with a rosdep key is declared below (keys checked against
       the rosdistro rosdep database; the *-pip keys and mcap-ros2-support install
       from PyPI through rosdep). -->
  <exec_depend>aiauv_description</exec_depend>
  <exec_depend>aiauv_sim</exec_depend>
  <exec_depend>aiauv_observers</exec_depend>
  <exec_depend>aiauv_allocation</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-pil</exec_depend>
  <exec_depend>python3-tqdm</exec_depend>
  <exec_depend>python3-websockets</exec_depend>
  <exec_depend>casadi-pip</exec_depend>
  <!-- the baseline laws' inverse dynamics of the base (base_model.py) -->
  <exec_depend>pinocchio</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <!-- No rosdep key: install from PyPI (pip install -r requirements.lock, see the
       README, "A stock ROS 2 Jazzy install"):
       dask: the sweeps (tools/sweep/)
       distributed: the sweeps (tools/sweep/) -->
  <test_depend>python3-pytest</test_depend>
  <test_depend>geometry_msgs</test_depend>
  <test_depend>nav_msgs</test_depend>
  <test_depend>rosgraph_msgs</test_depend>
  <test_depend>sensor_msgs</test_depend>
  <test_depend>trajectory_msgs</test_depend>
  <test_depend>std_msgs</test_depend>
  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
