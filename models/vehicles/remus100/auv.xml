<!-- Torpedo AUV close to the Flinders / REMUS-100 vehicle (paper Sec. 2.1, Fig. 1):
     1.33 m long, 0.19 m diameter: ellipsoidal nose, cylinder, conical tail, four fins.
     Body frame FRD with its origin at the centre of buoyancy; world NED (gravity +z).
     This file is the vehicle's geometry and nothing else (sim/vehicle.py): the body
     "auv" with its hull geoms (group 1: their extent is the hull's length and radius)
     and appendages (group 2), and one actuator per thruster and fin acting at a site,
     whose z axis is the direction of positive thrust or of positive lift. The mass,
     inertia and CG, the added-mass armature and the actuators' time constants and
     ranges come from remus100.toml (set by sim/world.py); the timestep is this file's.
     The site "sonar" at the nose tip is where the forward-looking sonar's rays start
     (sim/sonar.py; its frame's x is the fan's axis).
     Actuators are first-order filters with zero gain: their activation is the lagged
     command (force, propeller speed or fin angle), turned into forces by
     sim/hydrodynamics.py. -->
<mujoco model="auv">
  <compiler angle="degree"/>
  <option timestep="0.01" gravity="0 0 9.81" integrator="Euler" density="0" viscosity="0"/>
  <visual>
    <headlight ambient="0.35 0.35 0.4" diffuse="0.6 0.6 0.6"/>
    <global offwidth="1280" offheight="960"/>
  </visual>
  <asset>
    <mesh name="tailcone" vertex="-0.250 0.0950 0.0000  -0.250 0.0878 0.0364  -0.250 0.0672 0.0672  -0.250 0.0364 0.0878  -0.250 0.0000 0.0950  -0.250 -0.0364 0.0878  -0.250 -0.0672 0.0672  -0.250 -0.0878 0.0364  -0.250 -0.0950 0.0000  -0.250 -0.0878 -0.0364  -0.250 -0.0672 -0.0672  -0.250 -0.0364 -0.0878  -0.250 -0.0000 -0.0950  -0.250 0.0364 -0.0878  -0.250 0.0672 -0.0672  -0.250 0.0878 -0.0364  -0.620 0.0250 0.0000  -0.620 0.0231 0.0096  -0.620 0.0177 0.0177  -0.620 0.0096 0.0231  -0.620 0.0000 0.0250  -0.620 -0.0096 0.0231  -0.620 -0.0177 0.0177  -0.620 -0.0231 0.0096  -0.620 -0.0250 0.0000  -0.620 -0.0231 -0.0096  -0.620 -0.0177 -0.0177  -0.620 -0.0096 -0.0231  -0.620 -0.0000 -0.0250  -0.620 0.0096 -0.0231  -0.620 0.0177 -0.0177  -0.620 0.0231 -0.0096"/>
    <material name="hull" rgba="0.95 0.75 0.1 1"/>
    <material name="dark" rgba="0.15 0.15 0.15 1"/>
  </asset>
  <default>
    <geom contype="1" conaffinity="0" group="1"/>
    <site group="3" size="0.01"/>
    <general dyntype="filter" gaintype="fixed" gainprm="0" biastype="none"/>
  </default>
  <worldbody>
    <body name="auv" pos="0 0 5">
      <freejoint name="root"/>
      <geom name="nose" type="ellipsoid" size="0.17 0.095 0.095" pos="0.50 0 0" material="hull"/>
      <geom name="body" type="cylinder" size="0.095 0.375" pos="0.125 0 0" euler="0 90 0" material="hull"/>
      <geom name="tail" type="mesh" mesh="tailcone" material="hull"/>
      <geom name="hub" type="cylinder" size="0.012 0.02" pos="-0.64 0 0" euler="0 90 0" material="dark"/>
      <geom name="fin_top_geom" group="2" type="box" size="0.04 0.003 0.05" pos="-0.60 0 -0.08" material="dark"/>
      <geom name="fin_bottom_geom" group="2" type="box" size="0.04 0.003 0.05" pos="-0.60 0 0.08" material="dark"/>
      <geom name="fin_port_geom" group="2" type="box" size="0.04 0.05 0.003" pos="-0.60 -0.08 0" material="dark"/>
      <geom name="fin_stbd_geom" group="2" type="box" size="0.04 0.05 0.003" pos="-0.60 0.08 0" material="dark"/>
      <site name="cb" pos="0 0 0"/>
      <site name="sonar" pos="0.67 0 0"/>
      <site name="prop" pos="-0.66 0 0" euler="0 90 0"/>
      <site name="lat_fore" pos="0.35 0 0" euler="-90 0 0"/>
      <site name="lat_aft" pos="-0.40 0 0" euler="-90 0 0"/>
      <site name="vert_fore" pos="0.35 0 0"/>
      <site name="vert_aft" pos="-0.40 0 0"/>
      <site name="fin_top" pos="-0.638 0 -0.08" euler="-90 0 0"/>
      <site name="fin_bottom" pos="-0.638 0 0.08" euler="-90 0 0"/>
      <site name="fin_port" pos="-0.638 -0.08 0" euler="180 0 0"/>
      <site name="fin_stbd" pos="-0.638 0.08 0" euler="180 0 0"/>
    </body>
  </worldbody>
  <actuator>
    <general name="prop" site="prop"/>
    <general name="lat_fore" site="lat_fore"/>
    <general name="lat_aft" site="lat_aft"/>
    <general name="vert_fore" site="vert_fore"/>
    <general name="vert_aft" site="vert_aft"/>
    <general name="fin_top" site="fin_top"/>
    <general name="fin_bottom" site="fin_bottom"/>
    <general name="fin_port" site="fin_port"/>
    <general name="fin_stbd" site="fin_stbd"/>
  </actuator>
</mujoco>
