<!-- Can Disposal (ID-VD): a room; two cans on a small table in front of the robot; the
     dustbin stands behind, to the right, or right-behind, out of view. Placement: catalog.json. -->
<mujoco model="can_disposal">
  <include file="../monte02/monte02.xml"/>
  <!-- Held cans must not creep out of the fingers (soft contacts slip slowly without it). -->
  <option noslip_iterations="4"/>
  <default>
    <default class="furniture">
      <geom type="box" rgba="0.55 0.4 0.28 1" condim="4" friction="1 0.01 0.001"/>
    </default>
    <default class="wall">
      <geom type="box" rgba="0.86 0.84 0.78 1"/>
    </default>
    <default class="bin">
      <geom type="box" rgba="0.15 0.45 0.2 1" mass="0.6"/>
    </default>
  </default>
  <worldbody>
    <light pos="0 0 3" dir="0 0 -1" directional="true"/>
    <geom name="floor" type="plane" size="0 0 0.1" rgba="0.7 0.68 0.64 1"/>
    <geom class="wall" pos="3 0 0.75" size="0.05 3 0.75"/>
    <geom class="wall" pos="-3 0 0.75" size="0.05 3 0.75"/>
    <geom class="wall" pos="0 3 0.75" size="3 0.05 0.75"/>
    <geom class="wall" pos="0 -3 0.75" size="3 0.05 0.75"/>
    <body name="table" pos="0.75 0 0">
      <geom name="table_top" class="furniture" pos="0 0 0.73" size="0.25 0.45 0.02"/>
      <geom class="furniture" pos="0.2 0.4 0.355" size="0.025 0.025 0.355"/>
      <geom class="furniture" pos="0.2 -0.4 0.355" size="0.025 0.025 0.355"/>
      <geom class="furniture" pos="-0.2 0.4 0.355" size="0.025 0.025 0.355"/>
      <geom class="furniture" pos="-0.2 -0.4 0.355" size="0.025 0.025 0.355"/>
    </body>
    <body name="can_left" pos="0.62 0.28 0.81">
      <freejoint/>
      <geom name="can_left" type="cylinder" size="0.033 0.06" rgba="0.8 0.1 0.1 1" mass="0.05" condim="4" friction="1 0.02 0.001"/>
    </body>
    <body name="can_right" pos="0.62 -0.28 0.81">
      <freejoint/>
      <geom name="can_right" type="cylinder" size="0.033 0.06" rgba="0.1 0.3 0.8 1" mass="0.05" condim="4" friction="1 0.02 0.001"/>
    </body>
    <!-- An open bin from five boxes: MuJoCo collides a mesh by its convex hull, pieces keep it hollow. -->
    <body name="dustbin" pos="-1.3 -1.3 0">
      <freejoint/>
      <geom name="dustbin_bottom" class="bin" pos="0 0 0.01" size="0.18 0.18 0.01"/>
      <geom name="dustbin_wall_px" class="bin" pos="0.17 0 0.22" size="0.01 0.18 0.2"/>
      <geom name="dustbin_wall_nx" class="bin" pos="-0.17 0 0.22" size="0.01 0.18 0.2"/>
      <geom name="dustbin_wall_py" class="bin" pos="0 0.17 0.22" size="0.16 0.01 0.2"/>
      <geom name="dustbin_wall_ny" class="bin" pos="0 -0.17 0.22" size="0.16 0.01 0.2"/>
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
