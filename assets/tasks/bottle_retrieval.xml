<!-- Bottle Retrieval (ID-MD): a closed cabinet with two shelves and hinged doors; the bottle
     stands on the top or bottom shelf. A side table receives it. Placement: catalog.json. -->
<mujoco model="bottle_retrieval">
  <include file="../monte02/monte02.xml"/>
  <!-- The held bottle must not creep out of the fingers (soft contacts slip slowly without it). -->
  <option noslip_iterations="4"/>
  <default>
    <default class="cabinet">
      <geom type="box" rgba="0.9 0.88 0.82 1" condim="4" friction="1 0.01 0.001"/>
    </default>
    <default class="furniture">
      <geom type="box" rgba="0.55 0.4 0.28 1" condim="4" friction="1 0.01 0.001"/>
    </default>
    <default class="door">
      <!-- Axis down: the doors open outward (towards the robot) at the angles the catalog and
           predicates use (left 0..3.0, right -3.0..0: nearly flat against the front). -->
      <joint type="hinge" axis="0 0 -1" damping="0.5" armature="0.01"/>
      <geom type="box" rgba="0.62 0.48 0.36 1" mass="1.0"/>
    </default>
  </default>
  <worldbody>
    <light pos="0.5 0 3" dir="0 0 -1" directional="true"/>
    <geom name="floor" type="plane" size="0 0 0.1" rgba="0.78 0.78 0.76 1"/>
    <!-- Cabinet: front face at x = 0.8, 0.4 deep, 0.6 wide; shelf tops at z = 0.70 and 1.00. -->
    <body name="cabinet" pos="1.0 0 0">
      <geom class="cabinet" name="cabinet_back" pos="0.19 0 0.65" size="0.01 0.3 0.65"/>
      <geom class="cabinet" name="cabinet_side_l" pos="0 0.29 0.65" size="0.2 0.01 0.65"/>
      <geom class="cabinet" name="cabinet_side_r" pos="0 -0.29 0.65" size="0.2 0.01 0.65"/>
      <geom class="cabinet" name="cabinet_top" pos="0 0 1.29" size="0.2 0.3 0.01"/>
      <geom class="cabinet" name="cabinet_base" pos="0 0 0.345" size="0.2 0.28 0.345"/>
      <geom class="cabinet" name="shelf_bottom" pos="0 0 0.69" size="0.19 0.28 0.01"/>
      <geom class="cabinet" name="shelf_top" pos="0 0 0.99" size="0.19 0.28 0.01"/>
      <body name="door_left" pos="-0.21 0.3 0.99">
        <joint name="door_left_hinge" class="door" range="0 3.0"/>
        <geom class="door" name="door_left" pos="0 -0.15 0" size="0.01 0.15 0.3"/>
        <geom class="door" name="door_left_handle" pos="-0.03 -0.26 0" size="0.01 0.01 0.06" rgba="0.2 0.2 0.22 1" mass="0.05"/>
      </body>
      <body name="door_right" pos="-0.21 -0.3 0.99">
        <joint name="door_right_hinge" class="door" range="-3.0 0"/>
        <geom class="door" name="door_right" pos="0 0.15 0" size="0.01 0.15 0.3"/>
        <geom class="door" name="door_right_handle" pos="-0.03 0.26 0" size="0.01 0.01 0.06" rgba="0.2 0.2 0.22 1" mass="0.05"/>
      </body>
    </body>
    <body name="side_table" pos="0.45 -0.85 0">
      <geom name="side_table_top" class="furniture" pos="0 0 0.73" size="0.25 0.25 0.02"/>
      <geom class="furniture" pos="0 0 0.355" size="0.03 0.03 0.355"/>
    </body>
    <body name="bottle" pos="1.0 0 1.09">
      <freejoint/>
      <geom name="bottle_body" type="cylinder" size="0.032 0.07" rgba="0.1 0.7 0.3 1" mass="0.2" condim="4" friction="1 0.02 0.001"/>
      <geom name="bottle_neck" type="cylinder" size="0.012 0.02" pos="0 0 0.09" rgba="0.1 0.7 0.3 1" mass="0.01"/>
    </body>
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
