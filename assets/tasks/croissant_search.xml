<!-- Croissant Search (ID-VD): a table with a plate; the croissant lies on the left or right
     end of the table, outside the head camera's initial view. Placement: catalog.json. -->
<mujoco model="croissant_search">
  <include file="../monte02/monte02.xml"/>
  <!-- The held croissant must not creep out of the fingers (soft contacts slip slowly without it). -->
  <option noslip_iterations="4"/>
  <default>
    <default class="furniture">
      <geom type="box" rgba="0.55 0.4 0.28 1" condim="4" friction="1 0.01 0.001"/>
    </default>
  </default>
  <worldbody>
    <light pos="0.5 0 3" dir="0 0 -1" directional="true"/>
    <geom name="floor" type="plane" size="0 0 0.1" rgba="0.78 0.78 0.76 1"/>
    <body name="table" pos="0.62 0 0">
      <geom name="table_top" class="furniture" pos="0 0 0.73" size="0.3 0.95 0.02"/>
      <geom class="furniture" pos="0.26 0.9 0.355" size="0.025 0.025 0.355"/>
      <geom class="furniture" pos="0.26 -0.9 0.355" size="0.025 0.025 0.355"/>
      <geom class="furniture" pos="-0.26 0.9 0.355" size="0.025 0.025 0.355"/>
      <geom class="furniture" pos="-0.26 -0.9 0.355" size="0.025 0.025 0.355"/>
    </body>
    <!-- The plate is part of the set: a mocap body, placed by the scene's draw and then fixed,
         so a brushing elbow cannot slide it away. -->
    <body name="plate" pos="0.5 0 0.755" mocap="true">
      <geom name="plate" type="cylinder" size="0.1 0.005" rgba="0.95 0.95 0.97 1"/>
    </body>
    <!-- A crescent of three capsules, golden brown. -->
    <body name="croissant" pos="0.38 0.62 0.775">
      <freejoint/>
      <geom name="croissant_mid" type="capsule" size="0.025 0.035" quat="0.7071 0 0.7071 0" rgba="0.85 0.55 0.18 1" mass="0.05"/>
      <geom name="croissant_l" type="capsule" size="0.018 0.025" pos="0.045 0.03 0" quat="0.6533 0.2706 0.6533 0.2706" rgba="0.85 0.55 0.18 1" mass="0.02"/>
      <geom name="croissant_r" type="capsule" size="0.018 0.025" pos="-0.045 0.03 0" quat="0.6533 -0.2706 0.6533 -0.2706" rgba="0.85 0.55 0.18 1" mass="0.02"/>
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
