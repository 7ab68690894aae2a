<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>spatial_ee</name>
  <version>0.1.0</version>
  <description>The nodes of the spatially embedded embodied evolution ecosystem (spatial-ee): physics_node (the shared MuJoCo arena and the fitness evaluations), controller_node (the HyperNEAT controllers of its arena slots), evolution_manager (pairing, reproduction, death selection and the run's records), bag_recorder and foxglove_bridge; and launch/ecosystem.launch.py, which starts an experiment.</description>
  <maintainer email="spatial-ee@example.org">spatial-ee</maintainer>
  <license>MIT OR Apache-2.0</license>

  <exec_depend>spatial_ee_msgs</exec_depend>
  <exec_depend>launch</exec_depend>
  <exec_depend>ament_index_python</exec_depend>

  <export>
    <build_type>ament_cargo</build_type>
  </export>
</package>
