<!-- Cylinder Hunt (ID-MD): two inverted bowls on a table; the cylinder hides under the left
     or right one; a goal marker shows where it goes. Placement: catalog.json. -->
<mujoco model="cylinder_hunt">
  <include file="../monte02/monte02.xml"/>
  <default>
    <default class="furniture">
      <geom type="box" rgba="0.55 0.4 0.28 1" condim="4" friction="1 0.01 0.001"/>
    </default>
    <!-- Collision bits: 1 scenery and objects (the default), 2 the robot (contype 2,
         conaffinity 1). A bowl's walls (4) meet only the robot and what they must enclose
         (bit 8, the cylinder): they would otherwise touch the table with 4 contacts each, 64 in
         all, most of this scene's physics time. The bowl rests on four small feet inside its
         walls instead (one contact each); they are in group 3, so neither drawn nor seen. -->
    <default class="bowl_wall">
      <geom type="box" size="0.005 0.0393 0.04" rgba="0.25 0.35 0.75 1" mass="0.02" contype="4" conaffinity="10"/>
    </default>
    <default class="bowl_foot">
      <geom type="sphere" size="0.005" mass="0.001" group="3"/>
    </default>
  </default>
  <worldbody>
    <light pos="0.5 0 3" dir="0 0 -1" directional="true"/>
    <geom name="floor" type="plane" size="0 0 0.1" rgba="0.78 0.78 0.76 1"/>
    <body name="table" pos="0.8 0 0">
      <geom name="table_top" class="furniture" pos="0 0 0.73" size="0.35 0.6 0.02"/>
      <geom class="furniture" pos="0.3 0.55 0.355" size="0.025 0.025 0.355"/>
      <geom class="furniture" pos="0.3 -0.55 0.355" size="0.025 0.025 0.355"/>
      <geom class="furniture" pos="-0.3 0.55 0.355" size="0.025 0.025 0.355"/>
      <geom class="furniture" pos="-0.3 -0.55 0.355" size="0.025 0.025 0.355"/>
    </body>
    <!-- An inverted bowl: a lid, eight wall pieces, four feet and a knob post to grasp it by, so that it is hollow for collision. -->
    <body name="bowl_left" pos="0.62 0.2 0.75">
      <freejoint/>
      <geom name="bowl_left_lid" type="cylinder" pos="0 0 0.085" size="0.095 0.005" rgba="0.25 0.35 0.75 1" mass="0.08"/>
      <geom name="bowl_left_wall0" class="bowl_wall" pos="0.0900 0.0000 0.0400" quat="1.00000 0 0 0.00000"/>
      <geom name="bowl_left_wall1" class="bowl_wall" pos="0.0636 0.0636 0.0400" quat="0.92388 0 0 0.38268"/>
      <geom name="bowl_left_wall2" class="bowl_wall" pos="0.0000 0.0900 0.0400" quat="0.70711 0 0 0.70711"/>
      <geom name="bowl_left_wall3" class="bowl_wall" pos="-0.0636 0.0636 0.0400" quat="0.38268 0 0 0.92388"/>
      <geom name="bowl_left_wall4" class="bowl_wall" pos="-0.0900 0.0000 0.0400" quat="0.00000 0 0 1.00000"/>
      <geom name="bowl_left_wall5" class="bowl_wall" pos="-0.0636 -0.0636 0.0400" quat="-0.38268 0 0 0.92388"/>
      <geom name="bowl_left_wall6" class="bowl_wall" pos="-0.0000 -0.0900 0.0400" quat="-0.70711 0 0 0.70711"/>
      <geom name="bowl_left_wall7" class="bowl_wall" pos="0.0636 -0.0636 0.0400" quat="-0.92388 0 0 0.38268"/>
      <geom name="bowl_left_knob" type="cylinder" pos="0 0 0.11" size="0.012 0.02" rgba="0.2 0.2 0.22 1" mass="0.01" friction="1.5 0.02 0.001"/>
      <geom class="bowl_foot" pos="0.09 0 0.005"/>
      <geom class="bowl_foot" pos="0 0.09 0.005"/>
      <geom class="bowl_foot" pos="-0.09 0 0.005"/>
      <geom class="bowl_foot" pos="0 -0.09 0.005"/>
    </body>
    <!-- An inverted bowl: a lid, eight wall pieces, four feet and a knob post to grasp it by, so that it is hollow for collision. -->
    <body name="bowl_right" pos="0.62 -0.2 0.75">
      <freejoint/>
      <geom name="bowl_right_lid" type="cylinder" pos="0 0 0.085" size="0.095 0.005" rgba="0.25 0.35 0.75 1" mass="0.08"/>
      <geom name="bowl_right_wall0" class="bowl_wall" pos="0.0900 0.0000 0.0400" quat="1.00000 0 0 0.00000"/>
      <geom name="bowl_right_wall1" class="bowl_wall" pos="0.0636 0.0636 0.0400" quat="0.92388 0 0 0.38268"/>
      <geom name="bowl_right_wall2" class="bowl_wall" pos="0.0000 0.0900 0.0400" quat="0.70711 0 0 0.70711"/>
      <geom name="bowl_right_wall3" class="bowl_wall" pos="-0.0636 0.0636 0.0400" quat="0.38268 0 0 0.92388"/>
      <geom name="bowl_right_wall4" class="bowl_wall" pos="-0.0900 0.0000 0.0400" quat="0.00000 0 0 1.00000"/>
      <geom name="bowl_right_wall5" class="bowl_wall" pos="-0.0636 -0.0636 0.0400" quat="-0.38268 0 0 0.92388"/>
      <geom name="bowl_right_wall6" class="bowl_wall" pos="-0.0000 -0.0900 0.0400" quat="-0.70711 0 0 0.70711"/>
      <geom name="bowl_right_wall7" class="bowl_wall" pos="0.0636 -0.0636 0.0400" quat="-0.92388 0 0 0.38268"/>
      <geom name="bowl_right_knob" type="cylinder" pos="0 0 0.11" size="0.012 0.02" rgba="0.2 0.2 0.22 1" mass="0.01" friction="1.5 0.02 0.001"/>
      <geom class="bowl_foot" pos="0.09 0 0.005"/>
      <geom class="bowl_foot" pos="0 0.09 0.005"/>
      <geom class="bowl_foot" pos="-0.09 0 0.005"/>
      <geom class="bowl_foot" pos="0 -0.09 0.005"/>
    </body>
    <body name="cylinder" pos="0.62 0.2 0.785">
      <freejoint/>
      <geom name="cylinder" type="cylinder" size="0.028 0.035" contype="9" rgba="0.95 0.75 0.1 1" mass="0.06"/>
    </body>
    <geom name="goal_marker" type="cylinder" pos="0.6 0 0.7505" size="0.05 0.0005" rgba="0.9 0.1 0.1 1" contype="0" conaffinity="0"/>
    <!-- Clutter for the wide randomization level (asa_robot::scene::DISTRACTORS): parked far
         away unless a scene's draw stands one on free surface. -->
    <body name="distractor_box" pos="40 40 0.03">
      <freejoint/>
      <geom name="distractor_box" type="box" size="0.03 0.03 0.03" rgba="0.15 0.55 0.5 1" mass="0.1"/>
    </body>
    <body name="distractor_can" pos="41 40 0.045">
      <freejoint/>
      <geom name="distractor_can" type="cylinder" size="0.035 0.045" rgba="0.5 0.3 0.6 1" mass="0.1"/>
    </body>
    <body name="distractor_bar" pos="42 40 0.02">
      <freejoint/>
      <geom name="distractor_bar" type="capsule" size="0.02 0.05" quat="0.7071 0 0.7071 0" rgba="0.4 0.45 0.3 1" mass="0.1"/>
    </body>
  </worldbody>
</mujoco>
